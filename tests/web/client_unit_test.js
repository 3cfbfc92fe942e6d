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
const IbracTransport = require(path.join(web, 'transport.js'));
const VideoWorker = require(path.join(web, 'video_worker.js'));
const IbracVideoSource = require(path.join(web, 'video_source.js'));
const TfEditor = require(path.join(web, 'tf_editor.js'));
const IbracClip = require(path.join(web, 'clip_controls.js'));
const IbracSliceView = require(path.join(web, 'slice_view.js'));
const IbracWorkerDecoder = require(path.join(web, 'worker_decoder.js'));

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

// FNV-1a 64 of the worker (32-bit halves) against base/hash.h's values: the empty input, one
// byte, and a megabyte (carries through every bit of both halves).
function testVideoHash() {
  const hash = (bytes) => VideoWorker.i420Hash(Uint8Array.from(bytes));
  assert.strictEqual(hash([]), 'cbf29ce484222325');
  assert.strictEqual(hash([0x61]), 'af63dc4c8601ec8c');  // "a", the published FNV-1a 64 vector
  assert.strictEqual(hash([...'foobar'].map((c) => c.charCodeAt(0))), '85944171f73967e8');
  const big = new Uint8Array(1 << 20);
  for (let i = 0; i < big.length; ++i) big[i] = (i * 2654435761) >>> 24;
  let ref = 0xcbf29ce484222325n;
  for (const b of big) ref = ((ref ^ BigInt(b)) * 0x100000001b3n) & 0xffffffffffffffffn;
  assert.strictEqual(VideoWorker.i420Hash(big), ref.toString(16).padStart(16, '0'));
}

async function testTransportChoice() {
  const url = (d) => IbracTransport.webSocketUrl({ protocol: 'http:', host: '127.0.0.1:8080' }, d);
  assert.strictEqual(url([]), 'ws://127.0.0.1:8080/ws?frame_header=binary&frame_hash=after', 'no video: the IBRAC stream');
  assert.strictEqual(url(['av1', 'h264']), 'ws://127.0.0.1:8080/ws?decoders=av1,h264&frame_header=binary&frame_hash=after');
  const withToken = (d) => IbracTransport.webSocketUrl(
    { protocol: 'http:', host: '10.0.0.5:8080', search: '?transport=av1&token=ab12' }, d);
  assert.strictEqual(withToken([]), 'ws://10.0.0.5:8080/ws?frame_header=binary&frame_hash=after&token=ab12', 'the page\'s token goes along');
  assert.strictEqual(withToken(['av1']), 'ws://10.0.0.5:8080/ws?decoders=av1&frame_header=binary&frame_hash=after&token=ab12');
  global.Worker = function () {};
  const fake = { isConfigSupported: async (c) => ({ supported: !c.codec.startsWith('vp09') }) };
  assert.deepStrictEqual(await IbracTransport.decodableCodecs(fake), ['av1', 'h264']);
  assert.deepStrictEqual(await IbracTransport.decodableCodecs(fake, 'h264'), ['h264']);
  assert.deepStrictEqual(await IbracTransport.decodableCodecs(fake, 'ibrac'), []);
  assert.deepStrictEqual(await IbracTransport.decodableCodecs(undefined), [], 'no WebCodecs');
  delete global.Worker;
  const env = { wasm: 'wasm', video: () => 'video' };
  assert.strictEqual(IbracTransport.sourceFor({ transport: 'ibrac' }, env), 'wasm');
  assert.strictEqual(IbracTransport.sourceFor({}, env), 'wasm', 'a protocol 1 server');
  assert.strictEqual(IbracTransport.sourceFor({ transport: 'av1' }, env), 'video');
}

