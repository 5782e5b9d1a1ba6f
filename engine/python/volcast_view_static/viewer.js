// volcast view's page (engine/python/volcast_view.py): sends the view as JSON state
// messages over the WebSocket, draws the frames the server streams back. No framework, no
// build step. window.volcastStats holds what the page measured (frames, input-to-display
// latency by frame kind, errors): the browser tests and bench/run_view.sh read it. The parts
// loaded before it (viewer_views.js, viewer_overlay.js) push themselves on window.volcastParts
// and are handed `api` (below): start(api, hello), moved(cam) whenever the view is sent or
// the canvas resized, transfer(points) when the server sends the control points, ctrlDrag(dx,
// dy) for a ctrl-drag on the image.
'use strict';
(() => {
  const params = new URLSearchParams(location.search);
  const token = params.get('token') || '';
  const $ = (id) => document.getElementById(id);
  const canvas = $('view'), ctx = canvas.getContext('2d');
  // The view: a square of ?size=N pixels, or (without it) of the room the page gives it,
  // following the window
  const fixedSize = Number(params.get('size')) || 0;
  let largest = 2048;  // a side, at most: the server's --max-pixels (hello.max_pixels) sets it
  function fitView() {
    const room = Math.min($('stage').clientWidth, window.innerHeight - 60);
    const size = Math.min(largest, Math.max(16, fixedSize || 8 * Math.floor(Math.max(128, Math.min(2048, room)) / 8)));
    if (size === canvas.width && canvas.style.width) return false;
    canvas.width = canvas.height = size;
    canvas.style.width = canvas.style.height = size + 'px';
    return true;
  }
  fitView();
  let resizeTimer = null;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { if (fitView()) { tell('moved', cam); schedule(false); } }, 200);
  });
  const tfCanvas = $('tf'), tfCtx = tfCanvas.getContext('2d');
  const stats = window.volcastStats = {
    frames: 0, kinds: {}, latencies: { draft: [], full: [], refine: [] }, errors: [], session: null,
    last: null, converged: false, sent: 0, times: [], draftWidths: [],
  };

  // --- vectors and the camera's turntable (viewer_camera.js) ---
  const C = window.volcastCamera;
  const { unit } = C;

  // --- the view ---
  let hello = null, ws = null, seq = 0;
  let cam = null, points = [], renderChanged = {}, transferChanged = null, qualityChanged = null, selected = -1;
  let lightChanged = null, extra = {};
  const sentAt = new Map();
  const parts = window.volcastParts || [];
  const tell = (what, ...args) => parts.forEach((p) => p[what] && p[what](...args));

  // The turntable's axis: the scene camera's up as loaded (Reset view), the patient's S after a
  // view button (viewer_views.js)
  let upAxis = [0, 1, 0];
  const basis = () => C.basis(cam);
  const orbit = (dx, dy) => C.orbit(cam, upAxis, dx, dy);
  const pan = (dx, dy) => C.pan(cam, dx, dy, canvas.height);
  const zoom = (factor) => C.zoom(cam, factor);

  // --- messages ---
  let scheduled = false, pendingInteracting = false;
  function schedule(interacting) {
    pendingInteracting = interacting;
    if (!interacting) { flush(); return; }
    if (scheduled) return;
    scheduled = true;
    requestAnimationFrame(() => { scheduled = false; flush(); });
  }
  function flush() {
    if (!ws || ws.readyState !== WebSocket.OPEN || !cam) return;
    const msg = {
      type: 'state', seq: ++seq, interacting: pendingInteracting, viewport: [canvas.width, canvas.height],
      camera: { eye: cam.eye, center: cam.center, up: cam.up, projection: cam.projection, fov_y: cam.fov_y,
        view_height: cam.view_height },
    };
    if (transferChanged) { msg.transfer = transferChanged; transferChanged = null; }
    if (qualityChanged) { msg.quality = qualityChanged; qualityChanged = null; }
    if (lightChanged) { msg.lights = lightChanged; lightChanged = null; }
    if (Object.keys(renderChanged).length) { msg.render = renderChanged; renderChanged = {}; }
    Object.assign(msg, extra);
    extra = {};
    tell('moved', cam);
    sentAt.set(seq, performance.now());
    if (sentAt.size > 500) sentAt.delete(sentAt.keys().next().value);
    stats.sent++;
    ws.send(JSON.stringify(msg));
  }
  function setMessage(text, error) {
    $('message').textContent = text;
    $('message').className = error ? 'note error' : 'note';
  }

  let lastEstimate = null;  // the last full frame's error estimate (render.tolerance), or null
  async function onFrame(buffer) {
    const view = new DataView(buffer);
    const n = view.getUint32(0);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, n)));
    const blob = new Blob([new Uint8Array(buffer, 4 + n)], { type: 'image/' + header.format });
    const bitmap = await createImageBitmap(blob);
    ctx.imageSmoothingEnabled = true;
    ctx.drawImage(bitmap, 0, 0, canvas.width, canvas.height);
    bitmap.close();
    const t0 = sentAt.get(header.seq);
    // input to display: from sending the view this frame shows to drawing it
    if (t0 !== undefined) stats.latencies[header.kind].push(performance.now() - t0);
    stats.times.push([performance.now(), header.kind]);
    if (header.kind === 'draft') stats.draftWidths.push(header.width);
    stats.frames++;
    stats.kinds[header.kind] = (stats.kinds[header.kind] || 0) + 1;
    stats.last = header;
    stats.converged = header.kind !== 'draft' && header.converged && header.seq === seq;
    const what = header.kind === 'draft' ? `draft ${header.width}x${header.height}`
      : header.kind === 'full' ? `full ${header.width}x${header.height}`
      : `pass ${header.pass + 1}${header.converged ? ', converged' : ''}`;
    // (with render.tolerance: the full frame's error estimate, docs/model.md 18.1)
    if (header.kind === 'full') lastEstimate = header.estimate || null;
    const est = header.kind !== 'draft' && lastEstimate
      ? `, error estimate RMSE ${lastEstimate.rmse.toExponential(1)} (tolerance ${lastEstimate.tolerance}: ` +
        `${lastEstimate.met ? 'met' : 'above'})` : '';
    $('state').textContent = what + est;
    $('device').textContent = `${header.backend} on ${header.device}`;
    const lat = t0 !== undefined ? `, input to display ${(performance.now() - t0).toFixed(0)} ms` : '';
    $('timing').textContent = `frame ${header.render_ms.toFixed(1)} ms${lat}`;
  }

  let drawing = Promise.resolve();  // the frames drawn so far, in order
  function connect() {
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    ws = new WebSocket(`${scheme}://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.binaryType = 'arraybuffer';
    ws.onmessage = (e) => {
      // Frames are drawn in the order they came: each one's decoding waits for the one before
      // (decoded at once, an older frame finishing after a newer one drew over it and left the
      // page showing a pass before the last, never converged)
      if (typeof e.data !== 'string') { drawing = drawing.then(() => onFrame(e.data)).catch(() => {}); return; }
      const msg = JSON.parse(e.data);
      if (msg.type === 'hello') start(msg);
      else if (msg.type === 'error') { stats.errors.push(msg.message); setMessage(msg.message, true); }
      else if (msg.type === 'transfer') { points = msg.points; selected = -1; drawTransfer(); tell('transfer', points); }
      else if (msg.type === 'render') showStep(msg.render.step);
    };
    ws.onclose = () => { $('state').textContent = 'disconnected'; };
  }

  // --- the controls ---
  const stepScale = { lo: 1, hi: 1 };
  function start(h) {
    hello = h;
    stats.session = h.session;
    $('title').textContent = `volcast view: ${h.name}`;
    $('device').textContent = h.device;
    cam = Object.assign({}, h.camera);
    upAxis = unit(h.camera.up);
    points = h.transfer.points;
    $('tf-note').textContent = !h.editable ? `this scene's transfer function (${h.transfer.kind}) is not edited here`
      : h.transfer.kind === 'points' ? 'drag a point; click to add one; double-click to remove it'
      : `the scene's ${h.transfer.kind} are not control points: click to start control points, or pick a preset`;
    for (const name of h.presets) {
      const o = document.createElement('option');
      o.textContent = name;
      $('preset').appendChild(o);
    }
    if (h.preset) $('preset').value = h.preset;  // (the scene's own preset, not "-")
    $('preset').disabled = !h.editable;
    $('colour').disabled = !h.editable;
    largest = Math.min(4096, Math.floor(Math.sqrt(h.max_pixels)));
    fitView();
    stepScale.lo = h.finest_spacing / 8; stepScale.hi = h.finest_spacing * 4;
    showStep(h.render.step);
    $('mode').value = h.render.mode;
    const [lo, hi] = h.range;
    const iso = h.render.iso_value;
    $('iso').value = String(Math.round(1000 * (hi > lo ? (iso - lo) / (hi - lo) : 0.5)));
    $('iso-out').textContent = iso.toPrecision(4);
    $('projection').value = cam.projection;
    $('shading').checked = h.shaded;
    $('light').value = 'scene';
    buildCrop(h);
    // The settings this scene cannot take (the compatibility table's, docs/compatibility.md):
    // a mode it refuses is disabled with the table's reason; a key none of whose other
    // choices it takes is shown, not changed
    const refusedModes = (h.refused || {}).mode || {};
    Array.from($('mode').options).forEach((o) => {
      if (refusedModes[o.value]) { o.disabled = true; o.title = refusedModes[o.value]; }
    });
    const locked = h.locked || {};
    const lock = (ids, why) => ids.forEach((id) => { $(id).disabled = true; $(id).title = why; });
    if (locked.mode) lock(['mode', 'iso'], locked.mode);
    if (locked.crop) lock(['crop-on', 'crop-invert'], locked.crop);
    if (locked.crop) cropSliders.forEach((s) => { s.disabled = true; s.title = locked.crop; });
    drawTransfer();
    tell('start', api, h);
    schedule(false);
  }
  function showStep(step) {
    $('step').value = String(Math.round(100 * Math.log(step / stepScale.lo) / Math.log(stepScale.hi / stepScale.lo)));
    $('step-out').textContent = step.toPrecision(3);
  }
  $('quality').addEventListener('change', () => { qualityChanged = $('quality').value; schedule(false); });
  const isoValue = () => {
    const [lo, hi] = hello.range;
    return lo + (hi - lo) * Number($('iso').value) / 1000;
  };
  const stepValue = () => stepScale.lo * Math.pow(stepScale.hi / stepScale.lo, Number($('step').value) / 100);
  $('step').addEventListener('input', () => {
    renderChanged.step = stepValue(); $('step-out').textContent = renderChanged.step.toPrecision(3); schedule(true);
  });
  $('step').addEventListener('change', () => { renderChanged.step = stepValue(); schedule(false); });
  $('iso').addEventListener('input', () => {
    renderChanged.iso_value = isoValue(); $('iso-out').textContent = renderChanged.iso_value.toPrecision(4); schedule(true);
  });
  $('iso').addEventListener('change', () => { renderChanged.iso_value = isoValue(); schedule(false); });
  $('mode').addEventListener('change', () => {
    renderChanged.mode = $('mode').value;
    if (renderChanged.mode === 'isosurface') renderChanged.iso_value = isoValue();
    schedule(false);
  });
  $('projection').addEventListener('change', () => {
    const b = basis();
    if ($('projection').value === 'orthographic') cam.view_height = 2 * b.dist * Math.tan((cam.fov_y * Math.PI) / 360);
    cam.projection = $('projection').value;
    schedule(false);
  });
  $('shading').addEventListener('change', () => { renderChanged.shading = $('shading').checked; schedule(false); });
  // the scene's lights, one directional light along the view (turning with the eye), or none
  $('light').addEventListener('change', () => {
    lightChanged = $('light').value;
    if (lightChanged !== 'none' && !$('shading').checked) { $('shading').checked = true; renderChanged.shading = true; }
    schedule(false);
  });
  $('reset-view').addEventListener('click', () => {
    cam = Object.assign({}, hello.camera);
    upAxis = unit(hello.camera.up);
    schedule(false);
  });
  $('preset').addEventListener('change', () => {
    if (!$('preset').value) return;
    transferChanged = { preset: $('preset').value };
    schedule(false);
  });

  // The crop box: six sliders over the volume's box (the clip planes: viewer_clips.js)
  let cropSliders = [];
  function cropValue() {
    const [lo, hi] = hello.box;
    const v = cropSliders.map((s, i) => lo[i % 3] + (hi[i % 3] - lo[i % 3]) * Number(s.value) / 1000);
    return { min: [Math.min(v[0], v[3]), Math.min(v[1], v[4]), Math.min(v[2], v[5])],
      max: [Math.max(v[0], v[3]), Math.max(v[1], v[4]), Math.max(v[2], v[5])], invert: $('crop-invert').checked };
  }
  function cropChanged(interacting) {
    renderChanged.crop = $('crop-on').checked ? cropValue() : null;
    schedule(interacting);
  }
  function buildCrop(h) {
    const box = $('crop');
    const crop = h.render.crop;
    ['x min', 'y min', 'z min', 'x max', 'y max', 'z max'].forEach((name, i) => {
      const label = document.createElement('label');
      label.className = 'slider';
      label.textContent = name + ' ';
      const s = document.createElement('input');
      s.type = 'range'; s.min = '0'; s.max = '1000';
      const a = i % 3, [lo, hi] = h.box;
      const value = crop ? (i < 3 ? crop.min[a] : crop.max[a]) : (i < 3 ? lo[a] : hi[a]);
      s.value = String(Math.round(1000 * (hi[a] > lo[a] ? (value - lo[a]) / (hi[a] - lo[a]) : 0)));
      s.addEventListener('input', () => { if ($('crop-on').checked) cropChanged(true); });
      s.addEventListener('change', () => { if ($('crop-on').checked) cropChanged(false); });
      label.appendChild(s);
      box.appendChild(label);
      cropSliders.push(s);
    });
    $('crop-on').checked = !!crop;
    $('crop-invert').checked = !!(crop && crop.invert);
    $('crop-on').addEventListener('change', () => cropChanged(false));
    $('crop-invert').addEventListener('change', () => { if ($('crop-on').checked) cropChanged(false); });
  }

  // --- the transfer-function editor ---
  const linearToSrgb = (x) => (x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055);
  const srgbToLinear = (s) => (s <= 0.04045 ? s / 12.92 : Math.pow((s + 0.055) / 1.055, 2.4));
  const hex = (p) => '#' + [1, 2, 3].map((c) => Math.round(255 * Math.min(1, Math.max(0, linearToSrgb(p[c]))))
    .toString(16).padStart(2, '0')).join('');
  // (the value range inset by 8 pixels a side, so that the end points can be grabbed)
  const tfPad = 8;
  const tfX = (v) => { const [lo, hi] = hello.range; return tfPad + ((v - lo) / ((hi - lo) || 1)) * (tfCanvas.width - 2 * tfPad); };
  const tfV = (x) => { const [lo, hi] = hello.range; return lo + ((x - tfPad) / (tfCanvas.width - 2 * tfPad)) * ((hi - lo) || 1); };
  const tfY = (a) => tfCanvas.height - 4 - a * (tfCanvas.height - 8);
  const tfA = (y) => Math.min(1, Math.max(0, (tfCanvas.height - 4 - y) / (tfCanvas.height - 8)));
  function drawTransfer() {
    if (!hello) return;
    const W = tfCanvas.width, H = tfCanvas.height;
    tfCtx.clearRect(0, 0, W, H);
    const hist = hello.histogram, top = Math.log1p(Math.max(...hist, 1));
    tfCtx.fillStyle = '#3a3a44';
    hist.forEach((c, i) => {
      const h = (Math.log1p(c) / top) * (H - 8);
      const w = (W - 2 * tfPad) / hist.length;
      tfCtx.fillRect(tfPad + i * w, H - h, w + 0.5, h);
    });
    if (!points.length) return;
    tfCtx.strokeStyle = '#ddd';
    tfCtx.beginPath();
    points.forEach((p, i) => (i ? tfCtx.lineTo(tfX(p[0]), tfY(p[4])) : tfCtx.moveTo(tfX(p[0]), tfY(p[4]))));
    tfCtx.stroke();
    points.forEach((p, i) => {
      tfCtx.fillStyle = hex(p);
      tfCtx.strokeStyle = i === selected ? '#ff0' : '#000';
      tfCtx.beginPath();
      tfCtx.arc(tfX(p[0]), tfY(p[4]), 5, 0, 2 * Math.PI);
      tfCtx.fill();
      tfCtx.stroke();
    });
  }
  function colourAt(v) {
    if (!points.length) return [1, 1, 1];
    let i = 0;
    while (i < points.length && points[i][0] < v) i++;
    if (i === 0) return points[0].slice(1, 4);
    if (i === points.length) return points[points.length - 1].slice(1, 4);
    const a = points[i - 1], b = points[i], t = (v - a[0]) / ((b[0] - a[0]) || 1);
    return [1, 2, 3].map((c) => a[c] + t * (b[c] - a[c]));
  }
  function transferEdited(interacting) {
    transferChanged = { points: points.map((p) => p.slice()) };
    drawTransfer();
    schedule(interacting);
  }
  let dragging = -1;
  const tfPos = (e) => {
    const r = tfCanvas.getBoundingClientRect();
    return [((e.clientX - r.left) * tfCanvas.width) / r.width, ((e.clientY - r.top) * tfCanvas.height) / r.height];
  };
  function hit(x, y) {
    for (let i = 0; i < points.length; i++)
      if (Math.hypot(tfX(points[i][0]) - x, tfY(points[i][4]) - y) <= 7) return i;
    return -1;
  }
  tfCanvas.addEventListener('pointerdown', (e) => {
    if (!hello || !hello.editable) return;
    const [x, y] = tfPos(e);
    let i = hit(x, y);
    if (i < 0) {
      const v = tfV(x);
      points.push([v, ...colourAt(v), tfA(y)]);
      points.sort((a, b) => a[0] - b[0]);
      i = points.findIndex((p) => p[0] === v);
    }
    selected = dragging = i;
    $('colour').value = hex(points[i]);
    tfCanvas.setPointerCapture(e.pointerId);
    transferEdited(true);
  });
  tfCanvas.addEventListener('pointermove', (e) => {
    if (dragging < 0) return;
    const [x, y] = tfPos(e);
    const [lo, hi] = hello.range;
    const left = dragging > 0 ? points[dragging - 1][0] : lo - (hi - lo);
    const right = dragging < points.length - 1 ? points[dragging + 1][0] : hi + (hi - lo);
    points[dragging][0] = Math.min(right, Math.max(left, tfV(x)));
    points[dragging][4] = tfA(y);
    transferEdited(true);
  });
  tfCanvas.addEventListener('pointerup', () => { if (dragging >= 0) { dragging = -1; transferEdited(false); } });
  tfCanvas.addEventListener('dblclick', (e) => {
    if (!hello || !hello.editable) return;
    const [x, y] = tfPos(e);
    const i = hit(x, y);
    if (i >= 0 && points.length > 1) { points.splice(i, 1); selected = -1; transferEdited(false); }
  });
  $('colour').addEventListener('input', () => {
    if (selected < 0 || !points[selected]) return;
    const c = $('colour').value;
    [1, 3, 5].forEach((o, k) => { points[selected][k + 1] = srgbToLinear(parseInt(c.substr(o, 2), 16) / 255); });
    transferEdited(false);
  });

  // (for the browser tests: the control points, and where point i is drawn in page pixels)
  window.volcastView = {
    points: () => points.map((p) => p.slice()),
    camera: () => JSON.parse(JSON.stringify(cam)),
    sceneCamera: () => JSON.parse(JSON.stringify(hello.camera)),
    elevation: () => C.elevation(cam, upAxis),
    roll: () => C.roll(cam, upAxis),
    pointOnPage: (i) => {
      const r = tfCanvas.getBoundingClientRect();
      return [r.left + (tfX(points[i][0]) * r.width) / tfCanvas.width, r.top + (tfY(points[i][4]) * r.height) / tfCanvas.height];
    },
  };

  // What the parts may read and change: the camera (changed in place, then schedule), keys
  // of the next message (send), the elements
  const api = {
    $, C, canvas, camera: () => cam, hello: () => hello, schedule,
    send: (key, value) => { extra[key] = value; },
    render: (key, value) => { renderChanged[key] = value; },
    setAxis: (axis) => { upAxis = unit(axis); },
  };

  // --- orbit, pan and zoom: mouse, wheel and touch ---
  const pointers = new Map();
  let last = null, pinch = 0, wheelTimer = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    if (!cam) return;
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    // (ctrl-drag: the parts' (viewer_clips.js moves a clip plane); shift- or right-drag: pan)
    last = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey, part: e.ctrlKey };
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      pinch = Math.hypot(a[0] - b[0], a[1] - b[1]);
    }
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!last || !pointers.has(e.pointerId)) return;
    pointers.set(e.pointerId, [e.clientX, e.clientY]);
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const d = Math.hypot(a[0] - b[0], a[1] - b[1]);
      if (pinch > 0 && d > 0) zoom(pinch / d);
      pinch = d;
    } else {
      const dx = e.clientX - last.x, dy = e.clientY - last.y;
      last.x = e.clientX; last.y = e.clientY;
      if (last.part) tell('ctrlDrag', dx, dy); else if (last.pan) pan(dx, dy); else orbit(dx, dy);
    }
    schedule(true);
  });
  const release = (e) => {
    pointers.delete(e.pointerId);
    if (pointers.size === 0 && last) { last = null; pinch = 0; schedule(false); }
  };
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('wheel', (e) => {
    if (!cam) return;
    e.preventDefault();
    zoom(Math.exp(e.deltaY * 0.0015));
    schedule(true);
    clearTimeout(wheelTimer);
    wheelTimer = setTimeout(() => schedule(false), 250);
  }, { passive: false });

  // --- downloads ---
  const download = (path, name, extra = '') => {
    const a = document.createElement('a');
    a.href = `${path}?token=${encodeURIComponent(token)}&session=${stats.session}${extra}`;
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
  };
  $('save-scene').addEventListener('click', () => download('scene.json', 'volcast-scene.json'));
  // (the frame on screen: the full-quality frame averaged with the passes so far)
  $('save-exr').addEventListener('click', () => download('frame.exr', 'volcast-frame.exr', '&which=shown'));
  $('save-png').addEventListener('click', () => download('frame.png', 'volcast-frame.png', '&which=shown'));

  connect();
})();
