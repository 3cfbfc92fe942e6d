// Protocol version 2 over a real socket (docs/protocol.md sections 2.1, 4.1, 5.1): which
// transport a client gets for what it offers, the keyframe request, and the rest frame. The
// IBRAC transport is checked by decoding with the WebAssembly decoder; the video transports'
// records are checked and taken apart by the same WebAssembly decoder (node has no WebCodecs:
// tests/web/browser_video_test.js decodes the packets).
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const W = 64, H = 64;

const rawClient = (url) => h.rawClient(WebSocket, url);
const framesOf = h.framesOf;
const streamOf = (c) => c.msgs.find((m) => m.type === 'stream');

async function ibracTransport(server) {
  // No query: a protocol 1 client, the IBRAC stream, decoded to the server's hashes.
  const frames = [], errors = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, {
    frame: (msg, info) => frames.push({ msg, info }), error: (e) => errors.push(e),
  });
  assert.strictEqual(s.hello.protocol, 8);
  assert.strictEqual(s.hello.frame_hash, 'header', 'hashes in the frames unless asked');
  await h.waitFor(() => frames[0], 'first frame');
  assert.strictEqual(s.stream.transport, 'ibrac');
  assert.strictEqual(s.stream.codec, undefined);
  // An I-frame within serve's default --near 2, so not `exact` (the rest frame is).
  assert.strictEqual(frames[0].msg.frame_type, 'I', 'the first frame is an I-frame');
  assert.strictEqual(frames[0].msg.kind, 'derived', 'the first frame is near-lossless');
  assert.strictEqual(frames[0].msg.rendered_fraction, 1);
  const def = s.stream.default_view;
  // A P-frame, then (no camera for --rest-ms) the rest frame: an I-frame for the same view and id.
  const id = s.sendCamera({ ...def, azimuth: 4, target: [...def.target] });
  const p = await h.waitFor(() => frames.find((f) => f.msg.id === id), 'P-frame');
  assert.strictEqual(p.msg.frame_type, 'P');
  assert.strictEqual(p.msg.kind, 'derived');
  assert.ok(p.msg.rendered_fraction > 0 && p.msg.rendered_fraction < 1, 'rendered ' + p.msg.rendered_fraction);
  const rest = await h.waitFor(() => frames.find((f) => f.msg.id === id && f.msg.frame_type === 'I'), 'rest frame');
  assert.strictEqual(rest.msg.kind, 'exact');
  assert.deepStrictEqual(rest.msg.view, p.msg.view);
  assert.strictEqual(rest.msg.frame, p.msg.frame + 1);
  // A keyframe request: the next frame, for the same view, is an I-frame with the request's id.
  const kid = s.requestKeyframe();
  const k = await h.waitFor(() => frames.find((f) => f.msg.id === kid), 'keyframe answer');
  assert.strictEqual(k.msg.frame_type, 'I');
  assert.ok(frames.every((f) => f.info.hashOk), 'every frame decodes to the server\'s hash');
  // The video codec's quality means nothing to the IBRAC stream.
  const qid = s.sendQuality(30);
  const qe = await h.waitFor(() => errors.find((e) => e.id === qid), 'quality refused');
  assert.match(qe.message, /only in a video transport/);
  s.close();
}