// Asynchronous decodes (the video transports) are handed on in arrival order, an exact frame
// decoded at once waits for the video frames before it, a failed decode is an error, and a
// keyframe request is sent once until the frame that answers it.
async function testAsyncSession() {
  const sent = [];
  const socket = { send: (t) => sent.push(JSON.parse(t)), close() {} };
  const resolvers = [];
  const decoder = {
    setHeader() {},
    decode: (b) => {
      if (b[0] === 9) return { frame: 9, type: 'I', hash: 'e' };  // exact: synchronous
      return new Promise((resolve, reject) => resolvers.push({ resolve, reject, n: b[0] }));
    },
  };
  const order = [], errors = [];
  const s = new IbracSession(socket, decoder, {
    frame: (msg) => order.push(msg.frame), error: (e) => errors.push(e.message),
  });
  const text = (o) => socket.onmessage({ data: JSON.stringify(o) });
  const bin = (bytes) => socket.onmessage({ data: new Uint8Array(bytes).buffer });
  text({ type: 'stream', id: null, transport: 'av1' });
  bin(new Array(80).fill(0));
  text({ type: 'frame', id: null, frame: 1, hash: 'h1' }); bin([1]);
  text({ type: 'frame', id: null, frame: 2, hash: 'h2' }); bin([2]);
  text({ type: 'frame', id: null, frame: 9, hash: 'e' }); bin([9]);
  await new Promise((r) => setImmediate(r));
  assert.strictEqual(resolvers.length, 1, 'the second decode waits for the first');
  resolvers[0].resolve({ frame: 1, hash: 'h1' });
  await new Promise((r) => setImmediate(r));
  assert.strictEqual(resolvers.length, 2);
  resolvers[1].reject(new Error('video decoder: Decoding error.'));
  await new Promise((r) => setImmediate(r));
  assert.deepStrictEqual(order, [1, 9]);
  assert.deepStrictEqual(errors, ['client: decoder: video decoder: Decoding error.']);
  const k1 = IbracTransport.recover(s);
  assert.strictEqual(k1, null, 'a video stream is not restarted');
  IbracTransport.recover(s);
  assert.deepStrictEqual(sent.map((m) => m.type), ['keyframe'], 'asked once');
  text({ type: 'frame', id: sent[0].id, frame: 3, hash: 'h3', key: true }); bin([3]);
  await new Promise((r) => setImmediate(r));
  IbracTransport.recover(s);
  assert.deepStrictEqual(sent.map((m) => m.type), ['keyframe', 'keyframe'], 'answered: asked again');
}

// The transfer-function editor's composition (what a transfer_function message carries): the
// window makes the outside transparent, the colors stretch over the window, and values never
// decrease, so the server's strict check (protocol.md 4.3) accepts every composition.
// The video source draws a packet's picture as soon as the worker sends it, before its hash:
// onPicture gets the packet's message, draw() draws that picture, and decode() resolves with
// the hash that follows. A picture replaced by a newer one is closed; an error after the
// picture rejects.
// Protocol 8, section 3.7: a hash that follows its frame is matched to that frame by stream and
// frame number, read on arrival while the frames before it may still wait for their decodes:
// two streams' frame 0 and their hashes, all arrived before the first decode ends, each get
// their own hash (keyed by frame number alone, stream B's hash replaced stream A's and frame B
// waited for a hash that had come).
async function testHashAfterAcrossStreams() {
  const socket = { send() {}, close() {} };
  const resolvers = [];
  const decoder = {
    setHeader() {},
    decode: (b) => new Promise((resolve) => resolvers.push({ resolve, n: b[0] })),
  };
  const got = [];
  new IbracSession(socket, decoder, { frame: (msg, info) => got.push([msg.streamSeq, msg.hash, info.hashOk]) });
  const text = (o) => socket.onmessage({ data: JSON.stringify(o) });
  const bin = (bytes) => socket.onmessage({ data: new Uint8Array(bytes).buffer });
  const frame = (marker) => {  // a derived I-frame 0 whose hash follows (flag bit 5), then its records
    const b = new Uint8Array(113);
    b[0] = 112; b[1] = 0; b[2] = 32; b[112] = marker;
    return Array.from(b);
  };
  const hash = (lo) => { const b = new Uint8Array(16); b[0] = 16; b[1] = 3; b[8] = lo; return Array.from(b); };
  text({ type: 'hello', protocol: 8, frame_header: 'binary', frame_hash: 'after', width: 4, height: 4 });
  for (const [marker, lo] of [[1, 0xaa], [2, 0xbb]]) {
    text({ type: 'stream', id: null, width: 4, height: 4 });
    bin(new Array(80).fill(0));
    bin(frame(marker));
    bin(hash(lo));
  }
  const hex = (lo) => '00000000' + lo.toString(16).padStart(8, '0');
  for (const [i, lo] of [[0, 0xaa], [1, 0xbb]]) {
    await new Promise((r) => setImmediate(r));
    assert.strictEqual(resolvers.length, i + 1, 'decodes in arrival order');
    resolvers[i].resolve({ frame: 0, type: 'I', hash: hex(lo) });
  }
  await new Promise((r) => setImmediate(r));
  assert.deepStrictEqual(got, [[1, hex(0xaa), true], [2, hex(0xbb), true]]);
}

