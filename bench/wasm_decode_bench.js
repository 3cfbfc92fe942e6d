// The WebAssembly decoder's time per frame under node: decodes a recorded .ibrac stream
// (`ibrac encode ... -o s.ibrac`) a few times with the decoder of a site directory (the build's
// build/web/site) and prints the median decode time of its P-frames and I-frames, the CPU time
// of node's main thread (process.cpuUsage), which is what a loaded machine leaves least noisy.
// Usage: node bench/wasm_decode_bench.js SITE_DIR STREAM.ibrac [REPEATS]
'use strict';
const fs = require('fs');
const path = require('path');
const { loadDecoder } = require(path.join(__dirname, '..', 'tests', 'web', 'harness.js'));

function records(bytes) {
  const out = [];
  for (let pos = 80; pos < bytes.length;) {
    const size = bytes.readUInt32LE(pos);
    out.push(bytes.subarray(pos, pos + 4 + size));
    pos += 4 + size;
  }
  return out;
}

function median(v) {
  const s = [...v].sort((a, b) => a - b);
  return s.length ? s[Math.floor(s.length / 2)] : NaN;
}

async function main() {
  const [site, stream, repeats = '3'] = process.argv.slice(2);
  if (!site || !stream) {
    console.error('usage: node bench/wasm_decode_bench.js SITE_DIR STREAM.ibrac [REPEATS]');
    process.exit(2);
  }
  const bytes = fs.readFileSync(stream);
  const dec = await loadDecoder(path.resolve(site));
  const times = { P: [], I: [] }, wall = { P: [], I: [] };
  for (let r = 0; r < +repeats; ++r) {
    dec.setHeader(bytes.subarray(0, 80));
    for (const rec of records(bytes)) {
      const start = process.cpuUsage(), t0 = performance.now();
      const f = dec.decode(rec);
      const used = process.cpuUsage(start), ms = performance.now() - t0;
      if (!times[f.type]) continue;
      times[f.type].push((used.user + used.system) / 1000);
      wall[f.type].push(ms);
    }
  }
  for (const t of ['P', 'I'])
    console.log(`${t}-frames: ${times[t].length}, median ${median(times[t]).toFixed(1)} ms CPU, ` +
                `${median(wall[t]).toFixed(1)} ms wall`);
}

main().catch((e) => {
  console.error(e.message);
  process.exit(1);
});
