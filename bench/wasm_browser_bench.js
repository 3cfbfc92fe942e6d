// The WebAssembly decoder in Chromium (issue 10): Debian's headless Chromium (playwright-core,
// as the e2e tests start it) loads the site's decoder from a loopback HTTP server, decodes a
// recorded .ibrac stream `rounds` times in a dedicated Worker (as the page does), and on the
// page's thread times the previews of each next frame's camera from the references before it:
// the quick preview (src/decoder/quick_preview.h) at each scale asked for, with its drawing
// (putImageData of the small image, drawImage scaled up to the canvas), and the full-size one.
// Prints medians and 90th percentiles of wall time (performance.now; the machine's load shows
// in them: give `uptime` with the figures).
// --threads 1,2,4: decode with each R_I thread count in turn, one Worker each (1: the plain
// module, ibrac_decoder.js; more: ibrac_decoder_mt.js with WebAssembly threads, which needs the
// cross-origin isolation this server's COOP/COEP headers give). A count given twice runs twice
// (interleave them: 1,2,1,2), and is reported once per run.
// --pipeline: also the page's own path of every frame, with the product's files (decoder_worker.js
// driven by worker_decoder.js's IbracWorkerDecoder, as app.js uses them, R_I on the first
// --threads count), each stage timed on the page with performance.now: the worker's decode (its
// decodeMs: the WebAssembly call, RGBA and hash included), the rest of the round trip (the record's
// copy and transfer, the worker's copy of the RGBA out of WebAssembly memory, both messages), and
// the draw (putImageData); and in the bench's worker, that RGBA copy alone.
// --hashes FILE: each run's frame hashes of its first round (one line a run: the thread count,
// then the hashes in stream order), to compare with `ibrac decode --hashes` of the same stream.
// Usage: node bench/wasm_browser_bench.js SITE_DIR STREAM.ibrac [--rounds N] [--scales 2,4]
//        [--threads 1,2,4] [--pipeline] [--hashes FILE]
'use strict';
const fs = require('fs');
const http = require('http');
const path = require('path');
const h = require(path.join(__dirname, '..', 'tests', 'web', 'harness.js'));

const PAGE = `<!doctype html><canvas id="c"></canvas>
<script src="ibrac_decoder.js"></script><script src="decoder.js"></script>
<script src="worker_decoder.js"></script>`;

const WORKER = `importScripts('decoder.js');
self.onmessage = async (ev) => {
  const { stream, rounds, scales, threads } = ev.data;
  const bytes = new Uint8Array(stream);
  const mt = threads > 1;
  importScripts(mt ? 'ibrac_decoder_mt.js' : 'ibrac_decoder.js');
  const dec = await IbracFrameDecoder.create(IbracDecoder, mt
    ? { ibracWorkers: threads - 1, mainScriptUrlOrBlob: new URL('ibrac_decoder_mt.js', self.location.href).href }
    : {});
  const out = { P: [], I: [], take: [], frames: [], hashes: [], threads: mt ? dec.setThreads(threads) : 1 };
  for (let r = 0; r < rounds; ++r) {
    dec.setHeader(bytes.subarray(0, 80));
    for (let pos = 80; pos < bytes.length;) {
      const size = new DataView(bytes.buffer, pos, 4).getUint32(0, true);
      const rec = bytes.subarray(pos, pos + 4 + size);
      pos += 4 + size;
      const t0 = performance.now();
      const f = dec.decode(rec);
      const ms = performance.now() - t0;
      if (out[f.type]) out[f.type].push(ms);
      if (f.type === 'P') {
        // decoder_worker.js's takeRgba: the frame copied out of WebAssembly memory to transfer.
        const t1 = performance.now();
        dec.rgba().slice();
        out.take.push(performance.now() - t1);
      }
      if (r > 0) continue;
      out.hashes.push(f.hash);
      const reduced = {};
      if (f.storedSlot >= 0 && dec.reduced) for (const s of scales) reduced[s] = dec.reduced(f.storedSlot, s);
      out.frames.push({ camera: f.camera, storedSlot: f.storedSlot, reduced });
    }
  }
  self.postMessage(out);
};`;

