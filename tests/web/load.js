// Load and faults against one `ibrac serve` on loopback (issue 11 part 5, docs/security.md):
// N clients orbit at once, each sending the next camera as soon as the frame for its last one
// has arrived (as the page does: one camera per displayed frame). Phase "clean": only they run.
// Phase "faults": fault clients join them: ones that vanish while a frame is on its way, ones
// that never read what the server sends, ones that send garbage as fast as they can.
// Per phase and client: frames received and the latency from a camera message to the end of
// the frame with its id. The server's memory (VmRSS of /proc/PID/status) before the clients,
// at its peak, and after they have all gone.
//
// Used by tests/web/load_test.js (small, asserts behaviour only) and `make bench-load`
// (bench/load/run.sh: 32 clients, 60 s per phase, figures in docs/results.md).
'use strict';
const crypto = require('crypto');
const fs = require('fs');
const h = require('./harness');

function rssKiB(pid, field = 'VmRSS') {
  const m = new RegExp(field + ':\\s+(\\d+) kB').exec(fs.readFileSync('/proc/' + pid + '/status', 'utf8'));
  return m ? +m[1] : 0;
}

// Open file descriptors of the server: its listening socket, its files, and one socket per
// connection still open; after the load they say whether every session has ended.
function fdCount(pid) {
  return fs.readdirSync('/proc/' + pid + '/fd').length;
}
// Threads of the server: its I/O thread and workers, and a video encoder's own while its
// session lives.
function threadCount(pid) {
  return fs.readdirSync('/proc/' + pid + '/task').length;
}

// CPU seconds the server has used (user + system, /proc/PID/stat), to tell a server busy
// with fault clients from one that the machine's other processes starve.
function cpuSeconds(pid) {
  const f = fs.readFileSync('/proc/' + pid + '/stat', 'utf8');
  const fields = f.slice(f.lastIndexOf(')') + 2).split(' ');
  return (+fields[11] + +fields[12]) / 100;  // utime, stime in clock ticks (USER_HZ 100)
}

function percentile(sorted, p) {
  if (!sorted.length) return NaN;
  return sorted[Math.min(sorted.length - 1, Math.floor(p / 100 * sorted.length))];
}

// An orbiting client. Counts go into `c.phase` (switched from outside); `errors` lists
// everything a well-behaved client must never see: an error message, a close it did not ask
// for, a frame whose binary half is missing or has the wrong size, an id going backwards.
function orbiter(WebSocket, url, index, total) {
  const c = { index, errors: [], phase: null, closedByUs: false, got: 0 };
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    c.ws = ws;
    ws.binaryType = 'nodebuffer';
    let view = null, nextId = 0, sentAt = 0, waitingId = -1, pending = null, lastId = -1;
    const send = () => {
      if (ws.readyState !== WebSocket.OPEN) return;
      const step = 2;  // degrees per frame
      const az = (360 * index / total + step * nextId) % 360;
      waitingId = ++nextId;
      sentAt = performance.now();
      ws.send(JSON.stringify({ type: 'camera', id: waitingId, ...view, azimuth: az, target: [...view.target] }));
    };
    ws.on('message', (data, isBinary) => {
      if (isBinary) {
        if (!pending) return c.errors.push('a binary message without its text half');
        if (pending.type === 'frame') {
          if (pending.bytes !== data.length) c.errors.push('frame ' + pending.frame + ': ' + data.length + ' bytes, its message says ' + pending.bytes);
          c.got++;
          if (c.phase) {
            c.phase.frames++;
            c.phase.bytes += data.length;
            if (pending.id === waitingId) c.phase.latencies.push(performance.now() - sentAt);
          }
          if (pending.id !== null && pending.id < lastId) c.errors.push('id ' + pending.id + ' after ' + lastId);
          if (pending.id !== null) lastId = pending.id;
          if (pending.id === waitingId || waitingId < 0) send();
        }
        pending = null;
        return;
      }
      const m = JSON.parse(String(data));
      if (pending) c.errors.push('a ' + m.type + ' message between a ' + pending.type + ' and its binary half');
      if (m.type === 'stream') {
        view = m.default_view;
        pending = m;
      } else if (m.type === 'frame') {
        pending = m;
      } else if (m.type === 'error') {
        c.errors.push('error message: ' + m.message);
      }
    });
    ws.on('open', () => resolve(c));
    ws.on('error', (e) => { c.errors.push('socket error: ' + e.message); reject(e); });
    ws.on('close', (code, reason) => {
      if (!c.closedByUs) c.errors.push('closed by the server: ' + code + ' ' + reason);
    });
  });
}

