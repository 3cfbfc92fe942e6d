// IbracWorkerDecoder: the page's decoder for the IBRAC transport when it runs in a Web Worker
// (web/decoder_worker.js). The same face as IbracFrameDecoder for the session and the page
// (setHeader, decode, preview, draw), except that decode() and preview() return Promises: the
// session hands frames on in arrival order (web/session.js), and the page draws a preview
// when it is ready, if no newer frame has been drawn meanwhile (app.js drawPreview).
//
// draw() puts what was shown last on the canvas: the newest decoded frame, or the preview the
// page chose with showPreview().
//
// predict(view, maxAngle, id) (issue 10): the worker runs R_I for the view the page just asked
// the server for while the server renders it (Decoder::predict), so that the frame decodes
// without its walks when it comes. One prediction at a time and only while no decode waits in
// the worker (a walk in the way of a record that has arrived would delay it): the newest view
// asked for is predicted when the worker is free, unless its frame has been answered meanwhile
// (answered(id)). `predictions` counts what was asked, run, and the P-frames that found their
// walks kept (hits) or not (misses); `walks` the kept walks the frames used, `walksRun` the
// walks the predictions ran (one or two a view: Decoder::predict).
//
// With `quick` (an IbracFrameDecoder on the page's thread), previews do not wait for the worker:
// the worker sends every reference it stores reduced `previewScale` times, `quick` holds them,
// and preview() warps the nearest one at once on this thread (src/decoder/quick_preview.h: a
// few milliseconds where a full-size R_I in the worker would wait for the frame being decoded
// and then cost tens); draw() scales the small image up to the canvas, smoothed.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracWorkerDecoder = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  class IbracWorkerDecoder {
    constructor(worker, quick, previewScale) {
      this.worker = worker;
      this.quick = quick || null;
      this.previewScale = previewScale || 0;
      this.quickReady = false;   // this stream's header was accepted by `quick`
      this.quickShown = false;   // draw() draws the quick preview
      this.quickCanvas = null;   // the quick preview at its reduced size
      this.quickPreviews = 0;
      this.threads = 0;          // R_I's threads in the worker, once it has loaded its decoder
      this.width = 0;
      this.height = 0;
      this.waiting = new Map();  // token -> {resolve, reject}
      this.nextToken = 1;
      this.shown = null;         // the ImageData that draw() draws
      this.previewImage = null;  // the newest preview, until showPreview()
      this.decoding = 0;         // decodes posted to the worker and not answered yet
      this.predicting = false;   // a predict is in the worker
      this.predictWanted = null; // {view, maxAngle, id}: the newest view to predict when free
      this.predictions = { asked: 0, run: 0, hits: 0, misses: 0, walks: 0, walksRun: 0, ms: [] };
      worker.onmessage = (ev) => this._onWorker(ev.data);
    }

    // A new stream: the size comes from the `stream` message; a refused header fails the
    // stream's first decode, which the page treats as any decoding error.
    setHeader(bytes, msg) {
      this.width = msg.width;
      this.height = msg.height;
      this.shown = null;
      this.previewImage = null;
      this.quickShown = false;
      this.quickReady = false;
      this.predictWanted = null;
      if (this.quick) {
        try {
          this.quick.setHeader(bytes);
          this.quickReady = this.previewScale > 0;
        } catch (e) {
          // The worker refuses the same header and reports it with the first frame.
        }
      }
      const copy = bytes.slice();
      this.worker.postMessage({ type: 'header', bytes: copy.buffer, previewScale: this.quickReady ? this.previewScale : 0 },
                              [copy.buffer]);
      return { width: this.width, height: this.height };
    }

    decode(bytes) {
      const copy = bytes.slice();
      ++this.decoding;
      // The next prediction waits until the page has taken this frame (its answered(id)) and
      // the session has posted the records queued behind it: a task later, not a microtask.
      const done = () => {
        --this.decoding;
        setTimeout(() => this._predictNext(), 0);
      };
      return this._ask({ type: 'decode', bytes: copy.buffer }, [copy.buffer]).then((m) => {
        done();
        // A hidden frame (docs/bitstream.md 3.4) is a reference, never what the canvas shows.
        if (!m.info.hidden) {
          this.shown = this._image(m.rgba);
          this.quickShown = false;
        }
        if (m.info.type === 'P' && this.predictions.asked > 0) {
          if (m.info.predictedWalks > 0) ++this.predictions.hits; else ++this.predictions.misses;
          this.predictions.walks += m.info.predictedWalks;
        }
        if (m.reduced && this.quickReady) this.quick.addQuickReference(m.reduced.slot, m.reduced, m.info.camera);
        return m.info;
      }, (e) => {
        done();
        throw e;
      });
    }

    // R_I ahead for the view of camera request `id` ({azimuth, elevation, distance, target,
    // fov}; maxAngle: the stream message's). Returns nothing; the walk runs when the worker is
    // free, if it is still wanted then.
    predict(view, maxAngle, id) {
      ++this.predictions.asked;
      this.predictWanted = { view: { ...view, target: [...view.target] }, maxAngle, id };
      this._predictNext();
    }

    // A frame answering request `id` has come: a view asked for no later needs no prediction.
    answered(id) {
      if (this.predictWanted && id !== null && this.predictWanted.id <= id) this.predictWanted = null;
    }

    _predictNext() {
      if (this.predicting || this.decoding > 0 || !this.predictWanted) return;
      const w = this.predictWanted;
      this.predictWanted = null;
      this.predicting = true;
      this._ask({ type: 'predict', view: w.view, maxAngle: w.maxAngle }).then((m) => {
        ++this.predictions.run;
        this.predictions.walksRun = m.walksRun;
        if (this.predictions.ms.length < 100000) this.predictions.ms.push(m.ms);
      }, () => {}).then(() => {
        this.predicting = false;
        this._predictNext();
      });
    }

    // R_I's estimate for a camera: the quick preview, made at once (returns nothing; throws
    // when there is no reference yet), or without `quick` made in the worker after whatever it
    // is decoding (resolves once it is ready for showPreview(); rejects with no reference yet).
    preview(camera) {
      if (this.quickReady) {
        const q = this.quick.quickPreview(camera);
        if (!this.quickCanvas) this.quickCanvas = this._smallCanvas(q.width, q.height);
        const c = this.quickCanvas;
        if (c.width !== q.width || c.height !== q.height) {
          c.width = q.width;
          c.height = q.height;
        }
        const img = new ImageData(q.width, q.height);
        img.data.set(q.rgba);
        c.getContext('2d').putImageData(img, 0, 0);
        this.quickShown = true;
        ++this.quickPreviews;
        return undefined;
      }
      return this._ask({ type: 'preview', camera }).then((m) => {
        this.previewImage = this._image(m.rgba);
      });
    }

    showPreview() {
      if (this.previewImage) {
        this.shown = this.previewImage;
        this.quickShown = false;
      }
    }

    // The worker's pixels are put on the canvas as they came (an ImageData over the transferred
    // buffer), not copied into the page's ImageData first: a megabyte a frame at 512x512.
    draw(ctx) {
      if (this.quickShown) {
        ctx.imageSmoothingEnabled = true;
        ctx.imageSmoothingQuality = 'low';
        ctx.drawImage(this.quickCanvas, 0, 0, this.width, this.height);
      } else if (this.shown) {
        ctx.putImageData(this.shown, 0, 0);
      }
    }

    _smallCanvas(w, h) {
      if (typeof OffscreenCanvas !== 'undefined') return new OffscreenCanvas(w, h);
      const c = document.createElement('canvas');
      c.width = w;
      c.height = h;
      return c;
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
      if (m.type === 'ready') {
        this.threads = m.threads;
        return;
      }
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
