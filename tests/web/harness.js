// Shared pieces of the web tests: command-line arguments, a hard time limit, starting and
// always stopping `ibrac serve` on a free loopback port, loading the WebAssembly decoder under
// node, and the npm packages of web/ (ws, playwright-core).
'use strict';
const { spawn } = require('child_process');
const fs = require('fs');
const path = require('path');

// --ibrac PATH --site DIR --web DIR --out DIR --record PATH, all optional per test.
function args() {
  const a = {};
  const argv = process.argv.slice(2);
  for (let i = 0; i + 1 < argv.length; i += 2) {
    if (!argv[i].startsWith('--')) throw new Error('bad argument ' + argv[i]);
    a[argv[i].slice(2)] = argv[i + 1];
  }
  return a;
}

const children = new Set();
function killChildren() {
  for (const c of children) {
    try { c.kill('SIGKILL'); } catch (e) { /* already gone */ }
  }
}
process.on('exit', killChildren);

// Fails the test if it has not finished within `ms`.
function timeLimit(ms, name) {
  const t = setTimeout(() => {
    printVerboseLogs();
    console.error(name + ': FAILED: time limit of ' + ms / 1000 + ' s exceeded');
    killChildren();
    process.exit(1);
  }, ms);
  return () => clearTimeout(t);
}

// The logs of the servers started with -v (each frame's type, references and times), printed
// when the test fails: what a failure seen once under load needs to be read afterwards.
const verboseLogs = [];
function printVerboseLogs() {
  for (const l of verboseLogs) console.error('ibrac serve -v (server ' + l.n + ') log:\n' + l.text());
}

// Runs `main` and exits 0 on success, 1 with the error on failure.
function run(name, ms, main) {
  const done = timeLimit(ms, name);
  main().then(
    () => { done(); console.log(name + ': passed'); killChildren(); process.exit(0); },
    (e) => {
      done();
      printVerboseLogs();
      console.error(name + ': FAILED: ' + (e && e.stack ? e.stack : e));
      killChildren();
      process.exit(1);
    });
}

// Starts `ibrac serve --port 0 ...extra` on 127.0.0.1 (or opts.bind) and resolves with {url,
// wsUrl, token, proc, stop(), stderr()} once it prints its address; url and wsUrl lead to
// 127.0.0.1 and carry no token (token: the one printed, if any). With -v in `extra`, its log is
// printed should the test fail.
function startServer(ibrac, extra, opts = {}) {
  return new Promise((resolve, reject) => {
    const proc = spawn(ibrac, ['serve', '--bind', opts.bind || '127.0.0.1', '--port', '0', ...extra],
                       { stdio: ['ignore', 'pipe', 'pipe'] });
    children.add(proc);
    let out = '', err = '';
    proc.stderr.on('data', (d) => { err += d; });
    if (extra.includes('-v')) verboseLogs.push({ n: verboseLogs.length + 1, text: () => err });
    proc.stdout.on('data', (d) => {
      out += d;
      const m = /serving http:\/\/[^\s/]+:(\d+)\/(?:\?token=([^\s]+))? /.exec(out);
      if (m) {
        const url = 'http://127.0.0.1:' + m[1] + '/';
        resolve({
          url, port: +m[1], token: m[2], wsUrl: url.replace('http://', 'ws://') + 'ws', proc,
          stderr: () => err,
          stop: () => new Promise((res) => {
            if (proc.exitCode !== null) return res(proc.exitCode);
            proc.once('exit', (code, signal) => { children.delete(proc); res(code === null ? signal : code); });
            proc.kill('SIGTERM');
          }),
        });
      }
    });
    proc.once('exit', (code) => reject(new Error('ibrac serve exited with ' + code + ' before listening: ' + err)));
  });
}

// The npm packages live in web/node_modules (scripts/setup runs `npm ci` there).
function webRequire(webDir, name) {
  const p = path.join(webDir, 'node_modules', name);
  if (!fs.existsSync(p))
    throw new Error(p + ' is missing: run `npm ci` in web/ (scripts/setup does)');
  return require(p);
}

