// The video transports' decoder (docs/protocol.md section 2.1): WebCodecs' VideoDecoder in a Web
// Worker, so that decoding never blocks the page. The page (web/video_source.js) posts each
// codec packet; the worker answers every packet with either a decoded frame (its picture, then
// its hash) or an error:
//
//   in:  {type: 'configure', codec, width, height}
//        {type: 'decode', token, data (ArrayBuffer), key}
//   out: {type: 'picture', token, frame (VideoFrame, transferred)}   first, to be drawn
//        {type: 'frame', token, hash, format, decodeMs, codecMs}   then the packet's answer
//                                              (codecMs: decodeMs without the plane hash)
//        {type: 'error', token, message}       the packet gave no frame; the decoder waits
//                                              for the next key frame
//
// Every decoded frame's planes are read back packed (Y, then U, then V, no row padding) and
// hashed with FNV-1a 64 (base/hash.h), exactly what the server hashes from its own decode
// (video::i420_hash), so the page can check that it shows the server's frame bit for bit.
// The same file loads in node (module.exports) for the unit test of the hash.
(function (root) {
  'use strict';

  // FNV-1a 64 over bytes, continuing from state [hi, lo] (two uint32). The 64-bit product with
  // the prime 2^40 + 0x1b3 is split into 32-bit halves: lo * 0x1b3 < 2^41 is exact in a double.
  function fnv1a64(bytes, state) {
    let hi = state[0], lo = state[1];
    for (let i = 0; i < bytes.length; ++i) {
      lo = (lo ^ bytes[i]) >>> 0;
      const p = lo * 0x1b3;
      const plo = p >>> 0;
      hi = (Math.imul(hi, 0x1b3) + (p - plo) / 4294967296 + (lo << 8)) >>> 0;
      lo = plo;
    }
    state[0] = hi;
    state[1] = lo;
    return state;
  }
  const FNV_OFFSET = () => [0xcbf29ce4, 0x84222325];
  const hex = (state) => state[0].toString(16).padStart(8, '0') + state[1].toString(16).padStart(8, '0');

  // The packed I420 planes of a decoded frame: I420 is copied straight into a packed layout;
  // NV12 (what hardware decoders give) has its interleaved chroma split, so that both hash
  // alike. Other formats cannot be compared with the server's planes.
  async function packedI420(frame) {
    const w = frame.visibleRect ? frame.visibleRect.width : frame.codedWidth;
    const h = frame.visibleRect ? frame.visibleRect.height : frame.codedHeight;
    const cw = (w + 1) >> 1, ch = (h + 1) >> 1;
    const out = new Uint8Array(w * h + 2 * cw * ch);
    if (frame.format === 'I420' || frame.format === 'I420A') {
      const layout = [{ offset: 0, stride: w }, { offset: w * h, stride: cw },
                      { offset: w * h + cw * ch, stride: cw }];
      if (frame.format === 'I420A') {
        const all = new Uint8Array(frame.allocationSize());
        const planes = await frame.copyTo(all);
        copyPlane(all, planes[0], w, h, out, 0);
        copyPlane(all, planes[1], cw, ch, out, w * h);
        copyPlane(all, planes[2], cw, ch, out, w * h + cw * ch);
      } else {
        await frame.copyTo(out, { layout });
      }
      return { planes: out, width: w, height: h };
    }
    if (frame.format === 'NV12') {
      const all = new Uint8Array(frame.allocationSize());
      const planes = await frame.copyTo(all);
      copyPlane(all, planes[0], w, h, out, 0);
      const uv = planes[1];
      for (let y = 0; y < ch; ++y) {
        const row = uv.offset + y * uv.stride;
        for (let x = 0; x < cw; ++x) {
          out[w * h + y * cw + x] = all[row + 2 * x];
          out[w * h + cw * ch + y * cw + x] = all[row + 2 * x + 1];
        }
      }
      return { planes: out, width: w, height: h };
    }
    throw new Error('decoded frames are ' + frame.format + ', which cannot be compared with the server\'s I420 planes');
  }

  function copyPlane(src, layout, w, h, dst, at) {
    for (let y = 0; y < h; ++y) dst.set(src.subarray(layout.offset + y * layout.stride, layout.offset + y * layout.stride + w), at + y * w);
  }

  function i420Hash(planes) { return hex(fnv1a64(planes, FNV_OFFSET())); }

  const api = { fnv1a64, FNV_OFFSET, hex, i420Hash, packedI420 };
  if (typeof module === 'object' && module.exports) {
    module.exports = api;
    return;
  }

  // ---- the worker ------------------------------------------------------------------------
  let config = null;
  let decoder = null;
  let needKey = true;         // after configure or an error: delta packets cannot be decoded
  const pending = new Map();  // chunk timestamp -> {token, t0}
  let nextTimestamp = 0;
  // Frames are hashed one after the other, in output order, so answers keep packet order.
  let outputChain = Promise.resolve();

  function fail(token, message) {
    root.postMessage({ type: 'error', token, message });
  }

  function failPending(message) {
    for (const p of pending.values()) fail(p.token, message);
    pending.clear();
  }

  function open() {
    if (decoder && decoder.state !== 'closed') {
      try { decoder.close(); } catch (e) { /* already closed */ }
    }
    needKey = true;
    decoder = new VideoDecoder({
      output: (frame) => {
        // Low delay: frames come out in packet order, so an older packet still pending gave
        // no frame (a damaged packet the decoder skipped).
        for (const [t, q] of pending) {
          if (t >= frame.timestamp) break;
          pending.delete(t);
          outputChain = outputChain.then(() => fail(q.token, 'video decoder: the packet gave no frame'));
        }
        const p = pending.get(frame.timestamp);
        pending.delete(frame.timestamp);
        if (p) p.codecMs = performance.now() - p.t0;  // WebCodecs' part of decodeMs
        outputChain = outputChain.then(() => deliver(frame, p));
      },
      error: (e) => {
        const message = 'video decoder: ' + (e && e.message ? e.message : String(e));
        if (e && e.name === 'NotSupportedError') {
          // Not a damaged packet (that is an EncodingError): this configuration cannot decode
          // at all, here. Reopening would
          // fail the same way; the page falls back to the IBRAC stream.
          config = null;
          outputChain = outputChain.then(() => { failPending(message); fail(null, message); });
          return;
        }
        // The decoder is closed now: answer what is in flight, start a new one that waits for
        // a key frame (the page asks the server for one).
        outputChain = outputChain.then(() => {
          failPending(message);
          open();
        });
      },
    });
    decoder.configure({ codec: config.codec, codedWidth: config.width, codedHeight: config.height,
                        optimizeForLatency: true });
  }

  // The picture goes to the page as soon as it is decoded, so that the page draws it while this
  // worker reads its planes back and hashes them (2-3 ms of a 512x512 frame); the hash follows
  // in the packet's answer.
  async function deliver(frame, p) {
    if (!p) { frame.close(); return; }
    try {
      const shown = frame.clone();
      root.postMessage({ type: 'picture', token: p.token, frame: shown }, [shown]);
      const { planes } = await packedI420(frame);
      const hash = i420Hash(planes);
      root.postMessage({ type: 'frame', token: p.token, hash, format: frame.format,
                         decodeMs: performance.now() - p.t0, codecMs: p.codecMs });
    } catch (e) {
      fail(p.token, 'video decoder: ' + e.message);
    } finally {
      frame.close();
    }
  }

  // A packet unanswered for this long gave no frame and none came after it (a damaged last
  // packet): report it, so that the page asks for a key frame instead of waiting for ever.
  const STALL_MS = 1500;
  setInterval(() => {
    const first = pending.values().next();
    if (first.done || performance.now() - first.value.t0 < STALL_MS) return;
    outputChain = outputChain.then(() => {
      failPending('video decoder: no frame for ' + STALL_MS + ' ms');
      if (config) open();
    });
  }, 250);

  root.onmessage = (ev) => {
    const m = ev.data;
    if (m.type === 'configure') {
      failPending('video decoder: reconfigured');
      config = { codec: m.codec, width: m.width, height: m.height };
      try {
        open();
      } catch (e) {
        fail(null, 'video decoder: cannot configure ' + m.codec + ': ' + e.message);
      }
      return;
    }
    if (m.type !== 'decode') return;
    if (!decoder || decoder.state !== 'configured') return fail(m.token, 'video decoder: not configured');
    if (needKey && !m.key) return fail(m.token, 'video decoder: waiting for a key frame');
    const timestamp = nextTimestamp++;
    pending.set(timestamp, { token: m.token, t0: performance.now() });
    try {
      decoder.decode(new EncodedVideoChunk({ type: m.key ? 'key' : 'delta', timestamp, data: m.data }));
      needKey = false;
    } catch (e) {
      pending.delete(timestamp);
      fail(m.token, 'video decoder: ' + e.message);
      try { open(); } catch (e2) { /* reported on the next packet */ }
    }
  };
})(typeof self !== 'undefined' ? self : this);
