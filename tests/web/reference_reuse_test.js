// Reference reuse and P-frames from two references in `serve` (issue 9, server/reference_slots.h):
// a drag forth and back, each camera waiting for its answer, with references in the foreground
// (--background-references off) and no rest frames, so the frames are the policy's alone.
// Forward 0..30 degrees in steps of 6 makes one new reference (rendered ahead at 22 when the
// camera is at 12, half of --max-angle from the first: references_ahead.h
// kForegroundDueFraction); on the way back, with --references 2, the client still holds the
// first, so no step waits for a full render, and the steps within --max-angle of both references
// (18, 12, 6) name both (the record's reference_count, bitstream.md 3.1). With --references 1 the
// way back renders anew. Every frame decodes to the server's hash. No timing is asserted, and
// nothing asserted depends on timing: each camera waits for its answer (no camera replaces
// another), and the second reference is listed `always`. serve's default, `pays`, decides from
// the walk and render times it measures (encoder/second_reference.h): under load (ctest -j2, a
// CPU hog) one second walk slowed by another process (24 ms against 0.2) left the second
// unlisted on every later frame (since fixed: a second left out 16 times in a row is measured
// again), and this test failed; second_reference_test.cpp tests that rule and
// foreground_references_ahead_test.js runs it. On failure the server's -v log is printed.
'use strict';
const assert = require('assert');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const W = 64, H = 64;
const FORTH = [6, 12, 18, 24, 30], BACK = [24, 18, 12, 6, 0];

// The answers to the drag's cameras: {type, references (the record's count), hashOk}.
async function drag(server) {
  const frames = [];
  const wasm = await h.loadDecoder(a.site);
  const dec = {
    setHeader: (b, m) => wasm.setHeader(b, m),
    decode: (b, m) => {
      const info = wasm.decode(b, m);
      info.references = b[7];  // reference_count of the record
      return info;
    },
  };
  const s = await IbracSession.connect(WebSocket, server.wsUrl, dec, { frame: (msg, info) => frames.push({ msg, info }) });
  await h.waitFor(() => frames[0], 'first frame');
  const def = s.stream.default_view;
  const answers = [];
  for (const az of [...FORTH, ...BACK]) {
    const id = s.sendCamera({ ...def, azimuth: def.azimuth + az, target: [...def.target] });
    const f = await h.waitFor(() => frames.find((x) => x.msg.id === id && !x.info.hidden), 'answer ' + id);
    // A step waited for a full render when its answer is an I-frame or a P-frame from a
    // reference rendered ahead for it (a hidden I-frame before it, rendered_fraction 1).
    answers.push({ az, type: f.msg.frame_type, references: f.info.references,
                   waited: f.msg.frame_type === 'I' || f.msg.rendered_fraction >= 1 });
  }
  s.close();
  assert.ok(frames.every((f) => f.info.hashOk), 'every frame decodes to the server\'s hash');
  return answers;
}

const text = (answers) => answers.map((x) => x.az + ':' + x.type + (x.type === 'P' ? x.references : '') +
                                      (x.waited ? '!' : '')).join(' ');

h.run('reference_reuse', 60000, async () => {
  const common = ['--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '0', '--transport', 'ibrac',
                  '--background-references', 'off', '--max-angle', '20', '--max-residual', '1',
                  '--second-reference', 'always', '-v'];
  const two = await h.startServer(a.ibrac, [...common, '--references', '2']);
  try {
    const r = await drag(two);
    const forth = r.slice(0, FORTH.length), back = r.slice(FORTH.length);
    assert.strictEqual(forth.filter((x) => x.waited).length, 1, '--references 2, forth: one new reference: ' + text(r));
    assert.ok(back.every((x) => !x.waited && x.type === 'P'), '--references 2, back: the first reference reused: ' + text(r));
    // 24 and 0 lie beyond --max-angle of the reference at 0 or of the one at 22; 18, 12 and 6
    // within it of both.
    assert.deepStrictEqual(back.map((x) => x.references), [1, 2, 2, 2, 1],
                           '--references 2, back: P-frames from both references where both serve: ' + text(r));
    assert.ok(r.every((x) => x.type === 'I' || x.references <= 2));
  } finally {
    assert.strictEqual(await two.stop(), 0);
  }
  const one = await h.startServer(a.ibrac, [...common, '--references', '1']);
  try {
    const r = await drag(one);
    assert.ok(r.slice(FORTH.length).some((x) => x.waited), '--references 1, back: a new reference: ' + text(r));
    assert.ok(r.every((x) => x.type === 'I' || x.references === 1), text(r));
  } finally {
    assert.strictEqual(await one.stop(), 0);
  }
});
