// What a frame's header costs on the wire (issue 10; docs/protocol.md 3.3 and 3.5): one
// `ibrac serve` on loopback, a raw WebSocket client per transport and header kind, six camera
// steps of 2 degrees, every message's size recorded. Prints, per case, the frame headers' sizes
// (the JSON `frame` text messages, or the binary header's first byte) and the records' sizes.
//
//   node bench/web_header_bytes.js --ibrac build/bin/ibrac [--scene builtin:volume] [--size 512x512]
'use strict';
const path = require('path');
const h = require('../tests/web/harness');

const opts = Object.assign({ scene: 'builtin:volume', size: '512x512' }, h.args());
if (!opts.ibrac) {
  console.error('usage: node bench/web_header_bytes.js --ibrac PATH [--scene S] [--size WxH]');
  process.exit(2);
}
const WebSocket = h.webRequire(path.join(__dirname, '..', 'web'), 'ws');

async function measure(server, query) {
  const ws = new WebSocket(server.wsUrl + query);
  const headers = [], records = [];
  // What the next binary message is: 'header' after a `stream` (its sequence header), the
  // size of the `frame` text message before it, or null: a frame with its binary header.
  let stream = null, due = null;
  ws.on('message', (d, isBinary) => {
    if (!isBinary) {
      const m = JSON.parse(String(d));
      if (m.type === 'stream') { stream = m; due = 'header'; }
      if (m.type === 'frame') due = d.length;
      return;
    }
    if (due === 'header') {
      // the sequence header: not a frame
    } else if (due !== null) {
      headers.push(due);
      records.push(d.length);
    } else {
      headers.push(d[0]);
      records.push(d.length - d[0]);
    }
    due = null;
  });
  await new Promise((resolve, reject) => { ws.on('open', resolve); ws.on('error', reject); });
  await h.waitFor(() => (records.length ? true : undefined), 'first frame', 60000);
  for (let i = 1; i <= 6; ++i) {
    const n = records.length;
    ws.send(JSON.stringify({ type: 'camera', id: i, ...stream.default_view, azimuth: 2 * i }));
    await h.waitFor(() => (records.length > n ? true : undefined), 'frame ' + i, 60000);
  }
  ws.close();
  return { headers, records };
}

h.run('web_header_bytes', 600000, async () => {
  for (const transport of ['ibrac', 'av1']) {
    const server = await h.startServer(opts.ibrac, ['--size', opts.size, '--quality', 'fast', '--rest-ms', '0',
      '--transport', transport, '--scene', opts.scene]);
    try {
      for (const header of ['json', 'binary']) {
        const q = (transport === 'av1' ? '?decoders=av1&' : '?') + 'frame_header=' + header;
        const r = await measure(server, q);
        const wire = r.records.map((b, i) => b + r.headers[i]);
        console.log(`${transport} ${header}: headers ${r.headers.join(',')} bytes; records ${r.records.join(',')}; wire ${wire.join(',')}`);
      }
    } finally {
      await server.stop();
    }
  }
});