// The WebAssembly decoder of the built site, wrapped by web/decoder.js.
async function loadDecoder(siteDir) {
  const factory = require(path.join(siteDir, 'ibrac_decoder.js'));
  const IbracFrameDecoder = require(path.join(siteDir, 'decoder.js'));
  const wasmBinary = fs.readFileSync(path.join(siteDir, 'ibrac_decoder.wasm'));
  return IbracFrameDecoder.create(factory, { wasmBinary });
}

// The WebAssembly decoder as IbracSession's `dec`, each P- or I-frame's info with its record's
// slot, frame number and the (slot, number) names of the references it is predicted from
// (docs/bitstream.md 3.1), for the tests of which references the server names.
function namingDecoder(wasm) {
  return {
    setHeader: (b, m) => wasm.setHeader(b, m),
    decode: (b, m) => {
      const info = wasm.decode(b, m);
      const v = new DataView(b.buffer, b.byteOffset, b.byteLength);
      info.slot = b[6];
      info.number = v.getUint32(8, true);
      info.names = [];
      for (let k = 0; k < b[7]; ++k) info.names.push([b[120 + 5 * k], v.getUint32(121 + 5 * k, true)]);
      return info;
    },
  };
}

// A raw WebSocket client of `url` (the `ws` package's WebSocket): every text message parsed,
// every binary message kept, in order, in c.msgs; c.send(object) sends one as JSON.
function rawClient(WebSocket, url) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    ws.binaryType = 'arraybuffer';
    const c = { ws, msgs: [], send: (o) => ws.send(JSON.stringify(o)) };
    ws.on('message', (data, isBinary) => {
      c.msgs.push(isBinary ? new Uint8Array(data) : JSON.parse(data.toString()));
    });
    ws.on('open', () => resolve(c));
    ws.on('error', reject);
  });
}

// The [text, binary] pairs of the frames a rawClient received so far (JSON frame headers).
function framesOf(c) {
  const out = [];
  for (let i = 0; i + 1 < c.msgs.length; ++i)
    if (c.msgs[i].type === 'frame') out.push([c.msgs[i], c.msgs[i + 1]]);
  return out;
}

// Resolves with the next value `take()` returns that is not undefined, polling every 10 ms.
function waitFor(take, what, ms = 20000) {
  return new Promise((resolve, reject) => {
    const start = Date.now();
    const poll = () => {
      let v;
      try { v = take(); } catch (e) { return reject(e); }
      if (v !== undefined) return resolve(v);
      if (Date.now() - start > ms) return reject(new Error('timed out waiting for ' + what));
      setTimeout(poll, 10);
    };
    poll();
  });
}

// An 8-bit RGB or RGBA, non-interlaced PNG file (what `ibrac render` writes) as
// {width, height, rgb}: the RGB bytes in row order, for hashing against a frame.
function readPng(file) {
  const zlib = require('zlib');
  const buf = fs.readFileSync(file);
  if (buf.readUInt32BE(0) !== 0x89504e47) throw new Error(file + ': not a PNG');
  let width = 0, height = 0, channels = 0;
  const idat = [];
  for (let p = 8; p < buf.length;) {
    const len = buf.readUInt32BE(p), type = buf.toString('latin1', p + 4, p + 8);
    const body = buf.subarray(p + 8, p + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      channels = { 2: 3, 6: 4 }[body[9]];
      if (body[8] !== 8 || !channels || body[12] !== 0) throw new Error(file + ': not 8-bit RGB(A)');
    } else if (type === 'IDAT') {
      idat.push(body);
    }
    p += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const out = Buffer.alloc(stride * height);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let i = 0; i < stride; ++i) {
      const a = i >= channels ? out[y * stride + i - channels] : 0;
      const b = y > 0 ? out[(y - 1) * stride + i] : 0;
      const c = i >= channels && y > 0 ? out[(y - 1) * stride + i - channels] : 0;
      let pred = 0;
      if (filter === 1) pred = a;
      else if (filter === 2) pred = b;
      else if (filter === 3) pred = (a + b) >> 1;
      else if (filter === 4) {
        const pa = Math.abs(b - c), pb = Math.abs(a - c), pc = Math.abs(a + b - 2 * c);
        pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + i] = (line[i] + pred) & 255;
    }
  }
  const rgb = Buffer.alloc(width * height * 3);
  for (let i = 0; i < width * height; ++i) out.copy(rgb, 3 * i, channels * i, channels * i + 3);
  return { width, height, rgb };
}

