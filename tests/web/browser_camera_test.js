// A view found in the browser can be reused on the command line (issue 12): after a drag the
// page shows the camera of the frame on its canvas; the text its copy button gives, passed to
// `ibrac render --camera` with the server's scene options, renders exactly the page's exact
// (rest) frame, hash for hash. The key-frame line is a valid key-frame entry for the same
// camera. The panel's Residual row follows the frame's rendered_fraction, and the scene menu
// shows file names.
'use strict';
const assert = require('assert');
const { execFileSync } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('./harness');

const a = h.args();
const { chromium } = h.webRequire(a.web, 'playwright-core');
const SCENE = ['--scene', 'builtin:volume', '--size', '160x120', '--quality', 'fast'];

// The --camera value inside `--camera "..."`.
function cameraValue(argument) {
  const m = /^--camera "([^"]+)"$/.exec(argument);
  assert.ok(m, 'a --camera argument: ' + argument);
  return m[1];
}

// Resolves with the first value other than undefined that `take` returns in the page.
async function pageWaitFor(page, take, what) {
  for (let i = 0; i < 1000; ++i) {
    const v = await page.evaluate(take);
    if (v !== undefined) return v;
    await h.sleep(20);
  }
  throw new Error('timed out waiting for ' + what);
}

h.run('web_browser_camera', 100000, async () => {
  fs.mkdirSync(a.out, { recursive: true });
  // A second scene, a file: the scene menu shows its name, the full path on hover.
  const meshDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-camera-'));
  const mesh = path.join(meshDir, 'triangle.obj');
  fs.writeFileSync(mesh, 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n');
  const server = await h.startServer(a.ibrac, [...SCENE, '--scene', mesh, '--transport', 'ibrac', '--rest-ms', '100']);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-chromium-'));
  const context = await chromium.launchPersistentContext(profile,
    h.chromiumOptions({ viewport: { width: 1200, height: 900 }, deviceScaleFactor: 1 }));
  try {
    await context.grantPermissions(['clipboard-read', 'clipboard-write'], { origin: server.url });
    const page = context.pages()[0] || (await context.newPage());
    const problems = [];
    page.on('pageerror', (e) => problems.push('page error: ' + e.message));
    await page.goto(server.url, { timeout: 20000 });
    await page.evaluate(() => window.ibrac.ready);

    const menu = await page.evaluate(() => [...document.querySelectorAll('#scene-select option')]
      .map((o) => ({ text: o.textContent, title: o.title })));
    assert.deepStrictEqual(menu.map((o) => o.text), ['builtin:volume', 'triangle.obj']);
    assert.ok(menu[1].title.startsWith(mesh), 'the full path on hover: ' + menu[1].title);

    const box = await page.locator('#view').boundingBox();
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    for (let i = 1; i <= 6; ++i) {
      await page.mouse.move(cx + 15 * i, cy + 6 * i, { steps: 2 });
      await h.sleep(50);
    }
    await page.mouse.up();
    await page.evaluate(() => window.ibrac.settled());
    // The residual row of a derived frame is its rendered fraction.
    const derived = await page.evaluate(() => {
      const last = window.ibrac.log[window.ibrac.log.length - 1];
      return { rendered: last.rendered, text: window.ibrac.state().residualText };
    });
    assert.strictEqual(derived.text, derived.rendered >= 1 ? 'full frame' : (100 * derived.rendered).toFixed(2) + ' %');

    // Wait for the rest frame (the exact full render) of the final view to be drawn.
    const exact = await pageWaitFor(page, () => {
      const s = window.ibrac.state(), log = window.ibrac.log, last = log[log.length - 1];
      return last && last.kind === 'exact' && last.drawn && last.id >= s.lastSentId ? last : undefined;
    }, 'the rest frame');
    const state = await page.evaluate(() => window.ibrac.state());
    assert.notStrictEqual(state.view.azimuth, 0, 'the drag turned the camera');
    assert.strictEqual(state.residualText, 'full frame', 'an exact frame is rendered in full: ' + JSON.stringify(exact));
    assert.ok(state.camera, 'the page shows a camera');
    const shown = await page.locator('#camera-text').inputValue();
    const [argument, keyframe] = shown.split('\n');
    assert.strictEqual(argument, state.camera.argument);

    await page.locator('#camera-copy').click();
    const copied = await pageWaitFor(page, () => window.ibrac.state().copied || undefined, 'the copy');
    assert.strictEqual(copied, shown, 'the copy button copies the shown text');
    const clipboard = await page.evaluate(() => navigator.clipboard.readText());
    assert.strictEqual(clipboard, shown, 'the clipboard holds the camera');

    // The command line renders the page's exact frame.
    const png = path.join(a.out, 'camera.png');
    execFileSync(a.ibrac, ['render', ...SCENE, '--camera', cameraValue(argument), '-o', png]);
    const image = h.readPng(png);
    assert.strictEqual(image.width, 160);
    assert.strictEqual(h.fnv1a64(image.rgb), exact.serverHash, 'render --camera gives the page\'s exact frame');
    assert.strictEqual(exact.hash, exact.serverHash);

    // The key-frame line is an entry of a key-frame file for the same camera.
    const file = path.join(a.out, 'camera_path.json');
    fs.writeFileSync(file, JSON.stringify({ keyframes: [JSON.parse(keyframe)] }));
    const dir = path.join(a.out, 'keyframe');
    execFileSync(a.ibrac, ['render', ...SCENE, '--path', file, '-o', dir]);
    assert.strictEqual(h.fnv1a64(h.readPng(path.join(dir, 'frame_0000.png')).rgb), exact.serverHash,
                       'the key-frame entry gives the same frame');
    assert.deepStrictEqual(problems, []);
    console.log('camera ' + argument + ' renders the page\'s frame ' + exact.serverHash);
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
    fs.rmSync(meshDir, { recursive: true, force: true });
  }
});
