// End to end in a real browser: headless Chromium (Debian's, driven by playwright-core) loads
// the page from `ibrac serve`, the mouse drags to orbit for a number of steps, the wheel zooms,
// a shift-drag pans, and 'r' resets. Every frame the browser decoded must have the hash the
// server computed from its own derived frame, and the pixels left on the canvas must hash to
// the server's last frame (so the check covers drawing too). A screenshot is saved under the
// build directory; its canvas must not be blank. The server requires an access token, which
// the page carries from its address to its WebSocket (docs/security.md).
'use strict';
const assert = require('assert');
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('./harness');

const a = h.args();
const { chromium } = h.webRequire(a.web, 'playwright-core');
// FNV-1a 64 over the canvas's RGB bytes, in the page (base/hash.h), and the server's hash of
// the newest frame at the same moment (a rest frame may arrive at any time).
function canvasHashInPage() {
  const c = document.getElementById('view');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let hash = 0xcbf29ce484222325n;
  const prime = 0x100000001b3n, mask = 0xffffffffffffffffn;
  let sum = 0, sum2 = 0;
  for (let i = 0; i < d.length; i += 4) {
    for (let k = 0; k < 3; ++k) {
      hash = ((hash ^ BigInt(d[i + k])) * prime) & mask;
    }
    const y = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
    sum += y;
    sum2 += y * y;
  }
  const n = d.length / 4;
  const log = window.ibrac.log;
  return { hash: hash.toString(16).padStart(16, '0'), variance: sum2 / n - (sum / n) * (sum / n),
           serverHash: log[log.length - 1].serverHash };
}

