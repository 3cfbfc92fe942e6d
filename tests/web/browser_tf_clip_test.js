// The page's transfer-function editor (issue 12) in Chromium, IBRAC transport: the card shows
// the volume's histogram and function; choosing other colors and dragging a point of the
// opacity curve with the mouse each start a new stream whose frames differ from the old ones
// where the volume is (and not on the background), decode bit-exactly to the server's hashes,
// and render exactly what `ibrac render --tf` renders with the function the stream names. A
// mesh scene hides the card. The clipping card's plane cuts the volume and the mesh: the image
// changes, stays bit-exact, and `ibrac render --clip-plane` renders the same frame.
'use strict';
const assert = require('assert');
const { execFileSync } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('./harness');

const a = h.args();
const { chromium } = h.webRequire(a.web, 'playwright-core');
const TfEditor = require(path.join(a.web, 'tf_editor.js'));
const SCENE = ['--size', '160x120', '--quality', 'fast'];
const BACKGROUND = [14, 16, 22];  // kVolumeBackground

async function pageWaitFor(page, take, arg, what) {
  for (let i = 0; i < 1500; ++i) {
    const v = await page.evaluate(take, arg);
    if (v !== undefined) return v;
    await h.sleep(20);
  }
  // What the page was at: the newest request and the last frames (which one never came).
  const at = await page.evaluate(() => ({
    lastSentId: window.ibrac.state().lastSentId, drawn: window.ibrac.state().drawn,
    log: window.ibrac.log.slice(-6).map((f) => [f.id, f.type, f.kind, f.drawn ? 'drawn' : 'not drawn']),
  }));
  console.log('the page when the wait ended: ' + JSON.stringify(at));
  throw new Error('timed out waiting for ' + what);
}

// The exact (rest) frame that answers the newest request, once drawn; with the canvas pixels.
// `after`: the request id before the change; its message goes out on the next animation frame.
async function exactFrame(page, what, after = -1) {
  await pageWaitFor(page, (id) => (window.ibrac.state().lastSentId > id ? true : undefined), after, what + ' sent');
  const entry = await pageWaitFor(page, () => {
    const s = window.ibrac.state(), log = window.ibrac.log, last = log[log.length - 1];
    return !s.tfPending && last && last.kind === 'exact' && last.drawn && last.id >= s.lastSentId ? last : undefined;
  }, null, what);
  const pixels = await page.evaluate(() => {
    const c = document.getElementById('view');
    return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);
  });
  return { entry, pixels };
}

// Pixels (RGBA arrays) that differ, and the volume's footprint (not background) in `before`.
function compare(before, after) {
  let changed = 0, footprint = 0, changedOnBackground = 0;
  for (let i = 0; i < before.length; i += 4) {
    const bg = before[i] === BACKGROUND[0] && before[i + 1] === BACKGROUND[1] && before[i + 2] === BACKGROUND[2];
    const diff = before[i] !== after[i] || before[i + 1] !== after[i + 1] || before[i + 2] !== after[i + 2];
    if (!bg) ++footprint;
    if (diff) ++changed;
    if (diff && bg) ++changedOnBackground;
  }
  return { changed, footprint, changedOnBackground };
}

// The stream's transfer function as a .tf file; numbers in JavaScript's shortest exact form.
// The normal of the clipping card's axis choice.
function IbracClipNormal(axis) {
  return { x: [1, 0, 0], '-x': [-1, 0, 0], y: [0, 1, 0], '-y': [0, -1, 0], z: [0, 0, 1], '-z': [0, 0, -1] }[axis];
}

function tfText(tf) {
  let text = tf.points.map((p) => p.map(String).join(' ')).join('\n') + '\n';
  if (tf.gradient) text += 'gradient ' + tf.gradient.map(String).join(' ') + '\n';
  return text;
}

