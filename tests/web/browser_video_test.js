// The video transport end to end in a real browser (docs/protocol.md 2.1): `ibrac serve
// --transport av1`, headless Chromium decodes the packets with WebCodecs in a Web Worker. Every
// decoded frame's I420 planes must hash to what the server's own decoder got; previews are
// drawn while dragging; at rest the exact frame arrives and the canvas holds exactly its
// pixels. Then a damaged packet: the page reports the error, asks for a key frame, gets one,
// and keeps answering the mouse. `--codec vp9|h264` runs the same test on another codec.
'use strict';
const assert = require('assert');
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('./harness');

const a = h.args();
const codec = a.codec || 'av1';
const { chromium } = h.webRequire(a.web, 'playwright-core');
// FNV-1a 64 of the canvas's RGB bytes and the newest frame's server hash, at the same moment.
function canvasInPage() {
  const c = document.getElementById('view');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let hash = 0xcbf29ce484222325n;
  const prime = 0x100000001b3n, mask = 0xffffffffffffffffn;
  let sum = 0, sum2 = 0;
  for (let i = 0; i < d.length; i += 4) {
    for (let k = 0; k < 3; ++k) hash = ((hash ^ BigInt(d[i + k])) * prime) & mask;
    const y = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
    sum += y;
    sum2 += y * y;
  }
  const n = d.length / 4;
  const log = window.ibrac.log;
  const last = log[log.length - 1];
  return { hash: hash.toString(16).padStart(16, '0'), variance: sum2 / n - (sum / n) * (sum / n),
           last, badge: window.ibrac.state().badge };
}

