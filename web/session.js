// IbracSession: the client half of docs/protocol.md over one WebSocket, with no DOM, so the
// page (app.js) and the node tests run the same code. It pairs each "stream"/"frame"/"slice"
// text message with the binary message that follows it, feeds the decoder, checks the decoded
// frame's hash against the server's, and numbers the requests it sends.
//
// handlers: hello(msg), stream(msg), frame(msg, info), slice(msg, bytes), error(msg),
// close(event); all optional.
// handlers.decoderFor(streamMsg), optional: the decoder for a new stream (web/transport.js
// picks it by the stream's transport); without it every stream goes to `decoder`.
// A decoder's decode(bytes, msg) returns info, or a Promise of it (the video transports decode
// in a Worker): frames are handed on in arrival order either way.
// info = {frame, type, hash, residualPixels, camera, hidden, decodeMs, hashOk, latencyMs, bytes
// (the record), wireBytes (the record and its text header)}. A hidden frame (a reference the
// server rendered in the background, docs/bitstream.md 3.4) comes to frame() with msg.hidden
// true, set from the decoded record: it is not to be shown and answers no request.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracSession = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';
  const now = () => (typeof performance !== 'undefined' ? performance.now() : Date.now());

  class IbracSession {
    constructor(socket, decoder, handlers) {
      this.socket = socket;
      this.decoder = decoder;
      this.handlers = handlers || {};
      this.nextId = 1;
      this.sentAt = new Map();  // request id -> time sent, for latency
      this.pending = null;      // the text message whose binary half is due
      this.hello = null;
      this.stream = null;
      this.frames = 0;
      this.hashMismatches = 0;
      this.bytesIn = 0;
      this.queue = [];   // [text message, binary] pairs not yet decoded
      this.busy = false; // an asynchronous decode is in flight
      this.keyframeRequested = null;  // id of the unanswered keyframe request
      // Protocol 8, section 3.7: hashes that came after their frames, until the frame's decode
      // asks for them, and the decoded frame waiting for its hash. Keyed by the stream and the
      // frame number (every stream numbers its frames from 0), the stream counted as messages
      // arrive: a hash is read on arrival, while the frames before it may still wait to be
      // decoded, its own stream's `stream` message among them.
      this.hashes = new Map();
      this.awaitingHash = null;  // {key, resolve}
      this.streamsArrived = 0;
      socket.binaryType = 'arraybuffer';
      socket.onmessage = (ev) => this._onMessage(ev.data);
      socket.onclose = (ev) => this._call('close', ev);
    }

    _call(name, ...args) {
      const f = this.handlers[name];
      if (f) f(...args);
    }

    _send(obj) {
      obj.id = this.nextId++;
      this.sentAt.set(obj.id, now());
      this.socket.send(JSON.stringify(obj));
      return obj.id;
    }

    sendCamera(view) {
      return this._send({ type: 'camera', azimuth: view.azimuth, elevation: view.elevation,
                          distance: view.distance, target: view.target, fov: view.fov });
    }
    sendTolerance(value) { return this._send({ type: 'tolerance', value }); }
    // Video transports: a new stream at this constant quality (the codec's CRF scale).
    sendQuality(crf) { return this._send({ type: 'quality', crf }); }
    sendScene(name) { return this._send({ type: 'scene', name }); }
    sendReset() { return this._send({ type: 'reset' }); }
    // Volume scenes: the slice of this orientation ('axial', 'coronal', 'sagittal') at this
    // position; answered by a 'slice' message and its values (docs/protocol.md 4.5).
    sendSlice(orientation, position) { return this._send({ type: 'slice', orientation, position }); }
    // A new stream with this clip ({box, plane}, docs/protocol.md 4.4).
    sendClip(clip) { return this._send({ type: 'clip', box: clip.box, plane: clip.plane }); }
    // Volume scenes: a new stream with this transfer function ({points, gradient, name}).
    sendTransferFunction(tf) {
      return this._send({ type: 'transfer_function', points: tf.points, gradient: tf.gradient, name: tf.name });
    }
    // Video transports: the next frame is a key frame (after a decoding error). Asked once: until
    // the frame that answers it has arrived, further calls send nothing.
    requestKeyframe() {
      if (this.keyframeRequested === null) this.keyframeRequested = this._send({ type: 'keyframe' });
      return this.keyframeRequested;
    }
    // Raw text, for tests of the server's input handling.
    sendRaw(text) { this.socket.send(text); }

    close() { this.socket.close(1000, 'bye'); }

    // `decoderStatus`: the decoder's status name when the decoder failed (web/decoder.js).
    _protocolError(message, decoderStatus) {
      this._call('error', { type: 'error', id: null, message: 'client: ' + message, local: true,
                            decoderStatus: decoderStatus || null });
    }

    _onMessage(data) {
      if (typeof data === 'string') {
        this.bytesIn += data.length;
        let msg;
        try {
          msg = JSON.parse(data);
        } catch (e) {
          return this._protocolError('server sent malformed JSON');
        }
        if (this.pending) this._protocolError('text message where a binary one was due');
        this.pending = null;
        switch (msg.type) {
          case 'hello': this.hello = msg; return this._call('hello', msg);
          case 'stream': case 'frame': case 'slice': msg.textBytes = data.length; this.pending = msg; return;
          case 'error': return this._call('error', msg);
          default: return;  // unknown types are for newer clients (section 3)
        }
      }
      const arrivedAt = now();  // the binary message at the page (a latency's stages)
      let bytes = new Uint8Array(data);
      this.bytesIn += bytes.length;
      let msg = this.pending;
      this.pending = null;
      if (!msg && this.hello && this.hello.frame_header === 'binary' && bytes.length >= 2 &&
          bytes[1] === KIND_HASH) {
        // Section 3.7: a frame's hash, after the frame. Not queued: the frame's decode may be
        // waiting for it.
        const hm = IbracSession.parseHashMessage(bytes);
        if (hm.error) return this._protocolError('hash message: ' + hm.error, 'corrupt');
        return this._onHash(this.streamsArrived + ':' + hm.frame, hm.hash);
      }
      if (!msg && this.hello && this.hello.frame_header === 'binary') {
        // Section 3.5: a frame in one binary message, its header first.
        const f = IbracSession.parseFrameHeader(bytes, this.stream || this.hello);
        // A frame lost: the page recovers as after a decoding error (app.js onError).
        if (f.error) return this._protocolError('frame header: ' + f.error, 'corrupt');
        msg = f.msg;
        bytes = f.records;
      }
      if (!msg) return this._protocolError('binary message without its text header');
      // A slice (protocol 5) is not part of the decoded stream: handed on as it arrives.
      if (msg.type === 'slice') return this._call('slice', msg, bytes);
      if (msg.type === 'stream') ++this.streamsArrived;
      msg.streamSeq = this.streamsArrived;
      msg.arrivedAt = arrivedAt;
      // While an asynchronous decode is in flight, later messages wait for it (arrival order).
      this.queue.push([msg, bytes]);
      if (!this.busy) this._drain();
    }

    _drain() {
      while (this.queue.length) {
        const [msg, bytes] = this.queue.shift();
        const wait = this._onPair(msg, bytes);
        if (wait) {
          this.busy = true;
          wait.then(() => { this.busy = false; this._drain(); });
          return;
        }
      }
    }

    // Returns a Promise only when the decode is asynchronous.
    _onPair(msg, bytes) {
      try {
        if (msg.type === 'stream') {
          if (this.handlers.decoderFor) this.decoder = this.handlers.decoderFor(msg);
          this.decoder.setHeader(bytes, msg);
          this.stream = msg;
          return this._call('stream', msg);
        }
        if (this.keyframeRequested !== null && msg.id !== null && msg.id >= this.keyframeRequested)
          this.keyframeRequested = null;  // answered (if it fails to decode, ask again)
        const t0 = now();
        const result = this.decoder.decode(bytes, msg);
        if (result && typeof result.then === 'function') {
          return result.then((info) => this._onDecoded(msg, bytes, info, t0),
                             (e) => this._protocolError('decoder: ' + e.message, e.status || 'unknown'))
            .catch((e) => this._protocolError('page: ' + e.message));
        }
        return this._onDecoded(msg, bytes, result, t0);
      } catch (e) {
        this._protocolError('decoder: ' + e.message, e.status || 'unknown');
      }
      return undefined;
    }

    // A frame whose header said its hash follows (section 3.7) waits for it here: a Promise,
    // which keeps the frames after it in order, until _onHash brings it.
    _onDecoded(msg, bytes, info, t0) {
      if (msg.hashFollows) {
        const key = msg.streamSeq + ':' + msg.frame;
        const hash = this.hashes.get(key);
        if (hash === undefined) {
          return new Promise((resolve) => {
            this.awaitingHash = { key, resolve: (h) => { msg.hash = h; resolve(); } };
          }).then(() => this._checked(msg, bytes, info, t0));
        }
        this.hashes.delete(key);
        msg.hash = hash;
      }
      return this._checked(msg, bytes, info, t0);
    }

    _onHash(key, hash) {
      const w = this.awaitingHash;
      if (w && w.key === key) {
        this.awaitingHash = null;
        return w.resolve(hash);
      }
      // Its frame is still waiting to be decoded (or never decodes: a lost frame). The newest
      // few: the frames ahead of a hash in the queue are few (the server sends the next frame
      // only once this one and its hash are in the socket).
      this.hashes.set(key, hash);
      if (this.hashes.size > 16) this.hashes.delete(this.hashes.keys().next().value);
    }

    _checked(msg, bytes, info, t0) {
      if (info.decodeMs === undefined) info.decodeMs = now() - t0;
      info.receivedAt = t0;  // the message handed to the decoder (for the stages of a latency)
      info.bytes = bytes.length;
      info.wireBytes = bytes.length + msg.textBytes;
      info.hashOk = info.hash === msg.hash;
      if (!info.hashOk) ++this.hashMismatches;
      info.latencyMs = null;
      // A hidden frame (docs/bitstream.md 3.4: its record says so, whatever the message says):
      // a reference for the frames after it, which the decoder keeps and nothing shows. It
      // answers no request; the handler gets it for its bytes and hash, as msg.hidden.
      msg.hidden = !!info.hidden;
      if (info.hidden) return this._call('frame', msg, info);
      ++this.frames;
      if (msg.id !== null && this.sentAt.has(msg.id)) {
        info.latencyMs = now() - this.sentAt.get(msg.id);
        // Requests up to this id are answered or superseded.
        for (const id of this.sentAt.keys()) if (id <= msg.id) this.sentAt.delete(id);
      }
      this._call('frame', msg, info);
    }
  }

  const KINDS = ['derived', 'exact', 'video'];
  const KIND_HASH = 3;  // section 3.7: a hash message, not a frame
  // bit 4: reserved (version 6's hidden); bit 5: the hash follows (section 3.7)
  const FLAG_P = 1, FLAG_KEY = 2, FLAG_ID = 4, FLAG_EYE = 8, FLAG_HASH_FOLLOWS = 32;
  const HEADER_BYTES = 112, EYE_BYTES = 24, HASH_MESSAGE_BYTES = 16;
  const hex32 = (v) => v.toString(16).padStart(8, '0');

  // docs/protocol.md section 3.7: a hash message ({frame, hash}), or {error}.
  IbracSession.parseHashMessage = function (bytes) {
    if (bytes.length < HASH_MESSAGE_BYTES || bytes[0] < HASH_MESSAGE_BYTES || bytes[0] > bytes.length)
      return { error: 'hash message of ' + bytes.length + ' bytes, header size ' + bytes[0] };
    const d = new DataView(bytes.buffer, bytes.byteOffset, bytes.length);
    return { frame: d.getUint32(4, true), hash: hex32(d.getUint32(12, true)) + hex32(d.getUint32(8, true)) };
  };
  const ms = (v) => Math.round(v * 1000) / 1000;  // the JSON message's decimals
  const fraction = (v) => Math.round(v * 1e6) / 1e6;

  // docs/protocol.md section 3.5: the binary frame header at the start of `bytes`, as the
  // `frame` text message it replaces ({msg, records}), or {error}. `size`: the stream's (or
  // the hello's) width and height, for bpp and residual_fraction.
  IbracSession.parseFrameHeader = function (bytes, size) {
    if (bytes.length < HEADER_BYTES) return { error: 'frame message of ' + bytes.length + ' bytes, shorter than its header' };
    const d = new DataView(bytes.buffer, bytes.byteOffset, bytes.length);
    const headerBytes = d.getUint8(0), kind = d.getUint8(1), flags = d.getUint8(2);
    const hasEye = (flags & FLAG_EYE) !== 0;
    if (headerBytes < HEADER_BYTES + (hasEye ? EYE_BYTES : 0) || headerBytes > bytes.length)
      return { error: 'frame header size ' + headerBytes + ' does not fit its ' + bytes.length + '-byte message' };
    if (kind >= KINDS.length) return { error: 'frame header kind ' + kind + ' is unknown' };
    const hex = hex32;
    const pixels = size.width * size.height;
    const residualPixels = d.getUint32(24, true);
    const records = bytes.subarray(headerBytes);
    const msg = {
      type: 'frame',
      id: flags & FLAG_ID ? d.getFloat64(8, true) : null,
      frame: d.getUint32(4, true),
      frame_type: flags & FLAG_P ? 'P' : 'I',
      kind: KINDS[kind],
      bytes: records.length,
      bpp: fraction(8 * records.length / pixels),
      residual_fraction: fraction(residualPixels / pixels),
      residual_pixels: residualPixels,
      rendered_fraction: fraction(d.getFloat32(32, true)),
      encode_ms: ms(d.getFloat32(36, true)),
      ri_ms: ms(d.getFloat32(40, true)),
      rm_ms: ms(d.getFloat32(44, true)),
      entropy_ms: ms(d.getFloat32(48, true)),
      hash: hex(d.getUint32(20, true)) + hex(d.getUint32(16, true)),
      view: { azimuth: d.getFloat64(56, true), elevation: d.getFloat64(64, true),
              distance: d.getFloat64(72, true),
              target: [d.getFloat64(88, true), d.getFloat64(96, true), d.getFloat64(104, true)],
              fov: d.getFloat64(80, true) },
      textBytes: headerBytes,  // what the header costs on the wire (info.wireBytes)
    };
    if (msg.kind === 'video') {
      msg.key = (flags & FLAG_KEY) !== 0;
      msg.depth_bytes = d.getUint32(28, true);
      msg.video_encode_ms = ms(d.getFloat32(52, true));
    }
    // Section 3.7: the hash field is 0, the hash comes in its own message after the frame.
    if (flags & FLAG_HASH_FOLLOWS) {
      msg.hash = null;
      msg.hashFollows = true;
    }
    if (hasEye) msg.eye = [d.getFloat64(112, true), d.getFloat64(120, true), d.getFloat64(128, true)];
    return { msg, records };
  };

  // Opens `url` and resolves with an IbracSession once the server's hello has arrived.
  IbracSession.connect = function (WebSocketImpl, url, decoder, handlers) {
    return new Promise((resolve, reject) => {
      const socket = new WebSocketImpl(url);
      let settled = false;
      const h = Object.assign({}, handlers);
      const userHello = h.hello, userClose = h.close;
      h.hello = (msg) => {
        if (userHello) userHello(msg);
        if (!settled) { settled = true; resolve(session); }
      };
      h.close = (ev) => {
        if (!settled) { settled = true; reject(new Error('closed before hello: ' + ev.code)); }
        if (userClose) userClose(ev);
      };
      const session = new IbracSession(socket, decoder, h);
      socket.onerror = () => { if (!settled) { settled = true; reject(new Error('WebSocket error')); } };
    });
  };

  return IbracSession;
});
