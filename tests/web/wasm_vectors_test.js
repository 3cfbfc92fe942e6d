// The WebAssembly decoder under node decodes the committed conformance vectors
// (tests/vectors/, README there) to exactly the committed per-frame hashes, like the native
// `ibrac decode` (CTest conformance_vectors), and fails exactly the frames the native decoder
// reports, with the same messages where the records tile the stream.
'use strict';
const assert = require('assert');
const fs = require('fs');
const path = require('path');
const h = require('./harness');

const a = h.args();

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let i = 0; i < 256; ++i) {
    let c = i;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[i] = c >>> 0;
  }
  return t;
})();
function crc32(bytes) {
  let c = 0xffffffff;
  for (const b of bytes) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// Splits a stream into records as docs/bitstream.md section 8 says (the browser never needs
// this: the server sends one record per message). Returns the records and how many size fields
// were damaged (each is one native error line).
function splitStream(bytes, width, height) {
  const maxRecord = 120 + 5 * 8 + 4 + 1024 + 8 * width * height;
  const fits = (p) => {
    if (bytes.length - p < 4 + 116) return 0;
    const body = bytes.readUInt32LE(p);
    if (body < 116 || body + 4 > maxRecord || body + 4 > bytes.length - p) return 0;
    return body + 4;
  };
  const plausible = (p) => {
    const n = fits(p);
    // Only the flag bits the stream's version defines (3.1): store; in version 2 also hidden,
    // exact and view_dependent.
    const flags = bytes.readUInt16LE(4) >= 2 ? 15 : 1;
    if (!n || (bytes[p + 4] !== 1 && bytes[p + 4] !== 2) || (bytes[p + 5] & ~flags) !== 0) return 0;
    return crc32(bytes.subarray(p + 4, p + n - 4)) === bytes.readUInt32LE(p + n - 4) ? n : 0;
  };
  const records = [];
  let damaged = 0, pos = 80;
  while (pos < bytes.length) {
    const left = bytes.length - pos;
    const body = left >= 4 ? bytes.readUInt32LE(pos) : 0;
    if (left >= 4 && body >= 116 && body + 4 <= left && body + 4 <= maxRecord) {
      records.push(bytes.subarray(pos, pos + body + 4));
      pos += body + 4;
      continue;
    }
    ++damaged;
    if (left < 4) break;
    let next = pos + 1;
    while (next < bytes.length && !plausible(next)) ++next;
    pos = next;
  }
  return { records, damaged };
}

function readLines(file) {
  if (!fs.existsSync(file)) return [];
  return fs.readFileSync(file, 'utf8').split('\n').filter((l) => l.length > 0);
}

// Every vector twice: with the plain module, a fresh decoder per stream; with the module built
// with WebAssembly threads (ibrac_decoder_mt.js), one decoder on 3 threads for all the streams,
// as the page's Worker keeps one (R_I's rows split over a RowPool must give the same bits).
async function threadedDecoder() {
  const factory = require(path.join(a.site, 'ibrac_decoder_mt.js'));
  const IbracFrameDecoder = require(path.join(a.site, 'decoder.js'));
  const wasmBinary = fs.readFileSync(path.join(a.site, 'ibrac_decoder_mt.wasm'));
  const dec = await IbracFrameDecoder.create(factory, { wasmBinary, ibracWorkers: 2 });
  assert.strictEqual(dec.setThreads(3), 3, 'the threaded module runs R_I on 3 threads');
  return dec;
}

h.run('web_wasm_vectors', 60000, async () => {
  for (const threads of [1, 3]) await decodeVectors(threads === 1 ? null : await threadedDecoder(), threads);
});

async function decodeVectors(shared, threads) {
  const versions = fs.readdirSync(a.vectors).filter((d) => /^v\d+$/.test(d));
  assert.ok(versions.length > 0, 'no vector directories under ' + a.vectors);
  let streams = 0;
  for (const v of versions) {
    const dir = path.join(a.vectors, v);
    for (const file of fs.readdirSync(dir).filter((f) => f.endsWith('.ibrac')).sort()) {
      const name = file.slice(0, -'.ibrac'.length);
      const bytes = fs.readFileSync(path.join(dir, file));
      const expect = readLines(path.join(dir, name + '.hashes'));
      const errors = readLines(path.join(dir, name + '.stderr'));
      assert.ok(expect.length > 0, v + '/' + name + ': no expected hashes');
      const dec = shared || await h.loadDecoder(a.site);
      const info = dec.setHeader(bytes.subarray(0, 80));
      const { records, damaged } = splitStream(bytes, info.width, info.height);
      const got = [], messages = [];
      for (const r of records) {
        try {
          const f = dec.decode(r);
          if (!f.hidden) got.push(f.frame + ' ' + f.hash);  // as `ibrac decode --hashes`
        } catch (e) {
          assert.ok(e.code > 0, v + '/' + name + ': an error with a status code');
          messages.push('ibrac: ' + file + ': ' + e.message);
        }
      }
      assert.deepStrictEqual(got, expect, v + '/' + name + ': frame hashes (wasm vs committed)');
      assert.strictEqual(damaged + messages.length, errors.length,
                         v + '/' + name + ': as many failures as the native decoder reports');
      // The wasm decoder counts byte offsets over the records it was given, so its messages
      // equal the native ones only when the records tile the stream.
      if (damaged === 0) assert.deepStrictEqual(messages, errors, v + '/' + name + ': error messages');
      if (!shared) dec.destroy();
      console.log(v + '/' + name + ' (' + threads + ' R_I threads): ' + got.length + ' frames match, ' +
                  errors.length + ' errors');
      ++streams;
    }
  }
  assert.ok(streams >= 7, 'found ' + streams + ' vectors');
}