async function testVideoPictureFirst() {
  const posted = [];
  const worker = { postMessage: (m) => posted.push(m), onmessage: null };
  const record = { kind: 'video', frame: 7, key: false, hasDepth: false, payload: new Uint8Array([1, 2, 3]) };
  const wasm = { width: 4, height: 2, setVideoHeader() {}, videoMessage: () => ({ ...record, payload: new Uint8Array([1, 2, 3]) }) };
  const src = new IbracVideoSource(wasm, worker, null);
  const pictured = [];
  src.onPicture = (msg) => pictured.push(msg);
  const picture = (name) => ({ name, closed: false, close() { this.closed = true; } });
  const msg1 = { id: 3 }, msg2 = { id: 4 };
  const p1 = src.decode(new Uint8Array(1), msg1);
  const token1 = posted[0].token;
  const f1 = picture('first');
  worker.onmessage({ data: { type: 'picture', token: token1, frame: f1 } });
  assert.deepStrictEqual(pictured, [msg1], 'onPicture before the hash');
  const drawn = [];
  src.draw({ drawImage: (f) => drawn.push(f.name) }, null);
  assert.deepStrictEqual(drawn, ['first']);
  worker.onmessage({ data: { type: 'frame', token: token1, hash: 'abc', decodeMs: 3, codecMs: 1, format: 'I420' } });
  const info = await p1;
  assert.strictEqual(info.hash, 'abc');
  assert.strictEqual(info.codecMs, 1);
  assert.strictEqual(info.frame, 7);
  const p2 = src.decode(new Uint8Array(1), msg2);
  const f2 = picture('second');
  worker.onmessage({ data: { type: 'picture', token: posted[1].token, frame: f2 } });
  assert.ok(f1.closed && !f2.closed, 'the older picture is closed');
  worker.onmessage({ data: { type: 'error', token: posted[1].token, message: 'no planes' } });
  await assert.rejects(p2, /no planes/);
}

function testTfCompose() {
  const gray = [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]];
  const full = { curve: [[0, 0], [0.5, 0.4], [1, 0.8]], colors: gray, lo: 0, hi: 1 };
  assert.deepStrictEqual(TfEditor.compose(full),
                         [[0, 0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5, 0.4], [1, 1, 1, 1, 0.8]]);
  const win = TfEditor.compose({ curve: full.curve, colors: gray, lo: 0.25, hi: 0.75 });
  assert.deepStrictEqual(win.map((p) => p[0]), [0, 0.25, 0.25, 0.5, 0.75, 0.75, 1]);
  [0, 0, 0.2, 0.4, 0.6, 0, 0].forEach((a, i) => near(win[i][4], a, 1e-12, 'opacity ' + i + ', transparent outside'));
  assert.deepStrictEqual(win[2].slice(1, 4), [0, 0, 0], 'the colors start at the window');
  assert.deepStrictEqual(win[4].slice(1, 4), [1, 1, 1], 'and end at its top');
  near(win[3][1], 0.5, 1e-12, 'mid-window color');
  // Steps and the curve's ends hold.
  near(TfEditor.curveAt([[0.3, 0.1], [0.3, 0.9]], 0.3), 0.9, 0, 'a step takes the later point');
  near(TfEditor.curveAt([[0.3, 0.1], [0.6, 0.9]], 0.1), 0.1, 0, 'held below the first point');
  // A function round-trips through the editor's state.
  const tf = { points: [[0, 0, 0, 0, 0], [0.4, 0.9, 0.7, 0.6, 0.15], [1, 1, 1, 1, 0.6]], gradient: [0.01, 0.08] };
  const st = TfEditor.stateOf(tf);
  assert.deepStrictEqual(TfEditor.compose(st), tf.points);
  assert.deepStrictEqual(st.gradient, [0.01, 0.08]);
  for (const p of TfEditor.compose({ curve: [[0.9, 1]], colors: gray, lo: 0.999, hi: 1 }))
    for (const x of p) assert.ok(x >= 0 && x <= 1, 'in [0, 1]: ' + p);
}

