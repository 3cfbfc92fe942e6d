// The ibrac page: input (mouse, wheel, touch, keys) turns the orbit view; every animation frame
// the newest view goes to the server, and R_I's preview for it is drawn at once; the exact
// derived frame replaces it when it arrives (docs/protocol.md section 6). The panel shows the
// live numbers. Protocol and decoding live in session.js and decoder.js; how frames travel
// (the IBRAC stream or a video codec) is chosen in transport.js alone.
//
// window.ibrac exposes a small read-only view of the page for the end-to-end tests and the
// benchmark (tests/web/, bench/web_latency.js).
(function () {
  'use strict';
  const $ = (id) => document.getElementById(id);
  const Orbit = IbracOrbit;
  const canvas = $('view');
  const ctx = canvas.getContext('2d', { alpha: false });
  const plot = $('plot');
  const stats = new IbracStats(10000, 2000);
  const TOL_MIN = 0.001, TOL_MAX = 0.5;

  const st = {
    decoder: null,        // the WebAssembly decoder (the IBRAC transport)
    video: null,          // the video transports' decoder, made on first use
    decodable: [],        // video codecs this browser decodes (transport.js)
    session: null,
    stream: null,         // the current "stream" message
    view: null,           // what the user is looking at now
    sentView: null,       // the view of the last camera message
    lastSentId: 0,        // id of the newest message the drawn frame must answer
    awaitStreamId: null,  // a scene switch or reset is on its way: no cameras until it starts
    drawn: 'none',        // 'preview' | 'exact'
    drawnView: null,
    imageData: null,
    pointers: new Map(),
    log: [],              // per decoded frame, for tests
    waiters: [],          // requestView() promises
    blits: 0,             // draws on the canvas so far
    picture: null,        // a video frame drawn before its hash came: {msg, blits, at}
    lastFrame: null,
    reconnectMs: 500,
    lastPanel: 0,
    previews: 0,
    frameSeq: 0,          // server frames drawn: a preview asked for before one is stale
    previewBusy: null,    // the decoder whose preview is being made (a Worker's)
    previewWanted: null,  // the newest view to preview once it is done
    previewWantedAt: null,  // when the first view still waiting for a preview was asked for
    previewMs: [],        // for each preview drawn: ms from the view's change to the canvas
    ibrac: null,          // the IBRAC transport's decoder in a Worker (IbracWorkerDecoder)
    predict: true,        // the Worker runs R_I for each view sent while the server renders it
    pace: true,           // one camera request in flight (?pace=0: a request per changed view)
    lastSentAt: 0,        // performance.now() when the last camera request went
    answeredId: 0,        // the newest request id a shown frame (or an error) has answered
    paceOverdue: 0,       // paced requests sent with the one before still unanswered (after 1 s)
    errors: [],           // decoding errors the page recovered from
    quality: null,        // video transports: {max} of the CRF slider
    camera: null,         // the drawn frame's camera as the command line takes it
    copied: null,         // the text the copy button put on the clipboard
    tf: null,             // volume scenes: {scene, original (the stream's first function), presets}
    tfPending: null,      // a transfer_function message due on the next animation frame
    clipScene: null,      // the scene whose clip the Clipping card shows
    clipValues: null,     // the card's values (clip_controls.js)
    clipPending: null,    // a clip message due on the next animation frame
    slicePending: {},     // orientation -> slice position to ask for on the next animation frame
  };

  // ---- drawing -------------------------------------------------------------------------

  function ensureSize(w, h) {
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    if (!st.imageData || st.imageData.width !== w || st.imageData.height !== h)
      st.imageData = new ImageData(w, h);
  }

  // The decoder of the current stream: the WebAssembly decoder or the video source.
  const source = () => (st.session && st.session.decoder) || st.decoder;

  function blit() {
    source().draw(ctx, st.imageData);
    ++st.blits;
  }

  // What is on the canvas: 'preview' (the page's own R_I estimate), 'video' (a frame through
  // the video codec), 'exact' (a lossless full render) or 'derived' (an IBRAC P-frame, exactly
  // the server's).
  const BADGE_TITLES = {
    preview: 'The page\'s own estimate for the new view, until the server\'s frame arrives',
    video: 'The server\'s frame, through the video codec',
    exact: 'The exact full render, lossless',
    derived: 'The server\'s IBRAC frame, bit for bit',
  };
  function setBadge(kind) {
    const b = $('badge');
    b.hidden = false;
    b.className = 'badge ' + kind;
    b.textContent = kind;
    b.title = BADGE_TITLES[kind] || '';
  }

  function showPreview(view, asked) {
    blit();
    if (st.previewMs.length < 100000) st.previewMs.push(performance.now() - asked);
    st.drawn = 'preview';
    st.drawnView = Orbit.copyView(view);
    ++st.previews;
    setBadge('preview');
  }

  // R_I's estimate for `view`, drawn at once by a decoder on this thread, or when the worker
  // has it (IbracWorkerDecoder): then one preview at a time, the newest view asked for next,
  // and none drawn over a server frame that arrived after it was asked for.
  function drawPreview(view, askedAt) {
    if (!st.stream || !st.lastFrame) return;
    const asked = askedAt === undefined ? performance.now() : askedAt;
    const src = source();
    if (st.previewBusy === src) {
      st.previewWanted = Orbit.copyView(view);
      if (st.previewWantedAt === null) st.previewWantedAt = asked;
      return;
    }
    const cam = Orbit.orbitCamera(view, st.stream.width, st.stream.height);
    let r;
    try {
      r = src.preview(cam);
    } catch (e) {
      return;  // no reference yet; the exact frame will come
    }
    if (!r || typeof r.then !== 'function') return showPreview(view, asked);
    const seq = st.frameSeq;
    st.previewBusy = src;
    const next = () => {
      st.previewBusy = null;
      const wanted = st.previewWanted, wantedAt = st.previewWantedAt;
      st.previewWanted = null;
      st.previewWantedAt = null;
      if (wanted && source() === src && !Orbit.sameView(wanted, st.drawnView)) drawPreview(wanted, wantedAt);
    };
    r.then(() => {
      if (source() === src && st.frameSeq === seq) {
        src.showPreview();
        showPreview(view, asked);
      }
      next();
    }, next);
  }

  function overlay(text) {
    const o = $('overlay');
    o.hidden = !text;
    o.textContent = text || '';
  }

  function status(kind, text) {
    $('status').className = 'status ' + kind;
    $('status-text').textContent = text;
  }

  // ---- the panel -----------------------------------------------------------------------

  const fmtMs = (ms) => (ms < 10 ? ms.toFixed(2) : ms < 100 ? ms.toFixed(1) : ms.toFixed(0)) + ' ms';

  // What the plot and the Type row call a frame: IBRAC's I/P, or in a video transport the
  // packet's key/delta (an IBRAC reference there is not a key frame) and exact rest frames.
  const frameClass = (msg) => (msg.kind === 'video' ? (msg.key ? 'I' : 'P') : msg.frame_type);
  const frameLabel = (msg) => (msg.kind === 'video' ? (msg.key ? 'key' : 'delta')
    : msg.kind === 'exact' && IbracTransport.isVideo(st.stream) ? 'exact' : msg.frame_type);

  // The pixels the server ray-cast for this frame: in a video transport a delta packet may
  // carry an IBRAC I-frame or P-frame, so the row follows rendered_fraction, not the type.
  function residualText(msg) {
    const f = msg.rendered_fraction !== undefined ? msg.rendered_fraction
      : msg.frame_type === 'I' ? 1 : msg.residual_fraction;
    return f >= 1 ? 'full frame' : (100 * f).toFixed(2) + ' %';
  }

  function showFrame(msg, info) {
    const tag = frameClass(msg) === 'I' ? 'tag-i' : 'tag-p';
    $('s-type').innerHTML = '<span class="tag ' + tag + '">' + frameLabel(msg) + '</span> #' + msg.frame;
    $('s-type').title = msg.kind === 'video' ? 'IBRAC built it as a' + (msg.frame_type === 'I' ? 'n I' : ' P') +
      '-frame' + (msg.depth_bytes ? '; with ' + msg.depth_bytes + ' bytes of preview depth' : '') : '';
    $('s-bytes').textContent = IbracStats.formatBytes(info.bytes);
    $('s-bpp').textContent = msg.bpp.toFixed(msg.bpp < 1 ? 4 : 2);
    $('s-residual').textContent = residualText(msg);
    $('s-encode').textContent = fmtMs(msg.encode_ms);
    $('s-encode').title = 'R_I ' + msg.ri_ms.toFixed(1) + ' ms, R_M ' + msg.rm_ms.toFixed(1) +
      ' ms, entropy coding ' + msg.entropy_ms.toFixed(1) + ' ms';
    $('s-decode').textContent = fmtMs(info.decodeMs);
    if (info.latencyMs !== null) $('s-latency').textContent = fmtMs(info.latencyMs);
    const s = st.session;
    const check = $('s-check');
    check.textContent = (s.frames - s.hashMismatches) + ' / ' + s.frames;
    check.className = s.hashMismatches === 0 ? 'good' : 'bad';
    check.title = s.hashMismatches === 0 ? 'Every decoded frame has the hash of the server\'s derived frame'
      : s.hashMismatches + ' frames differ from the server\'s';
  }

  function showRates(now) {
    $('s-fps').textContent = stats.fps(now).toFixed(1);
    $('s-bw').textContent = IbracStats.formatBytes(stats.bytesPerSecond(now)) + '/s';
    $('s-frames').textContent = st.session ? String(st.session.frames) : '–';
    drawPlot(now);
  }

  // Bits per frame on a log axis, one bar per frame at its arrival time.
  function drawPlot(now) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.round(plot.clientWidth * dpr), h = Math.round(plot.clientHeight * dpr);
    if (w === 0 || h === 0) return;
    if (plot.width !== w || plot.height !== h) { plot.width = w; plot.height = h; }
    const g = plot.getContext('2d');
    const css = getComputedStyle(document.documentElement);
    g.clearRect(0, 0, w, h);
    const lo = 2, hi = 7;  // 100 bits .. 10 Mbit
    const pad = { l: 30 * dpr, r: 6 * dpr, t: 6 * dpr, b: 6 * dpr };
    const y = (bits) => {
      const v = Math.min(hi, Math.max(lo, Math.log10(Math.max(bits, 1))));
      return pad.t + (h - pad.t - pad.b) * (1 - (v - lo) / (hi - lo));
    };
    g.font = 10 * dpr + 'px ui-monospace, monospace';
    g.textBaseline = 'middle';
    const labels = { 2: '100', 3: '1k', 4: '10k', 5: '100k', 6: '1M', 7: '10M' };
    for (let d = lo; d <= hi; ++d) {
      const yy = Math.round(y(Math.pow(10, d))) + 0.5;
      g.strokeStyle = 'rgba(139,152,168,0.18)';
      g.beginPath(); g.moveTo(pad.l, yy); g.lineTo(w - pad.r, yy); g.stroke();
      g.fillStyle = 'rgba(139,152,168,0.8)';
      g.fillText(labels[d], 2 * dpr, yy);
    }
    const span = stats.historyMs;
    const bar = Math.max(2 * dpr, Math.round(dpr * 2));
    const colors = { I: css.getPropertyValue('--i-frame').trim() || '#f5a14c',
                     P: css.getPropertyValue('--p-frame').trim() || '#4c9aff' };
    for (const f of stats.series(now)) {
      const x = pad.l + (w - pad.l - pad.r - bar) * (1 - (now - f.t) / span);
      const top = y(f.bits);
      g.fillStyle = colors[f.type] || colors.P;
      g.fillRect(Math.round(x), top, bar, h - pad.b - top);
    }
  }

  // ---- the camera, for the command line -------------------------------------------------

  // The camera of the frame on the canvas as `ibrac render --camera` and a key-frame file take
  // it (docs/camera-paths.md). The eye is the frame record's exact position, and String() of a
  // number is the shortest text that reads back as the same double; the server made the
  // camera with look_at(eye, target, +y) and the view's fov, as --camera does, so the command
  // line renders exactly this frame (with the server's --scene, --size and scene options).
  const numText = (x) => (Object.is(x, -0) ? '-0' : String(x));
  function cameraOf(position, view) {
    const eye = position.map(numText).join(','), target = view.target.map(numText).join(',');
    const list = (t) => '[' + t.split(',').join(', ') + ']';
    return {
      eye: position.slice(), target: view.target.slice(), up: [0, 1, 0], fov: view.fov,
      argument: '--camera "eye=' + eye + ';target=' + target + ';up=0,1,0;fov=' + numText(view.fov) + '"',
      keyframe: '{"frame": 0, "eye": ' + list(eye) + ', "target": ' + list(target) + ', "up": [0, 1, 0]}',
    };
  }

  function showCamera(position, view) {
    if (!position || !view) return;
    st.camera = cameraOf(position, view);
    const short = (a) => a.map((x) => x.toFixed(3)).join(', ');
    $('c-eye').textContent = short(st.camera.eye);
    $('c-target').textContent = short(st.camera.target);
    $('c-up').textContent = '0, 1, 0 · ' + numText(view.fov) + '°';
    // A key-frame file holds the fov once, beside "keyframes".
    $('camera-text').value = st.camera.argument + '\n' + st.camera.keyframe +
      (view.fov === 40 ? '' : '\n"fov": ' + numText(view.fov));
  }

  $('camera-copy').addEventListener('click', async () => {
    const text = $('camera-text').value;
    if (!text) return;
    let copied = false;
    try {
      await navigator.clipboard.writeText(text);  // absent on a plain-http page from another host
      copied = true;
    } catch (e) {
      $('camera-text').select();
      copied = document.execCommand('copy');
    }
    st.copied = copied ? text : null;
    $('camera-copy').textContent = copied ? 'Copied' : 'Select the text above and copy it';
    setTimeout(() => { $('camera-copy').textContent = 'Copy camera'; }, 1500);
  });

  // ---- tolerance slider (log scale) ----------------------------------------------------

  const tolFromSlider = (s) => TOL_MIN * Math.pow(TOL_MAX / TOL_MIN, s / 1000);
  const sliderFromTol = (t) => Math.round(1000 * Math.log(t / TOL_MIN) / Math.log(TOL_MAX / TOL_MIN));
  const fmtTol = (t) => (t < 0.01 ? t.toFixed(4) : t.toFixed(3));

  // In a video transport the same slider sets the codec's constant quality (CRF, lower is
  // sharper); the IBRAC tolerance stays at the server's.
  const crfFromSlider = (s) => Math.round((s / 1000) * st.quality.max);
  $('tol').addEventListener('input', () => {
    $('tol-value').textContent = st.quality ? String(crfFromSlider(+$('tol').value)) : fmtTol(tolFromSlider(+$('tol').value));
  });
  $('tol').addEventListener('change', () => {
    if (!st.session) return;
    st.lastSentId = st.quality ? st.session.sendQuality(crfFromSlider(+$('tol').value))
      : st.session.sendTolerance(tolFromSlider(+$('tol').value));
  });

  function showControls(msg) {
    st.quality = IbracTransport.isVideo(msg) && msg.crf >= 0 ? { max: msg.transport === 'h264' ? 51 : 63 } : null;
    $('tol-name').textContent = st.quality ? 'Quality (CRF)' : 'Tolerance';
    $('tol-left').textContent = st.quality ? 'sharper' : 'more exact';
    $('tol').parentElement.title = st.quality
      ? 'The video codec\'s constant quality on its own scale (CRF). Lower: sharper frames, more bits.'
      : 'The smoothness threshold of the image-based renderer. Lower: more pixels rendered by the server, closer to a full render. Higher: fewer bits.';
    if (st.quality) {
      $('tol').value = Math.round((1000 * msg.crf) / st.quality.max);
      $('tol-value').textContent = String(msg.crf);
    } else {
      $('tol').value = sliderFromTol(Math.min(TOL_MAX, Math.max(TOL_MIN, msg.tolerance)));
      $('tol-value').textContent = fmtTol(msg.tolerance);
    }
  }
  $('scene-select').addEventListener('change', () => {
    if (!st.session) return;
    st.tfPending = null;  // edits of the old scene's function and clip
    st.clipPending = null;
    st.awaitStreamId = st.session.sendScene($('scene-select').value);
    st.lastSentId = st.awaitStreamId;
  });
  $('reset').addEventListener('click', resetView);

  function resetView() {
    if (st.stream) setView(Orbit.copyView(st.stream.default_view));
  }

  // ---- the transfer-function card (volume scenes) ----------------------------------------

  const tfEditor = new IbracTfEditor.Editor($('tf-canvas'), (message) => { st.tfPending = message; });
  // The window in the file's units (stream.volume.value_range: what normalized 0 and 1 stand
  // for; older servers send none, and the window shows normalized values).
  const fileValue = (u) => {
    const r = st.stream && st.stream.volume && st.stream.volume.value_range;
    return r ? r[0] + u * (r[1] - r[0]) : u;
  };
  const fmtValue = (u) => {
    const r = st.stream && st.stream.volume && st.stream.volume.value_range;
    if (!r) return u.toFixed(3);
    const x = fileValue(u), span = Math.abs(r[1] - r[0]);
    // As many decimals as a thousandth of the range needs.
    const decimals = span > 0 ? Math.min(6, Math.max(0, Math.ceil(-Math.log10(span / 1000)))) : 0;
    return x.toFixed(decimals);
  };

  function showWindow() {
    const s = tfEditor.state;
    $('tf-window').textContent = fmtValue(s.lo) + ' – ' + fmtValue(s.hi);
    $('tf-lo').value = Math.round(1000 * s.lo);
    $('tf-hi').value = Math.round(1000 * s.hi);
    $('tf-gradient').checked = !!s.gradient;
  }

  // A stream of a volume scene: a new scene shows its function; a stream that answers the
  // editor (or a tolerance change) keeps what the user is editing.
  function showTransferFunction(msg) {
    const card = $('tf-card');
    if (!msg.transfer_function) {
      card.hidden = true;
      st.tf = null;
      return;
    }
    card.hidden = false;
    if (!st.tf || st.tf.scene !== msg.scene) {
      st.tf = { scene: msg.scene, original: msg.transfer_function };
      const sel = $('tf-colors');
      sel.innerHTML = '';
      const own = document.createElement('option');
      own.value = '';
      own.textContent = msg.transfer_function.name + ' (the scene\'s)';
      sel.appendChild(own);
      for (const p of (st.session.hello && st.session.hello.tf_presets) || []) {
        const o = document.createElement('option');
        o.value = p.name;
        o.textContent = p.name;
        o.title = p.description || '';
        sel.appendChild(o);
      }
      tfEditor.show(msg.histogram || null, IbracTfEditor.stateOf(msg.transfer_function));
      tfEditor.setAxis((u) => fmtValue(u));
      showWindow();
    }
    tfEditor.draw();
  }

  function sendTfNow(message) {
    st.tfPending = message;
  }

  $('tf-colors').addEventListener('change', () => {
    if (!st.tf) return;
    const name = $('tf-colors').value;
    const presets = (st.session.hello && st.session.hello.tf_presets) || [];
    const preset = presets.find((p) => p.name === name);
    tfEditor.state.colors = (preset || st.tf.original).points.map((p) => p.slice());
    tfEditor.draw();
    sendTfNow(tfEditor.message());
  });
  for (const id of ['tf-lo', 'tf-hi']) {
    $(id).addEventListener('input', () => {
      if (!st.tf) return;
      const s = tfEditor.state;
      let lo = +$('tf-lo').value / 1000, hi = +$('tf-hi').value / 1000;
      if (lo >= hi) { if (id === 'tf-lo') lo = Math.max(0, hi - 0.001); else hi = Math.min(1, lo + 0.001); }
      s.lo = lo;
      s.hi = hi;
      showWindow();
      tfEditor.draw();
      sendTfNow(tfEditor.message());
    });
  }
  $('tf-gradient').addEventListener('change', () => {
    if (!st.tf) return;
    const own = st.tf.original.gradient;
    tfEditor.state.gradient = $('tf-gradient').checked ? (own ? own.slice() : [0.01, 0.08]) : null;
    sendTfNow(tfEditor.message());
  });
  $('tf-reset').addEventListener('click', () => {
    if (!st.tf) return;
    $('tf-colors').value = '';
    tfEditor.show(tfEditor.histogram, IbracTfEditor.stateOf(st.tf.original));
    showWindow();
    // The scene's own function exactly, not the editor's composition of it.
    const o = st.tf.original;
    sendTfNow({ points: o.points, gradient: o.gradient, name: o.name });
  });
  window.addEventListener('resize', () => tfEditor.draw());

  // ---- the slice view (volume scenes) ---------------------------------------------------

  const slicePanes = {};
  for (const o of IbracSliceView.ORIENTATIONS) {
    slicePanes[o] = { canvas: $('slice-' + o), slider: $('slice-' + o + '-pos'), label: $('slice-' + o + '-label') };
  }
  const sliceView = new IbracSliceView.View(slicePanes, $('slice-readout'),
    (orientation, position) => { st.slicePending[orientation] = position; });

  function showSlicesRow() {
    const on = !!sliceView.volume && $('slices-on').checked;
    $('slices').hidden = !on;
    $('slices-control').hidden = !sliceView.volume;
    document.querySelector('.viewport').classList.toggle('with-slices', on);
    if (on) sliceView.layout();
  }

  // Older servers (protocol < 5) send no `volume` and take no slice requests.
  function showSlices(msg) {
    const volume = st.session.hello && st.session.hello.protocol >= 5 ? msg.volume : null;
    if (!sliceView.setVolume(volume || null, msg.scene, msg.scene_index)) st.slicePending = {};
    showSlicesRow();
  }
  $('slices-on').addEventListener('change', showSlicesRow);
  window.addEventListener('resize', () => sliceView.layout());

  // ---- the clipping card ----------------------------------------------------------------

  const clipSlider = (id, v) => { $(id).value = String(Math.round(1000 * v)); };
  function showClipValues() {
    const v = st.clipValues;
    $('clip-box').checked = v.box;
    $('clip-box-sliders').hidden = !v.box;
    ['x', 'y', 'z'].forEach((a, i) => {
      clipSlider('clip-' + a + '0', v.lo[i]);
      clipSlider('clip-' + a + '1', v.hi[i]);
      $('clip-' + a + '-value').textContent = v.lo[i].toFixed(2) + ' – ' + v.hi[i].toFixed(2);
    });
    $('clip-plane').value = v.plane;
    $('clip-offset-control').hidden = !v.plane;
    clipSlider('clip-offset', v.offset);
    $('clip-offset-value').textContent = v.offset.toFixed(2);
  }

  // A new scene's first stream sets the card; streams that answer it keep the user's values.
  function showClip(msg) {
    $('clip-card').hidden = false;
    if (st.clipScene === msg.scene) return;
    st.clipScene = msg.scene;
    st.clipValues = IbracClip.valuesOf(msg.clip);
    showClipValues();
  }

  function clipChanged() {
    if (!st.clipValues) return;
    showClipValues();
    st.clipPending = IbracClip.compose(st.clipValues);
  }
  $('clip-box').addEventListener('change', () => { st.clipValues.box = $('clip-box').checked; clipChanged(); });
  ['x', 'y', 'z'].forEach((a, i) => {
    for (const end of [0, 1]) {
      $('clip-' + a + end).addEventListener('input', () => {
        const v = st.clipValues, x = +$('clip-' + a + end).value / 1000;
        // The other end moves along rather than crossing.
        if (end === 0) { v.lo[i] = Math.min(x, 0.999); v.hi[i] = Math.max(v.hi[i], v.lo[i] + 0.001); }
        else { v.hi[i] = Math.max(x, 0.001); v.lo[i] = Math.min(v.lo[i], v.hi[i] - 0.001); }
        clipChanged();
      });
    }
  });
  $('clip-plane').addEventListener('change', () => {
    const v = st.clipValues;
    v.plane = $('clip-plane').value;
    if (v.plane === 'view' && st.view) {
      // Facing the viewer, fixed from now on: the near half of the model is cut away.
      const f = Orbit.orbitCamera(st.view, 1, 1).forward;
      v.viewNormal = [-f[0], -f[1], -f[2]];
    }
    clipChanged();
  });
  $('clip-offset').addEventListener('input', () => { st.clipValues.offset = +$('clip-offset').value / 1000; clipChanged(); });

  // ---- input ---------------------------------------------------------------------------

  function setView(v) {
    if (!st.stream) return;
    const d0 = st.stream.default_view.distance;
    v.distance = Orbit.clamp(v.distance, 0.05 * d0, 20 * d0);
    const b = st.stream.bounds;
    for (let i = 0; i < 3; ++i) {
      const ext = b.hi[i] - b.lo[i];
      v.target[i] = Orbit.clamp(v.target[i], b.lo[i] - ext, b.hi[i] + ext);
    }
    st.view = v;
    // A quick preview costs a few milliseconds: drawn here, in the input event itself, not at
    // the next animation frame (issue 10: within 8 ms of the input).
    const src = source();
    if (src && src.quickReady && st.awaitStreamId === null && !Orbit.sameView(v, st.drawnView)) drawPreview(v);
  }

  function cssHeight() { return canvas.getBoundingClientRect().height || canvas.height; }

  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    try {
      canvas.setPointerCapture(e.pointerId);
    } catch (err) {
      // Synthetic or already released pointers cannot be captured; the drag still works.
    }
    canvas.focus();
    st.pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.button === 1 || e.shiftKey });
    e.preventDefault();
  });
  canvas.addEventListener('pointermove', (e) => {
    const p = st.pointers.get(e.pointerId);
    if (!p || !st.view) return;
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    if (st.pointers.size === 1) {
      if (p.pan || e.shiftKey) setView(Orbit.pan(st.view, dx, dy, cssHeight()));
      else setView(Orbit.orbit(st.view, dx, dy, 180 / cssHeight()));
    } else if (st.pointers.size === 2) {
      // Pinch: the change of the two fingers' distance zooms, their midpoint's motion pans.
      const [a, b] = [...st.pointers.entries()].map(([id, q]) => (id === e.pointerId ? { x: e.clientX, y: e.clientY } : q));
      const [a0, b0] = [...st.pointers.values()];
      const d0 = Math.hypot(a0.x - b0.x, a0.y - b0.y), d1 = Math.hypot(a.x - b.x, a.y - b.y);
      let v = st.view;
      if (d0 > 0 && d1 > 0) v = Orbit.zoom(v, d0 / d1, 0, Infinity);
      v = Orbit.pan(v, (a.x + b.x - a0.x - b0.x) / 2, (a.y + b.y - a0.y - b0.y) / 2, cssHeight());
      setView(v);
    }
    p.x = e.clientX;
    p.y = e.clientY;
  });
  const release = (e) => st.pointers.delete(e.pointerId);
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('wheel', (e) => {
    if (!st.view) return;
    e.preventDefault();
    const unit = e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1;
    setView(Orbit.zoom(st.view, Math.exp(e.deltaY * unit * 0.0015), 0, Infinity));
  }, { passive: false });
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    if ((e.key === 'r' || e.key === 'R') && !e.ctrlKey && !e.metaKey && !e.altKey) resetView();
  });

  // A paced request that no frame answers within this long (an error reply) stops holding back
  // the next one.
  const kPaceMaxWaitMs = 1000;

  // ---- the loop: send the newest view, preview it ----------------------------------------

  function sendViewIfChanged() {
    if (!st.session || !st.view || st.awaitStreamId !== null) return false;
    if (Orbit.sameView(st.view, st.sentView)) return false;
    // Paced (the default; ?pace=0 turns it off; docs/results.md "The client predicts while the
    // server renders"): one camera request in flight, so that the frame the server renders is
    // the view the Worker walks, and a frame that comes answers the newest request and is drawn
    // (unpaced, a drag's frames answer views the user has already left, and only previews
    // show). The preview of the newest view is drawn meanwhile; its request goes when the frame
    // in flight comes, or after kPaceMaxWaitMs should that answer never come (an error reply).
    const inFlight = st.pace && st.lastSentId > st.answeredId;
    if (inFlight && performance.now() - st.lastSentAt < kPaceMaxWaitMs) {
      if (!Orbit.sameView(st.view, st.drawnView)) drawPreview(st.view);
      return false;
    }
    if (inFlight) ++st.paceOverdue;
    st.sentView = Orbit.copyView(st.view);
    st.lastSentId = st.session.sendCamera(st.view);
    st.lastSentAt = performance.now();
    // The Worker walks the view's exact camera while the server renders it (issue 10).
    if (st.predict && st.ibrac && st.session.decoder === st.ibrac && st.stream && !IbracTransport.isVideo(st.stream))
      st.ibrac.predict(st.view, st.stream.max_angle, st.lastSentId);
    if (!Orbit.sameView(st.view, st.drawnView)) drawPreview(st.view);
    return true;
  }

  function tick(now) {
    requestAnimationFrame(tick);
    if (st.tfPending && st.session && st.awaitStreamId === null) {
      st.lastSentId = st.session.sendTransferFunction(st.tfPending);
      st.tfPending = null;
    }
    if (st.clipPending && st.session && st.awaitStreamId === null) {
      st.lastSentId = st.session.sendClip(st.clipPending);
      st.clipPending = null;
    }
    if (st.session && st.awaitStreamId === null) {
      // Not a frame request: the frames' ids (lastSentId) stay as they are.
      for (const [o, position] of Object.entries(st.slicePending)) st.session.sendSlice(o, position);
      st.slicePending = {};
    }
    sendViewIfChanged();
    if (now - st.lastPanel > 200) {
      st.lastPanel = now;
      showRates(performance.now());
    }
  }

  // ---- the session ---------------------------------------------------------------------

  function onHello(msg) {
    const sel = $('scene-select');
    sel.innerHTML = '';
    for (const s of msg.scenes) {
      const o = document.createElement('option');
      o.value = s.name;
      // The file's name in the menu (older servers send none), the full path on hover.
      o.textContent = s.display || s.name;
      o.title = s.name + (s.description ? '\n' + s.description : '');
      sel.appendChild(o);
    }
    $('scene-control').hidden = msg.scenes.length < 2;
    status('live', 'live');
    st.reconnectMs = 500;
  }

  function onStream(msg) {
    st.stream = msg;
    ensureSize(msg.width, msg.height);
    const adopt = st.view === null || (st.awaitStreamId !== null && msg.id !== null && msg.id >= st.awaitStreamId);
    if (adopt) {
      // A new scene or a reset: the server starts at the scene's default view.
      st.view = Orbit.copyView(msg.default_view);
      st.sentView = Orbit.copyView(msg.default_view);
      st.awaitStreamId = null;
    }
    st.lastFrame = null;
    $('scene-select').value = msg.scene;
    $('s-transport').textContent = IbracTransport.isVideo(msg) ? msg.transport.toUpperCase() + ' · WebCodecs' : 'IBRAC';
    $('key-i-label').textContent = IbracTransport.isVideo(msg) ? 'key / exact' : 'I-frame';
    $('key-p-label').textContent = IbracTransport.isVideo(msg) ? 'delta' : 'P-frame';
    $('s-transport').title = IbracTransport.isVideo(msg)
      ? 'IBRAC builds each frame, ' + msg.codec + ' compresses it; the browser decodes it in a Web Worker'
      : 'The IBRAC stream, decoded by the WebAssembly decoder';
    const info = st.session.hello && st.session.hello.scenes[msg.scene_index];
    $('scene-name').textContent = ((info && info.display) || msg.scene) + ' · ' + msg.width + '×' + msg.height;
    $('scene-name').title = msg.scene + (info ? '\n' + info.description : '');
    document.documentElement.style.setProperty('--aspect', String(msg.width / msg.height));
    showControls(msg);
    showTransferFunction(msg);
    showClip(msg);
    showSlices(msg);
  }

  function onFrame(msg, info) {
    const t = performance.now();
    stats.add(t, info.wireBytes, frameClass(msg));
    st.lastFrame = msg;
    if (!msg.hidden && msg.id !== null) st.answeredId = Math.max(st.answeredId, msg.id);
    if (st.ibrac && msg.id !== null) st.ibrac.answered(msg.id);
    // A hidden frame (bitstream.md 3.4, the decoder says so) is a reference, never shown.
    const current = !msg.hidden && (msg.id === null || msg.id >= st.lastSentId);
    let drawMs = null;
    // A video frame drawn as its picture arrived (videoSource) and still on the canvas.
    const early = st.picture && st.picture.msg === msg && st.picture.blits === st.blits ? st.picture : null;
    st.picture = null;
    if (current) {
      if (!early) blit();
      ++st.frameSeq;
      st.drawn = 'exact';
      st.drawnView = Orbit.copyView(msg.view);
      setBadge(msg.kind || (msg.frame_type === 'I' ? 'exact' : 'derived'));
      // A video record has no camera (docs/video-stream.md 4.1): its frame message has the eye.
      showCamera((info.camera && info.camera.position) || msg.eye, msg.view);
      overlay(null);
      drawMs = early ? early.drawMs : performance.now() - t;
    } else if (msg.frame_type === 'I' && st.view && !msg.hidden) {
      drawPreview(st.view);  // a new reference: a better preview of where the user is now
    }
    showFrame(msg, info);
    if (st.pace && current) sendViewIfChanged();  // the request it answered is no longer in flight
    // A video frame that differs from the server's means the decoder is out of step.
    if (!info.hashOk && IbracTransport.isVideo(st.stream)) IbracTransport.recover(st.session);
    const entry = {
      id: msg.id, frame: msg.frame, type: msg.frame_type, hash: info.hash, serverHash: msg.hash,
      hashOk: info.hashOk, bytes: info.bytes, wireBytes: info.wireBytes, decodeMs: info.decodeMs, latencyMs: info.latencyMs,
      drawn: current, hidden: !!msg.hidden, encodeMs: msg.encode_ms, residual: msg.residual_fraction,
      kind: msg.kind, key: !!msg.key, rendered: msg.rendered_fraction, depthBytes: msg.depth_bytes || 0,
      format: info.format, arrivedAt: msg.arrivedAt, predictedWalks: info.predictedWalks,
      worker: info.worker || null,
    };
    if (st.log.length < 100000) st.log.push(entry);
    if (current) {
      const done = early ? early.at : performance.now();
      st.waiters = st.waiters.filter((w) => {
        if (msg.id === null || msg.id < w.id) return true;
        // The stages of the latency (bench/web_latency.js): the server's encode_ms and, for a
        // video transport, its codec's video_encode_ms after it, the message at the page, the
        // decode (WebCodecs' part), the draw.
        w.resolve({ id: msg.id, frame: msg.frame, type: msg.frame_type, latencyMs: done - w.sent,
                    decodeMs: info.decodeMs, codecMs: info.codecMs, drawMs, bytes: info.bytes,
                    wireBytes: info.wireBytes, encodeMs: msg.encode_ms, videoEncodeMs: msg.video_encode_ms,
                    receivedMs: info.receivedAt - w.sent, drawnBeforeHash: !!early,
                    rendered: msg.rendered_fraction,
                    // The IBRAC Worker's stages (bench/web_latency.js --steps-json), from `sent`.
                    sentAt: w.sent, arrivedMs: msg.arrivedAt - w.sent, predictedWalks: info.predictedWalks,
                    worker: info.worker && { posted: info.worker.posted - w.sent, started: info.worker.started - w.sent,
                                             replied: info.worker.replied - w.sent,
                                             behindPredict: info.worker.behindPredict } });
        return false;
      });
    }
  }

  function onError(msg) {
    console.warn('ibrac:', msg.message);
    // A request the server refused is answered too (pacing waits for no frame for it).
    if (typeof msg.id === 'number') st.answeredId = Math.max(st.answeredId, msg.id);
    if (msg.local && msg.decoderStatus && st.session) {
      st.errors.push(msg.message);
      // Out of step: a video stream asks for a key frame, the IBRAC stream starts over.
      const id = IbracTransport.recover(st.session);
      if (id !== null) {
        st.awaitStreamId = id;
        st.lastSentId = id;
      }
    }
  }

  function connect() {
    status('connecting', 'connecting');
    const socket = new WebSocket(IbracTransport.webSocketUrl(location, st.decodable));
    st.view = null;
    st.sentView = null;
    st.stream = null;
    st.awaitStreamId = null;
    // A new session numbers its requests from 1 again.
    st.lastSentId = 0;
    st.answeredId = 0;
    st.lastSentAt = 0;
    st.tf = null;
    st.clipScene = null;
    st.slicePending = {};
    sliceView.setVolume(null);
    st.session = new IbracSession(socket, st.ibrac || st.decoder, {
      hello: onHello, stream: onStream, frame: onFrame, error: onError,
      slice: (msg, bytes) => sliceView.show(msg, bytes),
      decoderFor: (msg) => IbracTransport.sourceFor(msg, { wasm: st.ibrac || st.decoder, video: videoSource }),
      close: (ev) => {
        status('down', 'disconnected');
        overlay('Disconnected from the server' + (ev.reason ? ' (' + ev.reason + ')' : '') + '. Reconnecting…');
        setTimeout(connect, st.reconnectMs);
        st.reconnectMs = Math.min(5000, st.reconnectMs * 2);
      },
    });
  }

  function videoSource() {
    if (!st.video) {
      const makeCanvas = (w, h) => {
        const c = document.createElement('canvas');
        c.width = w;
        c.height = h;
        return c;
      };
      st.video = new IbracVideoSource(new IbracFrameDecoder(st.decoder.m), new Worker('video_worker.js'), makeCanvas);
      st.video.onFatal = (message) => {
        // Offer no video codec from now on: the reconnect gets the IBRAC stream.
        console.warn('ibrac: ' + message + '; switching to the IBRAC stream');
        st.decodable = [];
        if (st.session) st.session.close();
      };
      // The picture is drawn as it arrives; onFrame checks its hash when it follows, 2-3 ms later.
      st.video.onPicture = (msg) => {
        if (msg.id !== null && msg.id < st.lastSentId) return;  // a newer view is asked for
        const t = performance.now();
        blit();
        const at = performance.now();
        st.picture = { msg, blits: st.blits, at, drawMs: at - t };
      };
    }
    return st.video;
  }

  let readyResolve;
  const ready = new Promise((r) => { readyResolve = r; });

  async function main() {
    try {
      st.decoder = await IbracFrameDecoder.create(IbracDecoder, {});
    } catch (e) {
      overlay('The WebAssembly decoder failed to load: ' + e.message);
      status('down', 'no decoder');
      return;
    }
    // The IBRAC stream decodes in a Worker; ?worker=0 keeps it on this thread (to compare).
    // Its previews are quick ones (src/decoder/quick_preview.h), made on this thread by a decoder
    // of their own from references reduced 4 times each way (docs/results.md, "The browser's
    // decode"); ?preview_scale=N chooses another reduction, 0 the full-size preview in the worker.
    // The worker's R_I runs on ?threads=N threads where the page is cross-origin isolated (the
    // module with WebAssembly threads; web/decoder_worker.js falls back to one elsewhere); by
    // default as many as the machine's cores, at most 4 (docs/results.md, "The browser keeps up").
    const query = new URLSearchParams(location.search);
    // ?pace=0: a camera request for every changed view, not one in flight (to compare).
    st.pace = query.get('pace') !== '0';
    if (typeof Worker !== 'undefined' && query.get('worker') !== '0') {
      const scale = query.has('preview_scale') ? Number(query.get('preview_scale')) : 4;
      const threads = query.has('threads') ? Number(query.get('threads'))
        : self.crossOriginIsolated ? Math.min(4, navigator.hardwareConcurrency || 1) : 1;
      // ?second_ahead=always|never: the walk ahead's second reference (web/worker_decoder.js
      // predict; by default only while it likely ends before the frame's record comes).
      st.ibrac = new IbracWorkerDecoder(new Worker('decoder_worker.js?threads=' + threads),
                                        scale > 0 ? new IbracFrameDecoder(st.decoder.m) : null, scale,
                                        { secondAhead: query.get('second_ahead') || 'auto' });
      // ?predict=0: the Worker walks a frame only when its record has come (to compare).
      st.predict = query.get('predict') !== '0';
    }
    const only = new URLSearchParams(location.search).get('transport');
    st.decodable = await IbracTransport.decodableCodecs(window.VideoDecoder, only);
    overlay('Connecting…');
    connect();
    requestAnimationFrame(tick);
    const wait = () => (st.log.some((f) => f.drawn) ? readyResolve() : setTimeout(wait, 20));
    wait();
  }

  // ---- test and benchmark hooks --------------------------------------------------------

  window.ibrac = {
    ready,
    log: st.log,
    errors: () => st.errors.slice(),
    previewMs: () => st.previewMs.slice(),
    // Tests: the next video packet reaches the video decoder damaged.
    damageNextPacket() { if (st.video) st.video.damageNext = true; },
    state: () => ({
      view: st.view && Orbit.copyView(st.view), drawn: st.drawn, lastSentId: st.lastSentId,
      pace: st.pace, paceOverdue: st.paceOverdue,
      frames: st.session ? st.session.frames : 0, previews: st.previews,
      quickPreviews: (st.ibrac ? st.ibrac.quickPreviews : 0) + (st.video ? st.video.quickPreviews : 0),
      decoderThread: st.session && st.session.decoder === st.ibrac && st.ibrac ? 'worker' : 'page',
      // R_I's threads in the decoder the page uses; 0 until that decoder has loaded (the Worker's
      // is made once the page's own has loaded: until then a test must not read 1).
      decoderThreads: st.ibrac ? st.ibrac.threads : st.decoder ? 1 : 0,
      hashMismatches: st.session ? st.session.hashMismatches : 0,
      // The Worker's walks run ahead (issue 10): asked, run, P-frames that found theirs (hits) or
      // not (misses), walks used, each walk's ms.
      predictions: st.ibrac ? { ...st.ibrac.predictions, ms: st.ibrac.predictions.ms.slice() } : null,
      stream: st.stream, pending: st.waiters.length, decodable: st.decodable.slice(),
      transport: st.stream ? st.stream.transport || 'ibrac' : null, badge: $('badge').textContent,
      camera: st.camera, copied: st.copied, residualText: $('s-residual').textContent,
      tf: st.tf && { scene: st.tf.scene, editor: JSON.parse(JSON.stringify(tfEditor.state)),
                     message: tfEditor.message(), hidden: $('tf-card').hidden },
      tfCardHidden: $('tf-card').hidden, tfPending: !!st.tfPending || !!st.clipPending,
      clip: st.clipValues && JSON.parse(JSON.stringify(st.clipValues)),
      slices: Object.fromEntries(Object.entries(sliceView.slices).map(([o, x]) => [o, x.msg])),
      sliceReading: sliceView.reading(),
      slicesHidden: $('slices').hidden,
    }),
    // Shows `view` and resolves when its exact frame is on the canvas, with the time from
    // sending the camera message to drawing the frame.
    requestView(view) {
      setView(Orbit.copyView(view));
      return new Promise((resolve) => {
        const sent = performance.now();  // before the preview, which the user waits for too
        if (!sendViewIfChanged()) {
          resolve({ id: st.lastSentId, latencyMs: 0, unchanged: true });
          return;
        }
        st.waiters.push({ id: st.lastSentId, sent, resolve });
      });
    },
    // Resolves once the newest request has been answered and drawn.
    settled() {
      return new Promise((resolve) => {
        const poll = () => {
          const last = st.log[st.log.length - 1];
          const done = !Orbit.sameView(st.view, st.sentView) ? false
            : last && last.drawn && last.id !== null && last.id >= st.lastSentId;
          if (done) resolve(st.log.length); else setTimeout(poll, 20);
        };
        poll();
      });
    },
    // What the frame on the canvas would cost as JPEG (quality 75) and PNG.
    async imageSizes() {
      const blob = (type, q) => new Promise((r) => canvas.toBlob((b) => r(b ? b.size : -1), type, q));
      return { jpeg75: await blob('image/jpeg', 0.75), png: await blob('image/png') };
    },
  };

  main();
})();
