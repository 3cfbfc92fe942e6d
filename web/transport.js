// IbracTransport: the one place where the page decides how frames travel (docs/protocol.md
// section 2.1). Before connecting it asks WebCodecs which of AV1, VP9 and H.264 this browser
// decodes and names them, in that order, in the WebSocket's request; the server picks the first
// it allows, or the IBRAC stream. When a stream starts, sourceFor() hands the session the
// decoder for that stream's transport. The rest of the page does not care which one runs: both
// decoders have setHeader(), decode(), preview(camera) and draw(ctx, imageData).
//
// A page address with ?transport=ibrac (or av1, vp9, h264) narrows the offer to that one.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracTransport = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  // What isConfigSupported is asked; the stream message names the exact string of the stream.
  const VIDEO_CODECS = [
    { name: 'av1', codec: 'av01.0.04M.08' },
    { name: 'vp9', codec: 'vp09.00.10.08' },
    { name: 'h264', codec: 'avc1.42001f' },
  ];

  // The names of the video codecs this browser decodes, in order of preference. `only`: a
  // transport name the user asked for ('ibrac': none).
  async function decodableCodecs(VideoDecoderImpl, only) {
    if (only === 'ibrac' || !VideoDecoderImpl || typeof Worker === 'undefined') return [];
    const out = [];
    for (const c of VIDEO_CODECS) {
      if (only && only !== c.name) continue;
      try {
        const r = await VideoDecoderImpl.isConfigSupported({ codec: c.codec, codedWidth: 512, codedHeight: 512 });
        if (r && r.supported) out.push(c.name);
      } catch (e) {
        // Not supported here.
      }
    }
    return out;
  }

  // The WebSocket address for a page at `location`, offering `decoders`; a client that offers
  // none gets the IBRAC stream. It asks for binary frame headers (protocol.md 3.5), which a
  // server of protocol 3 or older ignores: session.js reads either kind, as hello says.
  // The page's access token (`?token=` in its address, docs/security.md) goes along.
  function webSocketUrl(location, decoders) {
    const base = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws';
    const query = [];
    if (decoders.length) query.push('decoders=' + decoders.join(','));
    // Frames with a binary header (protocol.md 3.5): a third of a small frame's bytes saved.
    query.push('frame_header=binary');
    // Each frame's hash after the frame (protocol.md 3.7): the server sends the frame before
    // it checks it, and the page compares the hash when it comes.
    query.push('frame_hash=after');
    const token = new URLSearchParams(location.search || '').get('token');
    if (token) query.push('token=' + encodeURIComponent(token));
    return base + '?' + query.join('&');
  }

  function isVideo(stream) {
    return !!stream && stream.transport !== undefined && stream.transport !== 'ibrac';
  }

  // The decoder for a new stream. env = {wasm: the IbracFrameDecoder, video(): the
  // IbracVideoSource, created on first use}.
  function sourceFor(stream, env) {
    return isVideo(stream) ? env.video() : env.wasm;
  }

  // After a decoding error: a video stream needs only a key frame (the session asks once until
  // it is answered); the IBRAC stream starts over with `reset`, whose id is returned so that
  // the page waits for the new stream.
  function recover(session) {
    if (isVideo(session.stream)) {
      session.requestKeyframe();
      return null;
    }
    return session.sendReset();
  }

  return { VIDEO_CODECS, decodableCodecs, webSocketUrl, isVideo, sourceFor, recover };
});
