// IbracSliceView: the page's slice view (issue 12, docs/protocol.md 3.5 and 4.5): the axial,
// coronal and sagittal slices of a volume scene, each with a position slider, and a readout of
// the voxel under the cursor: its index (i, j, k) in the file, its value in the file's units
// and its physical coordinate. The server sends each slice's raw values (float32, the file's
// units) with where every pixel's voxel lies, so the readout needs no request of its own and
// the page greys the slice by the window it shows: the data's full value range.
// Each slice's edges carry orientation letters (R/L, A/P, S/I) when the file names an
// anatomical space. The pure functions (voxelAt, physicalAt, edgeLetters, formatValue, greys)
// have no DOM, for node tests.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracSliceView = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  const ORIENTATIONS = ['axial', 'coronal', 'sagittal'];
  const MAX_HEIGHT_PX = 190;  // CSS pixels; the row under the 3D view is .viewport's --slices-height

  // The file index (i, j, k) of slice pixel (u, v): origin + u * right + v * down.
  function voxelAt(msg, u, v) {
    return [0, 1, 2].map((a) => msg.origin[a] + u * msg.right[a] + v * msg.down[a]);
  }

  // The physical coordinate of file index ijk: the rows of index_to_physical times (i, j, k, 1).
  function physicalAt(msg, ijk) {
    return msg.index_to_physical.map((r) => r[0] * ijk[0] + r[1] * ijk[1] + r[2] * ijk[2] + r[3]);
  }

  // The letters at a slice's four edges, {left, right, top, bottom}, or null when the file's
  // space is not anatomical (.den, raw, NRRD's scanner-xyz). They come from the file's own
  // index-to-physical matrix, not from the layout's table (docs/slices.md), so they stay right
  // whatever the file's orientation or --up: a pixel step to the right is the index step
  // msg.right, which the matrix turns into a physical direction; its largest component names
  // the letter (RAS: +x is R; LPS: +x is L, +y is P; the space's name spells its + ends).
  const OPPOSITE = { R: 'L', L: 'R', A: 'P', P: 'A', S: 'I', I: 'S' };
  function edgeLetters(msg) {
    const space = msg.space || '';
    if (!/^[RL][AP][SI]$/.test(space)) return null;
    const toward = (step) => {
      const d = msg.index_to_physical.map((r) => r[0] * step[0] + r[1] * step[1] + r[2] * step[2]);
      let a = 0;
      for (let n = 1; n < 3; ++n) if (Math.abs(d[n]) > Math.abs(d[a])) a = n;
      if (d[a] === 0) return '';
      return d[a] > 0 ? space[a] : OPPOSITE[space[a]];
    };
    const right = toward(msg.right), down = toward(msg.down);
    if (!right || !down) return null;
    return { left: OPPOSITE[right], right, top: OPPOSITE[down], bottom: down };
  }

  // A value as the readout shows it: integers whole, others to 6 significant digits.
  function formatValue(x) {
    if (!Number.isFinite(x)) return String(x);
    return Number.isInteger(x) ? String(x) : String(Number(x.toPrecision(6)));
  }

  // RGBA bytes of the values greyed linearly from lo (black) to hi (white).
  function greys(values, lo, hi) {
    const out = new Uint8ClampedArray(4 * values.length);
    const scale = hi > lo ? 255 / (hi - lo) : 0;
    for (let n = 0; n < values.length; ++n) {
      const g = hi > lo ? (values[n] - lo) * scale : (values[n] >= hi ? 255 : 0);
      out[4 * n] = out[4 * n + 1] = out[4 * n + 2] = g;
      out[4 * n + 3] = 255;
    }
    return out;
  }

  // The values of a slice's binary half: little-endian float32 (docs/protocol.md 3.5).
  function decodeValues(bytes) {
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const out = new Float32Array(bytes.byteLength >> 2);
    for (let n = 0; n < out.length; ++n) out[n] = view.getFloat32(4 * n, true);
    return out;
  }

  class View {
    // panes: {axial: {canvas, slider, label}, ...}; readout: the element the reading goes to;
    // request(orientation, position): asks the server for a slice.
    constructor(panes, readout, request) {
      this.panes = panes;
      this.readout = readout;
      this.request = request;
      this.volume = null;   // the stream's `volume` (section 3.2)
      this.scene = null;
      this.slices = {};     // orientation -> {msg, values}
      this.hover = null;    // {orientation, u, v} under the cursor
      for (const o of ORIENTATIONS) {
        const p = panes[o];
        p.edges = this._frame(p.canvas);
        p.slider.addEventListener('input', () => this._ask(o, +p.slider.value));
        p.canvas.addEventListener('pointermove', (e) => this._move(o, e));
        p.canvas.addEventListener('pointerleave', () => { this.hover = null; this._showReadout(); });
        // A click moves the other two slices through the voxel clicked.
        p.canvas.addEventListener('click', (e) => this._click(o, e));
      }
    }

    // A stream of a volume scene (or null for a mesh). A new scene starts at the middle slices;
    // streams that answer an edit of the same scene keep what is shown.
    setVolume(volume, scene, sceneIndex) {
      if (!volume) { this.volume = null; this.scene = null; this.slices = {}; return false; }
      if (this.scene === scene && this.volume) return true;
      this.volume = volume;
      this.scene = scene;
      this.sceneIndex = sceneIndex;
      this.slices = {};
      for (const o of ORIENTATIONS) {
        const p = this.panes[o], n = volume.slices[o];
        p.slider.max = String(n - 1);
        p.slider.value = String(Math.floor(n / 2));
        this._ask(o, Math.floor(n / 2));
      }
      return true;
    }

    // Wraps the canvas in a box that also holds its four edge letters; returns the letters'
    // elements (none without a DOM).
    _frame(canvas) {
      if (typeof document === 'undefined' || !canvas.parentElement) return null;
      const box = document.createElement('div');
      box.className = 'slice-frame';
      canvas.parentElement.insertBefore(box, canvas);
      box.appendChild(canvas);
      const edges = {};
      for (const side of ['left', 'right', 'top', 'bottom']) {
        const e = document.createElement('span');
        e.className = 'slice-edge slice-edge-' + side;
        e.setAttribute('aria-hidden', 'true');
        box.appendChild(e);
        edges[side] = e;
      }
      return edges;
    }

    _showEdges(o, msg) {
      const edges = this.panes[o].edges;
      if (!edges) return;
      const letters = edgeLetters(msg);
      for (const side of Object.keys(edges)) edges[side].textContent = letters ? letters[side] : '';
    }

    _ask(o, position) {
      this.panes[o].label.textContent = (position + 1) + ' / ' + this.volume.slices[o];
      this.request(o, position);
    }

    // The answer to a request: draw it if it is of the current scene and slider position.
    show(msg, bytes) {
      if (!this.volume || msg.scene_index !== this.sceneIndex) return;
      const values = decodeValues(bytes);
      if (values.length !== msg.width * msg.height) return;
      this.slices[msg.orientation] = { msg, values };
      const c = this.panes[msg.orientation].canvas;
      if (c.width !== msg.width || c.height !== msg.height) { c.width = msg.width; c.height = msg.height; }
      this._layout(msg.orientation);
      this._showEdges(msg.orientation, msg);
      const [lo, hi] = msg.value_range[0] <= msg.value_range[1] ? msg.value_range : [msg.value_range[1], msg.value_range[0]];
      c.getContext('2d').putImageData(new ImageData(greys(values, lo, hi), msg.width, msg.height), 0, 0);
      this._showReadout();
    }

    // Pixels as long as the voxels are: the box keeps the slice's physical aspect, as large as
    // the pane's width and MAX_HEIGHT_PX allow.
    _layout(o) {
      const s = this.slices[o];
      if (!s) return;
      const c = this.panes[o].canvas, m = s.msg;
      const aspect = (m.width * m.pixel_spacing[0]) / (m.height * m.pixel_spacing[1]);
      const pane = c.closest ? c.closest('.slice-pane') : c.parentElement;
      const room = pane ? pane.clientWidth : 0;
      const h = Math.max(1, Math.min(MAX_HEIGHT_PX, room > 0 ? room / aspect : MAX_HEIGHT_PX));
      c.style.width = (h * aspect).toFixed(1) + 'px';
      c.style.height = h.toFixed(1) + 'px';
    }

    layout() { for (const o of ORIENTATIONS) this._layout(o); }

    _pixel(o, e) {
      const s = this.slices[o];
      if (!s) return null;
      const r = this.panes[o].canvas.getBoundingClientRect();
      const u = Math.floor(((e.clientX - r.left) / r.width) * s.msg.width);
      const v = Math.floor(((e.clientY - r.top) / r.height) * s.msg.height);
      if (u < 0 || v < 0 || u >= s.msg.width || v >= s.msg.height) return null;
      return { orientation: o, u, v };
    }

    _move(o, e) {
      this.hover = this._pixel(o, e);
      this._showReadout();
    }

    _click(o, e) {
      const p = this._pixel(o, e);
      if (!p) return;
      const ijk = voxelAt(this.slices[o].msg, p.u, p.v);
      for (const other of ORIENTATIONS) {
        const s = this.slices[other];
        if (other === o || !s) continue;
        const idx = ijk[s.msg.normal_axis];
        const position = s.msg.normal_step > 0 ? idx : s.msg.count - 1 - idx;
        this.panes[other].slider.value = String(position);
        this._ask(other, position);
      }
    }

    // What is under the cursor, or null.
    reading() {
      const h = this.hover;
      const s = h && this.slices[h.orientation];
      if (!s) return null;
      const voxel = voxelAt(s.msg, h.u, h.v);
      return { orientation: h.orientation, u: h.u, v: h.v, voxel,
               value: s.values[h.v * s.msg.width + h.u], physical: physicalAt(s.msg, voxel), space: s.msg.space };
    }

    _showReadout() {
      const r = this.reading();
      if (!r) { this.readout.textContent = 'Point at a slice to read a voxel'; return; }
      const mm = r.physical.map((x) => x.toFixed(2)).join(', ');
      this.readout.textContent = r.orientation + ' · voxel (' + r.voxel.join(', ') + ') · value ' +
        formatValue(r.value) + ' · ' + (r.space ? r.space + ' (' + mm + ') mm' : 'position (' + mm + ')');
    }
  }

  return { View, ORIENTATIONS, voxelAt, physicalAt, edgeLetters, formatValue, greys, decodeValues };
});