// A video transport: the stream names it and its codec string, the header is a video stream's,
// the first frame is a key frame with the preview depth, a keyframe request is answered by a
// key frame, the rest frame is an exact record whose pixels hash as the server says, and a
// quality request starts a new stream at that CRF.
async function videoTransport(server) {
  const dec = await h.loadDecoder(a.site);
  const c = await rawClient(server.wsUrl + '?decoders=av1,vp9,h264');
  const first = await h.waitFor(() => framesOf(c)[0], 'first video frame');
  const st = streamOf(c);
  assert.strictEqual(st.transport, 'av1');
  assert.match(st.codec, /^av01\./);
  assert.ok(st.crf >= 0, 'the stream names its CRF: ' + st.crf);
  const header = c.msgs[c.msgs.indexOf(st) + 1];
  assert.strictEqual(header.length, 80);
  assert.strictEqual(String.fromCharCode(...header.slice(0, 4)), 'IBRV');
  dec.setVideoHeader(header, st.tolerance);
  const check = ([msg, bytes]) => {
    assert.strictEqual(msg.bytes, bytes.length);
    const r = dec.videoMessage(bytes);
    assert.strictEqual(r.kind, msg.kind === 'exact' ? 'exact' : 'video');
    assert.strictEqual(r.frame, msg.frame);
    if (r.kind === 'video') {
      assert.strictEqual(r.key, msg.key);
      assert.strictEqual(r.hasDepth, msg.depth_bytes > 0);
      assert.ok(r.payload.length > 0 && r.payload.length < bytes.length);
    } else {
      assert.strictEqual(r.hash, msg.hash, 'the exact frame decodes to the server\'s hash');
    }
    return r;
  };
  assert.strictEqual(first[0].kind, 'video');
  assert.ok(first[0].key, 'a joining client starts at a key frame');
  assert.ok(first[0].depth_bytes > 0, 'with the depth for its previews');
  assert.match(first[0].hash, /^[0-9a-f]{16}$/);
  check(first);
  const def = st.default_view;
  const send = (o) => { const id = ++c.nextId; c.send({ ...o, id }); return id; };
  c.nextId = 100;
  const cam = send({ type: 'camera', ...def, azimuth: 3, target: [...def.target] });
  const delta = await h.waitFor(() => framesOf(c).find(([m]) => m.id === cam && m.kind === 'video'), 'delta frame');
  assert.strictEqual(delta[0].key, false);
  check(delta);
  const rest = await h.waitFor(() => framesOf(c).find(([m]) => m.id === cam && m.kind === 'exact'), 'rest frame');
  assert.strictEqual(rest[0].rendered_fraction, 1);
  check(rest);
  const kid = send({ type: 'keyframe' });
  const key = await h.waitFor(() => framesOf(c).find(([m]) => m.id === kid), 'keyframe answer');
  assert.strictEqual(key[0].kind, 'video');
  assert.strictEqual(key[0].key, true);
  check(key);
  const qid = send({ type: 'quality', crf: 45 });
  await h.waitFor(() => framesOf(c).find(([m]) => m.id === qid), 'quality answer');
  const restarted = c.msgs.filter((m) => m.type === 'stream').pop();
  assert.strictEqual(restarted.id, qid);
  assert.strictEqual(restarted.crf, 45);
  assert.ok(framesOf(c).find(([m]) => m.id === qid)[0].key, 'a new stream starts at a key frame');
  // A new transfer function is a scene change: a new stream that names it, from a key frame.
  const points = [[0, 0, 0, 0, 0], [0.4, 0.2, 0.6, 1, 0.3], [1, 1, 1, 1, 0.8]];
  const tid = send({ type: 'transfer_function', points, gradient: null, name: 'blue' });
  const tf = await h.waitFor(() => framesOf(c).find(([m]) => m.id === tid), 'transfer function answer');
  const tfStream = c.msgs.filter((m) => m.type === 'stream').pop();
  assert.strictEqual(tfStream.id, tid);
  assert.deepStrictEqual(tfStream.transfer_function, { name: 'blue', points, gradient: null });
  assert.strictEqual(tfStream.histogram.length, 256);
  assert.strictEqual(tf[0].key, true, 'the new function starts at a key frame');
  assert.strictEqual(tf[0].frame, 0);
  assert.notStrictEqual(tf[0].hash, key[0].hash, 'the same view looks different');
  check(tf);
  c.ws.close();
}