// What garbage clients send, made once (so that making it does not take the CPU the server
// needs): random bytes as binary and as text, a few larger than the server reads (64 KiB),
// broken JSON, and valid JSON of the wrong shape.
const GARBAGE = (() => {
  const g = [];
  for (let i = 0; i < 48; ++i) {
    const bytes = crypto.randomBytes(i % 12 === 0 ? 70000 : 1 + (i * 37) % 300);
    g.push(i % 2 ? bytes : bytes.toString('latin1'));
  }
  g.push('{"type":"camera","azimuth":', '{"type":"camera","azimuth":1e400}', '[]', 'null',
         '{"type":"scene","scene":"../../etc/passwd"}', '{"type":"tolerance","tolerance":-1}');
  return g;
})();

// A fault client that is gone comes back after this long. Every new session costs the server
// an I-frame (the unasked first frame, about ten P-frames' work): a client that reconnects
// in a tight loop is a connection flood, which limits per address in front of the server are
// for (docs/security.md), not this test.
const RECONNECT_MS = 1000;

// Fault clients, each in a loop until stop() is called. `counts` says what happened.
function faults(WebSocket, url, plan) {
  const counts = { vanished: 0, nonReaders: 0, garbageSessions: 0, garbageMessages: 0, refused: 0, closes: {} };
  let running = true;
  const sockets = new Set();
  let opened = 0;
  const total = plan.vanish + plan.noRead + plan.garbage;
  const connect = (onOpen) => {
    if (!running) return;
    const ws = new WebSocket(url);
    sockets.add(ws);
    ws.on('open', () => {
      if (++opened === total && plan.onReady) plan.onReady();
      onOpen(ws);
    });
    ws.on('error', () => {});
    ws.on('unexpected-response', () => { counts.refused++; ws.terminate(); });
    ws.on('close', (code) => {
      sockets.delete(ws);
      counts.closes[code] = (counts.closes[code] || 0) + 1;
    });
    return ws;
  };
  // Vanishes as soon as a frame's text half has arrived (the unasked first frame, or with
  // every other connection the answer to its camera), so that its binary half is on its way
  // or still being written; then comes back as a new session.
  let vanishes = 0;
  const vanisher = () => connect((ws) => {
    const waitFor = vanishes++ % 2 ? 1 : null;
    ws.on('message', (data, isBinary) => {
      if (isBinary) return;
      const m = JSON.parse(String(data));
      if (m.type === 'stream') {
        const v = m.default_view;
        ws.send(JSON.stringify({ type: 'camera', id: 1, ...v, azimuth: 33, target: [...v.target] }));
      } else if (m.type === 'frame' && m.id === waitFor) {
        ws.terminate();
        counts.vanished++;
        setTimeout(vanisher, RECONNECT_MS);
      }
    });
  });
  // Sends a camera every 20 ms (well within the message rate, orbiting as slowly as the
  // measured clients) and reads nothing: the server's frames pile up in the socket buffers
  // until its writes stop completing; from then on it costs the server nothing.
  const nonReader = () => connect((ws) => {
    counts.nonReaders++;
    // The default view of the built-in scenes (the stream message, which says it, is not read).
    const view = { elevation: 15, distance: 5.3, target: [0, 0, 0] };
    ws._socket.pause();
    let id = 0;
    const t = setInterval(() => {
      if (ws.readyState !== WebSocket.OPEN) return clearInterval(t);
      ws.send(JSON.stringify({ type: 'camera', id: ++id, ...view, azimuth: (id * 0.1) % 360, target: [...view.target] }));
    }, 20);
    ws.on('close', () => { clearInterval(t); setTimeout(nonReader, 50); });
  });
  // Random text and binary messages, as fast as the socket takes them; the server closes it
  // (too many messages, or too big), and it comes back.
  const garbage = () => connect((ws) => {
    counts.garbageSessions++;
    const blast = () => {
      if (ws.readyState !== WebSocket.OPEN) return;
      for (let i = 0; i < 64 && ws.bufferedAmount < (1 << 20); ++i) {
        const g = GARBAGE[(counts.garbageMessages * 7 + i) % GARBAGE.length];
        ws.send(g, { binary: typeof g !== 'string' });
        counts.garbageMessages++;
      }
      setImmediate(blast);
    };
    blast();
    ws.on('close', () => setTimeout(garbage, RECONNECT_MS));
  });
  if (total === 0 && plan.onReady) setImmediate(plan.onReady);
  for (let i = 0; i < plan.vanish; ++i) vanisher();
  for (let i = 0; i < plan.noRead; ++i) nonReader();
  for (let i = 0; i < plan.garbage; ++i) garbage();
  return {
    counts,
    stop: () => { running = false; for (const ws of sockets) ws.terminate(); },
  };
}

