// The IBRAC transport's decoder in a Web Worker (issue 10), so that neither decoding (tens of
// milliseconds a frame in WebAssembly) nor R_I's previews block the page's input and drawing.
// The same WebAssembly decoder as on the page (decoder.js), driven by web/worker_decoder.js:
//
//   in:  {type: 'header', bytes (ArrayBuffer), previewScale}  a new stream; answered only on error
//        {type: 'decode', token, bytes (ArrayBuffer)}
//        {type: 'preview', token, camera}
//        {type: 'predict', token, view, maxAngle}   R_I for a view ahead of its frame (issue 10)
//   out: {type: 'ready', threads}                         the decoder loaded, R_I on `threads`
//        {type: 'frame', token, info, rgba (ArrayBuffer, transferred), reduced}
//        {type: 'preview', token, rgba}
//        {type: 'predicted', token, ms, walksRun, startedAt}  the walks are kept for the frame
//                                                             (walksRun: all predicts' walks so far;
//                                                             startedAt: timeOrigin + now at its start)
//        {type: 'error', token, message, status}           status: base/status.h's code name
//
// Messages are handled in arrival order, so a decode always sees the header before it. With a
// previewScale, each frame that is stored as a reference comes with `reduced`: that reference
// reduced previewScale times (IbracFrameDecoder.reduced, plus its slot), which the page's own
// decoder warps for its quick previews (src/decoder/quick_preview.h) while this worker decodes.
//
// A predict (IbracFrameDecoder.predict, Decoder::predict) walks the view's exact camera (the
// server's, src/base/orbit_view.h) against the references the server will most likely name, so
// that when the frame's record comes only its residual and fill remain. The page sends one at
// a time and only while no decode is queued here (web/worker_decoder.js), so a walk never
// holds up a record that is already waiting.
//
// R_I's threads (issue 10): the worker's URL says how many, decoder_worker.js?threads=N. With
// N > 1 on a cross-origin-isolated page (SharedArrayBuffer; the server sends COOP/COEP) it loads
// the module built with WebAssembly threads, ibrac_decoder_mt.js, whose R_I splits its rows over
// N threads (N - 1 Workers of its own, started with it) and gives the same bits; anywhere else, or
// if that module fails to start, the plain one on this thread alone.
'use strict';
importScripts('decoder.js');

async function loadDecoder() {
  const asked = Math.floor(Number(new URL(self.location.href).searchParams.get('threads'))) || 1;
  if (asked > 1 && self.crossOriginIsolated && typeof SharedArrayBuffer !== 'undefined') {
    try {
      importScripts('ibrac_decoder_mt.js');
      const url = new URL('ibrac_decoder_mt.js', self.location.href).href;
      const dec = await IbracFrameDecoder.create(IbracDecoder, { ibracWorkers: asked - 1, mainScriptUrlOrBlob: url });
      return { dec, threads: dec.setThreads(asked) };
    } catch (e) {
      console.warn('ibrac: the decoder with threads failed to start (' + e.message + '); decoding on one thread');
    }
  }
  importScripts('ibrac_decoder.js');
  return { dec: await IbracFrameDecoder.create(IbracDecoder, {}), threads: 1 };
}

const ready = loadDecoder().then((r) => {
  self.postMessage({ type: 'ready', threads: r.threads });
  return r.dec;
});
let headerError = null;  // the stream's header was refused: its frames cannot be decoded
let previewScale = 0;    // 0: no reduced references

// A copy of the decoder's RGBA (a view into WebAssembly memory) to hand over without copying again.
const takeRgba = (dec) => dec.rgba().slice().buffer;

self.onmessage = async (ev) => {
  const m = ev.data;
  let dec;
  try {
    dec = await ready;
  } catch (e) {
    self.postMessage({ type: 'error', token: m.token === undefined ? null : m.token, message: 'decoder failed to load: ' + e.message, status: 'internal' });
    return;
  }
  try {
    if (m.type === 'header') {
      headerError = null;
      previewScale = m.previewScale || 0;
      try {
        dec.setHeader(new Uint8Array(m.bytes));
      } catch (e) {
        headerError = e;
      }
    } else if (m.type === 'decode') {
      if (headerError) throw headerError;
      const t0 = performance.now();
      const info = dec.decode(new Uint8Array(m.bytes));
      info.decodeMs = performance.now() - t0;
      // When the decode started, on the clock every context shares (timeOrigin + now): the
      // page tells how long the record waited here (bench/web_latency.js --steps-json).
      info.workerStartedAt = performance.timeOrigin + t0;
      const rgba = takeRgba(dec);
      const transfer = [rgba];
      let reduced = null;
      if (previewScale > 0 && info.storedSlot >= 0) {
        reduced = dec.reduced(info.storedSlot, previewScale);
        reduced.slot = info.storedSlot;
        transfer.push(reduced.rgb.buffer, reduced.codes.buffer);
      }
      self.postMessage({ type: 'frame', token: m.token, info, rgba, reduced }, transfer);
    } else if (m.type === 'predict') {
      if (headerError) throw headerError;
      const t0 = performance.now();
      dec.predict(m.view, m.maxAngle);
      self.postMessage({ type: 'predicted', token: m.token, ms: performance.now() - t0, walksRun: dec.walksRunAhead(),
                         startedAt: performance.timeOrigin + t0 });
    } else if (m.type === 'preview') {
      dec.preview(m.camera);
      const rgba = takeRgba(dec);
      self.postMessage({ type: 'preview', token: m.token, rgba }, [rgba]);
    }
  } catch (e) {
    self.postMessage({ type: 'error', token: m.token, message: e.message, status: e.status || 'unknown' });
  }
};
