// volcast view's overlays, a part of the page (viewer.js hands it its api): an orientation
// marker (the patient axes R/L, A/P, S/I drawn from the current camera, bottom left) and a scale
// bar (bottom right), on a canvas over the view. They are the page's alone: neither the frames,
// the saved EXR nor the saved scene holds them. The scale bar measures the plane through the
// camera's centre (perspective: 2 d tan(fov_y / 2) over the view's height in pixels, d the eye's
// distance to the centre; orthographic: view_height over it), a length of 1, 2 or 5 x 10^k
// world units (mm for a volume file with a patient frame) near a quarter of the view's width.
'use strict';
(window.volcastParts = window.volcastParts || []).push((() => {
  let api = null, hello = null, marker = {}, bar = null;
  const $ = (id) => document.getElementById(id);
  const AXES = [['R', 'L'], ['A', 'P'], ['S', 'I']];
  const COLOURS = { R: '#f66', L: '#f66', A: '#6d6', P: '#6d6', S: '#69f', I: '#69f' };

  // 1, 2 or 5 x 10^k, the largest not over `x`
  function roundDown(x) {
    const p = Math.pow(10, Math.floor(Math.log10(x)));
    return [5, 2, 1].map((m) => m * p).find((v) => v <= x * (1 + 1e-12)) || p;
  }

  function drawMarker(ctx, cam, W, H) {
    const b = api.C.basis(cam);
    const radius = Math.max(14, 0.09 * Math.min(W, H)), cx = radius + 14, cy = H - radius - 14;
    marker = {};
    ctx.font = `bold ${Math.max(10, Math.round(radius * 0.42))}px system-ui, sans-serif`;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.lineWidth = 2;
    // (the far half of each axis first, so that the near letters draw over it)
    const ends = [];
    for (const pair of AXES)
      for (const letter of pair) {
        const d = hello.patient.directions[letter];
        const x = api.C.dot(d, b.right), y = api.C.dot(d, b.up), toward = api.C.dot(d, b.forward) / b.dist;
        ends.push({ letter, x: cx + radius * x, y: cy - radius * y, toward });
      }
    ends.sort((p, q) => q.toward - p.toward);
    for (const e of ends) {
      ctx.strokeStyle = ctx.fillStyle = COLOURS[e.letter];
      ctx.globalAlpha = e.toward > 0.9 ? 0.35 : 1;  // (pointing away: behind the centre)
      ctx.beginPath();
      ctx.moveTo(cx, cy);
      ctx.lineTo(cx + 0.72 * (e.x - cx), cy + 0.72 * (e.y - cy));
      ctx.stroke();
      ctx.fillText(e.letter, e.x, e.y);
      marker[e.letter] = [e.x, e.y, e.toward];
    }
    ctx.globalAlpha = 1;
  }

  function drawBar(ctx, cam, W, H) {
    const each = api.C.perPixel(cam, H);
    const length = roundDown(0.25 * W * each), pixels = length / each;
    const x1 = W - 12, x0 = x1 - pixels, y = H - 14;
    ctx.fillStyle = '#000';
    ctx.globalAlpha = 0.5;
    ctx.fillRect(x0 - 1, y - 3, pixels + 2, 6);
    ctx.globalAlpha = 1;
    ctx.fillStyle = '#fff';
    ctx.fillRect(x0, y - 2, pixels, 4);
    const label = `${Number(length.toPrecision(3))}${hello.patient.frame ? ' mm' : ''}`;
    ctx.font = `${Math.max(10, Math.round(H * 0.04))}px system-ui, sans-serif`;
    ctx.textAlign = 'right';
    ctx.textBaseline = 'bottom';
    ctx.fillText(label, x1, y - 5);
    bar = { length, pixels, label, row: y, left: x0, right: x1 };
  }

  function moved(cam) {
    if (!api || !cam) return;
    const o = $('overlay'), view = api.canvas;
    if (o.width !== view.width || o.height !== view.height) {
      o.width = view.width; o.height = view.height;
      o.style.width = view.style.width; o.style.height = view.style.height;
    }
    const ctx = o.getContext('2d');
    ctx.clearRect(0, 0, o.width, o.height);
    marker = {};
    bar = null;
    if ($('show-marker').checked) drawMarker(ctx, cam, o.width, o.height);
    if ($('show-scale').checked) drawBar(ctx, cam, o.width, o.height);
  }

  function start(a, h) {
    api = a;
    hello = h;
    for (const id of ['show-marker', 'show-scale']) $(id).addEventListener('change', () => moved(api.camera()));
    // (for the browser tests: where each letter is drawn and what the bar states)
    Object.assign(window.volcastView, {
      marker: () => JSON.parse(JSON.stringify(marker)),
      scaleBar: () => (bar ? Object.assign({}, bar) : null),
    });
  }
  return { start, moved };
})());
