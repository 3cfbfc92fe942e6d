// Several browsers dragging at once against one server (issue 10: "no client starved, each gets
// at least a fifth of the frame rate it gets alone"). One `ibrac serve` on loopback, N pages of
// one headless Chromium (separate browser contexts: separate sessions, workers and decoders),
// each in a closed loop: it asks for the next view of an orbit (2 degrees on) as soon as the
// frame for the last one is on its canvas. First client 0 drags alone, then all N together;
// per client: frames drawn per second, camera-to-canvas latency (median, p90).
//
//   node bench/web_many.js --ibrac build/bin/ibrac [--clients 8] [--seconds 30] [--size 512x512]
//        [--scene builtin:volume] [--transport ibrac|av1] [--quality fast]
//        [--extra "--background-references on"]   (more of serve's options)
//        [--log FILE]   (serve --verbose's log of both phases into FILE, for bench/web_many_log.js)
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('../tests/web/harness');

const opts = Object.assign({
  clients: '8', seconds: '30', size: '512x512', scene: 'builtin:volume', transport: 'ibrac', quality: 'fast',
}, h.args());
if (!opts.ibrac) {
  console.error('usage: node bench/web_many.js --ibrac PATH [--clients N] [--seconds S] [--size WxH] [--scene S] [--transport T]');
  process.exit(2);
}
const { chromium } = h.webRequire(path.join(__dirname, '..', 'web'), 'playwright-core');

const median = (v) => (v.length ? [...v].sort((a, b) => a - b)[v.length >> 1] : NaN);
const pct = (v, p) => (v.length ? [...v].sort((a, b) => a - b)[Math.min(v.length - 1, Math.floor(p * v.length))] : NaN);
const f1 = (x) => (Number.isFinite(x) ? x.toFixed(1) : '-');

// In the page: orbit for `seconds`, one request at a time; resolves with each step's latency.
function dragInPage({ seconds, phase }) {
  return (async () => {
    const start = window.ibrac.state().view;
    const end = performance.now() + seconds * 1000;
    const lat = [];
    for (let i = 1; performance.now() < end; ++i) {
      const view = { ...start, azimuth: start.azimuth + 2 * i + 1000 * phase, target: [...start.target] };
      const r = await window.ibrac.requestView(view);
      if (!r.unchanged) lat.push(r.latencyMs);
    }
    return lat;
  })();
}

let aloneLog = 0;
h.run('web_many', 30 * 60 * 1000, async () => {
  const n = +opts.clients, seconds = +opts.seconds;
  const server = await h.startServer(opts.ibrac, ['--scene', opts.scene, '--size', opts.size, '--quality', opts.quality,
    '--transport', opts.transport, '--rest-ms', '0', '--max-sessions', String(n + 2),
    ...(opts.log ? ['--verbose'] : []), ...(opts.extra ? opts.extra.split(' ').filter(Boolean) : [])]);
  // Pages in background tabs must not be throttled: all of them drag at once.
  const browser = await chromium.launch(h.chromiumOptions({
    args: [...h.CHROMIUM_FLAGS, '--disable-renderer-backgrounding', '--disable-background-timer-throttling'],
  }));
  try {
    const query = opts.transport === 'ibrac' ? '?transport=ibrac' : '?transport=' + opts.transport;
    const pages = [];
    for (let i = 0; i < n; ++i) {
      const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
      const page = await context.newPage();
      await page.goto(server.url + query);
      await page.evaluate(() => window.ibrac.ready);
      pages.push(page);
    }
    const transport = (await pages[0].evaluate(() => window.ibrac.state())).transport;
    const report = (label, lat) => {
      const fps = lat.length / seconds;
      console.log(`${label.padEnd(22)} ${f1(fps).padStart(5)} frames/s   latency median ${f1(median(lat)).padStart(6)} ms, p90 ${f1(pct(lat, 0.9)).padStart(6)} ms`);
      return fps;
    };
    console.log(`\n${opts.scene} ${opts.size} --quality ${opts.quality}${opts.extra ? ' ' + opts.extra : ''}, transport ${transport}, ${n} clients, ${seconds} s per phase, ${os.cpus().length} cores`);
    const alone = report('client 0 alone', await pages[0].evaluate(dragInPage, { seconds, phase: 0 }));
    aloneLog = server.stderr().length;
    const together = await Promise.all(pages.map((p, i) => p.evaluate(dragInPage, { seconds, phase: i + 1 })));
    const rates = together.map((lat, i) => report(`client ${i} of ${n} at once`, lat));
    const worst = Math.min(...rates);
    console.log(`all together: ${f1(rates.reduce((a, b) => a + b, 0))} frames/s in all; the slowest client gets ` +
                `${f1(100 * worst / alone)}% of client 0's rate alone (issue 10 asks at least 20%: ${worst >= alone / 5 ? 'met' : 'NOT met'})`);
    for (const p of pages) {
      const st = await p.evaluate(() => window.ibrac.state());
      if (st.hashMismatches) throw new Error('a client decoded ' + st.hashMismatches + ' frames unlike the server');
    }
  } finally {
    await browser.close();
    await server.stop();
    if (opts.log) {
      const log = server.stderr();
      fs.writeFileSync(opts.log, log.slice(0, aloneLog) + 'ibrac: --- all clients at once ---\n' + log.slice(aloneLog));
    }
  }
});
