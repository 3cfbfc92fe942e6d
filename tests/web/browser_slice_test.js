// The page's slice view (issue 12) in Chromium: "a slice shows the voxel value the data has
// there". The test writes a small NIfTI-1 file itself: int16 samples of a closed form that
// no two voxels share by accident, scaled by scl_slope/scl_inter, and an sform that turns,
// shears and shifts the index space. With the mouse over chosen pixels of each slice, the
// readout must name the voxel that pixel shows in the radiological layout (docs/slices.md),
// the value this test computes for that voxel from its own numbers, and the physical
// coordinate its sform gives; a slider moves a slice, a click moves the other two through the
// clicked voxel, the edge letters name the patient's directions, and a mesh scene hides the view.
'use strict';
const assert = require('assert');
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('./harness');

const a = h.args();
const { chromium } = h.webRequire(a.web, 'playwright-core');
const NX = 20, NY = 16, NZ = 12;
const stored = (i, j, k) => 3 * i - 5 * j + 7 * k + 11 * ((i * j) % 5) - 40;
const SLOPE = 0.5, INTER = -8;
const fileValue = (i, j, k) => SLOPE * stored(i, j, k) + INTER;  // exact in float32
// i mostly anterior (+y), j to the patient's left (-x in RAS), k superior with a shear.
const SROW = [[0, -2, 0.5, 10], [1.5, 0, 0, -20], [0.25, 0, 3, 5]];
const physical = (v) => SROW.map((r) => r[0] * v[0] + r[1] * v[1] + r[2] * v[2] + r[3]);
// Which voxel slice pixel (u, v) at position p shows, in the layout of docs/slices.md, for this
// sform (world x = patient left = +j, world y = superior = +k, world z = anterior = +i).
const EXPECTED = {
  axial: (u, v, p) => [NX - 1 - v, u, p],        // from the feet, anterior up
  coronal: (u, v, p) => [p, u, NZ - 1 - v],      // from the front
  sagittal: (u, v, p) => [NX - 1 - u, p, NZ - 1 - v],  // from the patient's left
};

// The NIfTI-1 header of the standard (nifti1.h offsets), little-endian.
function niftiFile() {
  const b = Buffer.alloc(352 + 2 * NX * NY * NZ);
  b.writeInt32LE(348, 0);
  [3, NX, NY, NZ, 1, 1, 1, 1].forEach((d, i) => b.writeInt16LE(d, 40 + 2 * i));
  b.writeInt16LE(4, 70);    // datatype int16
  b.writeInt16LE(16, 72);   // bitpix
  [1, 1.5, 2, 3].forEach((p, i) => b.writeFloatLE(p, 76 + 4 * i));
  b.writeFloatLE(352, 108); // vox_offset
  b.writeFloatLE(SLOPE, 112);
  b.writeFloatLE(INTER, 116);
  b.writeInt16LE(0, 252);   // qform_code
  b.writeInt16LE(2, 254);   // sform_code: aligned
  SROW.forEach((row, r) => row.forEach((x, c) => b.writeFloatLE(x, 280 + 16 * r + 4 * c)));
  b.write('n+1\0', 344, 'latin1');
  let at = 352;
  for (let k = 0; k < NZ; ++k)
    for (let j = 0; j < NY; ++j)
      for (let i = 0; i < NX; ++i, at += 2) b.writeInt16LE(stored(i, j, k), at);
  return b;
}

async function pageWaitFor(page, take, arg, what) {
  for (let i = 0; i < 1500; ++i) {
    const v = await page.evaluate(take, arg);
    if (v !== undefined) return v;
    await h.sleep(20);
  }
  throw new Error('timed out waiting for ' + what);
}

// Waits until the slice of orientation o at `position` is shown.
const sliceAt = (page, o, position) => pageWaitFor(page, ([o, p]) => {
  const s = window.ibrac.state().slices[o];
  return s && s.position === p ? s : undefined;
}, [o, position], o + ' slice ' + position);

