// IbracClip: the page's clipping controls (docs/protocol.md 4.4, issue 12): a box as three
// pairs of sliders (the kept part of each axis, as fractions of the model's bounds) and one
// plane, its normal chosen from the axes or facing the current view, moved by an offset
// slider. compose() turns the controls' values into a `clip` message's fields and is pure, so
// the node unit tests check it; app.js binds it to the DOM.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracClip = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';

  // The plane's normal points to the side cut away.
  const NORMALS = { x: [1, 0, 0], '-x': [-1, 0, 0], y: [0, 1, 0], '-y': [0, -1, 0], z: [0, 0, 1], '-z': [0, 0, -1] };
  const STEPS = 1000;  // slider units per 1

  // values: {box: bool, lo: [3], hi: [3], plane: '' | axis name | 'view', offset, viewNormal}.
  // Each box axis keeps at least one slider step, so low < high as the server requires.
  function compose(values) {
    let box = null;
    if (values.box) {
      const lo = [], hi = [];
      for (let a = 0; a < 3; ++a) {
        const l = Math.min(Math.max(values.lo[a], 0), 1 - 1 / STEPS);
        lo.push(l);
        hi.push(Math.max(Math.min(values.hi[a], 1), l + 1 / STEPS));
      }
      box = [...lo, ...hi];
    }
    let plane = null;
    const normal = values.plane === 'view' ? values.viewNormal : NORMALS[values.plane];
    if (normal) plane = [...normal, Math.min(1, Math.max(-1, values.offset))];
    return { box, plane };
  }

  // The controls' values a stream's `clip` shows (a plane that is no axis shows as 'view').
  function valuesOf(clip) {
    const v = { box: !!(clip && clip.box), lo: [0, 0, 0], hi: [1, 1, 1], plane: '', offset: 0, viewNormal: null };
    if (v.box) { v.lo = clip.box.slice(0, 3); v.hi = clip.box.slice(3, 6); }
    if (clip && clip.plane) {
      const n = clip.plane.slice(0, 3);
      const axis = Object.keys(NORMALS).find((k) => NORMALS[k].every((x, i) => x === n[i]));
      v.plane = axis || 'view';
      v.viewNormal = axis ? null : n;
      v.offset = clip.plane[3];
    }
    return v;
  }

  return { compose, valuesOf, NORMALS, STEPS };
});
