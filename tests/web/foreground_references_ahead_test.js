// Without references in the background (issue 10, server/references_ahead.h
// kForegroundDueFraction; VideoStreamEncoder::place_reference_ahead): during a steady drag the
// frame that needs a new reference waits for it as before, but the server renders it for a view
// half of --max-angle AHEAD of the camera, once the camera is half of --max-angle from the
// current one. So the full renders come as P-frames from the new reference (rendered_fraction 1,
// frame_type P), the first one after half of --max-angle instead of after all of it, one each
// --max-angle after that, and the client's preview still gets depth (the frame's own) once it is
// --preview-spacing from the last. With --references-ahead off, the reference is rendered for
// the camera: an I-frame, first beyond --max-angle. Video records are checked by the WebAssembly
// decoder (node has no WebCodecs; the browser tests decode the packets and check every hash).
// The IBRAC transport the same way, its reference ahead a hidden I-frame just before the P-frame
// that names it, every frame decoded to the server's hash.
// With --background-references idle (what auto gives the video transports on 2 cores) the
// references come at the same steps (each within a step of the same view), rendered beforehand on the idle cores (server/idle_references.h): given the
// idle time (the drag waits, after each answer, for serve -v to say its idle renders are done),
// no step waits for a full render, and every frame is still at the server's hash.
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const W = 64, H = 64;
const STEP = 2;  // degrees per step
const MAX_ANGLE = 20;

// A drag of `steps` steps to the right, each waiting for its answer (then for `settle()`, if
// given); the answers' [msg, bytes].
async function drag(server, steps, settle) {
  const dec = await h.loadDecoder(a.site);
  const c = await h.rawClient(WebSocket, server.wsUrl + '?decoders=av1');
  await h.waitFor(() => h.framesOf(c)[0], 'first frame');
  const st = c.msgs.find((m) => m.type === 'stream');
  assert.strictEqual(st.transport, 'av1');
  dec.setVideoHeader(c.msgs[c.msgs.indexOf(st) + 1], st.tolerance);
  const def = st.default_view;
  const answers = [];
  for (let i = 1; i <= steps; ++i) {
    const id = 100 + i;
    c.send({ type: 'camera', ...def, azimuth: def.azimuth + STEP * i, target: [...def.target], id });
    const f = await h.waitFor(() => h.framesOf(c).find(([m]) => m.id === id), 'answer ' + id);
    const r = dec.videoMessage(f[1]);
    assert.strictEqual(r.kind, 'video');
    assert.strictEqual(r.hasDepth, f[0].depth_bytes > 0, 'the depth record is where the message says');
    answers.push({ az: STEP * i, msg: f[0] });
    if (settle) await settle();
  }
  c.ws.close();
  return answers;
}

// The same drag over the IBRAC transport, decoded by the WebAssembly decoder: the answers, and
// every frame (hidden ones too) with the names of the references it is predicted from.
async function ibracDrag(server, steps, settle) {
  const IbracSession = require(path.join(a.site, 'session.js'));
  const frames = [];
  const dec = h.namingDecoder(await h.loadDecoder(a.site));
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, { frame: (msg, info) => frames.push({ msg, info }) });
  await h.waitFor(() => frames[0], 'first frame');
  const def = s.stream.default_view;
  const answers = [];
  for (let i = 1; i <= steps; ++i) {
    const id = s.sendCamera({ ...def, azimuth: def.azimuth + STEP * i, target: [...def.target] });
    const f = await h.waitFor(() => frames.find((g) => g.msg.id === id && !g.info.hidden), 'answer ' + id);
    answers.push({ az: STEP * i, msg: f.msg, info: f.info });
    if (settle) await settle();
  }
  s.close();
  return { answers, frames };
}

const full = (x) => x.msg.rendered_fraction >= 1;
const text = (answers) => answers.map((x) => x.az + ':' + x.msg.frame_type +
                                      (full(x) ? '!' : '') + (x.msg.depth_bytes ? 'd' : '')).join(' ');

async function withServer(ahead, body, transport = 'av1', mode = 'off') {
  const server = await h.startServer(a.ibrac, [
    '--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '0', '--transport', transport,
    '--background-references', mode, '--references-ahead', ahead, '--max-angle', String(MAX_ANGLE),
    '--max-residual', '1', '-v']);
  try {
    await body(server);
  } finally {
    assert.strictEqual(await server.stop(), 0);
  }
}

// serve -v's idle renders: every one submitted is done or dropped.
function idleSettled(server) {
  const log = server.stderr();
  const ids = (what) => new Set([...log.matchAll(new RegExp('idle reference (\\d+): ' + what, 'g'))].map((m) => m[1]));
  const submitted = ids('submitted'), done = ids('all rows done'), dropped = ids('dropped');
  return [...submitted].every((n) => done.has(n) || dropped.has(n));
}
// serve -v's references ahead: {frame number: rows rendered when it was due} (null: all).
function referencesAhead(server) {
  const out = {};
  for (const m of server.stderr().matchAll(/frame (\d+) reference ahead: [\d.]+ degrees ahead, (?:(\d+) of \d+ rows|rendered now)/g))
    out[m[1]] = m[2] === undefined ? null : Number(m[2]);
  return out;
}