// The fault clients run in a child process of their own, so that their loops do not delay
// the measured clients' event loop (which would count as server latency).
function faultProcess(web, url, plan) {
  const child = require('child_process').fork(__filename, ['--fault-worker', url, '--web', web, '--faults', JSON.stringify(plan)]);
  // Resolves once every fault client is connected (node takes a while to start on a busy
  // machine; the phase must not begin before the faults do).
  const ready = new Promise((resolve) => child.once('message', resolve));
  return {
    ready,
    stop: () => new Promise((resolve) => {
      child.on('message', (m) => { if (typeof m === 'object') { child.kill(); resolve(m); } });
      child.send('stop');
    }),
  };
}

function summary(clients, name, seconds) {
  const lat = [].concat(...clients.map((c) => c[name].latencies)).sort((x, y) => x - y);
  const perClient = clients.map((c) => c[name].frames).sort((x, y) => x - y);
  const total = perClient.reduce((s, x) => s + x, 0);
  return {
    frames: total,
    fps_per_client: total / clients.length / seconds,
    frames_min: perClient[0],
    frames_median: percentile(perClient, 50),
    frames_max: perClient[perClient.length - 1],
    mbytes: clients.reduce((s, c) => s + c[name].bytes, 0) / 1e6,
    latency_ms: { p50: percentile(lat, 50), p90: percentile(lat, 90), p99: percentile(lat, 99), max: lat[lat.length - 1] },
  };
}