// FNV-1a 64 of bytes as 16 hex digits (base/hash.h frame_hash over RGB bytes).
function fnv1a64(bytes) {
  let hash = 0xcbf29ce484222325n;
  const prime = 0x100000001b3n, mask = 0xffffffffffffffffn;
  for (const b of bytes) hash = ((hash ^ BigInt(b)) * prime) & mask;
  return hash.toString(16).padStart(16, '0');
}

function sleep(ms) { return new Promise((r) => setTimeout(r, ms)); }

// The page's quick preview (src/decoder/quick_preview.h), from the user's side: a one-finger
// step of 6 pixels at the canvas' centre, dispatched as pointer events, and what the canvas
// holds within that same input event, before any frame can answer it: the page's state (drawn,
// badge, quick previews made for the step), the PSNR against the frame it moved from, the share
// of pixels changed and the luminance variance (a blank canvas has none).
function quickPreviewStep(page, pointerId) {
  return page.evaluate((id) => {
    const c = document.getElementById('view');
    const r = c.getBoundingClientRect();
    const x = r.left + r.width / 2, y = r.top + r.height / 2;
    const ctx2 = c.getContext('2d');
    const before = ctx2.getImageData(0, 0, c.width, c.height).data.slice();
    const previewsBefore = window.ibrac.state().quickPreviews;
    const ev = (type, px) => c.dispatchEvent(new PointerEvent(type, {
      pointerId: id, pointerType: 'touch', clientX: px, clientY: y, bubbles: true, button: 0, buttons: 1 }));
    ev('pointerdown', x);
    ev('pointermove', x + 6);
    const after = ctx2.getImageData(0, 0, c.width, c.height).data;
    const st = window.ibrac.state();
    ev('pointerup', x + 6);
    let se = 0, changed = 0, sum = 0, sum2 = 0;
    for (let i = 0; i < after.length; i += 4) {
      for (let k = 0; k < 3; ++k) se += (after[i + k] - before[i + k]) ** 2;
      if (after[i] !== before[i] || after[i + 1] !== before[i + 1] || after[i + 2] !== before[i + 2]) ++changed;
      const l = 0.299 * after[i] + 0.587 * after[i + 1] + 0.114 * after[i + 2];
      sum += l;
      sum2 += l * l;
    }
    const n = after.length / 4;
    return { drawn: st.drawn, badge: st.badge, quickPreviews: st.quickPreviews - previewsBefore,
             psnr: 10 * Math.log10(255 * 255 / (se / (3 * n))), changed: changed / n,
             variance: sum2 / n - (sum / n) ** 2 };
  }, pointerId);
}

// How every browser test and benchmark starts Debian's Chromium: headless, no GPU, nothing
// fetched from the network behind the test's back. `more` adds to or overrides the options
// (viewport, deviceScaleFactor, args).
const CHROMIUM_FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];
function chromiumOptions(more = {}) {
  return Object.assign({ executablePath: '/usr/bin/chromium', headless: true, args: CHROMIUM_FLAGS }, more);
}

module.exports = { args, run, startServer, webRequire, loadDecoder, namingDecoder, rawClient, framesOf,
                   waitFor, sleep, readPng, fnv1a64, quickPreviewStep, CHROMIUM_FLAGS, chromiumOptions };
