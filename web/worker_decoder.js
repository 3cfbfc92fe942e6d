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
// (answered(id)); the second reference's walk is a step of its own, run only while it likely
// ends before the frame's record (see predict). `predictions` counts what was asked, run, and
// the P-frames that found their walks kept (hits) or not (misses); `walks` the kept walks the
// frames used, `walksRun` the walks the predictions ran (one or two a view: Decoder::predict),
// `seconds` the views whose second step ran.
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
  // The worker's times come as timeOrigin + now (decoder_worker.js): on this context's clock.
  const timeOrigin = () => performance.timeOrigin;
  // predict()'s first step: a max_angle within which no second reference lies (a reference
  // this near the view would be walked too: the same bits either way). <= 0 would mean no limit.
  const kNearestOnly = 1e-9;
  const kArrivals = 8;
  const median = (v) => {
    const s = [...v].sort((a, b) => a - b);
    const m = s.length >> 1;
    return s.length % 2 ? s[m] : 0.5 * (s[m - 1] + s[m]);
  };

  class IbracWorkerDecoder {
    // options: {secondAhead: 'auto' | 'always' | 'never'} (predict()), now (the clock, for tests).
    constructor(worker, quick, previewScale, options) {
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
      this.predictWanted = null; // {view, maxAngle, id, askedAt, step}: the next walk ahead when free
      this.secondAhead = (options && options.secondAhead) || 'auto';  // predict()'s second step
      this.now = (options && options.now) || (() => performance.now());  // a test's clock
      this.answeredId = 0;       // the newest request a frame has answered (answered())
      this.lastAsked = null;     // the newest view predicted, until its record comes
      this.arrivals = [];        // ms from request to record, the last kArrivals P-frames
      // seconds: the views whose second step ran; log: every step (bench/web_latency.js).
      this.predictions = { asked: 0, run: 0, seconds: 0, hits: 0, misses: 0, walks: 0, walksRun: 0, ms: [], log: [] };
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

    decode(bytes, msg) {
      this._recordArrived(msg);
      const copy = bytes.slice();
      ++this.decoding;
      // A latency's stages (bench/web_latency.js --steps-json): when the record went to the
      // worker, whether a walk ahead held the worker then, when its answer came.
      const posted = this.now(), behindPredict = this.predicting;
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
        m.info.worker = { posted, behindPredict, started: m.info.workerStartedAt - timeOrigin(), replied: this.now() };
        return m.info;
      }, (e) => {
        done();
        throw e;
      });
    }

    // R_I ahead for the view of camera request `id` ({azimuth, elevation, distance, target,
    // fov}; maxAngle: the stream message's). Returns nothing; the walk runs when the worker is
    // free, if it is still wanted then.
    //
    // In two steps (docs/results.md, "The IBRAC transport's P-frame tail"): first the nearest
    // reference alone (a max_angle no second reference lies within), then, as a second message,
    // the view with its own max_angle, which walks the second reference when Decoder::predict's
    // rule wants it (the first is kept and not walked again). The second step runs only while
    // it pays: the frame still unanswered, no record in the worker, and the walk likely over
    // before the frame's record comes (time since the request + the first walk's time, against
    // the median of the last kArrivals P-frames' records after their requests). A walk cannot be
    // stopped once the worker runs it, and a second walk that outlasts the server's frame holds
    // that frame's decode behind it; when the record names the second, its decode walks it.
    // secondAhead: 'auto' (that rule), 'always' (both steps whenever the first ends with the
    // view still wanted, the page's behaviour before) or 'never' (the first step only).
    predict(view, maxAngle, id) {
      ++this.predictions.asked;
      this.predictWanted = { view: { ...view, target: [...view.target] }, maxAngle, id, askedAt: this.now(), step: 1 };
      this._predictNext();
    }

    // A frame answering request `id` has come: a view asked for no later needs no prediction.
    answered(id) {
      if (id === null) return;
      this.answeredId = Math.max(this.answeredId, id);
      if (this.predictWanted && this.predictWanted.id <= id) this.predictWanted = null;
    }

    // The P-frame record answering the newest predicted view: how long after its request it
    // came (the second step's estimate of when a record comes).
    _recordArrived(msg) {
      const w = this.lastAsked;
      if (!msg || msg.frame_type !== 'P' || !w || msg.id !== w.id) return;
      this.lastAsked = null;
      this.arrivals.push((msg.arrivedAt !== undefined ? msg.arrivedAt : this.now()) - w.askedAt);
      if (this.arrivals.length > kArrivals) this.arrivals.shift();
    }

    // Whether the second step of view `w` runs now, its first walk having taken `firstMs`.
    _secondPays(w, firstMs) {
      if (this.secondAhead === 'never' || this.decoding > 0 || w.id <= this.answeredId) return false;
      if (this.secondAhead === 'always' || this.arrivals.length === 0) return true;
      return this.now() - w.askedAt + firstMs <= median(this.arrivals);
    }

    _predictNext() {
      if (this.predicting || this.decoding > 0 || !this.predictWanted) return;
      const w = this.predictWanted;
      this.predictWanted = null;
      this.predicting = true;
      if (w.step === 1) this.lastAsked = w;
      const posted = this.now();
      const maxAngle = w.step === 1 ? kNearestOnly : w.maxAngle;
      this._ask({ type: 'predict', view: w.view, maxAngle }).then((m) => {
        const walks = m.walksRun - this.predictions.walksRun;
        this.predictions.walksRun = m.walksRun;
        if (w.step === 1) ++this.predictions.run;
        if (w.step === 2) ++this.predictions.seconds;
        if (this.predictions.log.length < 100000) {
          // One figure a view: its steps' times summed.
          if (w.step === 1) this.predictions.ms.push(m.ms); else this.predictions.ms[this.predictions.ms.length - 1] += m.ms;
          this.predictions.log.push({ id: w.id, step: w.step, posted, started: m.startedAt - timeOrigin(), ms: m.ms,
                                      replied: this.now(), walks });
        }
        // The second step, unless a newer view is wanted (it goes first) or it does not pay.
        if (w.step === 1 && !this.predictWanted && this._secondPays(w, m.ms)) this.predictWanted = { ...w, step: 2 };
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
