// A real drag in the page (issue 10): `ibrac serve` on loopback, the page in headless Chromium,
// the mouse held down and moved every `--every` ms (16: one move per animation frame, as a
// user's drag), so that the page sends a camera message per animation frame and the server
// answers the newest it has. Measured: the drawn P-frames' latency (camera message sent -> the
// frame decoded in the page: the session's own figure, which the draw follows in the same
// task), the Worker's decode, and how many P-frames found the walk the Worker ran ahead for
// their view (web/worker_decoder.js predict).
//
//   node bench/web_drag.js --ibrac build/bin/ibrac [--scene builtin:volume] [--size 512x512]
//        [--moves 120] [--every 16] [--px 3] [--page-query predict=0] [--extra "..."]
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('../tests/web/harness');

const opts = Object.assign({ scene: 'builtin:volume', size: '512x512', moves: '120', every: '16', px: '3',
                             extra: '', 'page-query': '' }, h.args());
if (!opts.ibrac) {
  console.error('usage: node bench/web_drag.js --ibrac PATH [--scene S] [--moves N] [--every MS] [--px PIXELS]');
  process.exit(2);
}
const { chromium } = h.webRequire(path.join(__dirname, '..', 'web'), 'playwright-core');
const median = (v) => {
  const s = [...v].sort((a, b) => a - b);
  return s.length ? (s.length % 2 ? s[s.length >> 1] : 0.5 * (s[(s.length >> 1) - 1] + s[s.length >> 1])) : NaN;
};
const pct = (v, p) => [...v].sort((a, b) => a - b)[Math.min(v.length - 1, Math.floor(p * v.length))];
const f1 = (x) => (Number.isFinite(x) ? x.toFixed(1) : '-');

h.run('web_drag', 3 * 60 * 1000, async () => {
  const extra = opts.extra ? opts.extra.split(' ').filter(Boolean) : [];
  const server = await h.startServer(opts.ibrac, ['--scene', opts.scene, '--size', opts.size, '--transport', 'ibrac',
                                                  '--rest-ms', '0', ...extra]);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-drag-'));
  const context = await chromium.launchPersistentContext(profile, h.chromiumOptions({ viewport: { width: 1280, height: 900 } }));
  let log, before, after;
  try {
    const page = context.pages()[0] || (await context.newPage());
    await page.goto(server.url + (opts['page-query'] ? '?' + opts['page-query'] : ''));
    await page.evaluate(() => window.ibrac.ready);
    const box = await page.locator('#view').boundingBox();
    const x0 = box.x + box.width / 4, y = box.y + box.height / 2;
    const first = (await page.evaluate(() => window.ibrac.log.length));
    before = (await page.evaluate(() => window.ibrac.state())).predictions;
    await page.mouse.move(x0, y);
    await page.mouse.down();
    const t0 = Date.now();
    for (let i = 1; i <= +opts.moves; ++i) {
      await page.mouse.move(x0 + (+opts.px) * (i % 100), y);  // back to the start every 100 moves
      const wait = t0 + i * +opts.every - Date.now();
      if (wait > 0) await h.sleep(wait);
    }
    await page.mouse.up();
    await page.evaluate(() => window.ibrac.settled());
    log = (await page.evaluate(() => window.ibrac.log)).slice(first);
    after = (await page.evaluate(() => window.ibrac.state())).predictions;
    const bad = log.filter((f) => f.hash !== f.serverHash).length;
    if (bad) throw new Error(bad + ' frames differ from the server');
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
  }
  // A video frame that came with a reference rendered ahead (rendered 1) waited for a full render.
  const P = log.filter((f) => f.type === 'P' && !(f.rendered >= 1));
  const drawn = P.filter((f) => f.drawn && Number.isFinite(f.latencyMs));
  const lat = drawn.map((f) => f.latencyMs);
  console.log(`\n${opts.scene} ${opts.size}: ${opts.moves} moves every ${opts.every} ms, ${log.length} frames ` +
              `(${P.length} P, ${log.length - P.length} I), page query: ${opts['page-query'] || 'none'}`);
  console.log(`P-frames drawn              ${drawn.length}: camera -> decoded median ${f1(median(lat))} ms, ` +
              `p90 ${f1(pct(lat, 0.9))} ms, p99 ${f1(pct(lat, 0.99))} ms`);
  console.log(`decode in the Worker        P median ${f1(median(P.map((f) => f.decodeMs)))} ms`);
  if (after && before) {
    const d = (k) => after[k] - before[k];
    console.log(`walks run ahead             ${d('run')} of ${d('asked')} views asked, median ` +
                `${f1(median(after.ms.slice(before.ms.length)))} ms; P-frames that found theirs ${d('hits')}, ` +
                `that did not ${d('misses')}`);
  }
});
