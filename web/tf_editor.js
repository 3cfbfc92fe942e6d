// IbracTfEditor: the page's transfer-function editor (docs/protocol.md 4.3, issue 12). It draws
// the volume's value histogram (log counts), the opacity curve over it as draggable points and
// the color map as a strip, and composes what it shows into the points of a
// `transfer_function` message:
//   - the opacity curve: points (value, opacity), linear in between, constant beyond the ends;
//   - the colors: a preset's (hello.tf_presets) or the stream's own, stretched over the window;
//   - the window [lo, hi]: values outside it are transparent.
// compose() is pure (no DOM), so the node unit tests check it; the class binds it to a canvas.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracTfEditor = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  const MAX_POINTS = 48;     // the editor's own; the message allows 64 (window points included)
  const HIT_PX = 7;          // how near a pointer must be to grab a point, CSS pixels
  const STRIP_PX = 10;       // height of the color strip under the curve, CSS pixels
  const PAD_PX = 6;          // left and right margin, so that the end points show whole
  const LABEL_PX = 14;       // the value axis' band above the plot, so that no point covers a label
  const clamp01 = (x) => Math.min(1, Math.max(0, x));

  // Linear interpolation of [value, ...channels] stops at v, constant beyond the ends; a step
  // (two stops at one value) takes the later stop from that value on, as the server does.
  function lerpStops(stops, v, channels) {
    if (!stops.length) return channels.map(() => 0);
    let i = 0;
    while (i < stops.length && stops[i][0] <= v) ++i;
    if (i === 0) return channels.map((c) => stops[0][c]);
    if (i === stops.length) return channels.map((c) => stops[stops.length - 1][c]);
    const a = stops[i - 1], b = stops[i];
    const f = (v - a[0]) / (b[0] - a[0]);
    return channels.map((c) => a[c] + (b[c] - a[c]) * f);
  }

  // Opacity of the curve at v; curve = [[value, opacity], ...] sorted by value.
  const curveAt = (curve, v) => lerpStops(curve, v, [1])[0];
  // Color [r, g, b] of a color map (transfer-function points [v, r, g, b, a]) at map position u.
  const colorAt = (map, u) => lerpStops(map, u, [1, 2, 3]);

  // The message's points for an editor state {curve, colors, lo, hi}: colors stretched over
  // [lo, hi], opacity zero outside it. Values never decrease; at most MAX_POINTS + 6 points.
  function compose(state) {
    const lo = clamp01(state.lo), hi = Math.max(lo, clamp01(state.hi));
    const span = hi - lo;
    const color = (v) => colorAt(state.colors, span > 0 ? clamp01((v - lo) / span) : 0);
    const point = (v, a) => [v, ...color(v).map(clamp01), clamp01(a)];
    const out = [];
    if (lo > 0) out.push(point(0, 0), point(lo, 0));
    out.push(point(lo, curveAt(state.curve, lo)));
    for (const [v, a] of state.curve) if (v > lo && v < hi) out.push(point(v, a));
    if (hi > lo) out.push(point(hi, curveAt(state.curve, hi)));
    if (hi < 1) out.push(point(hi, 0), point(1, 0));
    return out;
  }

  // The editor state a transfer function ({points, gradient}) shows: its opacity curve, its own
  // colors, the full window.
  function stateOf(tf) {
    return {
      curve: tf.points.map((p) => [p[0], p[4]]),
      colors: tf.points.map((p) => p.slice()),
      lo: 0, hi: 1,
      gradient: tf.gradient ? tf.gradient.slice() : null,
    };
  }

  class Editor {
    // canvas: the drawing; onChange(message fields) when the user changed something.
    constructor(canvas, onChange) {
      this.canvas = canvas;
      this.onChange = onChange;
      this.histogram = null;
      this.axisLabel = null;
      this.state = null;
      this.drag = -1;
      canvas.addEventListener('pointerdown', (e) => this._down(e));
      canvas.addEventListener('pointermove', (e) => this._move(e));
      canvas.addEventListener('pointerup', () => this._up());
      canvas.addEventListener('pointercancel', () => this._up());
      canvas.addEventListener('dblclick', (e) => this._remove(e));
      canvas.addEventListener('contextmenu', (e) => { e.preventDefault(); this._remove(e); });
    }

    // How a value on the axis is written (the page: in the file's units); null: not written.
    setAxis(label) {
      this.axisLabel = label;
      this.draw();
    }

    // A new volume stream: its histogram and the editor state to show.
    show(histogram, state) {
      this.histogram = histogram;
      this.state = state;
      this.draw();
    }

    // The fields of a transfer_function message for the current state.
    message() {
      return { points: compose(this.state), gradient: this.state.gradient, name: 'page' };
    }

    _changed() {
      this.draw();
      if (this.onChange) this.onChange(this.message());
    }

    // Canvas position <-> (value, opacity); opacity on a square-root axis, so the small
    // opacities volumes need (0.01..0.3) get most of the height.
    _geometry() {
      const r = this.canvas.getBoundingClientRect();
      const h = (r.height || this.canvas.height) - STRIP_PX - LABEL_PX;
      return { w: r.width || this.canvas.width, h: Math.max(1, h), left: r.left, top: r.top, pad: PAD_PX, y0: LABEL_PX };
    }
    _toCanvas(v, a, g) { return [g.pad + v * (g.w - 2 * g.pad), g.y0 + (1 - Math.sqrt(clamp01(a))) * g.h]; }
    _fromEvent(e, g) {
      const x = clamp01((e.clientX - g.left - g.pad) / (g.w - 2 * g.pad));
      const y = clamp01((e.clientY - g.top - g.y0) / g.h);
      return [x, (1 - y) * (1 - y)];
    }
    _nearest(e, g) {
      let best = -1, bestD = HIT_PX;
      this.state.curve.forEach(([v, a], i) => {
        const [x, y] = this._toCanvas(v, a, g);
        const d = Math.hypot(x - (e.clientX - g.left), y - (e.clientY - g.top));
        if (d <= bestD) { best = i; bestD = d; }
      });
      return best;
    }

    _down(e) {
      if (!this.state || e.button !== 0) return;
      const g = this._geometry();
      let i = this._nearest(e, g);
      if (i < 0) {
        if (this.state.curve.length >= MAX_POINTS) return;
        const [v, a] = this._fromEvent(e, g);
        const curve = this.state.curve;
        i = 0;
        while (i < curve.length && curve[i][0] <= v) ++i;
        curve.splice(i, 0, [v, a]);
        this._changed();
      }
      this.drag = i;
      try { this.canvas.setPointerCapture(e.pointerId); } catch (err) { /* synthetic pointer */ }
      e.preventDefault();
    }

    _move(e) {
      if (this.drag < 0 || !this.state) return;
      const g = this._geometry();
      const curve = this.state.curve, i = this.drag;
      let [v, a] = this._fromEvent(e, g);
      // A point stays between its neighbours, so values never decrease.
      if (i > 0) v = Math.max(v, curve[i - 1][0]);
      if (i + 1 < curve.length) v = Math.min(v, curve[i + 1][0]);
      curve[i] = [v, a];
      this._changed();
    }

    _up() { this.drag = -1; }

    _remove(e) {
      if (!this.state || this.state.curve.length <= 1) return;
      const i = this._nearest(e, this._geometry());
      if (i < 0) return;
      this.state.curve.splice(i, 1);
      this.drag = -1;
      this._changed();
    }

    draw() {
      const c = this.canvas, dpr = (typeof window !== 'undefined' && window.devicePixelRatio) || 1;
      const w = Math.round(c.clientWidth * dpr), h = Math.round(c.clientHeight * dpr);
      if (!w || !h || !this.state) return;
      if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
      const g = c.getContext('2d');
      g.clearRect(0, 0, w, h);
      const strip = Math.round(STRIP_PX * dpr), y0 = Math.round(LABEL_PX * dpr), plotH = h - strip - y0;
      const pad = PAD_PX * dpr, X = (v) => pad + v * (w - 2 * pad);
      // Histogram, log counts; the window's outside dimmed.
      if (this.histogram && this.histogram.length) {
        const n = this.histogram.length;
        const logs = this.histogram.map((x) => Math.log1p(x));
        const top = Math.max(...logs) || 1;
        g.fillStyle = 'rgba(139,152,168,0.35)';
        for (let i = 0; i < n; ++i) {
          const bh = (logs[i] / top) * plotH;
          g.fillRect(X(i / n), y0 + plotH - bh, Math.ceil((w - 2 * pad) / n), bh);
        }
      }
      const s = this.state;
      g.fillStyle = 'rgba(13,16,20,0.55)';
      g.fillRect(0, y0, X(s.lo), plotH);
      g.fillRect(X(s.hi), y0, w - X(s.hi), plotH);
      // The composed function: its colors as a strip, its opacity as the curve.
      const points = compose(s);
      for (let x = 0; x < w; ++x) {
        const [r, gg, b] = lerpStops(points, clamp01((x + 0.5 - pad) / (w - 2 * pad)), [1, 2, 3]);
        g.fillStyle = 'rgb(' + Math.round(255 * r) + ',' + Math.round(255 * gg) + ',' + Math.round(255 * b) + ')';
        g.fillRect(x, y0 + plotH, 1, strip);
      }
      // The value axis: the data's lowest and highest value at the ends, the middle between.
      if (this.axisLabel) {
        g.fillStyle = 'rgba(223,230,238,0.75)';
        g.font = Math.round(10 * dpr) + 'px ui-monospace, monospace';
        g.textBaseline = 'top';
        for (const [u, align] of [[0, 'left'], [0.5, 'center'], [1, 'right']]) {
          g.textAlign = align;
          g.fillText(this.axisLabel(u), u === 0 ? pad + 2 * dpr : u === 1 ? w - pad - 2 * dpr : X(u), 2 * dpr);
        }
      }
      const geo = { w, h: plotH, pad, y0 };
      g.strokeStyle = '#dfe6ee';
      g.lineWidth = 1.5 * dpr;
      g.beginPath();
      for (let x = 0; x <= w; x += 2) {
        const v = clamp01((x - pad) / (w - 2 * pad)), a = lerpStops(points, v, [4])[0];
        const [px, py] = this._toCanvas(v, a, geo);
        if (x === 0) g.moveTo(px, py); else g.lineTo(px, py);
      }
      g.stroke();
      for (const [v, a] of s.curve) {
        const [px, py] = this._toCanvas(v, a, geo);
        // Points outside the window do nothing until it widens: drawn hollow.
        const inside = v >= s.lo && v <= s.hi;
        const [r, gg, b] = colorAt(s.colors, s.hi > s.lo ? clamp01((v - s.lo) / (s.hi - s.lo)) : 0);
        g.fillStyle = inside ? 'rgb(' + Math.round(255 * r) + ',' + Math.round(255 * gg) + ',' + Math.round(255 * b) + ')'
          : 'rgba(0,0,0,0)';
        g.strokeStyle = inside ? '#0d1014' : 'rgba(139,152,168,0.9)';
        g.lineWidth = 1.5 * dpr;
        g.beginPath();
        g.arc(px, py, 4.5 * dpr, 0, 2 * Math.PI);
        g.fill();
        g.stroke();
      }
    }
  }

  return { Editor, compose, stateOf, curveAt, colorAt, MAX_POINTS, STRIP_PX, PAD_PX, LABEL_PX };
});