// The transfer_function message in the IBRAC transport: an I-frame of a new stream; bad ones
// get an error naming the field and change nothing; a mesh scene has none to change.
async function transferFunction(server) {
  const frames = [], errors = [], streams = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, {
    frame: (msg, info) => frames.push({ msg, info }), error: (e) => errors.push(e),
    stream: (msg) => streams.push(msg),
  });
  await h.waitFor(() => frames[0], 'first frame');
  assert.ok(s.hello.tf_presets.some((p) => p.name === 'grayscale' && p.points.length > 1), 'presets in hello');
  assert.strictEqual(streams[0].transfer_function.name, 'builtin');
  const id = s.sendTransferFunction({ points: [[0, 0, 0, 0, 0], [1, 1, 0, 0, 0.5]], gradient: null, name: 'red' });
  const f = await h.waitFor(() => frames.find((x) => x.msg.id === id), 'answer');
  assert.strictEqual(f.msg.frame_type, 'I');
  assert.strictEqual(f.msg.frame, 0);
  assert.strictEqual(streams[streams.length - 1].transfer_function.name, 'red');
  assert.notStrictEqual(f.msg.hash, frames[0].msg.hash);
  const bad = s.sendTransferFunction({ points: [[0.5, 0, 0, 0, 0], [0.2, 1, 1, 1, 1]], gradient: null, name: 'x' });
  const e = await h.waitFor(() => errors.find((x) => x.id === bad), 'error');
  assert.match(e.message, /^transfer_function: 'points'\[1\]: value 0.2 is below the previous 0.5/);
  const mesh = s.sendScene('builtin:mesh');
  await h.waitFor(() => frames.find((x) => x.msg.id === mesh), 'mesh frame');
  assert.strictEqual(streams[streams.length - 1].transfer_function, undefined, 'a mesh has none');
  const m = s.sendTransferFunction({ points: [[0, 0, 0, 0, 0]], gradient: null, name: 'x' });
  assert.match((await h.waitFor(() => errors.find((x) => x.id === m), 'mesh error')).message, /the scene is a mesh/);
  // Back on the volume: its own function again.
  const back = s.sendScene('builtin:volume');
  await h.waitFor(() => frames.find((x) => x.msg.id === back), 'volume frame');
  assert.strictEqual(streams[streams.length - 1].transfer_function.name, 'builtin');
  assert.ok(frames.every((x) => x.info.hashOk), 'every frame decodes to the server\'s hash');
  s.close();
}

// A session with the WebAssembly decoder on `query`'s address, its frames and errors collected,
// once its first frame has come.
async function openSession(server, query) {
  const frames = [], errors = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl + query, dec, {
    frame: (msg, info) => frames.push({ msg, info }), error: (e) => errors.push(e),
  });
  await h.waitFor(() => frames[0], 'first frame ' + query);
  return { s, frames, errors };
}