function serve(site) {
  const types = { '.js': 'text/javascript', '.wasm': 'application/wasm', '.html': 'text/html' };
  const server = http.createServer((req, res) => {
    const name = req.url.split('?')[0];
    // As `ibrac serve` does: cross-origin isolated, so that SharedArrayBuffer exists.
    res.setHeader('Cross-Origin-Opener-Policy', 'same-origin');
    res.setHeader('Cross-Origin-Embedder-Policy', 'require-corp');
    if (name === '/' || name === '/bench.html') {
      res.setHeader('Content-Type', 'text/html');
      return res.end(PAGE);
    }
    if (name === '/bench_worker.js') {
      res.setHeader('Content-Type', 'text/javascript');
      return res.end(WORKER);
    }
    const file = path.join(site, path.basename(name));
    if (!fs.existsSync(file)) {
      res.statusCode = 404;
      return res.end();
    }
    res.setHeader('Content-Type', types[path.extname(file)] || 'application/octet-stream');
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

function stats(v) {
  const s = [...v].sort((a, b) => a - b);
  const at = (q) => (s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : NaN);
  return `median ${at(0.5).toFixed(2)} ms, p90 ${at(0.9).toFixed(2)} ms (${s.length})`;
}

async function main() {
  const argv = process.argv.slice(2);
  const opt = (name, dflt) => {
    const i = argv.indexOf(name);
    return i >= 0 ? argv.splice(i, 2)[1] : dflt;
  };
  const rounds = +opt('--rounds', '3');
  const scales = opt('--scales', '2,4').split(',').map(Number);
  const threadRuns = opt('--threads', '1').split(',').map(Number);
  const hashFile = opt('--hashes', '');
  const pipelineAt = argv.indexOf('--pipeline');
  const pipeline = pipelineAt >= 0;
  if (pipeline) argv.splice(pipelineAt, 1);
  const [site, stream] = argv;
  if (!site || !stream) {
    console.error('usage: node bench/wasm_browser_bench.js SITE_DIR STREAM.ibrac [--rounds N] [--scales 2,4]');
    process.exit(2);
  }
  const web = path.join(__dirname, '..', 'web');
  const { chromium } = h.webRequire(web, 'playwright-core');
  const server = await serve(path.resolve(site));
  const browser = await chromium.launch(h.chromiumOptions());
  try {
    const page = await browser.newPage();
    await page.goto(`http://127.0.0.1:${server.address().port}/bench.html`);
    const bytes = [...fs.readFileSync(stream)];
    const result = await page.evaluate(async ({ bytes, rounds, scales, threadRuns, pipeline }) => {
      const runs = [];
      for (const threads of threadRuns) {
        const stream = new Uint8Array(bytes).buffer;
        const w = new Worker('bench_worker.js');
        runs.push(await new Promise((resolve, reject) => {
          w.onmessage = (ev) => resolve(ev.data);
          w.onerror = (ev) => reject(new Error('worker: ' + ev.message));
          w.postMessage({ stream, rounds, scales, threads }, [stream]);
        }));
        w.terminate();
      }
      const decoded = runs[0];
      // The previews, on this thread: each frame's camera from the references held before it.
      const full = await IbracFrameDecoder.create(IbracDecoder, {});
      const header = new Uint8Array(bytes.slice(0, 80));
      full.setHeader(header);
      const quick = {};
      for (const s of scales) {
        quick[s] = new IbracFrameDecoder(full.m);
        quick[s].setHeader(header);
      }
      const canvas = document.getElementById('c');
      canvas.width = full.width;
      canvas.height = full.height;
      const ctx = canvas.getContext('2d', { alpha: false });
      const times = { full: [] };
      for (const s of scales) times[s] = [];
      // The full-size preview needs the references themselves: decode the stream once more here.
      const recs = [];
      for (let pos = 80; pos < bytes.length;) {
        const size = bytes[pos] | (bytes[pos + 1] << 8) | (bytes[pos + 2] << 16) | (bytes[pos + 3] << 24);
        recs.push(new Uint8Array(bytes.slice(pos, pos + 4 + size)));
        pos += 4 + size;
      }
      // A decoder without quick previews (an older build, to compare decode times): none timed.
      const hasQuick = typeof full.quickPreview === 'function';
      if (!hasQuick) scales = [];
      for (let k = 0; k < recs.length; ++k) {
        if (k > 0) {
          const cam = decoded.frames[k].camera;
          for (const s of scales) {
            const t0 = performance.now();
            const q = quick[s].quickPreview(cam);
            const small = new OffscreenCanvas(q.width, q.height);
            const img = new ImageData(q.width, q.height);
            img.data.set(q.rgba);
            small.getContext('2d').putImageData(img, 0, 0);
            ctx.imageSmoothingEnabled = true;
            ctx.drawImage(small, 0, 0, canvas.width, canvas.height);
            times[s].push(performance.now() - t0);
          }
          const t0 = performance.now();
          full.preview(cam);
          times.full.push(performance.now() - t0);
        }
        const f = full.decode(recs[k]);
        for (const s of scales)
          if (f.storedSlot >= 0) quick[s].addQuickReference(f.storedSlot, decoded.frames[k].reduced[s], f.camera);
      }
      // The page's path, with the product's worker: decode, message back, draw.
      const stages = { decode: [], messages: [], draw: [], total: [] };
      if (pipeline) {
        const wd = new IbracWorkerDecoder(new Worker('decoder_worker.js?threads=' + threadRuns[0]), null, 0);
        for (let r = 0; r < rounds; ++r) {
          wd.setHeader(header, { width: full.width, height: full.height });
          for (const rec of recs) {
            const t0 = performance.now();
            const info = await wd.decode(rec);
            const t1 = performance.now();
            wd.draw(ctx);
            const t2 = performance.now();
            if (info.type !== 'P') continue;
            stages.decode.push(info.decodeMs);
            stages.messages.push(t1 - t0 - info.decodeMs);
            stages.draw.push(t2 - t1);
            stages.total.push(t2 - t0);
          }
        }
        wd.worker.terminate();
      }
      return { runs: runs.map((r) => ({ P: r.P, I: r.I, take: r.take, threads: r.threads, hashes: r.hashes })), times,
               stages, crossOriginIsolated: self.crossOriginIsolated };
    }, { bytes, rounds, scales, threadRuns, pipeline });
    console.log(`${path.basename(stream)} in ${await browser.version()}, ${rounds} rounds in a Worker` +
                (result.crossOriginIsolated ? ', cross-origin isolated' : ''));
    for (const run of result.runs) {
      console.log(`decode P-frames, ${run.threads} R_I thread(s): ${stats(run.P)}`);
      console.log(`decode I-frames, ${run.threads} R_I thread(s): ${stats(run.I)}`);
      console.log(`  P-frame RGBA copied out of WebAssembly memory: ${stats(run.take)}`);
    }
    if (hashFile)
      fs.writeFileSync(hashFile, result.runs.map((r) => [r.threads, ...r.hashes].join(' ') + '\n').join(''));
    if (pipeline) {
      const s = result.stages;
      console.log(`page path of a P-frame (decoder_worker.js, ${threadRuns[0]} R_I thread(s)):`);
      console.log(`  decode in the worker: ${stats(s.decode)}`);
      console.log(`  copies and messages: ${stats(s.messages)}`);
      console.log(`  draw (putImageData): ${stats(s.draw)}`);
      console.log(`  decode() call to pixels on the canvas: ${stats(s.total)}`);
    }
    for (const s of scales.filter((x) => result.times[x].length))
      console.log(`quick preview, scale ${s}, drawn: ${stats(result.times[s])}`);
    console.log(`full-size preview (R_I only): ${stats(result.times.full)}`);
  } finally {
    await browser.close();
    server.close();
  }
}

main().catch((e) => {
  console.error(e.message);
  process.exit(1);
});
