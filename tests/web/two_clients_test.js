// Two clients at once, each with its own camera and references: every frame each one decodes
// (with the WebAssembly decoder, through web/session.js) has the server's hash, carries exactly
// the camera its request asked for, and the two streams do not mix. Then a burst of camera
// messages: the latest camera wins, the answer ids only grow, and the last request is answered.
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const Orbit = require(path.join(a.site, 'orbit.js'));
const W = 96, H = 96;

async function client(server) {
  const frames = [];
  const errors = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, {
    frame: (msg, info) => frames.push({ msg, info }),
    error: (e) => errors.push(e.message),
  });
  return { s, frames, errors };
}

// Sends a camera message and waits for the frame that answers it.
async function look(c, view) {
  const id = c.s.sendCamera(view);
  return h.waitFor(() => c.frames.find((f) => f.msg.id === id), 'frame ' + id);
}

function checkCamera(frame, view) {
  const want = Orbit.orbitCamera(view, W, H);
  const got = frame.info.camera;
  for (const k of ['position', 'right', 'up', 'forward'])
    for (let i = 0; i < 3; ++i)
      assert.ok(Math.abs(got[k][i] - want[k][i]) < 1e-9, k + '[' + i + ']: ' + got[k][i] + ' vs ' + want[k][i]);
  assert.ok(Math.abs(got.focal - want.focal) < 1e-9);
}

h.run('web_two_clients', 80000, async () => {
  const server = await h.startServer(a.ibrac, ['--size', W + 'x' + H, '--quality', 'fast',
                                              '--scene', 'builtin:volume', '--scene', 'builtin:mesh', '-v']);
  const c1 = await client(server), c2 = await client(server);
  // Each gets its own first I-frame for the default view.
  await h.waitFor(() => (c1.frames.length && c2.frames.length) || undefined, 'first frames');
  const def = c1.s.stream.default_view;
  const views1 = [], views2 = [];
  for (let i = 0; i < 6; ++i) {
    views1.push({ ...def, azimuth: 3 * i, target: [...def.target] });
    views2.push({ ...def, azimuth: -3 * i, elevation: def.elevation + 2, distance: def.distance * 0.97, target: [...def.target] });
  }
  // Interleaved: both clients ask at the same time.
  for (let i = 0; i < views1.length; ++i) {
    const [f1, f2] = await Promise.all([look(c1, views1[i]), look(c2, views2[i])]);
    checkCamera(f1, views1[i]);
    checkCamera(f2, views2[i]);
    if (i > 0) assert.notStrictEqual(f1.info.hash, f2.info.hash, 'different cameras, different images');
  }
  for (const c of [c1, c2]) {
    assert.deepStrictEqual(c.errors, []);
    assert.ok(c.frames.every((f) => f.info.hashOk), 'every frame matches the server hash');
    assert.strictEqual(c.s.hashMismatches, 0);
    const types = c.frames.map((f) => f.msg.frame_type).join('');
    assert.ok(types.includes('P'), 'P-frames were sent: ' + types);
    // Frame numbers are each session's own, the displayed frames counting from 0 without gaps
    // (a hidden reference, bitstream.md 3.4, is a name outside display order).
    c.frames.filter((f) => !f.info.hidden).forEach((f, i) => assert.strictEqual(f.msg.frame, i));
  }

  // A burst: 25 cameras at once. The answers' ids increase, the last id is answered, every
  // frame still decodes to the server's hash.
  const before = c1.frames.length;
  let last = 0;
  for (let i = 0; i < 25; ++i) last = c1.s.sendCamera({ ...def, azimuth: 60 + i, target: [...def.target] });
  const final = await h.waitFor(() => c1.frames.find((f) => f.msg.id === last), 'burst answer');
  checkCamera(final, { ...def, azimuth: 60 + 24, target: [...def.target] });
  // (the answers: a hidden reference rendered ahead keeps the id of the frame before it)
  const burst = c1.frames.slice(before).filter((f) => !f.info.hidden);
  for (let i = 1; i < burst.length; ++i) assert.ok(burst[i].msg.id > burst[i - 1].msg.id);
  assert.ok(burst.every((f) => f.info.hashOk));
  console.log('burst of 25 camera messages answered by ' + burst.length + ' frames');

  // A controls message restarts the stream (new header, I-frame) and keeps the view.
  const tolId = c2.s.sendTolerance(0.1);
  const restarted = await h.waitFor(() => c2.frames.find((f) => f.msg.id === tolId), 'tolerance answer');
  assert.strictEqual(restarted.msg.frame_type, 'I');
  assert.strictEqual(restarted.msg.frame, 0);
  assert.strictEqual(c2.s.stream.tolerance, 0.1);
  checkCamera(restarted, views2[views2.length - 1]);

  // A scene switch: a new stream of the other scene, at its default view, for this client only.
  assert.deepStrictEqual(c1.s.hello.scenes.map((x) => x.name), ['builtin:volume', 'builtin:mesh']);
  const sceneId = c1.s.sendScene('builtin:mesh');
  const switched = await h.waitFor(() => c1.frames.find((f) => f.msg.id === sceneId), 'scene answer');
  assert.strictEqual(c1.s.stream.scene, 'builtin:mesh');
  assert.strictEqual(c1.s.stream.scene_index, 1);
  assert.strictEqual(switched.msg.frame_type, 'I');
  assert.ok(switched.info.hashOk);
  checkCamera(switched, c1.s.stream.default_view);
  assert.strictEqual(c2.s.stream.scene, 'builtin:volume', 'the other session keeps its scene');
  const after = await look(c2, views2[0]);
  assert.ok(after.info.hashOk);

  c1.s.close();
  c2.s.close();
  assert.strictEqual(await server.stop(), 0, 'server exits cleanly on SIGTERM');
});