// Section 3.5: a client that asks for binary frame headers gets the same frames as one that
// reads the JSON `frame` messages, field for field, in one binary message each, with a header
// of 112 bytes (136 with a video frame's eye) instead of about 300.
async function binaryFrameHeader(server) {
  const open = (query) => openSession(server, query);
  const json = await open(''), bin = await open('?frame_header=binary');
  assert.strictEqual(json.s.hello.frame_header, 'json');
  assert.strictEqual(bin.s.hello.frame_header, 'binary');
  const def = json.s.stream.default_view;
  const camera = { ...def, azimuth: 5.5, elevation: 21.25, target: [0.125, -0.25, 0] };
  const idj = json.s.sendCamera(camera), idb = bin.s.sendCamera(camera);
  const pj = await h.waitFor(() => json.frames.find((f) => f.msg.id === idj), 'P-frame (json)');
  const pb = await h.waitFor(() => bin.frames.find((f) => f.msg.id === idb), 'P-frame (binary)');
  assert.strictEqual(pb.msg.frame_type, 'P');
  for (const [j, b] of [[json.frames[0], bin.frames[0]], [pj, pb]]) {
    for (const k of ['type', 'frame', 'frame_type', 'kind', 'bytes', 'residual_pixels', 'hash', 'bpp',
                     'residual_fraction', 'rendered_fraction'])
      assert.deepStrictEqual(b.msg[k], j.msg[k], k + ' of frame ' + j.msg.frame);
    assert.deepStrictEqual(b.msg.view, j.msg.view, 'the view, exact');
    assert.ok(b.info.hashOk && j.info.hashOk, 'both decode to the server\'s hash');
    assert.ok(Math.abs(b.msg.encode_ms - j.msg.encode_ms) < 1e9, 'a time');
    assert.strictEqual(b.msg.textBytes, 112);
    assert.ok(j.msg.textBytes > 250, 'the JSON header: ' + j.msg.textBytes + ' bytes');
    assert.strictEqual(b.info.wireBytes, b.info.bytes + 112);
  }
  assert.strictEqual(pb.msg.id, idb, 'the request id');
  assert.deepStrictEqual(json.errors.concat(bin.errors), []);
  json.s.close();
  bin.s.close();

  // Damaged headers are reported, never decoded.
  const size = { width: W, height: H };
  const good = new Uint8Array(120);
  good[0] = 112;
  assert.ok(IbracSession.parseFrameHeader(good, size).msg, 'a well-formed header');
  assert.match(IbracSession.parseFrameHeader(good.subarray(0, 100), size).error, /shorter than its header/);
  const big = good.slice(); big[0] = 130;
  assert.match(IbracSession.parseFrameHeader(big, size).error, /header size 130 does not fit/);
  const eyeless = good.slice(); eyeless[2] = 8;
  assert.match(IbracSession.parseFrameHeader(eyeless, size).error, /header size 112/);
  const kind = good.slice(); kind[1] = 3;
  assert.match(IbracSession.parseFrameHeader(kind, size).error, /kind 3 is unknown/);

  // A video frame: its key flag, depth size and exact eye; the records are the video stream's.
  const dec = await h.loadDecoder(a.site);
  const c = await rawClient(server.wsUrl + '?decoders=av1&frame_header=binary');
  const first = await h.waitFor(() => c.msgs.find((m) => m instanceof Uint8Array && m.length > 80 && c.msgs.indexOf(m) > 2), 'video frame');
  const st = streamOf(c);
  dec.setVideoHeader(c.msgs[c.msgs.indexOf(st) + 1], st.tolerance);
  const f = IbracSession.parseFrameHeader(first, st);
  assert.strictEqual(f.msg.kind, 'video');
  assert.strictEqual(f.msg.textBytes, 136);
  assert.strictEqual(f.msg.key, true);
  assert.ok(f.msg.depth_bytes > 0);
  assert.strictEqual(f.msg.eye.length, 3);
  const r = dec.videoMessage(f.records);
  assert.strictEqual(r.key, true);
  assert.strictEqual(r.frame, f.msg.frame);
  assert.strictEqual(r.hasDepth, true);
  c.ws.close();
}

