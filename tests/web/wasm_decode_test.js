// The WebAssembly decoder under node decodes recorded .ibrac streams to the same frame hashes as
// the native decoder (written by ibrac_web_record), rejects damaged records with a message
// instead of crashing, recovers at the next I-frame, and previews after a reference exists.
'use strict';
const assert = require('assert');
const { execFileSync } = require('child_process');
const fs = require('fs');
const path = require('path');
const h = require('./harness');

const a = h.args();

function splitStream(bytes) {
  const header = bytes.subarray(0, 80);
  const records = [];
  let pos = 80;
  while (pos < bytes.length) {
    const size = bytes.readUInt32LE(pos);
    records.push(bytes.subarray(pos, pos + 4 + size));
    pos += 4 + size;
  }
  assert.strictEqual(pos, bytes.length, 'records tile the file');
  return { header, records };
}

function record(name, extra) {
  const file = path.join(a.out, name + '.ibrac');
  const hashes = path.join(a.out, name + '.hashes');
  execFileSync(a.record, ['-o', file, '--hashes', hashes, ...extra], { stdio: ['ignore', 'ignore', 'inherit'] });
  const expect = fs.readFileSync(hashes, 'utf8').trim().split('\n').map((l) => {
    const [frame, hash] = l.split(' ');
    return { frame: +frame, hash };
  });
  return { ...splitStream(fs.readFileSync(file)), expect };
}

// src/decoder/orbit_view_test.cpp's constant: the FNV-1a of 1000 orbit cameras' bits.
const ORBIT_CAMERAS_HASH = 'e52625ff761bf955';

