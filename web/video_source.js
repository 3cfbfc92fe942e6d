// IbracVideoSource: the page's decoder for the video transports (docs/protocol.md 2.1, the
// records of docs/video-stream.md). The WebAssembly decoder checks and splits each binary
// message into its records, decodes `exact` records and `preview depth` records, and runs the
// preview; the codec packet of a `video` record goes to WebCodecs in web/video_worker.js, and
// its answer (the VideoFrame and the hash of its planes) resolves decode()'s Promise.
//
// Same face as IbracFrameDecoder for the session and the page: setHeader(bytes, msg),
// decode(bytes, msg) -> info or Promise(info), preview(camera), draw(ctx, imageData).
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracVideoSource = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  class IbracVideoSource {
    // `wasm`: an IbracFrameDecoder of its own (previews and exact frames); `worker`: a Worker
    // running video_worker.js; `makeCanvas(w, h)`: a 2D canvas to read a decoded frame's RGBA.
    constructor(wasm, worker, makeCanvas) {
      this.wasm = wasm;
      this.worker = worker;
      this.makeCanvas = makeCanvas;
      this.waiting = new Map();  // token -> {resolve, reject, record}
      this.nextToken = 1;
      this.frame = null;         // the newest decoded VideoFrame
      this.showing = 'none';     // what draw() draws: 'video' (this.frame) or 'rgba' (wasm)
      this.damageNext = false;   // tests: flip bits of the next codec packet
      this.scratch = null;
      this.quickCanvas = null;   // the quick preview at its reduced size
      this.quickPreviews = 0;
      this.quickReady = true;    // previews are quick: the page draws them in the input event
      this.onFatal = null;       // (message): this browser cannot decode the stream at all
      // (msg): a packet's picture is decoded, its hash not yet: the page may draw it now (it
      // checks the hash when decode() resolves). Optional.
      this.onPicture = null;
      worker.onmessage = (ev) => this._onWorker(ev.data);
    }

    get width() { return this.wasm.width; }
    get height() { return this.wasm.height; }

    setHeader(bytes, msg) {
      this.wasm.setVideoHeader(bytes, msg.tolerance);
      this._dropFrame();
      this.showing = 'none';
      for (const w of this.waiting.values()) w.reject(new Error('a new stream started'));
      this.waiting.clear();
      this.worker.postMessage({ type: 'configure', codec: msg.codec, width: this.width, height: this.height });
      return { width: this.width, height: this.height };
    }

    decode(bytes, msg) {
      const r = this.wasm.videoMessage(bytes);
      if (r.kind === 'exact') {
        // Lossless, decoded right here; it is the preview reference now.
        this.showing = 'rgba';
        this._dropFrame();
        return { frame: r.frame, type: 'I', kind: 'exact', hash: r.hash, camera: r.camera, key: false };
      }
      const token = this.nextToken++;
      const data = r.payload;  // a copy of the packet, transferred to the worker
      if (this.damageNext) {
        this.damageNext = false;
        for (let i = Math.min(8, data.length - 1); i < data.length; ++i) data[i] ^= 0x5a;
      }
      this.worker.postMessage({ type: 'decode', token, data: data.buffer, key: r.key }, [data.buffer]);
      return new Promise((resolve, reject) => this.waiting.set(token, { resolve, reject, record: r, msg }));
    }

    _onWorker(m) {
      const w = this.waiting.get(m.token);
      if (!w) {
        if (m.frame) m.frame.close();
        // configure() failed although isConfigSupported said yes: no packet can be decoded.
        if (m.type === 'error' && m.token === null && this.onFatal) this.onFatal(m.message);
        return;
      }
      if (m.type === 'picture') {
        // The newest picture from now on (packets are answered in order).
        this._dropFrame();
        this.frame = m.frame;
        this.showing = 'video';
        if (this.onPicture) this.onPicture(w.msg);
        return;
      }
      this.waiting.delete(m.token);
      if (m.type === 'error') return w.reject(new Error(m.message));
      if (!this.frame) return w.reject(new Error('video decoder: a hash without its picture'));
      this.showing = 'video';
      const r = w.record;
      if (r.hasDepth) {
        // The preview reference: this picture's colour (as the browser converts it) with the
        // depth the server sent for it.
        try {
          this.wasm.videoPicture(r.frame, this._rgbaOf(this.frame));
        } catch (e) {
          return w.reject(e);
        }
      }
      w.resolve({ frame: r.frame, type: 'P', kind: 'video', hash: m.hash, camera: r.camera, key: r.key,
                  decodeMs: m.decodeMs, codecMs: m.codecMs, format: m.format });
    }

    _rgbaOf(frame) {
      const w = this.width, h = this.height;
      if (!this.scratch || this.scratch.width !== w || this.scratch.height !== h) this.scratch = this.makeCanvas(w, h);
      const g = this.scratch.getContext('2d', { willReadFrequently: true });
      g.drawImage(frame, 0, 0, w, h);
      return g.getImageData(0, 0, w, h).data;
    }

    _dropFrame() {
      if (this.frame) this.frame.close();
      this.frame = null;
    }

    // The quick preview (src/decoder/quick_preview.h), as the IBRAC transport's: R_I at a quarter
    // of the size each way from the preview reference (the last picture that came with depth, or
    // the last exact frame) reduced as much, drawn scaled up; throws when there is none yet.
    preview(cam) {
      const q = this.wasm.quickPreview(cam);
      if (!this.quickCanvas || this.quickCanvas.width !== q.width || this.quickCanvas.height !== q.height)
        this.quickCanvas = this.makeCanvas(q.width, q.height);
      const img = new ImageData(q.width, q.height);
      img.data.set(q.rgba);
      this.quickCanvas.getContext('2d').putImageData(img, 0, 0);
      this.showing = 'quick';
      ++this.quickPreviews;
    }

    draw(ctx, imageData) {
      if (this.showing === 'video' && this.frame) {
        ctx.drawImage(this.frame, 0, 0, this.width, this.height);
      } else if (this.showing === 'quick') {
        ctx.imageSmoothingEnabled = true;
        ctx.imageSmoothingQuality = 'low';
        ctx.drawImage(this.quickCanvas, 0, 0, this.width, this.height);
      } else if (this.showing === 'rgba') {
        imageData.data.set(this.wasm.rgba());
        ctx.putImageData(imageData, 0, 0);
      }
    }
  }

  return IbracVideoSource;
});
