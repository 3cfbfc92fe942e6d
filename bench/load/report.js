// Turns the JSON reports of tests/web/load.js (one per transport) into the markdown table
// docs/results.md quotes.   node bench/load/report.js FILE.json
'use strict';
const reports = JSON.parse(require('fs').readFileSync(process.argv[2], 'utf8'));
const f1 = (x) => (Number.isFinite(x) ? x.toFixed(1) : '-');
const mib = (k) => (k / 1024).toFixed(0);
console.log('| transport | phase | frames | per client: min / median / max | fps per client | latency p50 / p90 / p99 / max (ms) | errors |');
console.log('| --- | --- | --- | --- | --- | --- | --- |');
for (const r of reports) {
  for (const name of ['clean', 'faults']) {
    const p = r[name], l = p.latency_ms;
    console.log(`| ${r.transport} | ${name} | ${p.frames} | ${p.frames_min} / ${p.frames_median} / ${p.frames_max} | ` +
                `${p.fps_per_client.toFixed(2)} | ${f1(l.p50)} / ${f1(l.p90)} / ${f1(l.p99)} / ${f1(l.max)} | ` +
                `${name === 'clean' ? r.errors.length : ''} |`);
  }
}
console.log('');
console.log('| transport | server RSS before / peak / after (MiB) | fps with faults / clean | fault clients: vanished, never-reading sessions, garbage sessions (messages), closes by code, refused |');
console.log('| --- | --- | --- | --- |');
for (const r of reports) {
  const c = r.fault_counts;
  console.log(`| ${r.transport} | ${mib(r.rss_kib.before)} / ${mib(r.rss_kib.peak)} / ${mib(r.rss_kib.after)} | ` +
              `${(r.faults.fps_per_client / r.clean.fps_per_client * 100).toFixed(0)}% | ${c.vanished}, ${c.nonReaders}, ` +
              `${c.garbageSessions} (${c.garbageMessages}), ${JSON.stringify(c.closes)}, ${c.refused} |`);
}
