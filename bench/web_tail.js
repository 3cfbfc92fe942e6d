// The P-frames that make the IBRAC transport's latency tail (issue 10), stage by stage: reads
// what bench/web_latency.js wrote with --steps-json (and, with --server-log, serve -v's log of
// the same run) and prints the worst N P-frames of the run, and the medians of all of them:
//
//   node bench/web_tail.js --json run.json [--server-log run.log] [--worst 5]
//
// Stages, all from the camera message sent (ms on the page's clock):
//   arrived   the frame's binary message at the page (the server's encode_ms is inside it)
//   posted    handed to the Worker (later than arrived when a frame before it was still decoding
//             or a hash was due)
//   started   the Worker began its decode (later than posted when a walk ahead held the Worker)
//   decode    the Worker's decode
//   drawn     the latency: the frame on the canvas
// and for the step's own walk ahead (web/worker_decoder.js predict): when it started and how
// long it ran, and how many walks the frame found ready (predicted) of those it needed.
'use strict';
const fs = require('fs');
const h = require('../tests/web/harness');

const opts = Object.assign({ worst: '5' }, h.args());
if (!opts.json) {
  console.error('usage: node bench/web_tail.js --json run.json [--server-log run.log] [--worst 5]');
  process.exit(2);
}
const run = JSON.parse(fs.readFileSync(opts.json, 'utf8'));

// serve -v: "session 1 frame 7 P derived 3429 bytes rendered 0.033 encode 54.8 ms hash follows
// references 1 of 2 degrees ... walks 17.45 0.00 ms ... ri 17.63 rm 35.80 ms"; the frame's line,
// and the lines between the frame before it and this one (references ahead, background renders).
const server = new Map();
if (opts['server-log']) {
  let between = [];
  for (const line of fs.readFileSync(opts['server-log'], 'utf8').split('\n')) {
    const m = / frame (\d+) P derived .*encode ([\d.]+) ms/.exec(line);
    if (m) {
      server.set(+m[1], { line: line.replace(/^ibrac: session \d+ /, ''), before: between });
      between = [];
    } else if (!/ hash [0-9a-f]{16}$/.test(line) && line.trim()) {
      between.push(line.replace(/^ibrac: session \d+ /, ''));
    }
  }
}

const f1 = (x) => (Number.isFinite(x) ? x.toFixed(1) : '-');
const median = (v) => {
  const s = v.filter(Number.isFinite).sort((a, b) => a - b);
  if (!s.length) return NaN;
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : 0.5 * (s[m - 1] + s[m]);
};
const predictOf = new Map();
for (const p of (run.predictions && run.predictions.log) || []) predictOf.set(p.id, p);

const full = (r) => r.type === 'I' || r.rendered >= 1;
const P = run.steps.map((r, i) => ({ ...r, step: i + 1 })).filter((r) => !full(r));
const row = (r) => {
  const w = r.worker || {};
  const p = predictOf.get(r.id);
  return {
    step: r.step, frame: r.frame, latency: r.latencyMs, encode: r.encodeMs, arrived: r.arrivedMs,
    posted: w.posted, started: w.started, decode: r.decodeMs, drawn: r.latencyMs,
    behind: w.behindPredict ? 'yes' : 'no', walkStart: p ? p.started - r.sentAt : NaN, walkMs: p ? p.ms : NaN,
    walks: p ? p.walks : NaN, found: r.predictedWalks,
  };
};
const cols = ['step', 'frame', 'latency', 'encode', 'arrived', 'posted', 'started', 'decode', 'behind',
              'walkStart', 'walkMs', 'walks', 'found'];
const print = (r) => console.log(cols.map((c) => String(typeof r[c] === 'number' ? (Number.isInteger(r[c]) ? r[c] : f1(r[c])) : r[c]).padStart(9)).join(''));

console.log(`${run.scene} ${run.transport}: ${P.length} P-frames; ms from the camera message sent`);
console.log(cols.map((c) => c.padStart(9)).join(''));
const rows = P.map(row);
const worst = [...rows].sort((a, b) => b.latency - a.latency).slice(0, +opts.worst);
for (const r of worst) {
  print(r);
  const s = server.get(r.frame);
  if (s) {
    for (const b of s.before) console.log('           | ' + b);
    console.log('           > ' + s.line);
  }
}
const med = {};
for (const c of cols) med[c] = c === 'behind' ? rows.filter((r) => r.behind === 'yes').length + '/' + rows.length : median(rows.map((r) => r[c]));
med.step = 'median';
med.frame = '';
print(med);
