// Bad input costs only the connection it came from. A well-behaved client stays connected
// throughout while others send malformed JSON, wrong types, huge or NaN-like numbers, unknown
// message types, bad slice requests, binary messages, deep nesting, an oversized message (closed with 1009), vanish
// in the middle of a frame, or stop reading; after each, the good client still gets correct
// frames and new clients are still served. Also the HTTP side: paths outside the client's
// folder, MIME types, the WebSocket path and cross-origin upgrades.
'use strict';
const assert = require('assert');
const http = require('http');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));

function get(url, pathname, headers) {
  return new Promise((resolve, reject) => {
    const u = new URL(url);
    // `path` is sent as is: node does not normalize "..".
    const req = http.request({ host: u.hostname, port: u.port, path: pathname, method: 'GET', headers },
      (res) => {
        let body = '';
        res.on('data', (d) => { body += d; });
        res.on('end', () => resolve({ status: res.statusCode, type: res.headers['content-type'], body }));
      });
    req.on('error', reject);
    req.end();
  });
}

// A raw ws client collecting text messages; resolves once open.
function raw(url, options) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url, options);
    const c = { ws, texts: [], binaries: 0, closed: null };
    ws.on('message', (d, isBinary) => { if (isBinary) ++c.binaries; else c.texts.push(JSON.parse(d.toString())); });
    ws.on('close', (code, reason) => { c.closed = { code, reason: reason.toString() }; });
    ws.on('open', () => resolve(c));
    ws.on('error', reject);
    ws.on('unexpected-response', (req, res) => reject(new Error('HTTP ' + res.statusCode)));
  });
}

const nextError = (c, from) => h.waitFor(() => c.texts.slice(from).find((m) => m.type === 'error'), 'error reply');

async function goodClient(server) {
  const frames = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, { frame: (msg, info) => frames.push({ msg, info }) });
  await h.waitFor(() => frames[0], 'first frame');
  let az = 0;
  return {
    s, frames,
    // One more correct frame for a new view, or the test fails.
    async check() {
      const view = { ...s.stream.default_view, azimuth: (az += 5) };
      const id = s.sendCamera(view);
      const f = await h.waitFor(() => frames.find((x) => x.msg.id === id), 'good client frame');
      assert.ok(f.info.hashOk, 'good client frame matches the server');
    },
  };
}

