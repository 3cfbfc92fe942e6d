// References in the background (issue 10, docs/architecture.md): during a drag every camera is
// answered by a P-frame from the reference the client has, while the new reference renders
// beside them; it arrives as a hidden I-frame (docs/protocol.md 3.3), decoded and not shown,
// before the P-frames that name it, and every frame decodes to the server's hash. With
// --background-references off the same drag has cameras answered by full renders.
// No timing is asserted: the drag goes on, step by step, until two references have come.
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const W = 64, H = 64;
const STEP = 4;  // degrees: two steps turn past serve's --max-angle 6

// Drags until `hiddenWanted` hidden frames have come (or `maxSteps`); each camera waits for its
// answer, as bench/web_latency.js does. Returns every frame and the answers.
async function drag(server, query, hiddenWanted, maxSteps) {
  const frames = [];
  const dec = await h.loadDecoder(a.site);
  const s = await IbracSession.connect(WebSocket, server.wsUrl + query, dec, {
    frame: (msg, info) => frames.push({ msg, info }),
  });
  await h.waitFor(() => frames[0], 'first frame');
  const def = s.stream.default_view;
  const answers = [];
  for (let i = 1; i <= maxSteps; ++i) {
    if (frames.filter((f) => f.msg.hidden).length >= hiddenWanted) break;
    const id = s.sendCamera({ ...def, azimuth: def.azimuth + STEP * i, target: [...def.target] });
    answers.push(await h.waitFor(() => frames.find((f) => f.msg.id === id && !f.msg.hidden), 'answer ' + id));
  }
  s.close();
  return { frames, answers };
}

function checkBackground({ frames, answers }, what) {
  const hidden = frames.filter((f) => f.msg.hidden);
  assert.ok(hidden.length >= 2, what + ': two references came in ' + answers.length + ' steps');
  assert.ok(answers.every((f) => f.msg.frame_type === 'P'),
            what + ': every camera answered by a P-frame: ' + answers.map((f) => f.msg.frame_type).join(''));
  for (const f of hidden) {
    assert.strictEqual(f.msg.frame_type, 'I', what + ': a hidden frame is an I-frame');
    assert.strictEqual(f.msg.kind, 'exact');
    const next = frames[frames.indexOf(f) + 1];
    assert.ok(next && !next.msg.hidden && next.msg.frame_type === 'P' && next.msg.frame === f.msg.frame + 1,
              what + ': the P-frame that answers the camera follows its reference');
  }
  for (let i = 1; i < frames.length; ++i) {
    assert.ok(frames[i].msg.id === null || frames[i - 1].msg.id === null || frames[i].msg.id >= frames[i - 1].msg.id,
              what + ': ids never decrease');
    assert.strictEqual(frames[i].msg.frame, frames[i - 1].msg.frame + 1);
  }
  assert.ok(frames.every((f) => f.info.hashOk), what + ': every frame decodes to the server\'s hash');
}

h.run('background_reference', 80000, async () => {
  const common = ['--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '0', '--transport', 'ibrac'];
  const on = await h.startServer(a.ibrac, common);
  try {
    checkBackground(await drag(on, '', 2, 200), 'json headers');
    checkBackground(await drag(on, '?frame_header=binary', 2, 200), 'binary headers');
  } finally {
    assert.strictEqual(await on.stop(), 0);
  }
  const off = await h.startServer(a.ibrac, [...common, '--background-references', 'off']);
  try {
    const r = await drag(off, '', 1, 8);
    assert.ok(r.answers.some((f) => f.msg.frame_type === 'I'), 'off: a camera waits for a full render');
    assert.ok(!r.frames.some((f) => f.msg.hidden), 'off: no hidden frames');
    assert.ok(r.frames.every((f) => f.info.hashOk));
  } finally {
    assert.strictEqual(await off.stop(), 0);
  }
});