h.run('web_browser_video_' + codec, 140000, async () => {
  fs.mkdirSync(a.out, { recursive: true });
  const server = await h.startServer(a.ibrac, ['--size', '192x192', '--quality', 'fast', '--transport', codec,
                                              '--rest-ms', '300']);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-chromium-'));
  const context = await chromium.launchPersistentContext(profile,
    h.chromiumOptions({ viewport: { width: 1200, height: 760 }, deviceScaleFactor: 1 }));
  try {
    const page = context.pages()[0] || (await context.newPage());
    const problems = [];
    page.on('pageerror', (e) => problems.push('page error: ' + e.message));
    page.on('console', (m) => { if (m.type() === 'error') problems.push('console: ' + m.text()); });
    await page.goto(server.url, { timeout: 20000 });
    await page.evaluate(() => window.ibrac.ready);
    const first = await page.evaluate(() => window.ibrac.state());
    assert.ok(first.decodable.includes(codec), 'Chromium decodes ' + codec + ': ' + first.decodable);
    assert.strictEqual(first.transport, codec);

    // A drag, each step waiting for its frame.
    const box = await page.locator('#view').boundingBox();
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    for (let i = 1; i <= 10; ++i) {
      await page.mouse.move(cx + 10 * i, cy + 2 * i, { steps: 2 });
      await h.sleep(60);
    }
    await page.mouse.up();
    await page.evaluate(() => window.ibrac.settled());
    const dragged = await page.evaluate(() => window.ibrac.state());
    assert.ok(dragged.previews > 0, 'previews were drawn while dragging');
    // The panel's Residual row is the last frame's rendered fraction (a delta packet may carry
    // a full IBRAC render or a few pixels).
    const row = await page.evaluate(() => ({ text: window.ibrac.state().residualText,
                                             last: window.ibrac.log[window.ibrac.log.length - 1] }));
    assert.strictEqual(row.text, row.last.rendered >= 1 ? 'full frame' : (100 * row.last.rendered).toFixed(2) + ' %');
    let log = await page.evaluate(() => window.ibrac.log);
    const video = log.filter((f) => f.kind === 'video');
    assert.ok(video.length >= 5, 'video frames decoded: ' + video.length);
    assert.ok(video[0].key, 'the stream starts with a key frame');
    assert.ok(video.some((f) => !f.key), 'delta frames too');
    assert.ok(video.some((f) => f.depthBytes > 0), 'the first frame brought the preview depth');
    for (const f of log) assert.strictEqual(f.hash, f.serverHash, 'frame ' + f.frame + ' (' + f.kind + '): browser vs server hash');

    // At rest: the exact frame, on the canvas pixel for pixel.
    let rest;
    for (const t0 = Date.now(); !rest; await h.sleep(50)) {
      const c = await page.evaluate(canvasInPage);
      if (c.last.kind === 'exact') rest = c;
      else if (Date.now() - t0 > 20000) throw new Error('no rest frame within 20 s');
    }
    assert.strictEqual(rest.badge, 'exact');
    assert.strictEqual(rest.hash, rest.last.serverHash, 'the canvas holds the exact frame');
    assert.ok(rest.variance > 20, 'canvas is not blank: luminance variance ' + rest.variance);
    await page.screenshot({ path: path.join(a.out, 'page.png') });

    // The quick preview (src/decoder/quick_preview.h), as on the IBRAC transport: a one-finger
    // step is drawn within its input event from the preview reference reduced 4 times, looks
    // like the frame it moved from, and differs from it.
    const quick = await h.quickPreviewStep(page, 43);
    console.log(`quick preview: ${quick.psnr.toFixed(1)} dB against the frame before, ${(100 * quick.changed).toFixed(0)}% of the pixels changed`);
    assert.strictEqual(quick.quickPreviews, 1, 'one quick preview for the step');
    assert.strictEqual(quick.drawn, 'preview', 'the preview is on the canvas within the input event');
    assert.ok(quick.changed > 0.02, 'the preview shows the moved view: ' + quick.changed);
    assert.ok(quick.psnr > 18, 'the preview looks like the frame it moved from: ' + quick.psnr.toFixed(1) + ' dB');
    await page.evaluate(() => window.ibrac.settled());

    // A damaged packet: an error, a key frame asked for and received, the page still answers.
    const before = (await page.evaluate(() => window.ibrac.log)).length;
    const view = (await page.evaluate(() => window.ibrac.state())).view;
    await page.evaluate(() => window.ibrac.damageNextPacket());
    await page.evaluate((v) => window.ibrac.requestView({ ...v, azimuth: v.azimuth + 5 }), view);
    // The answer may be the damaged picture itself (H.264 conceals): wait for the key frame.
    let after = [], recoveredAt = -1;
    for (const t0 = Date.now(); recoveredAt < 0 && Date.now() - t0 < 20000; await h.sleep(50)) {
      after = (await page.evaluate(() => window.ibrac.log)).slice(before);
      recoveredAt = after.findIndex((f) => f.kind === 'video' && f.key && f.hash === f.serverHash);
    }
    const errors = await page.evaluate(() => window.ibrac.errors());
    assert.ok(recoveredAt >= 0, 'a fresh key frame came after the damage: ' +
              JSON.stringify(after.map((f) => [f.frame, f.kind, f.key, f.hash === f.serverHash])));
    // H.264 decoders conceal damage instead of failing: the damaged picture decodes, its hash
    // differs from the server's, and that is what makes the page ask for a key frame. Those
    // pictures (before the key frame only) are left out of the bit-exact check below.
    const concealed = codec === 'h264'
      ? after.slice(0, recoveredAt).filter((f) => f.hash !== f.serverHash).map((f) => f.frame) : [];
    if (codec === 'h264') assert.ok(errors.length >= 1 || concealed.length >= 1, 'the damage was noticed');
    else assert.ok(errors.length >= 1 && /video decoder/.test(errors[0]), 'the damage was reported: ' + errors);
    for (let i = 1; i <= 3; ++i) {
      const r = await page.evaluate((v) => window.ibrac.requestView(v), { ...view, azimuth: view.azimuth + 5 + 3 * i });
      assert.ok(r.latencyMs >= 0, 'the page answers after the damage');
    }
    log = await page.evaluate(() => window.ibrac.log);
    for (const f of log) {
      if (concealed.includes(f.frame)) continue;
      assert.strictEqual(f.hash, f.serverHash, 'frame ' + f.frame + ' (' + f.kind + '): browser vs server hash');
    }
    assert.deepStrictEqual(problems, []);
    const kinds = log.map((f) => (f.kind === 'exact' ? 'E' : f.key ? 'K' : 'v')).join('');
    console.log(log.length + ' frames (' + kinds + ') in ' + codec + ', every decoded picture bit-exact with the server' +
                (concealed.length ? ' but the ' + concealed.length + ' concealed after the damage' : '') + '; ' +
                'screenshot ' + path.join(a.out, 'page.png'));
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
  }
});
