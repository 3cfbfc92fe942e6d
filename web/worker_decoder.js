// IbracWorkerDecoder: the page's decoder for the IBRAC transport when it runs in a Web Worker
// (web/decoder_worker.js). The same face as IbracFrameDecoder for the session and the page
// (setHeader, decode, preview, draw), except that decode() and preview() return Promises: the
// session hands frames on in arrival order (web/session.js), and the page draws a preview
// when it is ready, if no newer frame has been drawn meanwhile (app.js drawPreview).
//
// draw() puts what was shown last on the canvas: the newest decoded frame, or the preview the
// page chose with showPreview().
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracWorkerDecoder = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  class IbracWorkerDecoder {
    constructor(worker) {
      this.worker = worker;
      this.width = 0;
      this.height = 0;
      this.waiting = new Map();  // token -> {resolve, reject}
      this.nextToken = 1;
      this.shown = null;         // the ImageData that draw() draws
      this.previewImage = null;  // the newest preview, until showPreview()
      worker.onmessage = (ev) => this._onWorker(ev.data);
    }

    // A new stream: the size comes from the `stream` message; a refused header fails the
    // stream's first decode, which the page treats as any decoding error.
    setHeader(bytes, msg) {
      this.width = msg.width;
      this.height = msg.height;
      this.shown = null;
      this.previewImage = null;
      const copy = bytes.slice();
      this.worker.postMessage({ type: 'header', bytes: copy.buffer }, [copy.buffer]);
      return { width: this.width, height: this.height };
    }

    decode(bytes) {
      const copy = bytes.slice();
      return this._ask({ type: 'decode', bytes: copy.buffer }, [copy.buffer]).then((m) => {
        // A hidden frame (docs/bitstream.md 3.4) is a reference, never what the canvas shows.
        if (!m.info.hidden) this.shown = this._image(m.rgba);
        return m.info;
      });
    }

    // R_I's estimate for a camera, made in the worker after whatever it is decoding; resolves
    // once it is ready for showPreview(). Rejects when there is no reference yet.
    preview(camera) {
      return this._ask({ type: 'preview', camera }).then((m) => {
        this.previewImage = this._image(m.rgba);
      });
    }

    showPreview() {
      if (this.previewImage) this.shown = this.previewImage;
    }

    // The worker's pixels are put on the canvas as they came (an ImageData over the transferred
    // buffer), not copied into the page's ImageData first: a megabyte a frame at 512x512.
    draw(ctx) {
      if (this.shown) ctx.putImageData(this.shown, 0, 0);
    }

    _image(buffer) {
      return new ImageData(new Uint8ClampedArray(buffer), this.width, this.height);
    }

    _ask(message, transfer) {
      const token = this.nextToken++;
      message.token = token;
      return new Promise((resolve, reject) => {
        this.waiting.set(token, { resolve, reject });
        this.worker.postMessage(message, transfer || []);
      });
    }

    _onWorker(m) {
      const w = this.waiting.get(m.token);
      if (!w) return;
      this.waiting.delete(m.token);
      if (m.type === 'error') {
        const e = new Error(m.message);
        e.status = m.status;
        w.reject(e);
      } else {
        w.resolve(m);
      }
    }
  }

  return IbracWorkerDecoder;
});
