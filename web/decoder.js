// IbracFrameDecoder: the project's C++ decoder, compiled to WebAssembly (web/wasm/wasm_api.cpp),
// behind a small JavaScript class. Works in the browser (after ibrac_decoder.js is loaded, which
// defines the IbracDecoder factory) and in node (the tests pass the factory and wasmBinary).
//
// Errors from the decoder (a damaged record, a missing reference) throw an Error carrying the
// decoder's one-line message, its StatusCode number in `.code` and the code's name in `.status`
// ("corrupt", "not_found", ...: base/status.h); `decoder.codes` maps each name to its number.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracFrameDecoder = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';
  const TYPES = { 1: 'I', 2: 'P' };

  class IbracFrameDecoder {
    // `moduleFactory`: the emscripten factory (global IbracDecoder in the browser).
    // `moduleOptions`: e.g. {wasmBinary} under node, {locateFile} in the browser.
    static async create(moduleFactory, moduleOptions) {
      const m = await moduleFactory(moduleOptions || {});
      return new IbracFrameDecoder(m);
    }

    constructor(module) {
      this.m = module;
      this.h = module._ibrac_create();
      this.width = 0;
      this.height = 0;
      // The status codes as the WebAssembly module names them: {ok: 0, invalid_argument: 1, ...}.
      this.codes = {};
      this.codeNames = [];
      for (let c = 0; ; ++c) {
        const name = module.UTF8ToString(module._ibrac_status_code_name(c));
        if (!name) break;
        this.codes[name] = c;
        this.codeNames.push(name);
      }
    }

    destroy() {
      if (this.h) this.m._ibrac_destroy(this.h);
      this.h = 0;
    }

    // R_I on `threads` threads (the module with WebAssembly threads, ibrac_decoder_mt.js, started
    // with at least threads - 1 `ibracWorkers`; the plain module stays on one). Drops the stream:
    // call it before setHeader. Returns the number of threads R_I uses.
    setThreads(threads) {
      return this.m._ibrac_set_threads(this.h, threads);
    }

    // WebAssembly memory as bytes, looked up at every use: growing the memory replaces its
    // buffer, and with threads the growth may happen on another thread, which leaves this
    // thread's Module.HEAPU8 over the old, shorter buffer.
    _heap() {
      const mem = this.m.wasmMemory;
      if (mem && this.m.HEAPU8.buffer !== mem.buffer) return new Uint8Array(mem.buffer);
      return this.m.HEAPU8;
    }

    _copyIn(bytes) {
      const p = this.m._ibrac_input(this.h, bytes.length);
      if (!p) throw this._error(this.codes.limit, 'message too large');
      this._heap().set(bytes, p);
    }

    _error(code, message) {
      const e = new Error(message || this.m.UTF8ToString(this.m._ibrac_error(this.h)));
      e.code = code;
      e.status = this.codeNames[code] || 'unknown';
      return e;
    }

    // A sequence header (80 bytes): starts a new stream, drops all references.
    setHeader(bytes) {
      this._copyIn(bytes);
      const rc = this.m._ibrac_set_header(this.h, bytes.length);
      if (rc !== 0) throw this._error(rc);
      this.width = this.m._ibrac_width(this.h);
      this.height = this.m._ibrac_height(this.h);
      return { width: this.width, height: this.height, tolerance: this.m._ibrac_tolerance(this.h) };
    }

    // One frame record. Returns what the frame is; its pixels are in rgba() until the next call.
    decode(bytes) {
      this._copyIn(bytes);
      const rc = this.m._ibrac_decode(this.h, bytes.length);
      if (rc !== 0) throw this._error(rc);
      return {
        frame: this.m._ibrac_frame_number(this.h),
        type: TYPES[this.m._ibrac_frame_type(this.h)] || '?',
        hash: this.m.UTF8ToString(this.m._ibrac_frame_hash(this.h)),
        residualPixels: this.m._ibrac_residual_pixels(this.h),
        hidden: this.m._ibrac_frame_hidden(this.h) !== 0,
        storedSlot: this.m._ibrac_frame_stored_slot(this.h),  // -1: kept as no reference
        camera: this.camera(),
        // P-frames: how many of its references' walks predict() had run (0: walked here).
        predictedWalks: this.m._ibrac_frame_predicted_walks(this.h),
      };
    }

    // Issue 10: R_I now for an orbit view {azimuth, elevation, distance, target, fov}, against
    // the references the server will most likely name (Decoder::predict; `maxAngle` is the
    // stream message's max_angle), so that the frame for it decodes without walking them when it
    // comes. The camera is the server's, bit for bit (src/base/orbit_view.h).
    predict(view, maxAngle) {
      const t = view.target;
      const rc = this.m._ibrac_predict(this.h, view.azimuth, view.elevation, view.distance, t[0], t[1], t[2],
                                       view.fov, maxAngle || 0);
      if (rc !== 0) throw this._error(rc);
    }

    // The walks predict() has run so far (each reference it walked for a view counts one).
    walksRunAhead() {
      return this.m._ibrac_walks_run_ahead(this.h);
    }

    // predict() for a camera {position, right, up, forward, focal} of the stream's size.
    predictCamera(cam, maxAngle) {
      const p = cam.position, r = cam.right, u = cam.up, f = cam.forward;
      const rc = this.m._ibrac_predict_camera(this.h, p[0], p[1], p[2], r[0], r[1], r[2], u[0], u[1], u[2],
                                              f[0], f[1], f[2], cam.focal, maxAngle || 0);
      if (rc !== 0) throw this._error(rc);
    }

    // The server's camera of an orbit view at a size, bit for bit (src/base/orbit_view.h).
    orbitCamera(view, width, height) {
      const t = view.target;
      const rc = this.m._ibrac_orbit_camera(this.h, view.azimuth, view.elevation, view.distance, t[0], t[1], t[2],
                                            view.fov, width, height);
      if (rc !== 0) throw this._error(rc);
      return { width, height, ...this._camera(this.m._ibrac_view_camera) };
    }

    // A camera {position, right, up, forward, focal} read number by number with `get`
    // (_ibrac_frame_camera or _ibrac_view_camera: 0-2 position, ..., 12 focal).
    _camera(get) {
      const c = [];
      for (let i = 0; i < 13; ++i) c.push(get(this.h, i));
      return { position: c.slice(0, 3), right: c.slice(3, 6), up: c.slice(6, 9),
               forward: c.slice(9, 12), focal: c[12] };
    }

    // The exact camera of the last decoded frame, as base/camera.h has it.
    camera() {
      return this._camera(this.m._ibrac_frame_camera);
    }

    // R_I's immediate estimate for a camera {position, right, up, forward, focal}.
    preview(cam) {
      const p = cam.position, r = cam.right, u = cam.up, f = cam.forward;
      const rc = this.m._ibrac_preview(this.h, p[0], p[1], p[2], r[0], r[1], r[2], u[0], u[1], u[2],
                                       f[0], f[1], f[2], cam.focal);
      if (rc !== 0) throw this._error(rc);
    }

    // ---- quick previews (src/decoder/quick_preview.h) --------------------------------------

    // The reference in `slot` reduced `scale` times, as copies: {width, height, scale, rgb
    // (packed RGB), codes (Uint16Array of depth codes)}; what addQuickReference() takes.
    reduced(slot, scale) {
      const rc = this.m._ibrac_reduce(this.h, slot, scale);
      if (rc !== 0) throw this._error(rc);
      const w = this.m._ibrac_reduced_width(this.h), h = this.m._ibrac_reduced_height(this.h);
      const rgbAt = this.m._ibrac_reduced_rgb(this.h), codesAt = this.m._ibrac_reduced_codes(this.h);
      const codes = new Uint16Array(w * h);
      codes.set(new Uint16Array(this._heap().buffer, codesAt, w * h));
      return { width: w, height: h, scale, rgb: this._heap().slice(rgbAt, rgbAt + w * h * 3), codes };
    }

    // A reduced reference (from reduced(), maybe another decoder's) held in `slot` for
    // quickPreview(); `camera` is its full-size camera (the frame's).
    addQuickReference(slot, reduced, camera) {
      const n = reduced.width * reduced.height;
      const bytes = new Uint8Array(n * 5);
      bytes.set(reduced.rgb, 0);
      bytes.set(new Uint8Array(reduced.codes.buffer, reduced.codes.byteOffset, n * 2), n * 3);
      this._copyIn(bytes);
      const p = camera.position, r = camera.right, u = camera.up, f = camera.forward;
      const rc = this.m._ibrac_quick_reference(this.h, slot, reduced.scale, bytes.length, p[0], p[1], p[2],
                                               r[0], r[1], r[2], u[0], u[1], u[2], f[0], f[1], f[2], camera.focal);
      if (rc !== 0) throw this._error(rc);
    }

    // The quick preview of a camera from the nearest quick reference: {width, height, rgba}, the
    // reduced image (rgba a view into wasm memory, valid until the next call).
    quickPreview(cam) {
      const p = cam.position, r = cam.right, u = cam.up, f = cam.forward;
      const rc = this.m._ibrac_quick_preview(this.h, p[0], p[1], p[2], r[0], r[1], r[2], u[0], u[1], u[2],
                                             f[0], f[1], f[2], cam.focal);
      if (rc !== 0) throw this._error(rc);
      const w = this.m._ibrac_quick_width(this.h), h = this.m._ibrac_quick_height(this.h);
      return { width: w, height: h, rgba: new Uint8ClampedArray(this._heap().buffer, this.m._ibrac_rgba(this.h), w * h * 4) };
    }

    // RGBA pixels of the last decode or preview: a view into wasm memory, valid until the next
    // call on this decoder.
    rgba() {
      const n = this.width * this.height * 4;
      return new Uint8ClampedArray(this._heap().buffer, this.m._ibrac_rgba(this.h), n);
    }

    // The page's face of a decoder (web/transport.js): put the last decode or preview on a 2D
    // canvas through `imageData` (the stream's size).
    draw(ctx, imageData) {
      imageData.data.set(this.rgba());
      ctx.putImageData(imageData, 0, 0);
    }

    // ---- the video transports (docs/video-stream.md; web/video_source.js) ----------------

    // A video stream's sequence header ("IBRV"); `tolerance`: R_I's for previews.
    setVideoHeader(bytes, tolerance) {
      this._copyIn(bytes);
      const rc = this.m._ibrac_video_set_header(this.h, bytes.length, tolerance || 0.05);
      if (rc !== 0) throw this._error(rc);
      this.width = this.m._ibrac_width(this.h);
      this.height = this.m._ibrac_height(this.h);
      return { width: this.width, height: this.height };
    }

    // One binary message of a video stream: its records checked and taken apart. An `exact`
    // frame is decoded (rgba(), its hash); a `video` record's packet is returned as a copy.
    videoMessage(bytes) {
      this._copyIn(bytes);
      const rc = this.m._ibrac_video_message(this.h, bytes.length);
      if (rc !== 0) throw this._error(rc);
      const exact = this.m._ibrac_video_kind(this.h) === 1;
      const r = {
        kind: exact ? 'exact' : 'video',
        frame: this.m._ibrac_frame_number(this.h),
        // A `video` record carries no camera (video-stream.md 4.1); an exact frame's is exact.
        camera: exact ? this.camera() : null,
        key: this.m._ibrac_video_key(this.h) !== 0,
        hasDepth: this.m._ibrac_video_has_depth(this.h) !== 0,
      };
      if (exact) {
        r.hash = this.m.UTF8ToString(this.m._ibrac_frame_hash(this.h));
      } else {
        const p = this.m._ibrac_video_payload(this.h), n = this.m._ibrac_video_payload_size(this.h);
        r.payload = this._heap().slice(p, p + n);
      }
      return r;
    }

    // The RGBA of the decoded picture of `frame`, whose message carried a preview depth: with
    // that depth it becomes the preview reference.
    videoPicture(frame, rgba) {
      this._copyIn(rgba);
      const rc = this.m._ibrac_video_picture(this.h, frame, rgba.length);
      if (rc !== 0) throw this._error(rc);
    }
  }

  return IbracFrameDecoder;
});