// The idle drag: the references ahead at the steps the foreground rule puts them (as with
// --background-references off above), each rendered whole by the idle cores before it was due.
function checkIdleDrag(server, r, label) {
  const settle = referencesAhead(server);
  const at = Object.keys(settle).map(Number);
  assert.ok(at.length >= 2, label + ': references ahead: ' + JSON.stringify(settle));
  const az = at.map((n) => r.find((x) => x.msg.frame === n)).map((x) => x && x.az);
  assert.ok(az[0] > MAX_ANGLE / 2 && az[0] <= MAX_ANGLE / 2 + STEP, label + ': the first as without: ' + az);
  for (let k = 1; k < az.length; ++k)
    assert.ok(az[k] - az[k - 1] >= MAX_ANGLE && az[k] - az[k - 1] <= MAX_ANGLE + STEP, label + ': one each --max-angle: ' + az);
  assert.ok(at.every((n) => settle[n] === 0), label + ': rendered on the idle cores beforehand: ' + JSON.stringify(settle));
  assert.ok(r.every((x) => x.msg.frame_type === 'P' && x.msg.rendered_fraction < 0.5),
            label + ': no step waits for a full render: ' + text(r));
}

h.run('foreground_references_ahead', 400000, async () => {
  await withServer('on', async (server) => {
    const r = await drag(server, 25);  // 50 degrees
    const renders = r.filter(full);
    assert.ok(r.every((x) => x.msg.frame_type === 'P'), 'no I-frame after the first: ' + text(r));
    assert.ok(renders.length >= 2, 'full renders placed ahead: ' + text(r));
    assert.ok(renders[0].az > MAX_ANGLE / 2 && renders[0].az <= MAX_ANGLE / 2 + STEP,
              'the first just beyond half of --max-angle: ' + text(r));
    for (let k = 1; k < renders.length; ++k) {
      const gap = renders[k].az - renders[k - 1].az;
      assert.ok(gap >= MAX_ANGLE && gap <= MAX_ANGLE + STEP, 'one each --max-angle: ' + text(r));
    }
    // The preview depth: the first frame's reference at 0, then, once the camera is more than
    // --preview-spacing (20) from the last, the next new reference's (here the frame that shows
    // the camera of the one placed ahead; on a drag that strays from the line, the frame's own).
    const depth = r.filter((x) => x.msg.depth_bytes > 0);
    assert.ok(depth.length >= 2, 'depth for the preview as the drag goes on: ' + text(r));
    depth.forEach((x, k) => {
      const gap = x.az - (k ? depth[k - 1].az : 0);
      assert.ok(gap > 20 && gap <= 20 + 2 * STEP, 'depth once the preview is 20 degrees away: ' + text(r));
    });
    assert.ok(r.filter((x) => !full(x)).every((x) => x.msg.rendered_fraction < 0.5),
              'the frames between ray-cast their possible hits only: ' + text(r));
  });
  await withServer('on', async (server) => {
    const { answers: r, frames } = await ibracDrag(server, 25);
    assert.ok(frames.every((f) => f.info.hashOk), 'every frame decodes to the server\'s hash');
    assert.ok(r.every((x) => x.msg.frame_type === 'P'), 'IBRAC: no I-frame answers a step: ' + text(r));
    const renders = r.filter(full);
    assert.ok(renders.length >= 2 && renders[0].az > MAX_ANGLE / 2 && renders[0].az <= MAX_ANGLE / 2 + STEP,
              'IBRAC: references ahead from half of --max-angle: ' + text(r));
    for (const x of renders) {
      const at = frames.findIndex((f) => f.msg === x.msg);
      const hidden = frames[at - 1];
      assert.ok(hidden && hidden.info.hidden && hidden.msg.frame_type === 'I', 'a hidden reference just before it');
      assert.ok(hidden.msg.view.azimuth - x.msg.view.azimuth > STEP, 'ahead of the camera it comes with');
      assert.ok(x.info.names.some(([slot, n]) => slot === hidden.info.slot && n === hidden.info.number),
                'the P-frame names it: ' + JSON.stringify(x.info.names));
    }
    assert.ok(frames.filter((f) => f.info.hidden).length === renders.length, 'one hidden reference each');
  }, 'ibrac');
  await withServer('on', async (server) => {
    const r = await drag(server, 25, () => h.waitFor(() => idleSettled(server) || undefined, 'idle renders', 120000));
    checkIdleDrag(server, r, 'av1, idle');
  }, 'av1', 'idle');
  await withServer('on', async (server) => {
    const { answers: r, frames } = await ibracDrag(server, 25, () => h.waitFor(() => idleSettled(server) || undefined, 'idle renders', 120000));
    assert.ok(frames.every((f) => f.info.hashOk), 'idle: every frame decodes to the server\'s hash');
    checkIdleDrag(server, r, 'ibrac, idle');
    assert.strictEqual(frames.filter((f) => f.info.hidden).length, Object.keys(referencesAhead(server)).length,
                       'idle: one hidden reference each');
  }, 'ibrac', 'idle');
  await withServer('off', async (server) => {
    const r = await drag(server, 15);  // 30 degrees
    const renders = r.filter(full);
    assert.ok(renders.length >= 1 && renders.every((x) => x.msg.frame_type === 'I'), text(r));
    assert.ok(renders[0].az > MAX_ANGLE, 'off: the reference for the camera, beyond --max-angle: ' + text(r));
  });
});