h.run('web_wasm_decode', 60000, async () => {
  fs.mkdirSync(a.out, { recursive: true });
  const dec = await h.loadDecoder(a.site);
  const streams = {
    // One I-frame, then P-frames against it.
    plain: record('plain', ['--frames', '10', '--step', '2', '--max-angle', '0']),
    // Derived references, and I-frames forced by the angle and interval policies.
    derived: record('derived', ['--frames', '12', '--step', '3', '--derived-references',
                                '--max-angle', '7', '--iframe-interval', '5']),
    // The built-in mesh: another renderer, other possible-hit reasons.
    mesh: record('mesh', ['--scene', 'builtin:mesh', '--frames', '6', '--step', '6', '--tolerance', '0.05']),
  };
  for (const [name, s] of Object.entries(streams)) {
    const info = dec.setHeader(s.header);
    assert.strictEqual(info.width, 96);
    assert.strictEqual(info.height, 80);
    const types = [];
    s.records.forEach((r, i) => {
      const f = dec.decode(r);
      assert.strictEqual(f.frame, s.expect[i].frame, name + ' frame number');
      assert.strictEqual(f.hash, s.expect[i].hash, name + ' frame ' + i + ' hash (wasm vs native)');
      types.push(f.type);
    });
    assert.strictEqual(types[0], 'I');
    assert.ok(types.includes('P'), name + ' has P-frames: ' + types.join(''));
    if (name === 'derived') assert.ok(types.lastIndexOf('I') > 0, 'derived has a later I-frame: ' + types.join(''));
    console.log(name + ': ' + s.records.length + ' frames ' + types.join('') + ' match the native decoder');
  }

  // Walks run ahead (Decoder::predict, issue 10): with the record's own camera predicted before
  // it, every P-frame uses its kept walk; with a focal one ulp off, none does; the frames are
  // the native decoder's either way.
  for (const [name, s] of Object.entries(streams)) {
    const plain = await h.loadDecoder(a.site);
    plain.setHeader(s.header);
    const cameras = s.records.map((r) => plain.decode(r).camera);
    for (const guess of ['right', 'wrong']) {
      const ahead = await h.loadDecoder(a.site);
      ahead.setHeader(s.header);
      let hits = 0, pFrames = 0;
      s.records.forEach((r, i) => {
        const cam = { ...cameras[i] };
        if (guess === 'wrong') cam.focal *= 1 + Number.EPSILON;  // the next double up
        ahead.predictCamera(cam, 0);
        const f = ahead.decode(r);
        assert.strictEqual(f.hash, s.expect[i].hash, name + ' frame ' + i + ' with a ' + guess + ' prediction');
        if (f.type === 'P') {
          ++pFrames;
          if (f.predictedWalks > 0) ++hits;
        }
      });
      assert.strictEqual(hits, guess === 'right' ? pFrames : 0, name + ': P-frames that used a ' + guess + ' walk');
    }
  }
  console.log('walks run ahead: the same frames, used exactly when the camera is the record\'s');

  // base/orbit_view.h in WebAssembly: the same bits as the native build (src/decoder/
  // orbit_view_test.cpp, CameraBitsMatchTheWebAssemblyBuild, hashes the same 1000 views).
  {
    let hash = 14695981039346656037n;
    const bits = new DataView(new ArrayBuffer(8));
    const mix = (v) => {
      bits.setFloat64(0, v, true);
      for (let k = 0; k < 8; ++k) hash = ((hash ^ BigInt(bits.getUint8(k))) * 1099511628211n) & 0xffffffffffffffffn;
    };
    for (let i = 0; i < 1000; ++i) {
      const view = { azimuth: (i * 7919 % 720001) / 100.0 - 3600.0, elevation: (i * 104729 % 17801) / 100.0 - 89.0,
                     distance: 0.25 + (i * 31 % 1000) / 64.0,
                     target: [(i % 7) / 8.0 - 0.375, (i % 5) / 4.0 - 0.5, (i % 3) / 2.0],
                     fov: 5.0 + (i * 13 % 1151) / 10.0 };
      const c = dec.orbitCamera(view, 512, 384);
      for (const v of [c.position, c.right, c.up, c.forward]) v.forEach(mix);
      mix(c.focal);
    }
    assert.strictEqual(hash.toString(16), ORBIT_CAMERAS_HASH, 'orbit cameras: WebAssembly vs native bits');
    assert.throws(() => dec.orbitCamera({ azimuth: 0, elevation: 0, distance: NaN, target: [0, 0, 0], fov: 40 }, 8, 8),
                  (e) => e.status === 'invalid_argument');
  }

  // Damage: a flipped payload byte fails the record's checksum; the next P-frame names its
  // missing reference only if the reference was lost, and an I-frame always recovers.
  const s = streams.derived;
  dec.setHeader(s.header);
  dec.decode(s.records[0]);
  const bad = Buffer.from(s.records[1]);
  bad[bad.length - 10] ^= 0x40;
  assert.strictEqual(dec.codes.ok, 0);
  assert.strictEqual(dec.codes.corrupt, 3, 'the module names the codes of base/status.h');
  assert.throws(() => dec.decode(bad), (e) => /checksum/.test(e.message) && e.status === 'corrupt' &&
                                             e.code === dec.codes.corrupt);
  assert.throws(() => dec.decode(s.records[1].subarray(0, 50)), (e) => e.message.length > 0);
  assert.throws(() => dec.decode(new Uint8Array(0)), (e) => e.message.length > 0);
  const nextI = s.records.findIndex((r, i) => i > 1 && frameType(r) === 'I');
  assert.ok(nextI > 1, 'found a later I-frame');
  const f = dec.decode(s.records[nextI]);
  assert.strictEqual(f.hash, s.expect[nextI].hash, 'recovered at the I-frame');

  // Preview: after a reference exists it fills the whole image.
  const cam = f.camera;
  dec.preview({ position: cam.position, right: cam.right, up: cam.up, forward: cam.forward, focal: cam.focal });
  const rgba = dec.rgba();
  assert.strictEqual(rgba.length, 96 * 80 * 4);
  assert.throws(() => dec.preview({ ...cam, focal: NaN }), /finite/);
  const fresh = await h.loadDecoder(a.site);
  assert.throws(() => fresh.preview(cam), /header/);
  assert.throws(() => fresh.decode(s.records[0]), /header/);
});

// The frame type byte follows the record's size field (docs/bitstream.md section 3).
function frameType(recordBytes) {
  return recordBytes[4] === 1 ? 'I' : 'P';
}
