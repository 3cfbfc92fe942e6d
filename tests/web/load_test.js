// The load and faults run of tests/web/load.js, small (a few clients, 64 x 64, seconds), in
// both transports: behaviour only, no speed. Every orbiting client gets frames before and
// while fault clients (vanishing mid-frame, never reading, sending garbage) hammer the same
// server, none of them sees an error or an unasked close, a newcomer is served afterwards,
// the server exits cleanly, and its memory after the clients have gone is back near where it
// started (at most half of what the load added, plus 8 MiB). `make bench-load` is the full
// run with figures (docs/results.md).
'use strict';
const assert = require('assert');
const h = require('./harness');
const { runLoad } = require('./load');

const a = h.args();

h.run('web_load', 170000, async () => {
  for (const transport of ['ibrac', 'av1']) {
    const r = await runLoad({
      ibrac: a.ibrac, web: a.web, transport, clients: 4, seconds: 2, size: '64x64',
      extra: ['--quality', 'fast'], faults: { vanish: 2, noRead: 2, garbage: 1 }, settleMs: 500,
    });
    const what = transport + ': ' + JSON.stringify(r);
    assert.deepStrictEqual(r.errors, [], what);
    assert.deepStrictEqual(r.clients_without_frames, [], what);
    assert.ok(r.fault_counts.vanished > 0 && r.fault_counts.nonReaders > 0 && r.fault_counts.garbageMessages > 0, what);
    const { before, peak, after } = r.rss_kib;
    // Not in the sanitizer pass: AddressSanitizer holds freed memory back (its quarantine).
    if (!process.env.ASAN_OPTIONS)
      assert.ok(after - before <= (peak - before) / 2 + 8192, 'memory back near the start: ' + what);
    assert.strictEqual(r.server_exit, 0, what);
    console.log(transport + ': ' + r.clean.frames + ' frames clean, ' + r.faults.frames + ' with faults; RSS ' +
                before + ' / ' + peak + ' / ' + after + ' KiB');
  }
});