// Runs one server through both phases. opts: {ibrac, web, transport, clients, seconds, size,
// extra: [more serve options], faults: {vanish, noRead, garbage}, settleMs, log}.
async function runLoad(opts) {
  const WebSocket = h.webRequire(opts.web, 'ws');
  const log = opts.log || (() => {});
  const server = await h.startServer(opts.ibrac, ['--size', opts.size, '--transport', opts.transport,
                                                  '--max-sessions', String(opts.clients + 32), ...(opts.extra || [])]);
  const pid = server.proc.pid;
  const url = server.wsUrl + (opts.transport === 'ibrac' ? '' : '?decoders=' + opts.transport);
  let peak = 0;
  const sampler = setInterval(() => { peak = Math.max(peak, rssKiB(pid)); }, 100);
  await h.sleep(300);
  const before = rssKiB(pid), fdsBefore = fdCount(pid), threadsBefore = threadCount(pid);
  const clients = [];
  for (let i = 0; i < opts.clients; ++i) clients.push(await orbiter(WebSocket, url, i, opts.clients));
  await h.waitFor(() => clients.every((c) => c.got > 0) || undefined, 'every client\'s first frame', 60000);
  const phase = async (name, seconds) => {
    for (const c of clients) c[name] = c.phase = { frames: 0, bytes: 0, latencies: [] };
    log(name + ': ' + seconds + ' s');
    const cpu0 = cpuSeconds(pid), t0 = performance.now();
    await h.sleep(seconds * 1000);
    // On a machine too busy for every client to get a frame in that time, the phase goes on
    // until each has one (up to a minute): the question is whether they are served at all.
    await h.waitFor(() => clients.every((c) => c[name].frames > 0) || undefined,
                    'a frame for every client in phase ' + name, 60000).catch(() => {});
    for (const c of clients) c.phase = null;
    const elapsed = (performance.now() - t0) / 1000;
    return { ...summary(clients, name, elapsed), seconds: elapsed, server_cpu_s: cpuSeconds(pid) - cpu0 };
  };
  const clean = await phase('clean', opts.seconds);
  const f = faultProcess(opts.web, url, opts.faults);
  await Promise.race([f.ready, h.sleep(30000)]);
  const withFaults = await phase('faults', opts.seconds);
  const faultCounts = await f.stop();
  const peakDuring = Math.max(peak, rssKiB(pid));
  for (const c of clients) { c.closedByUs = true; c.ws.close(); }
  // "After": once every session has ended (its socket closed, its encoder's threads gone),
  // then a little longer.
  const closedAt = performance.now();
  await h.waitFor(() => (fdCount(pid) <= fdsBefore && threadCount(pid) <= threadsBefore) || undefined,
                  'every session of the load ended', 30000);
  const endedMs = performance.now() - closedAt;
  await h.sleep(opts.settleMs || 1000);
  const after = rssKiB(pid), fdsAfter = fdCount(pid);
  clearInterval(sampler);
  // The server still serves a newcomer after all that.
  const probe = await orbiter(WebSocket, url, 0, 1);
  await h.waitFor(() => probe.got > 0 || undefined, 'a frame for a client after the load');
  probe.closedByUs = true;
  probe.ws.close();
  const exit = await server.stop();
  if (opts.stderrFile) fs.writeFileSync(opts.stderrFile, server.stderr());
  return {
    transport: opts.transport, clients: opts.clients, seconds: opts.seconds, size: opts.size,
    clean, faults: withFaults, fault_counts: faultCounts,
    errors: [].concat(...clients.map((c) => c.errors.map((e) => 'client ' + c.index + ': ' + e))),
    clients_without_frames: clients.filter((c) => !c.clean.frames || !c.faults.frames).map((c) => c.index),
    rss_kib: { before, peak: peakDuring, after }, fds: { before: fdsBefore, after: fdsAfter }, sessions_ended_ms: endedMs,
    server_exit: exit,
    server_stderr: server.stderr().split('\n').slice(-5).join('\n'),
  };
}

module.exports = { runLoad };

// As a program: node load.js --ibrac P --web DIR [--transport ibrac,av1] [--clients 32]
// [--seconds 60] [--size 256x256] [--json FILE]; prints one JSON report per transport.
if (require.main === module && process.argv[2] === '--fault-worker') {
  const a = h.args();
  const plan = JSON.parse(a.faults);
  plan.onReady = () => process.send('ready');
  const f = faults(h.webRequire(a.web, 'ws'), a['fault-worker'], plan);
  process.on('message', () => { f.stop(); process.send(f.counts); });
} else if (require.main === module) {
  const a = h.args();
  (async () => {
    const reports = [];
    for (const transport of (a.transport || 'ibrac,av1').split(',')) {
      const r = await runLoad({
        ibrac: a.ibrac, web: a.web, transport, clients: +(a.clients || 32), seconds: +(a.seconds || 60),
        size: a.size || '256x256', extra: (a.extra || '').split(' ').filter((x) => x),
        faults: JSON.parse(a.faults || '{"vanish":4,"noRead":4,"garbage":2}'), log: (l) => console.error(transport + ': ' + l),
        stderrFile: a.stderr && a.stderr + '.' + transport,
      });
      console.log(JSON.stringify(r));
      reports.push(r);
    }
    if (a.json) fs.writeFileSync(a.json, JSON.stringify(reports, null, 1));
    process.exit(reports.every((r) => !r.errors.length && !r.clients_without_frames.length) ? 0 : 1);
  })().catch((e) => { console.error('load: ' + (e.stack || e)); process.exit(1); });
}
