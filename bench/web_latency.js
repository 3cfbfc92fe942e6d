// Web remote-rendering benchmark (issue 4): `ibrac serve` on loopback, the page in headless
// Chromium, an interaction of N orbit steps. For each step the page sends one camera message
// and waits until that camera's exact derived frame is on the canvas. Measured per step:
//   latency  camera message sent -> derived frame drawn (performance.now() in the page)
//   decode   the WebAssembly decoder's time for the frame (I and P separately)
//   bytes    the frame record, and what canvas.toBlob makes of the same frame as JPEG (q 0.75)
//            and PNG
// Prints a table and appends one row per run to a CSV file.
//
//   node bench/web_latency.js --ibrac build/bin/ibrac [--scene builtin:volume] [--size 512x512]
//        [--steps 40] [--step 2] [--quality high] [--csv bench/results/web_latency.csv]
//        [--transport ibrac|av1|vp9|h264] [--rest-ms 0] [--extra "--derived-references"]
//        [--page-query worker=0]   (the page's address query: worker=0 decodes on the page's thread)
//        [--server-log FILE]   (serve's stderr; with --extra -v its log of every frame)
//        [--steps-json FILE]   (each step's stages, each decoded frame, each walk ahead)
//        [--path forth-back]   (the first half of the steps turns one way, the second half back
//                               to the start: a path that returns, for reference reuse)
// --transport (default ibrac, the figures before protocol 2) is serve's; a video transport's
// decode time is the Worker's (WebCodecs and the plane hash), and its bytes count every record.
// --rest-ms (default 0: off) is serve's too: this benchmark's steps are paced by its own
// measurements, so with rest frames on, a step would often wait for the full render of the
// rest frame before it, which is not what dragging costs.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('../tests/web/harness');

const opts = Object.assign({
  scene: 'builtin:volume', size: '512x512', steps: '40', step: '2', quality: 'high',
  csv: path.join(__dirname, 'results', 'web_latency.csv'), extra: '', transport: 'ibrac', 'rest-ms': '0',
  path: 'forth',
}, h.args());
if (!opts.ibrac) {
  console.error('usage: node bench/web_latency.js --ibrac PATH [--scene S] [--size WxH] [--steps N] [--step DEG]');
  process.exit(2);
}
const webDir = path.join(__dirname, '..', 'web');
const { chromium } = h.webRequire(webDir, 'playwright-core');

const median = (v) => {
  if (!v.length) return NaN;
  const s = [...v].sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : 0.5 * (s[m - 1] + s[m]);
};
const mean = (v) => v.reduce((a, b) => a + b, 0) / v.length;
const sum = (v) => v.reduce((a, b) => a + b, 0);
const pct = (v, p) => [...v].sort((a, b) => a - b)[Math.min(v.length - 1, Math.floor(p * v.length))];