// Moves the mouse to the middle of slice pixel (u, v) and parses the readout under the view.
async function readAt(page, o, slice, u, v) {
  const box = await page.locator('#slice-' + o).boundingBox();
  await page.mouse.move(box.x + ((u + 0.5) * box.width) / slice.width, box.y + ((v + 0.5) * box.height) / slice.height);
  const text = await pageWaitFor(page, (o) => {
    const t = document.getElementById('slice-readout').textContent;
    return t.startsWith(o + ' ') ? t : undefined;
  }, o, 'the readout');
  const m = /voxel \((\d+), (\d+), (\d+)\) · value (-?[\d.]+) · RAS \((-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\) mm$/.exec(text);
  assert.ok(m, 'a readout: ' + text);
  return { text, voxel: [+m[1], +m[2], +m[3]], value: +m[4], mm: [+m[5], +m[6], +m[7]] };
}

function checkReading(r, want, what) {
  assert.deepStrictEqual(r.voxel, want, what + ': the voxel (' + r.text + ')');
  assert.strictEqual(r.value, fileValue(...want), what + ': the file value (' + r.text + ')');
  physical(want).forEach((x, n) => assert.ok(Math.abs(r.mm[n] - x) <= 0.005, what + ': the position (' + r.text + ')'));
}

h.run('web_browser_slice', 120000, async () => {
  fs.mkdirSync(a.out, { recursive: true });
  const file = path.join(a.out, 'sform.nii');
  fs.writeFileSync(file, niftiFile());
  const server = await h.startServer(a.ibrac, ['--size', '96x96', '--quality', 'fast', '--transport', 'ibrac',
    '--scene', file, '--scene', 'builtin:mesh']);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-chromium-'));
  const context = await chromium.launchPersistentContext(profile,
    h.chromiumOptions({ viewport: { width: 1200, height: 900 }, deviceScaleFactor: 1 }));
  try {
    const page = context.pages()[0] || (await context.newPage());
    const problems = [];
    page.on('pageerror', (e) => problems.push('page error: ' + e.message));
    await page.goto(server.url, { timeout: 20000 });
    await page.evaluate(() => window.ibrac.ready);
    const stream = await pageWaitFor(page, () => window.ibrac.state().stream || undefined, null, 'the stream');
    assert.deepStrictEqual(stream.volume.dims, [NX, NY, NZ]);
    assert.deepStrictEqual(stream.volume.slices, { axial: NZ, coronal: NX, sagittal: NY });

    // Each orientation starts at its middle slice; corners and inner pixels read right.
    const count = { axial: NZ, coronal: NX, sagittal: NY };
    let readings = 0;
    for (const o of ['axial', 'coronal', 'sagittal']) {
      const p = Math.floor(count[o] / 2);
      const slice = await sliceAt(page, o, p);
      for (const [u, v] of [[0, 0], [slice.width - 1, slice.height - 1], [3, 2], [slice.width - 2, 1]]) {
        checkReading(await readAt(page, o, slice, u, v), EXPECTED[o](u, v, p), o + ' pixel ' + u + ',' + v);
        ++readings;
      }
    }
    assert.strictEqual(await page.evaluate(() => window.ibrac.state().slicesHidden), false);

    // The edge letters name the patient's directions as this sform has them (docs/slices.md's
    // table: the right on the image's left in the axial and coronal slices).
    const letters = await page.evaluate(() => Object.fromEntries(['axial', 'coronal', 'sagittal'].map((o) => {
      const frame = document.getElementById('slice-' + o).parentElement;
      return [o, ['left', 'right', 'top', 'bottom'].map((s) => frame.querySelector('.slice-edge-' + s).textContent).join('')];
    })));
    assert.deepStrictEqual(letters, { axial: 'RLAP', coronal: 'RLSI', sagittal: 'APSI' }, 'the edge letters');

    // The axial slider: another plane, and the readout follows it.
    await page.locator('#slice-axial-pos').fill('2');
    const axial = await sliceAt(page, 'axial', 2);
    checkReading(await readAt(page, 'axial', axial, 5, 7), EXPECTED.axial(5, 7, 2), 'axial slice 2');
    // A click there moves the coronal and sagittal slices through the clicked voxel.
    const [ci, cj] = EXPECTED.axial(5, 7, 2);
    await page.mouse.down();
    await page.mouse.up();
    const coronal = await sliceAt(page, 'coronal', ci);
    const sagittal = await sliceAt(page, 'sagittal', cj);
    checkReading(await readAt(page, 'coronal', coronal, 4, 3), EXPECTED.coronal(4, 3, ci), 'coronal after the click');
    checkReading(await readAt(page, 'sagittal', sagittal, 6, 1), EXPECTED.sagittal(6, 1, cj), 'sagittal after the click');
    readings += 3;

    // Slices take no frame requests: every frame still decodes bit-exactly and is drawn.
    const log = await page.evaluate(() => window.ibrac.log);
    assert.ok(log.length >= 1 && log.every((f) => f.hashOk), 'every frame has the server\'s hash');

    // A mesh has no slices.
    await page.selectOption('#scene-select', 'builtin:mesh');
    await pageWaitFor(page, () => (window.ibrac.state().stream.scene === 'builtin:mesh' ? true : undefined), null, 'the mesh');
    assert.strictEqual(await page.evaluate(() => window.ibrac.state().slicesHidden), true, 'a mesh hides the slices');
    assert.deepStrictEqual(problems, []);
    console.log('slice view: ' + readings + ' readings, each the voxel, file value and sform position of its pixel');
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
    await server.stop();
  }
});
