// What serve's --verbose log of bench/web_many.js (--log FILE) says about each session of the
// "all clients at once" phase: frames by kind, the P-frames' share of pixels left to R_M, the
// background renders (submitted, adopted, dropped; how long they queued and ran) and the
// references rendered in the foreground because none came from the background in time; and per
// band of a background render (serve logs one line as each starts): how many ran, as ahead or
// due, how long they waited in the scheduler, and the session's virtual time against the
// scheduler's clock when they started (a session far behind the clock is starved of turns).
//
//   node bench/web_many_log.js FILE
'use strict';
const fs = require('fs');

if (process.argv.length < 3) {
  console.error('usage: node bench/web_many_log.js FILE');
  process.exit(2);
}
let text = fs.readFileSync(process.argv[2], 'utf8');
const mark = text.indexOf('--- all clients at once ---');
if (mark >= 0) text = text.slice(mark);

const median = (v) => (v.length ? [...v].sort((a, b) => a - b)[v.length >> 1] : NaN);
const max = (v) => (v.length ? Math.max(...v) : NaN);
const f0 = (x) => (Number.isFinite(x) ? x.toFixed(0) : '-');
const f2 = (x) => (Number.isFinite(x) ? x.toFixed(2) : '-');

const sessions = new Map();
const get = (id) => {
  if (!sessions.has(id)) {
    sessions.set(id, { p: 0, i: 0, hidden: 0, residual: [], pMs: [], submit: { due: 0, ahead: 0 }, queuedAtSubmit: [],
                       adopted: 0, dropped: 0, droppedRan: 0, gaveUp: 0, queuedMs: [], renderMs: [], ageMs: [], foreground: 0,
                       bands: { due: 0, ahead: 0 }, bandWaitMs: [], bandLag: [] });
  }
  return sessions.get(id);
};
for (const line of text.split('\n')) {
  let m = /session (\d+) frame \d+ (\S+) (\S+) \d+ bytes rendered ([\d.]+) encode ([\d.]+) ms/.exec(line);
  if (m) {
    const s = get(m[1]);
    if (m[3] === 'reference') ++s.hidden;
    else if (m[2] === 'P') { ++s.p; s.residual.push(+m[4]); s.pMs.push(+m[5]); }
    else ++s.i;
    continue;
  }
  m = /session (\d+) background: submit (due|ahead) frame \d+, in flight before it (\d+)/.exec(line);
  if (m) { const s = get(m[1]); ++s.submit[m[2]]; s.queuedAtSubmit.push(+m[3]); continue; }
  m = /session (\d+) background: (adopted|dropped|gave up) \S+ frame \d+ queued (\d+) ms render (\d+) ms age (\d+) ms/.exec(line);
  if (m) {
    const s = get(m[1]);
    if (m[2] === 'adopted') { ++s.adopted; s.queuedMs.push(+m[3]); s.renderMs.push(+m[4]); s.ageMs.push(+m[5]); }
    else if (m[2] === 'dropped') { ++s.dropped; if (+m[4] > 0) ++s.droppedRan; }
    else ++s.gaveUp;
    continue;
  }
  m = /session (\d+) background: band rows \d+-\d+ (due|ahead) frame \d+ waited (\d+) ms vtime (-?\d+) clock (-?\d+)/.exec(line);
  if (m) {
    const s = get(m[1]);
    ++s.bands[m[2]];
    s.bandWaitMs.push(+m[3]);
    s.bandLag.push(+m[5] - +m[4]);
    continue;
  }
  m = /session (\d+) background: foreground reference/.exec(line);
  if (m) ++get(m[1]).foreground;
}
console.log('session  P   I  P residual median/max  P ms median  submitted due/ahead  in flight before it median/max  ' +
            'adopted  dropped (had run)  queued ms median/max  render ms median  age at adoption median  I in the foreground  ' +
            'bands due/ahead  band wait ms median/max  clock - vtime at band start median (pixels)');
for (const [id, s] of [...sessions].sort((a, b) => a[0] - b[0])) {
  console.log(`${id.padStart(7)} ${String(s.p).padStart(3)} ${String(s.i).padStart(3)}  ${f2(median(s.residual))}/${f2(max(s.residual))}` +
              `  ${f0(median(s.pMs))}  ${s.submit.due}/${s.submit.ahead}  ${f0(median(s.queuedAtSubmit))}/${f0(max(s.queuedAtSubmit))}` +
              `  ${s.adopted}  ${s.dropped} (${s.droppedRan})  ${f0(median(s.queuedMs))}/${f0(max(s.queuedMs))}` +
              `  ${f0(median(s.renderMs))}  ${f0(median(s.ageMs))}  ${s.foreground}` +
              `  ${s.bands.due}/${s.bands.ahead}  ${f0(median(s.bandWaitMs))}/${f0(max(s.bandWaitMs))}  ${f0(median(s.bandLag))}`);
}
