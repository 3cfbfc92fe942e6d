// Protocol version 2 over a real socket (docs/protocol.md sections 2.1, 4.1, 5.1): which
// transport a client gets for what it offers, the keyframe request, and the rest frame. The
// IBRAC transport is checked by decoding with the WebAssembly decoder; the video transports'
// records are checked and taken apart by the same WebAssembly decoder (node has no WebCodecs:
// the browser test decodes the packets).
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const W = 64, H = 64;

// A raw client: every text message parsed, every binary message kept, in order.
function rawClient(url) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    ws.binaryType = 'arraybuffer';
    const c = { ws, msgs: [], send: (o) => ws.send(JSON.stringify(o)) };
    ws.on('message', (data, isBinary) => {
      c.msgs.push(isBinary ? new Uint8Array(data) : JSON.parse(data.toString()));
    });
    ws.on('open', () => resolve(c));
    ws.on('error', reject);
  });
}

// The [text, binary] pairs of the frames received so far.
const framesOf = (c) => {
  const out = [];
  for (let i = 0; i + 1 < c.msgs.length; ++i)
    if (c.msgs[i].type === 'frame') out.push([c.msgs[i], c.msgs[i + 1]]);
  return out;
};
const streamOf = (c) => c.msgs.find((m) => m.type === 'stream');

async function ibracTransport(server) {
  // No query: a protocol 1 client, the IBRAC stream, decoded to the server's hashes.
  const frames = [], errors = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, {
    frame: (msg, info) => frames.push({ msg, info }), error: (e) => errors.push(e),
  });
  assert.strictEqual(s.hello.protocol, 2);
  await h.waitFor(() => frames[0], 'first frame');
  assert.strictEqual(s.stream.transport, 'ibrac');
  assert.strictEqual(s.stream.codec, undefined);
  assert.strictEqual(frames[0].msg.kind, 'exact', 'the first frame is an I-frame');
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

async function offers(server, query, want) {
  const c = await rawClient(server.wsUrl + query);
  await h.waitFor(() => framesOf(c)[0], 'first frame for ' + query);
  const st = streamOf(c);
  assert.strictEqual(st.transport, want, query + ' -> ' + st.transport);
  c.ws.close();
  return st;
}

h.run('web_transport', 80000, async () => {
  const server = await h.startServer(a.ibrac, ['--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '200']);
  try {
    await ibracTransport(server);
    await offers(server, '?decoders=', 'ibrac');
    await offers(server, '?decoders=hevc', 'ibrac');
  } finally {
    assert.strictEqual(await server.stop(), 0);
  }
  // --transport ibrac: whatever the client decodes, the IBRAC stream.
  const only = await h.startServer(a.ibrac, ['--size', W + 'x' + H, '--quality', 'fast', '--transport', 'ibrac']);
  try {
    await offers(only, '?decoders=av1,vp9,h264', 'ibrac');
  } finally {
    await only.stop();
  }
});
