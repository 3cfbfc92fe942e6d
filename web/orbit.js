// Orbit cameras on the client: the same formulas the server uses (src/server/protocol.cpp
// orbit_camera, base/camera.h look_at), so that the client's preview camera matches the
// camera of the frame that answers it to within rounding. The server's frame record carries
// the exact camera; this file only ever feeds previews and pan directions.
(function (root, factory) {
  if (typeof module === 'object' && module.exports) module.exports = factory();
  else root.IbracOrbit = factory();
})(typeof self !== 'undefined' ? self : this, function () {
  'use strict';
  const DEG = Math.PI / 180;
  // Limits the server enforces (docs/protocol.md section 4.2), kept a little inside.
  const MAX_ELEVATION = 89;

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const normalize = (a) => scale(a, 1 / Math.sqrt(dot(a, a)));

  // {azimuth, elevation, distance, target:[x,y,z], fov} -> {position, right, up, forward, focal}
  function orbitCamera(view, width, height) {
    const az = view.azimuth * DEG, el = view.elevation * DEG;
    const dir = [Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az)];
    const position = add(view.target, scale(dir, view.distance));
    const forward = normalize(sub(view.target, position));
    const right = normalize(cross(forward, [0, 1, 0]));
    const up = cross(right, forward);
    const focal = (0.5 * height) / Math.tan(0.5 * view.fov * DEG);
    return { width, height, position, right, up, forward, focal };
  }

  function copyView(v) {
    return { azimuth: v.azimuth, elevation: v.elevation, distance: v.distance,
             target: [v.target[0], v.target[1], v.target[2]], fov: v.fov };
  }

  // Turns by pixel deltas: `degPerPixel` of azimuth and elevation per pixel dragged.
  function orbit(view, dx, dy, degPerPixel) {
    const v = copyView(view);
    v.azimuth = wrapDegrees(v.azimuth - dx * degPerPixel);
    v.elevation = clamp(v.elevation + dy * degPerPixel, -MAX_ELEVATION, MAX_ELEVATION);
    return v;
  }

  // Moves the target in the image plane so that the scene follows the pointer: dx, dy are in
  // pixels of a view `viewHeight` pixels tall.
  function pan(view, dx, dy, viewHeight) {
    const v = copyView(view);
    const cam = orbitCamera(v, 1, 1);
    const worldPerPixel = (2 * v.distance * Math.tan(0.5 * v.fov * DEG)) / viewHeight;
    const move = add(scale(cam.right, -dx * worldPerPixel), scale(cam.up, dy * worldPerPixel));
    v.target = add(v.target, move);
    return v;
  }

  // Zooms by a factor (>1 moves away), within [minDistance, maxDistance].
  function zoom(view, factor, minDistance, maxDistance) {
    const v = copyView(view);
    v.distance = clamp(v.distance * factor, minDistance, maxDistance);
    return v;
  }

  function wrapDegrees(a) {
    a = a % 360;
    if (a > 180) a -= 360;
    if (a <= -180) a += 360;
    return a;
  }

  function clamp(x, lo, hi) { return Math.min(hi, Math.max(lo, x)); }

  function sameView(a, b) {
    return !!a && !!b && a.azimuth === b.azimuth && a.elevation === b.elevation &&
      a.distance === b.distance && a.fov === b.fov && a.target[0] === b.target[0] &&
      a.target[1] === b.target[1] && a.target[2] === b.target[2];
  }

  return { orbitCamera, orbit, pan, zoom, copyView, sameView, wrapDegrees, clamp, MAX_ELEVATION };
});