h.run('web_bad_input', 80000, async () => {
  const server = await h.startServer(a.ibrac, ['--size', '64x64', '--quality', 'fast']);

  // HTTP.
  const index = await get(server.url, '/');
  assert.strictEqual(index.status, 200);
  assert.match(index.type, /^text\/html/);
  assert.match(index.body, /<canvas id="view"/);
  assert.strictEqual((await get(server.url, '/ibrac_decoder.wasm')).type, 'application/wasm');
  assert.match((await get(server.url, '/app.js')).type, /^text\/javascript/);
  for (const p of ['/../CMakeLists.txt', '/%2e%2e/CMakeLists.txt', '/nope.js', '//etc/passwd', '/.git/config', '/web/app.js'])
    assert.strictEqual((await get(server.url, p)).status, 404, p);
  await assert.rejects(raw(server.url.replace('http', 'ws') + 'other'), /HTTP 404/);
  await assert.rejects(raw(server.wsUrl, { origin: 'http://evil.example' }), /HTTP 403/);
  const sameOrigin = await raw(server.wsUrl, { origin: server.url.replace(/\/$/, '') });
  sameOrigin.ws.close();

  const good = await goodClient(server);

  // Each bad message gets an error reply naming the problem, with the request's id.
  const bad = await raw(server.wsUrl);
  const cases = [
    ['{"type":"camera",', /malformed JSON/],
    ['not json at all', /malformed JSON/],
    ['[1,2,3]', /JSON object/],
    ['{"type":"teleport","id":7}', /unknown message type/],
    ['{"type":"camera","id":8,"azimuth":"NaN","elevation":0,"distance":1,"target":[0,0,0]}', /'azimuth' must be a number/],
    ['{"type":"camera","id":9,"azimuth":0,"elevation":0,"distance":1e400,"target":[0,0,0]}', /malformed JSON/],
    ['{"type":"camera","id":10,"azimuth":0,"elevation":0,"distance":1e300,"target":[0,0,0]}', /'distance' must be within/],
    ['{"type":"camera","id":11,"azimuth":0,"elevation":0,"distance":3,"target":[1e200,0,0]}', /'target'/],
    ['{"type":"camera","id":12,"azimuth":0,"elevation":0,"distance":3,"target":[Infinity,0,0]}', /malformed JSON/],
    ['{"type":"camera","id":13,"azimuth":0,"elevation":0,"distance":3,"target":[0,0,0],"fov":-3}', /'fov'/],
    ['{"type":"tolerance","id":14,"value":2}', /\(0, 1\]/],
    ['{"type":"scene","id":15,"name":"/etc/passwd"}', /no scene of that name/],
    ['{"type":"slice","id":16,"orientation":"axial","position":100000}', /'position' must be an integer 0\.\.65535/],
    ['{"type":"slice","id":17,"orientation":"axial","position":5000}', /^slice: axial position must be 0\.\.159, got 5000$/],
    ['{"type":"slice","id":18,"orientation":"oblique","position":1}', /'orientation' must be/],
    ['[' .repeat(30000) + ']'.repeat(30000), /malformed JSON|JSON object/],
  ];
  for (const [text, want] of cases) {
    const from = bad.texts.length;
    bad.ws.send(text);
    const e = await nextError(bad, from);
    assert.match(e.message, want, text.slice(0, 60));
    const id = /"id":(\d+)/.exec(text);
    if (id && !/malformed/.test(e.message)) assert.strictEqual(e.id, +id[1], 'error names the request');
  }
  let from = bad.texts.length;
  bad.ws.send(Buffer.from([1, 2, 3]), { binary: true });
  assert.match((await nextError(bad, from)).message, /binary messages are not accepted/);
  // A good slice request: its text half, then its values.
  from = bad.texts.length;
  const binariesBefore = bad.binaries;
  bad.ws.send(JSON.stringify({ type: 'slice', id: 98, orientation: 'sagittal', position: 3 }));
  const slice = await h.waitFor(() => bad.texts.slice(from).find((m) => m.type === 'slice' && m.id === 98), 'a slice');
  assert.strictEqual(slice.bytes, 4 * slice.width * slice.height);
  await h.waitFor(() => (bad.binaries > binariesBefore ? true : undefined), 'the slice values');
  // Still a working session after all that.
  from = bad.texts.length;
  bad.ws.send(JSON.stringify({ type: 'reset', id: 99 }));
  await h.waitFor(() => bad.texts.slice(from).find((m) => m.type === 'frame' && m.id === 99), 'frame after errors');
  await good.check();

  // Oversized: the server closes that connection with 1009 (message too big).
  bad.ws.send(JSON.stringify({ type: 'camera', pad: 'x'.repeat(70 * 1024) }));
  const closed = await h.waitFor(() => bad.closed || undefined, 'close after an oversized message');
  assert.strictEqual(closed.code, 1009);
  await good.check();

  // A client that vanishes while its frame is being encoded.
  for (let i = 0; i < 3; ++i) {
    const v = await raw(server.wsUrl);
    v.ws.send(JSON.stringify({ type: 'reset', id: 1 }));
    v.ws.terminate();
  }
  // A client that stops reading (its socket paused) while asking for many frames.
  const stuck = await raw(server.wsUrl);
  stuck.ws._socket.pause();
  for (let i = 0; i < 200; ++i) stuck.ws.send(JSON.stringify({ type: 'camera', azimuth: i, elevation: 0, distance: 3, target: [0, 0, 0] }));
  for (let i = 0; i < 200; ++i) stuck.ws.send('bad');
  // and many slices, of which the server holds one at a time (and the newest per orientation)
  for (let i = 0; i < 100; ++i) stuck.ws.send(JSON.stringify({ type: 'slice', orientation: 'axial', position: i }));
  await good.check();
  await good.check();

  // New clients are still served, with correct frames.
  const late = await goodClient(server);
  await late.check();
  assert.strictEqual(good.s.hashMismatches + late.s.hashMismatches, 0);
  stuck.ws.terminate();
  assert.strictEqual(await server.stop(), 0, 'server exits cleanly on SIGTERM');
});
