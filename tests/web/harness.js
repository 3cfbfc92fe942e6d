// Shared pieces of the web tests: command-line arguments, a hard time limit, starting and
// always stopping `ibrac serve` on a free loopback port, loading the WebAssembly decoder under
// node, and the npm packages of web/ (ws, playwright-core).
'use strict';
const { spawn } = require('child_process');
const fs = require('fs');
const path = require('path');

// --ibrac PATH --site DIR --web DIR --out DIR --record PATH, all optional per test.
function args() {
  const a = {};
  const argv = process.argv.slice(2);
  for (let i = 0; i + 1 < argv.length; i += 2) {
    if (!argv[i].startsWith('--')) throw new Error('bad argument ' + argv[i]);
    a[argv[i].slice(2)] = argv[i + 1];
  }
  return a;
}

const children = new Set();
function killChildren() {
  for (const c of children) {
    try { c.kill('SIGKILL'); } catch (e) { /* already gone */ }
  }
}
process.on('exit', killChildren);

// Fails the test if it has not finished within `ms`.
function timeLimit(ms, name) {
  const t = setTimeout(() => {
    console.error(name + ': FAILED: time limit of ' + ms / 1000 + ' s exceeded');
    killChildren();
    process.exit(1);
  }, ms);
  return () => clearTimeout(t);
}

// Runs `main` and exits 0 on success, 1 with the error on failure.
function run(name, ms, main) {
  const done = timeLimit(ms, name);
  main().then(
    () => { done(); console.log(name + ': passed'); killChildren(); process.exit(0); },
    (e) => { done(); console.error(name + ': FAILED: ' + (e && e.stack ? e.stack : e)); killChildren(); process.exit(1); });
}

// Starts `ibrac serve --port 0 ...extra` on 127.0.0.1 and resolves with {url, wsUrl, proc,
// stop(), stderr()} once it prints its address.
function startServer(ibrac, extra) {
  return new Promise((resolve, reject) => {
    const proc = spawn(ibrac, ['serve', '--bind', '127.0.0.1', '--port', '0', ...extra],
                       { stdio: ['ignore', 'pipe', 'pipe'] });
    children.add(proc);
    let out = '', err = '';
    proc.stderr.on('data', (d) => { err += d; });
    proc.stdout.on('data', (d) => {
      out += d;
      const m = /serving (http:\/\/127\.0\.0\.1:(\d+)\/)/.exec(out);
      if (m) {
        const url = m[1];
        resolve({
          url, port: +m[2], wsUrl: url.replace('http://', 'ws://') + 'ws', proc,
          stderr: () => err,
          stop: () => new Promise((res) => {
            if (proc.exitCode !== null) return res(proc.exitCode);
            proc.once('exit', (code, signal) => { children.delete(proc); res(code === null ? signal : code); });
            proc.kill('SIGTERM');
          }),
        });
      }
    });
    proc.once('exit', (code) => reject(new Error('ibrac serve exited with ' + code + ' before listening: ' + err)));
  });
}

// The npm packages live in web/node_modules (scripts/setup runs `npm ci` there).
function webRequire(webDir, name) {
  const p = path.join(webDir, 'node_modules', name);
  if (!fs.existsSync(p))
    throw new Error(p + ' is missing: run `npm ci` in web/ (scripts/setup does)');
  return require(p);
}

// The WebAssembly decoder of the built site, wrapped by web/decoder.js.
async function loadDecoder(siteDir) {
  const factory = require(path.join(siteDir, 'ibrac_decoder.js'));
  const IbracFrameDecoder = require(path.join(siteDir, 'decoder.js'));
  const wasmBinary = fs.readFileSync(path.join(siteDir, 'ibrac_decoder.wasm'));
  return IbracFrameDecoder.create(factory, { wasmBinary });
}

// Resolves with the next value `take()` returns that is not undefined, polling every 10 ms.
function waitFor(take, what, ms = 20000) {
  return new Promise((resolve, reject) => {
    const start = Date.now();
    const poll = () => {
      let v;
      try { v = take(); } catch (e) { return reject(e); }
      if (v !== undefined) return resolve(v);
      if (Date.now() - start > ms) return reject(new Error('timed out waiting for ' + what));
      setTimeout(poll, 10);
    };
    poll();
  });
}

function sleep(ms) { return new Promise((r) => setTimeout(r, ms)); }

module.exports = { args, run, startServer, webRequire, loadDecoder, waitFor, sleep };
