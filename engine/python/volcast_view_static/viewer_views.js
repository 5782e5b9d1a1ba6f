// volcast view's anatomical views and colour map, a part of the page (viewer.js hands it its
// api). The six view buttons put the eye where the CLI's --view puts it: on that side of the
// camera's centre at its distance, up toward S (A for superior and inferior), in the patient
// frame the server read from the volume file (hello.views, from volcast.anatomical_view). The
// colour-map menu, window and level send {"colormap": {name, window, level}}: the server
// makes the transfer function the CLI's --colormap NAME --window W --level L makes.
'use strict';
(window.volcastParts = window.volcastParts || []).push((() => {
  let api = null, range = [0, 1];
  let windowed = false;  // (window or level set: until then the map spans the volume's range, as the CLI's without them)
  const $ = (id) => document.getElementById(id);
  const WINDOW_STEPS = 1000;  // the sliders' steps: window over (0, 2 x range], level over the range +- half

  function showView(name) {
    const cam = api.camera(), v = api.hello().views[name], C = api.C;
    const dist = C.len(C.sub(cam.eye, cam.center));
    cam.eye = C.add(cam.center, C.mul(v.direction, dist));
    cam.up = v.up.slice();
    // (a drag then turns the eye about the patient's long axis, S, whatever the scene's up)
    api.setAxis(api.hello().patient.directions.S);
    api.schedule(false);
  }

  const span = () => range[1] - range[0];
  const windowOf = (t) => (2 * span() * Math.max(1, t)) / WINDOW_STEPS;
  const levelOf = (t) => range[0] - span() / 2 + (2 * span() * t) / WINDOW_STEPS;
  function sendColormap(interacting) {
    const name = $('colormap').value;
    if (!name) return;
    api.send('colormap', windowed ? { name, window: Number($('window').value), level: Number($('level').value) } : { name });
    api.schedule(interacting);
  }
  function slid(interacting) {
    windowed = true;
    $('window').value = String(Number(windowOf(Number($('window-slider').value)).toPrecision(6)));
    $('level').value = String(Number(levelOf(Number($('level-slider').value)).toPrecision(6)));
    sendColormap(interacting);
  }
  function typed() {
    // (a field being typed into, empty: nothing sent until it holds a number)
    if (['window', 'level'].some((id) => $(id).value.trim() === '' || !Number.isFinite(Number($(id).value)))) return;
    $('window-slider').value = String(Math.round((Number($('window').value) * WINDOW_STEPS) / (2 * span())));
    $('level-slider').value = String(Math.round(((Number($('level').value) - range[0] + span() / 2) * WINDOW_STEPS) / (2 * span())));
    windowed = true;
    sendColormap(false);
  }

  function start(a, h) {
    api = a;
    for (const name of Object.keys(h.views)) {
      const b = document.createElement('button');
      b.id = `view-${name}`;
      b.textContent = name;
      b.title = `the eye ${name === 'left' || name === 'right' ? 'to the patient\'s ' + name : name}: volcast render --view ${name}` +
        (h.patient.frame ? ` (the file's patient frame, ${h.patient.frame})` : ' (the grid\'s axes taken as RAS: the volume gives no patient frame)');
      b.addEventListener('click', () => showView(name));
      $('views').appendChild(b);
    }
    range = [h.range[0], h.range[1] > h.range[0] ? h.range[1] : h.range[0] + 1];
    for (const name of h.colormaps) {
      const o = document.createElement('option');
      o.textContent = name;
      $('colormap').appendChild(o);
    }
    $('window').value = String(Number(span().toPrecision(6)));
    $('level').value = String(Number(((range[0] + range[1]) / 2).toPrecision(6)));
    $('window-slider').value = String(WINDOW_STEPS / 2);
    $('level-slider').value = String(WINDOW_STEPS / 2);
    const off = !h.editable;
    ['colormap', 'window', 'level', 'window-slider', 'level-slider'].forEach((id) => { $(id).disabled = off; });
    $('colormap').addEventListener('change', () => sendColormap(false));
    $('window').addEventListener('change', typed);
    $('level').addEventListener('change', typed);
    for (const id of ['window-slider', 'level-slider']) {
      $(id).addEventListener('input', () => slid(true));
      $(id).addEventListener('change', () => slid(false));
    }
    // (a preset replaces the transfer function: the colour map is the preset's own again)
    $('preset').addEventListener('change', () => { $('colormap').value = ''; });
  }
  return { start };
})());