h.run('web_browser_e2e', 140000, async () => {
  fs.mkdirSync(a.out, { recursive: true });
  // The IBRAC transport (tests/web/browser_video_test.js runs the video ones).
  const server = await h.startServer(a.ibrac, ['--size', '256x256', '--quality', 'fast', '--transport', 'ibrac',
                                              '--token', 'browser-test-token-0123']);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-chromium-'));
  const context = await chromium.launchPersistentContext(profile,
    h.chromiumOptions({ viewport: { width: 1200, height: 760 }, deviceScaleFactor: 1 }));
  try {
    const page = context.pages()[0] || (await context.newPage());
    const problems = [];
    page.on('pageerror', (e) => problems.push('page error: ' + e.message));
    page.on('console', (m) => { if (m.type() === 'error') problems.push('console: ' + m.text()); });
    // R_I on 2 threads in the Worker (WebAssembly threads; the page is cross-origin isolated).
    await page.goto(server.url + '?token=' + server.token + '&threads=2', { timeout: 20000 });
    await page.evaluate(() => window.ibrac.ready);

    const box = await page.locator('#view').boundingBox();
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    // Orbit: a drag of 12 steps, each step waiting for its frame to settle.
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    for (let i = 1; i <= 12; ++i) {
      await page.mouse.move(cx + 12 * i, cy + 3 * i, { steps: 2 });
      await h.sleep(60);
    }
    await page.mouse.up();
    await page.evaluate(() => window.ibrac.settled());
    const afterDrag = await page.evaluate(() => window.ibrac.state());
    assert.notStrictEqual(afterDrag.view.azimuth, 0, 'the drag turned the camera');
    // Zoom with the wheel, pan with shift-drag.
    await page.mouse.move(cx, cy);
    for (let i = 0; i < 2; ++i) { await page.mouse.wheel(0, -120); await h.sleep(50); }
    await page.keyboard.down('Shift');
    await page.mouse.down();
    await page.mouse.move(cx - 30, cy + 20, { steps: 4 });
    await page.mouse.up();
    await page.keyboard.up('Shift');
    await page.evaluate(() => window.ibrac.settled());
    const moved = await page.evaluate(() => window.ibrac.state());
    assert.ok(moved.view.distance < afterDrag.view.distance, 'the wheel zoomed in');
    assert.ok(moved.view.target.some((t) => t !== 0), 'shift-drag panned');
    assert.ok(moved.previews > 0, 'previews were drawn while dragging');

    const log = await page.evaluate(() => window.ibrac.log);
    assert.ok(log.length >= 8, 'frames decoded: ' + log.length);
    for (const f of log) assert.strictEqual(f.hash, f.serverHash, 'frame ' + f.frame + ': browser vs server hash');
    // The page asks for binary frame headers (protocol.md 3.5): 112 bytes on the wire per frame.
    for (const f of log) assert.strictEqual(f.wireBytes - f.bytes, 112, 'frame ' + f.frame + ': header bytes');
    // The server's COOP/COEP headers make the page cross-origin isolated (SharedArrayBuffer).
    assert.strictEqual(await page.evaluate(() => self.crossOriginIsolated), true, 'cross-origin isolated');
    assert.ok(log.some((f) => f.type === 'P'), 'P-frames decoded');
    // One camera request in flight (the page's default): every frame the drags brought answers
    // the newest request and is drawn, unless a request had to go with the one before it still
    // unanswered after 1 s. (With a request per changed view most of a drag's frames are not.)
    const notDrawn = log.filter((f) => !f.hidden && !f.drawn).length;
    const paced = await page.evaluate(() => window.ibrac.state());
    assert.strictEqual(paced.pace, true, 'the page paces its camera requests');
    assert.ok(notDrawn <= paced.paceOverdue,
              notDrawn + ' frames not drawn, ' + paced.paceOverdue + ' requests sent overdue');
    const state = await page.evaluate(() => window.ibrac.state());
    assert.strictEqual(state.drawn, 'exact', 'the view settled to the exact frame');
    assert.strictEqual(state.decoderThread, 'worker', 'the IBRAC stream decodes in a Web Worker');
    assert.strictEqual(state.decoderThreads, 2, 'the Worker\'s R_I runs on 2 threads (ibrac_decoder_mt)');
    assert.strictEqual(state.hashMismatches, 0);

    // Walks run ahead (issue 10): for each view sent, the Worker walks the camera it computes
    // from the view (src/base/orbit_view.h) while the server renders; a P-frame finds its walk
    // only if the record's camera is that camera bit for bit, so hits prove the page and the
    // server compute the same camera. Steps that each wait for their frame leave the Worker
    // free for every view.
    const before = state.predictions;
    for (let i = 1; i <= 6; ++i) {
      const v = { ...state.view, azimuth: state.view.azimuth + 1.5 * i, target: [...state.view.target] };
      await page.evaluate((view) => window.ibrac.requestView(view), v);
    }
    const after = (await page.evaluate(() => window.ibrac.state())).predictions;
    const hits = after.hits - before.hits, misses = after.misses - before.misses;
    console.log(`walks run ahead: ${after.run - before.run} of ${after.asked - before.asked} views, ` +
                `${hits} P-frames found theirs, ${misses} did not`);
    assert.ok(hits >= 1 && hits >= misses, 'P-frames decoded with the walks run ahead: ' + hits + ' hits, ' + misses + ' misses');
    const canvas = await page.evaluate(canvasHashInPage);
    assert.strictEqual(canvas.hash, canvas.serverHash, 'canvas pixels are the server\'s frame');
    assert.ok(canvas.variance > 20, 'canvas is not blank: luminance variance ' + canvas.variance);

    // The quick preview (src/decoder/quick_preview.h): a one-finger step drawn in the input
    // event itself, before any frame can answer it. It must be on the canvas within that event,
    // look like the exact frame it moved away from (a broken warp, a blank or misplaced image
    // would not), and differ from it (the view did move).
    const quick = await h.quickPreviewStep(page, 41);
    console.log(`quick preview: ${quick.psnr.toFixed(1)} dB against the frame before, ${(100 * quick.changed).toFixed(0)}% of the pixels changed`);
    assert.strictEqual(quick.quickPreviews, 1, 'one quick preview for the step');
    assert.strictEqual(quick.drawn, 'preview', 'the preview is on the canvas within the input event');
    assert.strictEqual(quick.badge, 'preview');
    assert.ok(quick.changed > 0.02, 'the preview shows the moved view: ' + quick.changed + ' of the pixels changed');
    assert.ok(quick.psnr > 18, 'the preview looks like the frame it moved from: ' + quick.psnr.toFixed(1) + ' dB');
    assert.ok(quick.variance > 20, 'the preview is not blank: luminance variance ' + quick.variance);
    await page.evaluate(() => window.ibrac.settled());

    await page.locator('#view').screenshot({ path: path.join(a.out, 'canvas.png') });
    // The page as a user sees it, for looking at (not compared).
    await page.screenshot({ path: path.join(a.out, 'page.png') });

    // Touch, as pointer events: one finger orbits, two fingers moving apart zoom in.
    await page.evaluate(({ x, y }) => {
      const c = document.getElementById('view');
      const ev = (type, id, px, py) => c.dispatchEvent(new PointerEvent(type, {
        pointerId: id, pointerType: 'touch', clientX: px, clientY: py, bubbles: true, button: 0, buttons: 1 }));
      ev('pointerdown', 21, x, y);
      for (let i = 1; i <= 4; ++i) ev('pointermove', 21, x - 10 * i, y);
      ev('pointerup', 21, x - 40, y);
    }, { x: cx, y: cy });
    await page.evaluate(() => window.ibrac.settled());
    const touched = await page.evaluate(() => window.ibrac.state());
    assert.ok(touched.view.azimuth > moved.view.azimuth, 'one finger orbits');
    await page.evaluate(({ x, y }) => {
      const c = document.getElementById('view');
      const ev = (type, id, px, py) => c.dispatchEvent(new PointerEvent(type, {
        pointerId: id, pointerType: 'touch', clientX: px, clientY: py, bubbles: true, button: 0, buttons: 1 }));
      ev('pointerdown', 31, x - 20, y);
      ev('pointerdown', 32, x + 20, y);
      for (let i = 1; i <= 5; ++i) { ev('pointermove', 31, x - 20 - 8 * i, y); ev('pointermove', 32, x + 20 + 8 * i, y); }
      ev('pointerup', 31, x - 60, y);
      ev('pointerup', 32, x + 60, y);
    }, { x: cx, y: cy });
    await page.evaluate(() => window.ibrac.settled());
    const pinched = await page.evaluate(() => window.ibrac.state());
    assert.ok(pinched.view.distance < touched.view.distance * 0.6, 'pinching apart zooms in: ' +
              touched.view.distance + ' -> ' + pinched.view.distance);

    // 'r' goes back to the default view, exactly.
    await page.locator('#view').focus();
    await page.keyboard.press('r');
    await page.evaluate(() => window.ibrac.settled());
    const reset = await page.evaluate(() => window.ibrac.state());
    assert.deepStrictEqual(reset.view, reset.stream.default_view);
    const settledCanvas = await page.evaluate(canvasHashInPage);
    assert.strictEqual(settledCanvas.hash, settledCanvas.serverHash);
    const all = await page.evaluate(() => window.ibrac.log);
    for (const f of all) assert.strictEqual(f.hash, f.serverHash, 'frame ' + f.frame + ': browser vs server hash');
    assert.deepStrictEqual(problems, []);
    const types = all.map((f) => f.type).join('');
    console.log(all.length + ' frames (' + types + ') decoded bit-exact in Chromium; screenshot ' +
                path.join(a.out, 'page.png'));

    // Where the page is not cross-origin isolated (no COOP/COEP: here the responses lose them on
    // the way) there is no SharedArrayBuffer: the Worker must fall back to the plain module on one
    // thread. (Chromium then refuses the page's WebSocket to loopback, as a page it no longer
    // knows to be local, so this page only shows that its decoder loads and answers.)
    const plain = await context.newPage();
    await plain.route('**/*', async (route) => {
      const res = await route.fetch();
      const headers = { ...res.headers() };
      delete headers['cross-origin-opener-policy'];
      delete headers['cross-origin-embedder-policy'];
      await route.fulfill({ response: res, headers });
    });
    plain.on('pageerror', (e) => problems.push('page error (not isolated): ' + e.message));
    await plain.goto(server.url + '?token=' + server.token + '&threads=2', { timeout: 20000 });
    assert.strictEqual(await plain.evaluate(() => self.crossOriginIsolated), false, 'the second page is not isolated');
    await plain.waitForFunction(() => window.ibrac.state().decoderThreads > 0, null, { timeout: 20000 });
    assert.strictEqual(await plain.evaluate(() => window.ibrac.state().decoderThreads), 1,
                       'not isolated: the Worker decodes on one thread');
    await plain.close();
    assert.deepStrictEqual(problems, []);
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
  }
});
