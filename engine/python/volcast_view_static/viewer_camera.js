// volcast view's camera (viewer.js uses it): vectors, and the turntable a drag turns. A
// horizontal drag turns the eye about the volume's up axis (the scene camera's up as loaded),
// a vertical drag changes its elevation above that axis's horizon, kept within 89 degrees, and
// the camera's up stays that axis: the horizon stays level however far one drags. Also pan,
// zoom, a pixel's world length, and the elevation the browser tests read.
'use strict';
window.volcastCamera = (() => {
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const len = (a) => Math.sqrt(dot(a, a));
  const unit = (a) => mul(a, 1 / (len(a) || 1));
  const RADIANS_A_PIXEL = 0.008;
  const LIMIT = (89 * Math.PI) / 180;  // the elevation at most, either way

  function basis(cam) {
    const forward = sub(cam.center, cam.eye);
    const right = unit(cross(forward, cam.up));
    const up = unit(cross(right, forward));
    return { forward, right, up, dist: len(forward) };
  }
  // The eye's elevation above the horizon of `axis` (radians), and its direction on that horizon
  function place(cam, axis) {
    const offset = sub(cam.eye, cam.center);
    const r = len(offset) || 1;
    const elevation = Math.asin(Math.max(-1, Math.min(1, dot(offset, axis) / r)));
    let flat = sub(offset, mul(axis, dot(offset, axis)));
    // (an eye on the axis itself: its horizon direction is the one the camera's up points away from)
    if (len(flat) < 1e-9 * r) flat = mul(sub(cam.up, mul(axis, dot(cam.up, axis))), -Math.sign(dot(offset, axis)) || -1);
    return { r, elevation, flat: unit(flat) };
  }
  // The turntable: dx turns the eye about `axis` (a unit vector), dy raises or lowers it
  function orbit(cam, axis, dx, dy) {
    const p = place(cam, axis);
    const turn = -dx * RADIANS_A_PIXEL, c = Math.cos(turn), s = Math.sin(turn);
    // the horizon direction turned about the axis (Rodrigues, with flat perpendicular to the axis)
    const flat = add(mul(p.flat, c), mul(cross(axis, p.flat), s));
    const elevation = Math.max(-LIMIT, Math.min(LIMIT, p.elevation + dy * RADIANS_A_PIXEL));
    const offset = mul(add(mul(flat, Math.cos(elevation)), mul(axis, Math.sin(elevation))), p.r);
    cam.eye = add(cam.center, offset);
    cam.up = axis.slice();
  }
  // The world length of a pixel of a view `pixelsHigh` pixels high, in the plane through the
  // camera's centre (perspective: its height there, 2 d tan(fov_y / 2); orthographic: view_height)
  function perPixel(cam, pixelsHigh) {
    const height = cam.projection === 'orthographic' ? cam.view_height
      : 2 * len(sub(cam.center, cam.eye)) * Math.tan((cam.fov_y * Math.PI) / 360);
    return height / pixelsHigh;
  }
  function pan(cam, dx, dy, pixelsHigh) {
    const b = basis(cam), each = perPixel(cam, pixelsHigh);
    const move = add(mul(b.right, -dx * each), mul(b.up, dy * each));
    cam.eye = add(cam.eye, move);
    cam.center = add(cam.center, move);
  }
  function zoom(cam, factor) {
    if (cam.projection === 'orthographic') cam.view_height *= factor;
    else cam.eye = add(cam.center, mul(sub(cam.eye, cam.center), factor));
  }
  const degrees = (radians) => (radians * 180) / Math.PI;
  return {
    add, sub, mul, dot, cross, len, unit, basis, orbit, pan, zoom, perPixel,
    // the eye's elevation above the horizon of `axis`, in degrees, and the camera's roll: the
    // angle between its up and the plane of the axis and the view (0: the horizon level)
    elevation: (cam, axis) => degrees(place(cam, axis).elevation),
    roll: (cam, axis) => degrees(Math.asin(Math.max(-1, Math.min(1, dot(basis(cam).right, axis))))),
  };
})();
