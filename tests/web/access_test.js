// Access control from a client's side (docs/security.md): a server with an access token
// refuses the WebSocket without it (401) or with a wrong one (403) before sending anything,
// serves the page's own files to anyone and nothing else without the token; a non-loopback
// --bind gets a generated 128-bit token in the printed address; --no-token says so; bad
// --token values are command-line errors.
'use strict';
const assert = require('assert');
const fs = require('fs');
const http = require('http');
const os = require('os');
const path = require('path');
const { spawnSync } = require('child_process');
const h = require('./harness');

const a = h.args();
const WebSocket = h.webRequire(a.web, 'ws');
const TOKEN = 'a-test-token_0123456789';
const small = ['--size', '64x64', '--quality', 'fast', '--transport', 'ibrac'];

function get(url) {
  return new Promise((resolve, reject) => {
    http.get(url, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => resolve({ status: res.statusCode, body }));
    }).on('error', reject);
  });
}

// Opens a WebSocket; resolves {status} when the upgrade is refused, {hello} with the first
// message when it is accepted. `messages` counts what arrived on a refused one (must be 0).
function upgrade(url) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    ws.on('unexpected-response', (req, res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => { resolve({ status: res.statusCode, body }); });
      req.destroy();
    });
    ws.on('message', (data, isBinary) => {
      ws.terminate();
      resolve({ hello: isBinary ? null : JSON.parse(String(data)) });
    });
    ws.on('error', (e) => { if (!/Unexpected server response/.test(e.message)) reject(e); });
  });
}

async function withTokenGiven() {
  // A --web-root with the page and one file that is not the page's.
  const root = fs.mkdtempSync(path.join(os.tmpdir(), 'ibrac-access-'));
  fs.writeFileSync(path.join(root, 'index.html'), '<!doctype html><title>page</title>');
  fs.writeFileSync(path.join(root, 'app.js'), '// the page script');
  fs.writeFileSync(path.join(root, 'notes.txt'), 'not for strangers');
  const server = await h.startServer(a.ibrac, [...small, '--token', TOKEN, '--web-root', root]);
  try {
    assert.strictEqual(server.token, TOKEN, 'the printed address carries the token');
    // The page itself, to anyone: it must load before it can read the token from its address.
    for (const name of ['', 'app.js']) {
      const r = await get(server.url + name);
      assert.strictEqual(r.status, 200, '/' + name + ' without a token');
    }
    let r = await get(server.url + 'notes.txt');
    assert.strictEqual(r.status, 401, 'another file without the token');
    assert.ok(!r.body.includes('strangers'));
    r = await get(server.url + 'notes.txt?token=wrong-token-0123456789');
    assert.strictEqual(r.status, 403, 'another file with a wrong token');
    r = await get(server.url + 'notes.txt?token=' + TOKEN);
    assert.strictEqual(r.status, 200, 'another file with the token');
    assert.strictEqual(r.body, 'not for strangers');

    // The WebSocket: refused before any message (no hello, so no scene list, no frame).
    const refused = [
      [server.wsUrl, 401],
      [server.wsUrl + '?decoders=av1', 401],
      [server.wsUrl + '?token=', 403],
      [server.wsUrl + '?token=' + TOKEN.slice(0, -1), 403],  // a prefix
      [server.wsUrl + '?token=' + TOKEN + 'x', 403],          // longer
      [server.wsUrl + '?token=' + TOKEN.toUpperCase(), 403],
      [server.wsUrl + '?tokens=' + TOKEN, 401],
    ];
    for (const [url, status] of refused) {
      const u = await upgrade(url);
      assert.strictEqual(u.status, status, url);
      assert.ok(!u.hello, url + ': nothing is sent');
    }
    for (const url of [server.wsUrl + '?token=' + TOKEN, server.wsUrl + '?decoders=av1&token=' + TOKEN]) {
      const u = await upgrade(url);
      assert.ok(u.hello, url + ' is accepted');
      assert.strictEqual(u.hello.type, 'hello');
    }
  } finally {
    await server.stop();
    fs.rmSync(root, { recursive: true, force: true });
  }
}

// Any address that is not loopback: a generated token (32 hex digits, new each start).
async function generatedToken() {
  const tokens = [];
  for (let i = 0; i < 2; ++i) {
    const server = await h.startServer(a.ibrac, small, { bind: '0.0.0.0' });
    try {
      assert.match(server.token || '', /^[0-9a-f]{32}$/, 'a 128-bit token in hex');
      tokens.push(server.token);
      assert.strictEqual((await upgrade(server.wsUrl)).status, 401);
      assert.strictEqual((await upgrade(server.wsUrl + '?token=' + server.token)).hello.type, 'hello');
      assert.strictEqual((await get(server.url)).status, 200, 'the page');
    } finally {
      await server.stop();
    }
  }
  assert.notStrictEqual(tokens[0], tokens[1]);
}

async function noToken() {
  const server = await h.startServer(a.ibrac, [...small, '--no-token'], { bind: '0.0.0.0' });
  try {
    assert.strictEqual(server.token, undefined);
    assert.match(server.stderr(), /warning: --no-token/);
    assert.strictEqual((await upgrade(server.wsUrl)).hello.type, 'hello');
  } finally {
    await server.stop();
  }
}

function badCommandLines() {
  for (const extra of [['--token', 'short'], ['--token', 'with space 0123456789'],
                       ['--token', TOKEN, '--no-token']]) {
    const r = spawnSync(a.ibrac, ['serve', '--port', '0', ...extra], { encoding: 'utf8', timeout: 20000 });
    assert.strictEqual(r.status, 2, extra.join(' ') + ': ' + r.stderr);
    assert.match(r.stderr, /--(no-)?token/);
    assert.strictEqual(r.stderr.trim().split('\n').length, 1, 'one error line');
  }
}

h.run('web_access', 80000, async () => {
  badCommandLines();
  await withTokenGiven();
  await generatedToken();
  await noToken();
});