// Section 3.7 (protocol 8): a client that asks gets a P-frame's hash after the frame: the
// header's flag and a zero hash field, then a 16-byte hash message of that frame number before
// any later frame. The session checks it against its decode as before: the same frames and
// hashes as a client whose headers carry them.
async function hashAfterTheFrame(server) {
  const open = (query) => openSession(server, query);
  const inHeader = await open('?frame_header=binary');
  const after = await open('?frame_header=binary&frame_hash=after');
  assert.strictEqual(after.s.hello.frame_hash, 'after');
  const def = after.s.stream.default_view;
  for (let k = 1; k <= 3; ++k) {
    const camera = { ...def, azimuth: def.azimuth + 3 * k, target: [...def.target] };
    const ih = inHeader.s.sendCamera(camera), ia = after.s.sendCamera(camera);
    const fh = await h.waitFor(() => inHeader.frames.find((f) => f.msg.id === ih), 'frame ' + k);
    const fa = await h.waitFor(() => after.frames.find((f) => f.msg.id === ia), 'frame ' + k + ', hash after');
    assert.strictEqual(fa.msg.frame_type, 'P');
    assert.strictEqual(fa.msg.hashFollows, true, 'the header said the hash follows');
    assert.strictEqual(fh.msg.hashFollows, undefined);
    assert.strictEqual(fa.msg.hash, fh.msg.hash, 'the same hash, from its own message');
    assert.ok(fa.info.hashOk && fh.info.hashOk, 'both decode to the server\'s hash');
  }
  assert.strictEqual(after.frames[0].msg.hashFollows, undefined, 'a session\'s first frame keeps its hash');
  assert.deepStrictEqual(inHeader.errors.concat(after.errors), []);
  inHeader.s.close();
  after.s.close();

  // A video transport, message by message: each frame whose hash follows is followed by its
  // hash message, before the next frame.
  const c = await rawClient(server.wsUrl + '?decoders=av1&frame_header=binary&frame_hash=after');
  const isFrame = (m) => m instanceof Uint8Array && m.length >= 112 && m[1] !== 3;
  await h.waitFor(() => c.msgs.find((m, i) => i > 2 && isFrame(m)), 'first video frame');
  const st = streamOf(c);
  for (let k = 1; k <= 3; ++k) {
    const n = c.msgs.length;
    c.send({ type: 'camera', id: 100 + k, ...st.default_view, azimuth: st.default_view.azimuth + 3 * k });
    await h.waitFor(() => c.msgs.slice(n).find((m) => m instanceof Uint8Array && m[1] === 3), 'hash message ' + k);
  }
  const binaries = c.msgs.filter((m) => m instanceof Uint8Array).slice(1);  // after the sequence header
  let followed = 0;
  binaries.forEach((m, i) => {
    if (m[1] === 3) return;
    const f = IbracSession.parseFrameHeader(m, st).msg;
    if (!f.hashFollows) return assert.match(f.hash, /^[0-9a-f]{16}$/);
    ++followed;
    const next = binaries[i + 1];
    assert.ok(next && next[1] === 3, 'frame ' + f.frame + ': its hash message comes next');
    const hm = IbracSession.parseHashMessage(next);
    assert.strictEqual(hm.frame, f.frame);
    assert.match(hm.hash, /^[0-9a-f]{16}$/);
    assert.notStrictEqual(hm.hash, '0000000000000000');
  });
  assert.strictEqual(followed, 3, 'the three answers\' hashes followed them');
  assert.match(IbracSession.parseHashMessage(new Uint8Array(10)).error, /10 bytes/);
  c.ws.close();
}

async function offers(server, query, want) {
  const c = await rawClient(server.wsUrl + query);
  await h.waitFor(() => framesOf(c)[0], 'first frame for ' + query);
  const st = streamOf(c);
  assert.strictEqual(st.transport, want, query + ' -> ' + st.transport);
  c.ws.close();
  return st;
}

h.run('web_transport', 80000, async () => {
  const server = await h.startServer(a.ibrac, ['--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '200',
    '--scene', 'builtin:volume', '--scene', 'builtin:mesh']);
  try {
    await ibracTransport(server);
    await transferFunction(server);
    await binaryFrameHeader(server);
    await hashAfterTheFrame(server);
    await offers(server, '?decoders=', 'ibrac');
    await offers(server, '?decoders=hevc', 'ibrac');
    await videoTransport(server);
    assert.match((await offers(server, '?decoders=hevc,vp9', 'vp9')).codec, /^vp09\./);
    assert.match((await offers(server, '?decoders=h264', 'h264')).codec, /^avc1\./);
  } finally {
    assert.strictEqual(await server.stop(), 0);
  }
  // --transport ibrac: whatever the client decodes, the IBRAC stream; --transport vp9: only
  // that codec, else the IBRAC stream.
  const only = await h.startServer(a.ibrac, ['--size', W + 'x' + H, '--quality', 'fast', '--transport', 'ibrac']);
  try {
    await offers(only, '?decoders=av1,vp9,h264', 'ibrac');
  } finally {
    await only.stop();
  }
  const vp9 = await h.startServer(a.ibrac, ['--size', W + 'x' + H, '--quality', 'fast', '--transport', 'vp9']);
  try {
    await offers(vp9, '?decoders=av1', 'ibrac');
    await offers(vp9, '?decoders=av1,vp9', 'vp9');
  } finally {
    await vp9.stop();
  }
});
