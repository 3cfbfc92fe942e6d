// The page's plain JavaScript without a browser or server: orbit cameras against values worked
// out by hand, the stats window arithmetic, and the session's pairing of text and binary
// messages, driven through a fake socket and a fake decoder.
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const web = h.args().web;
const Orbit = require(path.join(web, 'orbit.js'));
const IbracStats = require(path.join(web, 'stats.js'));
const IbracSession = require(path.join(web, 'session.js'));

const near = (a, b, eps, what) => assert.ok(Math.abs(a - b) <= eps, what + ': ' + a + ' vs ' + b);

function testOrbit() {
  // Azimuth 90, elevation 0: the eye on +x of the target, looking down -x, up +y.
  const c = Orbit.orbitCamera({ azimuth: 90, elevation: 0, distance: 3, target: [1, 2, 3], fov: 40 }, 64, 48);
  near(c.position[0], 4, 1e-12, 'x');
  near(c.position[1], 2, 1e-12, 'y');
  near(c.position[2], 3, 1e-12, 'z');
  near(c.forward[0], -1, 1e-12, 'forward');
  near(c.up[1], 1, 1e-12, 'up');
  near(c.right[2], -1, 1e-12, 'right');  // cross(-x, +y) = -z
  near(c.focal, 24 / Math.tan((20 * Math.PI) / 180), 1e-9, 'focal');
  // Elevation 45 at azimuth 0: the eye above +z; the basis stays orthonormal.
  const d = Orbit.orbitCamera({ azimuth: 0, elevation: 45, distance: 2, target: [0, 0, 0], fov: 40 }, 8, 8);
  near(d.position[1], Math.SQRT2, 1e-12, 'elevated y');
  near(d.position[2], Math.SQRT2, 1e-12, 'elevated z');
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  near(dot(d.right, d.up), 0, 1e-12, 'right.up');
  near(dot(d.up, d.forward), 0, 1e-12, 'up.forward');
  near(dot(d.up, d.up), 1, 1e-12, '|up|');

  const v = { azimuth: 170, elevation: 80, distance: 5, target: [0, 0, 0], fov: 40 };
  const o = Orbit.orbit(v, -40, 50, 0.5);  // +20 azimuth wraps, +25 elevation clamps
  near(o.azimuth, -170, 1e-12, 'wrapped azimuth');
  assert.strictEqual(o.elevation, Orbit.MAX_ELEVATION);
  assert.strictEqual(v.azimuth, 170, 'orbit() does not modify its input');
  // Pan by a full view height moves the target by the visible height at the target's depth.
  const p = Orbit.pan({ azimuth: 0, elevation: 0, distance: 1, target: [0, 0, 0], fov: 90 }, 0, 100, 100);
  near(p.target[1], 2, 1e-12, 'pan up');
  const z = Orbit.zoom(v, 100, 1, 20);
  assert.strictEqual(z.distance, 20);
  assert.ok(Orbit.sameView(v, Orbit.copyView(v)));
  assert.ok(!Orbit.sameView(v, o));
}

function testStats() {
  const s = new IbracStats(10000, 2000);
  s.add(0, 1000, 'I');
  for (let t = 100; t <= 2000; t += 100) s.add(t, 100, 'P');
  // Window (0, 2000]: 20 P-frames of 100 bytes plus the I-frame at t=0 (inclusive edge).
  assert.strictEqual(s.fps(2000), (21 * 1000) / 2000);
  assert.strictEqual(s.bytesPerSecond(2000), ((1000 + 2000) * 1000) / 2000);
  assert.strictEqual(s.fps(10000), 0);
  s.add(13000, 50, 'P');  // pushes everything older than 3000 out of the history
  assert.strictEqual(s.series(13000).length, 1);
  assert.strictEqual(s.series(13000)[0].bits, 400);
  assert.strictEqual(IbracStats.formatBytes(999), '999 B');
  assert.strictEqual(IbracStats.formatBytes(1500), '1.50 kB');
  assert.strictEqual(IbracStats.formatBytes(2.5e6), '2.50 MB');
}

function testSession() {
  const sent = [];
  const socket = { send: (t) => sent.push(JSON.parse(t)), close() {} };
  const calls = [];
  const decoder = {
    setHeader: (b) => calls.push(['header', b.length]),
    decode: (b) => {
      if (b[0] === 0xff) throw new Error('damaged');
      calls.push(['decode', b.length]);
      return { frame: 3, type: 'P', hash: b[0] === 1 ? 'aaaa' : 'bbbb', residualPixels: 0, camera: {} };
    },
  };
  const got = { frames: [], errors: [], streams: 0, hello: 0 };
  const s = new IbracSession(socket, decoder, {
    hello: () => ++got.hello,
    stream: () => ++got.streams,
    frame: (msg, info) => got.frames.push([msg, info]),
    error: (e) => got.errors.push(e.message),
  });
  const text = (o) => socket.onmessage({ data: JSON.stringify(o) });
  const bin = (bytes) => socket.onmessage({ data: new Uint8Array(bytes).buffer });

  text({ type: 'hello', scenes: [] });
  assert.strictEqual(got.hello, 1);
  bin([1, 2, 3]);  // no header before it
  assert.match(got.errors.pop(), /binary message without/);
  text({ type: 'stream', id: null });
  bin(new Array(80).fill(0));
  assert.deepStrictEqual(calls.pop(), ['header', 80]);
  assert.strictEqual(got.streams, 1);

  const id1 = s.sendCamera({ azimuth: 1, elevation: 2, distance: 3, target: [0, 0, 0], fov: 40 });
  const id2 = s.sendTolerance(0.05);
  assert.deepStrictEqual(sent.map((m) => [m.type, m.id]), [['camera', id1], ['tolerance', id2]]);
  assert.strictEqual(id2, id1 + 1);
  text({ type: 'frame', id: id2, hash: 'aaaa' });
  bin([1, 9, 9]);
  const [msg, info] = got.frames.pop();
  assert.strictEqual(msg.id, id2);
  assert.ok(info.hashOk);
  assert.ok(info.latencyMs >= 0);
  assert.strictEqual(s.sentAt.size, 0, 'answered and superseded ids are forgotten');
  text({ type: 'frame', id: null, hash: 'aaaa' });
  bin([2]);  // decodes to 'bbbb'
  assert.ok(!got.frames.pop()[1].hashOk);
  assert.strictEqual(s.hashMismatches, 1);
  text({ type: 'frame', id: null, hash: 'x' });
  bin([0xff]);
  assert.match(got.errors.pop(), /decoder: damaged/);
  text({ type: 'frame', id: null });
  text({ type: 'error', id: 4, message: 'nope' });  // the binary half never came
  assert.deepStrictEqual(got.errors.splice(0), ['client: text message where a binary one was due', 'nope']);
  socket.onmessage({ data: '{not json' });
  assert.match(got.errors.pop(), /malformed JSON/);
  text({ type: 'future-message' });  // ignored
  assert.strictEqual(got.errors.length, 0);
}

h.run('web_client_unit', 20000, async () => {
  testOrbit();
  testStats();
  testSession();
});
