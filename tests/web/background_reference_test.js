// References in the background (issue 10, docs/architecture.md): during a drag every camera is
// answered by a P-frame from the reference the client has, while the new reference renders
// beside them; it arrives as an I-frame whose record has the bitstream's `hidden` flag
// (docs/bitstream.md 3.4, protocol.md 5.2), decoded and not shown, before the P-frames that
// name it, numbered as the displayed frame whose camera it has; every frame decodes to the
// server's hash, and a file of the messages decodes with `ibrac decode` to the displayed
// frames only. With --background-references off the same drag has cameras answered by full
// renders.
// No timing is asserted: the drag goes on, step by step, until two references have come.
'use strict';
const assert = require('assert');
const childProcess = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const IbracSession = require(path.join(a.site, 'session.js'));
const W = 64, H = 64;
const STEP = 4;  // degrees: two steps turn past serve's --max-angle 6

// Drags until `hiddenWanted` hidden frames have come (or `maxSteps`); each camera waits for its
// answer, as bench/web_latency.js does. Returns every frame, the answers, and the stream's
// bytes as they came (sequence header and records), which make an .ibrac file.
async function drag(server, query, hiddenWanted, maxSteps) {
  const frames = [];
  const stream = [];
  const wasm = await h.loadDecoder(a.site);
  const dec = {
    setHeader: (b, m) => { stream.push(Buffer.from(b)); return wasm.setHeader(b, m); },
    decode: (b, m) => { stream.push(Buffer.from(b)); return wasm.decode(b, m); },
  };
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
  return { frames, answers, stream: Buffer.concat(stream) };
}

// `ibrac decode --hashes` of the recorded stream: one line per displayed frame, none for the
// hidden ones (bitstream.md 3.4), each the hash the page got.
function checkRecorded({ frames, stream }, what) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-bg-'));
  try {
    const file = path.join(dir, 'drag.ibrac'), hashes = path.join(dir, 'hashes.txt');
    fs.writeFileSync(file, stream);
    childProcess.execFileSync(a.ibrac, ['decode', file, '-o', path.join(dir, 'png'), '--hashes', hashes,
                                        '--threads', '1']);
    const want = frames.filter((f) => !f.info.hidden).map((f) => f.msg.frame + ' ' + f.info.hash);
    assert.deepStrictEqual(fs.readFileSync(hashes, 'utf8').trim().split('\n'), want,
                           what + ': ibrac decode shows the displayed frames only');
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

function checkBackground({ frames, answers }, what) {
  // The decoder's flag (info.hidden: the record's bit), which session.js copies to msg.hidden.
  const hidden = frames.filter((f) => f.info.hidden);
  assert.ok(hidden.length >= 2, what + ': two references came in ' + answers.length + ' steps');
  assert.ok(frames.every((f) => f.msg.hidden === f.info.hidden), what + ': msg.hidden is the record\'s flag');
  assert.ok(answers.every((f) => f.msg.frame_type === 'P'),
            what + ': every camera answered by a P-frame: ' + answers.map((f) => f.msg.frame_type).join(''));
  const shown = frames.filter((f) => !f.info.hidden);
  for (const f of hidden) {
    assert.strictEqual(f.msg.frame_type, 'I', what + ': a hidden frame is an I-frame');
    assert.strictEqual(f.msg.kind, 'derived', what + ': within serve\'s default --near 2, not exact');
    const at = frames.indexOf(f);
    const next = frames[at + 1];
    assert.ok(next && !next.info.hidden && next.msg.frame_type === 'P',
              what + ': the P-frame that answers the camera follows its reference');
    // Its name: the displayed frame that was sent earlier for its camera (bitstream.md 3.4).
    const own = shown.find((s) => s.msg.frame === f.msg.frame);
    assert.ok(own && frames.indexOf(own) < at, what + ': a hidden reference is named after an earlier frame');
    assert.deepStrictEqual(f.info.camera, own.info.camera, what + ': ... whose camera it has');
  }
  for (let i = 1; i < frames.length; ++i) {
    assert.ok(frames[i].msg.id === null || frames[i - 1].msg.id === null || frames[i].msg.id >= frames[i - 1].msg.id,
              what + ': ids never decrease');
  }
  // The displayed frames are numbered 0, 1, 2, ... in display order.
  shown.forEach((f, i) => assert.strictEqual(f.msg.frame, i, what + ': displayed frame ' + i));
  assert.ok(frames.every((f) => f.info.hashOk), what + ': every frame decodes to the server\'s hash');
}

h.run('background_reference', 80000, async () => {
  const common = ['--size', W + 'x' + H, '--quality', 'fast', '--rest-ms', '0', '--transport', 'ibrac', '-v'];
  // (The default, auto, is off on fewer than 4 hardware threads: server_test checks the rule.)
  // References ahead of the motion (references_ahead_test.js) have a camera of no displayed
  // frame; this checks the plain rule.
  const on = await h.startServer(a.ibrac, [...common, '--background-references', 'on',
                                           '--references-ahead', 'off']);
  try {
    const json = await drag(on, '', 2, 200);
    checkBackground(json, 'json headers');
    checkRecorded(json, 'json headers');
    checkBackground(await drag(on, '?frame_header=binary', 2, 200), 'binary headers');
  } finally {
    assert.strictEqual(await on.stop(), 0);
  }
  // Off, the plain rule (foreground_references_ahead_test.js renders them ahead in the foreground).
  const off = await h.startServer(a.ibrac, [...common, '--background-references', 'off',
                                            '--references-ahead', 'off']);
  try {
    const r = await drag(off, '', 1, 8);
    assert.ok(r.answers.some((f) => f.msg.frame_type === 'I'), 'off: a camera waits for a full render');
    assert.ok(!r.frames.some((f) => f.info.hidden), 'off: no hidden frames');
    assert.ok(r.frames.every((f) => f.info.hashOk));
  } finally {
    assert.strictEqual(await off.stop(), 0);
  }
});