// The clipping card's message: a box whose ends never cross, a plane from an axis or the view.
function testEdgeLetters() {
  const letters = (space, m, right, down) =>
    IbracSliceView.edgeLetters({ space, index_to_physical: m, right, down });
  const eye = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]];
  // RAS, index axes on x, y, z: a step along +i is to the right (R), along -k is inferior.
  assert.deepStrictEqual(letters('RAS', eye, [1, 0, 0], [0, 0, -1]), { left: 'L', right: 'R', top: 'S', bottom: 'I' });
  // LPS spells its + ends: +x is the patient's left, +y posterior.
  assert.deepStrictEqual(letters('LPS', eye, [1, 0, 0], [0, 1, 0]), { left: 'R', right: 'L', top: 'A', bottom: 'P' });
  // The matrix decides, not the index axis: j mostly along -x, i along +y with a tilt.
  const m = [[0, -2, 0.5, 10], [1.5, 0, 0, -20], [0.25, 0, 3, 5]];
  assert.deepStrictEqual(letters('RAS', m, [0, 1, 0], [-1, 0, 0]), { left: 'R', right: 'L', top: 'A', bottom: 'P' });
  // No anatomical space, no letters.
  assert.strictEqual(letters('', eye, [1, 0, 0], [0, 1, 0]), null);
  assert.strictEqual(letters('scanner-xyz', eye, [1, 0, 0], [0, 1, 0]), null);
  assert.strictEqual(letters('unnamed', eye, [1, 0, 0], [0, 1, 0]), null);
}

function testClipCompose() {
  const none = IbracClip.compose({ box: false, lo: [0, 0, 0], hi: [1, 1, 1], plane: '', offset: 0 });
  assert.deepStrictEqual(none, { box: null, plane: null });
  const c = IbracClip.compose({ box: true, lo: [0, 0.5, 1], hi: [1, 0.5, 1], plane: '-y', offset: 0.25 });
  assert.deepStrictEqual(c.box, [0, 0.5, 0.999, 1, 0.501, 1]);
  assert.deepStrictEqual(c.plane, [0, -1, 0, 0.25]);
  const v = IbracClip.compose({ box: false, lo: [0, 0, 0], hi: [1, 1, 1], plane: 'view', offset: 3, viewNormal: [0.6, 0, 0.8] });
  assert.deepStrictEqual(v.plane, [0.6, 0, 0.8, 1], 'offset clamped to [-1, 1]');
  const back = IbracClip.valuesOf({ box: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], plane: [0, 0, -1, -0.5] });
  assert.deepStrictEqual([back.box, back.lo, back.hi, back.plane, back.offset],
                         [true, [0.1, 0.2, 0.3], [0.4, 0.5, 0.6], '-z', -0.5]);
  assert.strictEqual(IbracClip.valuesOf({ box: null, plane: [0.6, 0, 0.8, 0] }).plane, 'view');
}

