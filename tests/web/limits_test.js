// Per-session limits from a client's side (docs/security.md section 6): a client that sends
// more messages per second than --max-message-rate is closed with code 1008 and a reason that
// says so while another session goes on, and one that sends nothing for --idle-timeout is
// closed with code 1000 and the reason "idle".
'use strict';
const assert = require('assert');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const RATE = 40;

function open(url) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    const c = { ws, texts: [], closed: null };
    ws.on('message', (data, isBinary) => { if (!isBinary) c.texts.push(JSON.parse(String(data))); });
    ws.on('close', (code, reason) => { c.closed = { code, reason: String(reason) }; });
    ws.on('open', () => resolve(c));
    ws.on('error', reject);
  });
}

function camera(c, id, azimuth) {
  const d = c.texts.find((m) => m.type === 'stream').default_view;
  c.ws.send(JSON.stringify({ type: 'camera', id, ...d, azimuth }));
}

const small = ['--size', '48x48', '--quality', 'fast', '--transport', 'ibrac', '--rest-ms', '0'];

async function messageRate() {
  const server = await h.startServer(a.ibrac, [...small, '--max-message-rate', String(RATE),
                                              '--idle-timeout', '0']);
  try {
    const calm = await open(server.wsUrl);
    const flood = await open(server.wsUrl);
    await h.waitFor(() => (calm.texts.some((m) => m.type === 'stream') &&
                           flood.texts.some((m) => m.type === 'stream')) || undefined, 'streams');

    // Within the rate (fewer than the burst it allows): every request is answered.
    for (let i = 1; i <= RATE / 4; ++i) camera(calm, i, i);
    await h.waitFor(() => calm.texts.some((m) => m.type === 'frame' && m.id === RATE / 4) || undefined,
                    'the last calm request answered');
    assert.strictEqual(calm.closed, null);

    // Far beyond it at once: closed with 1008 and a reason naming the limit.
    for (let i = 1; i <= 20 * RATE; ++i) camera(flood, i, i % 360);
    const closed = await h.waitFor(() => flood.closed || undefined, 'the flooding client closed');
    assert.strictEqual(closed.code, 1008);
    assert.match(closed.reason, new RegExp('more than ' + RATE + ' messages per second'));

    // The calm client still gets frames.
    camera(calm, 1000, 45);
    await h.waitFor(() => calm.texts.some((m) => m.type === 'frame' && m.id === 1000) || undefined,
                    'a frame after the flood');
    assert.strictEqual(calm.closed, null);
  } finally {
    await server.stop();
  }
}

// A client that says nothing after connecting is closed as idle (--idle-timeout 1).
async function idleTimeout() {
  const server = await h.startServer(a.ibrac, [...small, '--idle-timeout', '1']);
  try {
    const quiet = await open(server.wsUrl);
    const idle = await h.waitFor(() => quiet.closed || undefined, 'the idle client closed', 30000);
    assert.strictEqual(idle.code, 1000);
    assert.strictEqual(idle.reason, 'idle: no message for 1 s');
    assert.ok(quiet.texts.some((m) => m.type === 'frame'), 'it was served before');
  } finally {
    await server.stop();
  }
}

h.run('web_limits', 80000, async () => {
  await messageRate();
  await idleTimeout();
});