h.run('web_browser_tf_clip', 120000, async () => {
  fs.mkdirSync(a.out, { recursive: true });
  const server = await h.startServer(a.ibrac, [...SCENE, '--scene', 'builtin:volume', '--scene', 'builtin:mesh',
    '--transport', 'ibrac', '--rest-ms', '100']);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-chromium-'));
  const context = await chromium.launchPersistentContext(profile,
    h.chromiumOptions({ viewport: { width: 1200, height: 900 }, deviceScaleFactor: 1 }));
  try {
    const page = context.pages()[0] || (await context.newPage());
    const problems = [];
    page.on('pageerror', (e) => problems.push('page error: ' + e.message));
    await page.goto(server.url, { timeout: 20000 });
    await page.evaluate(() => window.ibrac.ready);
    const first = await exactFrame(page, 'the first frame');
    const shown = await page.evaluate(() => window.ibrac.state());
    assert.strictEqual(shown.tfCardHidden, false, 'a volume scene shows the editor');
    assert.strictEqual(shown.stream.histogram.length, 256);
    assert.strictEqual(shown.stream.transfer_function.name, 'builtin');
    const options = await page.evaluate(() => [...document.querySelectorAll('#tf-colors option')].map((o) => o.value));
    assert.ok(options.includes('grayscale') && options.includes('ct-bone'), 'the presets: ' + options);

    // Other colors: a new stream, the volume's pixels change, the background stays.
    const sentId = () => page.evaluate(() => window.ibrac.state().lastSentId);
    let before = await sentId();
    await page.selectOption('#tf-colors', 'grayscale');
    const gray = await exactFrame(page, 'the grayscale frame', before);
    const c1 = compare(first.pixels, gray.pixels);
    assert.ok(c1.changed >= 0.5 * c1.footprint && c1.footprint > 1000, 'colors changed the volume: ' + JSON.stringify(c1));
    assert.strictEqual(c1.changedOnBackground, 0, 'and nothing else: ' + JSON.stringify(c1));

    // Drag a point of the faint outer shell (the lowest translucent point) down to transparent.
    const editor = (await page.evaluate(() => window.ibrac.state().tf.editor));
    const top = editor.curve.findIndex(([, op]) => op > 0 && op < 0.1);
    assert.ok(top >= 0, 'a translucent point: ' + JSON.stringify(editor.curve));
    const box = await page.locator('#tf-canvas').boundingBox();
    const plotH = box.height - TfEditor.STRIP_PX - TfEditor.LABEL_PX, pad = TfEditor.PAD_PX;
    const at = (v, op) => [box.x + pad + v * (box.width - 2 * pad),
                           box.y + TfEditor.LABEL_PX + (1 - Math.sqrt(op)) * plotH];
    const [v0, a0] = editor.curve[top];
    const [x0, y0] = at(v0, a0);
    before = await sentId();
    await page.mouse.move(x0, y0);
    await page.mouse.down();
    for (let i = 1; i <= 5; ++i) {
      const [x, y] = at(v0, a0 * (1 - i / 5));
      await page.mouse.move(x, y, { steps: 2 });
      await h.sleep(30);
    }
    await page.mouse.up();
    const dragged = await exactFrame(page, 'the frame of the dragged curve', before);
    const after = await page.evaluate(() => window.ibrac.state());
    assert.ok(after.tf.editor.curve[top][1] < 0.002, 'the point moved down: ' + JSON.stringify(after.tf.editor.curve));
    assert.strictEqual(after.tf.editor.curve.length, editor.curve.length, 'a drag adds no point');
    const c2 = compare(gray.pixels, dragged.pixels);
    assert.ok(c2.changed >= 0.3 * c2.footprint, 'opacity changed the volume: ' + JSON.stringify(c2));
    // (less opacity covers no new pixel)
    assert.strictEqual(c2.changedOnBackground, 0, JSON.stringify(c2));

    // Each change started a new stream at an I-frame, and every frame is the server's, bit for bit.
    const log = await page.evaluate(() => window.ibrac.log);
    assert.ok(log.length >= 3);
    assert.ok(log.every((f) => f.hashOk), 'every decoded frame has the server\'s hash');
    assert.strictEqual(dragged.entry.hash, dragged.entry.serverHash);

    // The command line renders the page's frame with the function the stream names.
    const tfFile = path.join(a.out, 'page.tf');
    fs.writeFileSync(tfFile, tfText(after.stream.transfer_function));
    const png = path.join(a.out, 'page_tf.png');
    execFileSync(a.ibrac, ['render', '--scene', 'builtin:volume', ...SCENE, '--tf', tfFile,
      '--camera', after.camera.argument.replace(/^--camera "|"$/g, ''), '-o', png]);
    assert.strictEqual(h.fnv1a64(h.readPng(png).rgb), dragged.entry.serverHash,
                       'render --tf gives the page\'s frame');

    // Reset: the scene's own function again, so the first frame's pixels.
    before = await sentId();
    await page.locator('#tf-reset').click();
    const reset = await exactFrame(page, 'the reset frame', before);
    assert.strictEqual(reset.entry.serverHash, first.entry.serverHash, 'reset gives the scene\'s function back');

    // The clip plane cuts away the +x half of the volume (the right of the image).
    const cut = async (scene, axis, what, previous, least) => {
      before = await sentId();
      await page.selectOption('#clip-plane', axis);
      const frame = await exactFrame(page, what, before);
      const state = await page.evaluate(() => window.ibrac.state());
      assert.deepStrictEqual(state.stream.clip, { box: null, plane: [...IbracClipNormal(axis), 0] });
      const c = compare(previous.pixels, frame.pixels);
      assert.ok(c.changed > least * c.footprint, what + ' changed the image: ' + JSON.stringify(c));
      // The command line renders it with --clip-plane (and the page's transfer function).
      const file = path.join(a.out, scene.replace(':', '_') + '_clip.png');
      const tfArgs = state.stream.transfer_function ? ['--tf', tfFile] : [];
      if (state.stream.transfer_function) fs.writeFileSync(tfFile, tfText(state.stream.transfer_function));
      execFileSync(a.ibrac, ['render', '--scene', scene, ...SCENE, ...tfArgs, '--clip-plane',
        state.stream.clip.plane.join(','), '--camera', state.camera.argument.replace(/^--camera "|"$/g, ''), '-o', file]);
      assert.strictEqual(h.fnv1a64(h.readPng(file).rgb), frame.entry.serverHash, 'render --clip-plane gives ' + what);
      return { frame, c };
    };
    const volumeCut = await cut('builtin:volume', 'x', 'the cut volume', reset, 0.2);
    const right = (p) => {
      let n = 0;
      for (let y = 0; y < 120; ++y)
        for (let x = 81; x < 160; ++x) {
          const i = 4 * (y * 160 + x);
          if (p[i] !== BACKGROUND[0] || p[i + 1] !== BACKGROUND[1] || p[i + 2] !== BACKGROUND[2]) ++n;
        }
      return n;
    };
    assert.ok(right(reset.pixels) > 500, 'the volume covers the right half before: ' + right(reset.pixels));
    assert.ok(right(volumeCut.frame.pixels) < 0.02 * right(reset.pixels),
              'the cut removed the right half: ' + right(volumeCut.frame.pixels));

    // A mesh has no transfer function: the card is hidden; the clip card starts at its clip.
    await page.selectOption('#scene-select', 'builtin:mesh');
    await pageWaitFor(page, () => (window.ibrac.state().stream.scene === 'builtin:mesh' ? true : undefined), null, 'the mesh');
    assert.strictEqual(await page.evaluate(() => window.ibrac.state().tfCardHidden), true, 'a mesh hides the editor');
    const mesh = await exactFrame(page, 'the mesh', -1);
    assert.strictEqual(await page.evaluate(() => window.ibrac.state().clip.plane), '', 'a new scene starts uncut');
    // (the front half: the floor, which covers the whole image, stays)
    await cut('builtin:mesh', 'z', 'the cut mesh', mesh, 0.05);
    const log2 = await page.evaluate(() => window.ibrac.log);
    assert.ok(log2.every((f) => f.hashOk), 'every decoded frame has the server\'s hash');
    assert.deepStrictEqual(problems, []);
    console.log('transfer function editor: ' + c1.changed + ' and ' + c2.changed + ' of ' + c1.footprint +
                ' volume pixels changed, every frame bit-exact');
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
  }
});