h.run('web_latency', 30 * 60 * 1000, async () => {
  const steps = +opts.steps, stepDeg = +opts.step;
  const extra = opts.extra ? opts.extra.split(' ').filter(Boolean) : [];
  // The CSV's `extra` column names a video transport (ibrac rows stay as they were).
  const label = (opts.transport !== 'ibrac' ? ['--transport', opts.transport] : [])
    .concat(opts['rest-ms'] !== '0' ? ['--rest-ms', opts['rest-ms']] : []).concat(extra)
    .concat(opts.path !== 'forth' ? ['(path ' + opts.path + ')'] : []);
  const server = await h.startServer(opts.ibrac, ['--scene', opts.scene, '--size', opts.size,
                                                  '--quality', opts.quality, '--transport', opts.transport,
                                                  '--rest-ms', opts['rest-ms'],
                                                  ...extra]);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-bench-'));
  const context = await chromium.launchPersistentContext(profile,
    h.chromiumOptions({ viewport: { width: 1280, height: 900 } }));
  const rows = [];
  let extraFigures = null;
  try {
    const page = context.pages()[0] || (await context.newPage());
    await page.goto(server.url + (opts['page-query'] ? '?' + opts['page-query'] : ''));
    await page.evaluate(() => window.ibrac.ready);
    // Main-thread tasks over 50 ms during the drag: what a decoder on the page costs its input.
    await page.evaluate(() => {
      window.benchLongTasks = [];
      new PerformanceObserver((l) => { for (const e of l.getEntries()) window.benchLongTasks.push(e.duration); })
        .observe({ entryTypes: ['longtask'] });
    });
    const start = await page.evaluate(() => window.ibrac.state().view);
    for (let i = 1; i <= steps; ++i) {
      const k = opts.path === 'forth-back' && 2 * i > steps ? steps - i : i;
      const view = { ...start, azimuth: start.azimuth + stepDeg * k, target: [...start.target] };
      const r = await page.evaluate((v) => window.ibrac.requestView(v), view);
      const sizes = await page.evaluate(() => window.ibrac.imageSizes());
      rows.push({ ...r, ...sizes });
    }
    extraFigures = {
      longTasks: await page.evaluate(() => window.benchLongTasks),
      previewMs: await page.evaluate(() => window.ibrac.previewMs()),
      thread: (await page.evaluate(() => window.ibrac.state())).decoderThread,
      predictions: (await page.evaluate(() => window.ibrac.state())).predictions,
    };
    const log = await page.evaluate(() => window.ibrac.log);
    // --steps-json FILE: every step's stages, every frame the page decoded (hidden ones too)
    // and every walk ahead, on the page's clock (bench/web_tail.js reads it).
    if (opts['steps-json']) {
      fs.writeFileSync(opts['steps-json'], JSON.stringify({ scene: opts.scene, transport: opts.transport,
                                                            steps: rows, frames: log, predictions: extraFigures.predictions }));
    }
    // Hidden references answer no step, so the rows miss their bytes: count them here.
    const hidden = log.filter((f) => f.hidden);
    extraFigures.hidden = hidden.length;
    extraFigures.hiddenBytes = hidden.reduce((a, f) => a + f.bytes, 0);
    extraFigures.hiddenWireBytes = hidden.reduce((a, f) => a + f.wireBytes, 0);
    const bad = log.filter((f) => f.hash !== f.serverHash).length;
    if (bad) throw new Error(bad + ' frames differ from the server');
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
    // --server-log FILE (with --extra -v): serve's log of every frame, e.g. each P-frame's
    // references (encoder/second_reference.h).
    if (opts['server-log']) fs.writeFileSync(opts['server-log'], server.stderr());
  }

  // A step waited for a full render when its answer is an I-frame or, in a video transport, a
  // frame that came with a reference rendered ahead of the drag (rendered_fraction 1).
  const full = (r) => r.type === 'I' || r.rendered >= 1;
  const P = rows.filter((r) => !full(r)), I = rows.filter(full);
  const lat = rows.map((r) => r.latencyMs);
  const latP = P.map((r) => r.latencyMs);
  const decP = P.map((r) => r.decodeMs), decI = I.map((r) => r.decodeMs);
  const dec = rows.map((r) => r.decodeMs);
  const bytes = rows.map((r) => r.bytes), jpeg = rows.map((r) => r.jpeg75), png = rows.map((r) => r.png);
  const [w, hgt] = opts.size.split('x').map(Number);
  const bpp = (b) => (8 * b) / (w * hgt);
  const summary = {
    date: new Date().toISOString().slice(0, 10), scene: opts.scene, size: opts.size, quality: opts.quality,
    extra: label.join(' '), steps, step_deg: stepDeg, p_frames: P.length, i_frames: I.length,
    latency_median_ms: median(lat), latency_p90_ms: pct(lat, 0.9), latency_p_median_ms: median(latP),
    encode_p_median_ms: median(P.map((r) => r.encodeMs)), encode_i_median_ms: median(I.map((r) => r.encodeMs)),
    decode_p_median_ms: median(decP), decode_i_median_ms: median(decI),
    decode_fps: 1000 / mean(dec), decode_p_fps: 1000 / median(decP),
    // Every byte sent during the drag, per step: the steps' frames and the hidden references.
    bytes_mean: (sum(bytes) + extraFigures.hiddenBytes) / rows.length,
    wire_bytes_mean: (sum(rows.map((r) => r.wireBytes)) + extraFigures.hiddenWireBytes) / rows.length,
    hidden_bytes_mean: extraFigures.hiddenBytes / rows.length, bytes_p_median: median(P.map((r) => r.bytes)), bytes_i_median: median(I.map((r) => r.bytes)),
    jpeg75_mean: mean(jpeg), png_mean: mean(png),
  };
  summary.ratio_jpeg = summary.jpeg75_mean / summary.bytes_mean;
  summary.ratio_png = summary.png_mean / summary.bytes_mean;

  const f1 = (x) => (Number.isFinite(x) ? x.toFixed(1) : '-');
  const kb = (x) => (Number.isFinite(x) ? (x / 1000).toFixed(1) + ' kB' : '-');
  console.log(`\n${opts.scene} ${opts.size} quality ${opts.quality} ${summary.extra}: ${steps} steps of ${stepDeg} deg, ` +
              `${P.length} P-frames, ${I.length} I-frames`);
  console.log(`camera -> frame on canvas   median ${f1(summary.latency_median_ms)} ms (P-frames ${f1(summary.latency_p_median_ms)} ms), p90 ${f1(summary.latency_p90_ms)} ms`);
  // p99 of 55-60 steps (pct: the element at floor(0.99 n)) is the worst of them. A step answered
  // by an I-frame waited for a full render.
  console.log(`                            p99 ${f1(pct(lat, 0.99))} ms, max ${f1(Math.max(...lat))} ms; ` +
              `${I.length} of ${rows.length} steps waited for a full render`);
  // Issue 10's latency target is for P-frames: their own tail, without the full renders (not a
  // CSV column: the committed CSV's columns stay as they are).
  console.log(`                            P-frames: p90 ${f1(pct(latP, 0.9))} ms, p99 ${f1(pct(latP, 0.99))} ms, ` +
              `max ${f1(Math.max(...latP))} ms`);
  console.log(`server encode               P median ${f1(summary.encode_p_median_ms)} ms, I median ${f1(summary.encode_i_median_ms)} ms`);
  // What R_M ray-cast for the P-frames (their possible hits): the load-independent part of it.
  const pct2 = (x) => (Number.isFinite(x) ? (100 * x).toFixed(2) + '%' : '-');
  console.log(`P-frames ray-cast           median ${pct2(median(P.map((r) => r.rendered)))} of the pixels, ` +
              `mean ${pct2(mean(P.map((r) => r.rendered)))}`);
  // A P-frame's latency stage by stage (medians of the P-frames' own figures; not CSV columns).
  // `at the page`: camera message sent -> its frame's message handed to the decoder (the
  // server: encode_ms, which for a video transport is IBRAC's part, the codec's
  // video_encode_ms after it, the server's own decode and hash; its queue; the socket). `in the
  // page`: the rest, of which WebCodecs (the Worker's decode), the plane hash when the frame
  // waited for it (a video frame is drawn before its hash since session 10), the draw, and the
  // messages (the WebAssembly decoder's record parsing, Worker messages, the event loop).
  const stage = (f) => f1(median(P.map(f).filter(Number.isFinite)));
  const fin = (x) => (Number.isFinite(x) ? x : NaN);
  const video = P.some((r) => Number.isFinite(r.codecMs));
  const hashMs = (r) => r.decodeMs - r.codecMs;
  const waited = (r) => (video ? r.codecMs + (r.drawnBeforeHash ? 0 : hashMs(r)) : r.decodeMs);
  console.log(`P-frame stages (median)     at the page ${stage((r) => r.receivedMs)} ms: encode ${stage((r) => r.encodeMs)} ms` +
              (video ? ` then the codec's ${stage((r) => fin(r.videoEncodeMs))} ms` : '') +
              `, the rest ${stage((r) => r.receivedMs - r.encodeMs - (fin(r.videoEncodeMs) || 0))} ms`);
  console.log(`                            in the page ${stage((r) => r.latencyMs - r.receivedMs)} ms: ` +
              (video ? `WebCodecs ${stage((r) => r.codecMs)} ms, plane hash ${stage(hashMs)} ms ` +
                       `(${P.filter((r) => r.drawnBeforeHash).length} of ${P.length} drawn before it), `
                     : `decode ${stage((r) => r.decodeMs)} ms, `) +
              `draw ${stage((r) => r.drawMs)} ms, messages ${stage((r) => r.latencyMs - r.receivedMs - waited(r) - r.drawMs)} ms`);
  console.log(`decode in Chromium          P median ${f1(summary.decode_p_median_ms)} ms (${f1(summary.decode_p_fps)} fps), ` +
              `I median ${f1(summary.decode_i_median_ms)} ms; all frames ${f1(summary.decode_fps)} fps`);
  console.log(`bytes per step              ${opts.transport} ${kb(summary.bytes_mean)} (${bpp(summary.bytes_mean).toFixed(3)} bpp; P median ${kb(summary.bytes_p_median)}, I median ${kb(summary.bytes_i_median)})`);
  console.log(`                            on the wire with the frame headers ${kb(summary.wire_bytes_mean)}`);
  console.log(`                            JPEG q75 ${kb(summary.jpeg75_mean)} (${f1(summary.ratio_jpeg)}x), PNG ${kb(summary.png_mean)} (${f1(summary.ratio_png)}x)`);

  const lt = extraFigures.longTasks, pv = extraFigures.previewMs;
  console.log(`references in the background ${extraFigures.hidden} (hidden frames, protocol.md 3.3), ` +
              `${kb(summary.hidden_bytes_mean)} per step of the bytes above`);
  console.log(`decoder thread              ${extraFigures.thread} (page query: ${opts['page-query'] || 'none'})`);
  // Issue 10: the Worker's walks run while the server renders (web/worker_decoder.js predict).
  const pr = extraFigures.predictions;
  if (pr) {
    console.log(`walks run ahead             ${pr.run} of ${pr.asked} views asked, median ${f1(median(pr.ms))} ms; ` +
                `P-frames that found theirs ${pr.hits}, that did not ${pr.misses} (page query: predict=0 turns it off)`);
    // Decoder::predict walks the second reference only while the server names it.
    if (pr.walksRun !== undefined && pr.run > 0) {
      console.log(`                            ${pr.walksRun} references walked for them, ${pr.walks} of those walks ` +
                  `used by their frames` + (pr.seconds !== undefined ? `; ${pr.seconds} views asked for a second walk` : ''));
    }
  }
  console.log(`preview on the canvas       ${pv.length} drawn, median ${f1(median(pv))} ms after the view changed, p90 ${f1(pct(pv, 0.9))} ms`);
  console.log(`main-thread tasks > 50 ms   ${lt.length}, ${f1(lt.reduce((a, b) => a + b, 0))} ms in all, longest ${f1(Math.max(0, ...lt))} ms`);

  if (opts.csv && opts.csv !== 'none') {
    const keys = Object.keys(summary);
    const exists = fs.existsSync(opts.csv);
    fs.mkdirSync(path.dirname(opts.csv), { recursive: true });
    const fmt = (v) => (typeof v !== 'number' ? '"' + v + '"'
      : !Number.isFinite(v) ? '' : Number.isInteger(v) ? String(v) : v.toFixed(3));
    fs.appendFileSync(opts.csv, (exists ? '' : keys.join(',') + '\n') + keys.map((k) => fmt(summary[k])).join(',') + '\n');
    console.log('appended to ' + opts.csv);
  }
});
