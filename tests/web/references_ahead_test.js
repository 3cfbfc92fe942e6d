// References rendered ahead of the motion (issue 10, server/references_ahead.h, protocol.md
// 5.2): during a drag with references in the background, the server renders the next reference
// where the drag is going, before the held ones stop serving the camera. It comes as a hidden
// I-frame whose view lies AHEAD of the camera it arrives with (the plain rule renders it for
// the camera of an earlier frame, behind), no camera waits for a full render, the P-frame it
// comes with names it, and every frame decodes to the server's hash. A drag that turns back before the
// render is done gets no reference where it no longer goes. No timing is asserted: the drag
// goes on, step by step, until the reference has come.
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const W = 64, H = 64;
const STEP = 2;  // degrees per step; --max-angle 20

async function connect(server) {
  const frames = [];
  const dec = h.namingDecoder(await h.loadDecoder(a.site));
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, { frame: (msg, info) => frames.push({ msg, info }) });
  await h.waitFor(() => frames[0], 'first frame');
  return { s, frames, def: s.stream.default_view };
}

// One step to azimuth `az` (degrees from the default view), waiting for its answer.
async function step(c, az) {
  const id = c.s.sendCamera({ ...c.def, azimuth: c.def.azimuth + az, target: [...c.def.target] });
  return h.waitFor(() => c.frames.find((f) => f.msg.id === id && !f.info.hidden), 'answer ' + id);
}

h.run('references_ahead', 80000, async () => {
  const server = await h.startServer(a.ibrac, [
    '--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '0', '--transport', 'ibrac',
    '--background-references', 'on', '--references-ahead', 'on', '--references', '4',
    '--max-angle', '20', '--max-residual', '1', '-v']);
  try {
    const c = await connect(server);
    const answers = [];
    let az = 0;
    // Forward until a hidden reference has come and two more steps have gone by.
    let after = -1;
    while (az < 160 && (after < 0 || answers.length < after + 2)) {
      az += STEP;
      answers.push({ az, f: await step(c, az) });
      if (after < 0 && c.frames.some((f) => f.info.hidden)) after = answers.length;
    }
    assert.ok(after > 0, 'a hidden reference came within ' + answers.length + ' steps');
    const at = c.frames.findIndex((f) => f.info.hidden);
    const hidden = c.frames[at], next = c.frames[at + 1];
    assert.strictEqual(hidden.msg.frame_type, 'I');
    assert.ok(next && !next.info.hidden && next.msg.frame_type === 'P', 'a P-frame follows its reference');
    const ahead = hidden.msg.view.azimuth - next.msg.view.azimuth;
    assert.ok(ahead > STEP, 'the reference lies ahead of the camera it comes with: ' +
              hidden.msg.view.azimuth + ' against ' + next.msg.view.azimuth);
    assert.ok(answers.every((x) => x.f.msg.frame_type === 'P'),
              'no camera waits for a full render: ' + answers.map((x) => x.f.msg.frame_type).join(''));
    // The P-frame it comes with is predicted from it (and from the first reference too when
    // that is still within --max-angle: that depends on how far the drag got while the
    // reference rendered, so it is not asserted).
    assert.ok(next.info.names.some(([slot, n]) => slot === hidden.info.slot && n === hidden.info.number),
              'the P-frame after the reference names it: ' + JSON.stringify(next.info.names) +
              ' against slot ' + hidden.info.slot + ', frame ' + hidden.info.number);
    assert.ok(c.frames.every((f) => f.info.hashOk), 'every frame decodes to the server\'s hash');
    c.s.close();

    // A drag that turns back at once: references ahead of the way forth are dropped, and
    // none is sent on the way back, where the first reference serves every camera.
    const d = await connect(server);
    const back = [];
    for (const x of [2, 4, 6, 8, 10, 12, 10, 8, 6, 4, 2, 0, -2, -4, -6, -8, -6, -4, -2, 0]) back.push(await step(d, x));
    for (const f of d.frames.filter((g) => g.info.hidden)) {
      assert.ok(Math.abs(f.msg.view.azimuth - d.def.azimuth) <= 32,
                'a reference ahead lies where the drag went, not beyond: ' + f.msg.view.azimuth);
    }
    assert.ok(back.every((f) => f.msg.frame_type === 'P'), 'no camera of the short drag waits');
    assert.ok(d.frames.every((f) => f.info.hashOk));
    d.s.close();
  } finally {
    assert.strictEqual(await server.stop(), 0);
  }
});