// The walk ahead in two steps (web/worker_decoder.js predict): the nearest reference first, the
// second only while it likely ends before the frame's record comes. A fake Worker that the test
// answers by hand, and a clock the test sets.
async function testWalkAheadSecondStep() {
  const tick = () => new Promise((r) => setTimeout(r, 2));
  const make = (secondAhead) => {
    const posted = [];
    const worker = { postMessage: (m) => posted.push(m), onmessage: null };
    const clock = { t: 0 };
    const dec = new IbracWorkerDecoder(worker, null, 0, { secondAhead, now: () => clock.t });
    dec.setHeader(new Uint8Array(80), { width: 8, height: 8 });
    const reply = (m, data) => worker.onmessage({ data: { token: m.token, ...data } });
    const predicts = () => posted.filter((m) => m.type === 'predict');
    return { dec, posted, clock, reply, predicts };
  };
  const view = (az) => ({ azimuth: az, elevation: 0, distance: 3, target: [0, 0, 0], fov: 40 });
  let walksRun = 0;
  const walked = (f, m, ms) => f.reply(m, { type: 'predicted', ms, walksRun: ++walksRun, startedAt: 0 });
  // A P-frame record for request `id` at the clock's time, decoded at once.
  const record = async (f, id) => {
    const p = f.dec.decode(new Uint8Array(4), { frame_type: 'P', id, arrivedAt: f.clock.t });
    const m = f.posted[f.posted.length - 1];
    assert.strictEqual(m.type, 'decode');
    f.reply(m, { type: 'frame', info: { type: 'P', hidden: true, predictedWalks: 1 } });
    await p;
    f.dec.answered(id);
    await tick();
  };

  const f = make('auto');
  f.dec.predict(view(2), 20, 1);
  assert.strictEqual(f.predicts().length, 1, 'the first step goes at once');
  assert.ok(f.predicts()[0].maxAngle > 0 && f.predicts()[0].maxAngle < 1e-6, 'the first step walks the nearest alone');
  f.clock.t = 30;
  walked(f, f.predicts()[0], 30);
  await tick();
  // No record has come yet: nothing known of when records come, the second step runs.
  assert.strictEqual(f.predicts().length, 2, 'the second step without a record time known');
  assert.strictEqual(f.predicts()[1].maxAngle, 20, 'the second step with the stream\'s max_angle');
  f.clock.t = 60;
  walked(f, f.predicts()[1], 30);
  f.clock.t = 50;  // the record came 50 ms after its request
  await record(f, 1);

  // A walk of 35 ms over at 35 ms: another 35 would end at 70, after a record due at 50.
  f.clock.t = 100;
  f.dec.predict(view(4), 20, 2);
  assert.strictEqual(f.predicts().length, 3);
  f.clock.t = 135;
  walked(f, f.predicts()[2], 35);
  await tick();
  assert.strictEqual(f.predicts().length, 3, 'no second step that would outlast the record');
  f.clock.t = 150;
  await record(f, 2);

  // A walk of 10 ms: the second (to 20 ms) ends before the record due at 50.
  f.clock.t = 200;
  f.dec.predict(view(6), 20, 3);
  f.clock.t = 210;
  walked(f, f.predicts()[3], 10);
  await tick();
  assert.strictEqual(f.predicts().length, 5, 'the second step that ends in time runs');
  assert.strictEqual(f.predicts()[4].maxAngle, 20);
  walked(f, f.predicts()[4], 10);
  f.clock.t = 250;
  await record(f, 3);

  // A record that has come during the first step: no second step, whatever its time.
  f.clock.t = 300;
  f.dec.predict(view(8), 20, 4);
  f.clock.t = 305;
  const p = f.dec.decode(new Uint8Array(4), { frame_type: 'P', id: 4, arrivedAt: 305 });
  walked(f, f.predicts()[5], 5);
  await tick();
  assert.strictEqual(f.predicts().length, 6, 'no second step while a record waits in the worker');
  f.reply(f.posted[f.posted.length - 1], { type: 'frame', info: { type: 'P', hidden: true, predictedWalks: 1 } });
  await p;
  assert.strictEqual(f.dec.predictions.run, 4);
  assert.strictEqual(f.dec.predictions.seconds, 2);

  // 'always': the second step whenever the view is still wanted; 'never': the first alone.
  for (const [mode, steps] of [['always', 2], ['never', 1]]) {
    const g = make(mode);
    g.clock.t = 0;
    g.dec.predict(view(2), 20, 1);
    g.clock.t = 20;
    await record(g, 1);  // a record time known: 20 ms, shorter than any second step
    walked(g, g.predicts()[0], 30);  // the first view's walk, over after its record came
    await tick();
    assert.strictEqual(g.predicts().length, 1, mode + ': no second step for a view answered');
    g.clock.t = 100;
    g.dec.predict(view(4), 20, 2);
    g.clock.t = 140;
    walked(g, g.predicts()[g.predicts().length - 1], 40);
    await tick();
    assert.strictEqual(g.predicts().filter((m) => m.view.azimuth === 4).length, steps, mode);
  }
}

h.run('web_client_unit', 20000, async () => {
  testTfCompose();
  testClipCompose();
  testEdgeLetters();
  testOrbit();
  testStats();
  testSession();
  testVideoHash();
  await testTransportChoice();
  await testAsyncSession();
  await testHashAfterAcrossStreams();
  await testVideoPictureFirst();
  await testWalkAheadSecondStep();
});
