// volcast view's clip planes, a part of the page (viewer.js hands it its api): the scene's
// planes and those added here, at most 8 (render.clip_planes). "Add clip plane" adds one
// through the camera's centre facing away from the eye (a plane keeps the side its normal
// points to: the half beyond the centre stays); each plane has a slider that moves it along
// its normal and a button that removes it; a ctrl-drag on the image moves the last plane
// along its normal, a pixel up the world length of a pixel at the camera's centre.
'use strict';
(window.volcastParts = window.volcastParts || []).push((() => {
  let api = null, planes = [], diagonal = 1;
  const MAX_PLANES = 8;
  const $ = (id) => document.getElementById(id);

  function send(interacting) {
    api.render('clip_planes', planes.map((p) => ({ point: p.point.slice(), normal: p.normal.slice() })));
    api.schedule(interacting);
  }
  function move(i, distance, interacting) {
    const C = api.C;
    planes[i].point = C.add(planes[i].point, C.mul(C.unit(planes[i].normal), distance));
    send(interacting);
  }

  function list() {
    const box = $('clips');
    box.textContent = '';
    planes.forEach((p, i) => {
      const label = document.createElement('label');
      label.className = 'slider';
      label.textContent = `clip plane ${i + 1} `;
      const s = document.createElement('input');
      s.type = 'range'; s.min = '-500'; s.max = '500'; s.value = '0'; s.id = `clip-${i}`;
      // (the slider moves the plane by its offset from the middle, then comes back to it)
      const slid = (interacting) => { move(i, (diagonal * Number(s.value)) / 1000, interacting); s.value = '0'; };
      s.addEventListener('input', () => slid(true));
      s.addEventListener('change', () => slid(false));
      const remove = document.createElement('button');
      remove.id = `clip-remove-${i}`;
      remove.textContent = 'remove';
      remove.addEventListener('click', () => { planes.splice(i, 1); list(); send(false); });
      label.append(s, ' ', remove);
      box.appendChild(label);
    });
    const locked = (api.hello().locked || {}).clip_planes;
    $('add-clip').disabled = !!locked || planes.length >= MAX_PLANES;
    $('add-clip').title = locked || (planes.length >= MAX_PLANES ? `at most ${MAX_PLANES} clip planes` :
      'a plane through the camera\'s centre, facing away from the eye; ctrl-drag the image to move the last one');
  }

  function start(a, h) {
    api = a;
    planes = (h.render.clip_planes || []).map((p) => ({ point: p.point.slice(), normal: p.normal.slice() }));
    diagonal = a.C.len(a.C.sub(h.box[1], h.box[0])) || 1;
    $('add-clip').addEventListener('click', () => {
      const cam = api.camera(), C = api.C;
      planes.push({ point: cam.center.slice(), normal: C.unit(C.sub(cam.center, cam.eye)) });
      list();
      send(false);
    });
    list();
    window.volcastView.clipPlanes = () => JSON.parse(JSON.stringify(planes));
  }
  function ctrlDrag(dx, dy) {
    if (!planes.length) return;
    move(planes.length - 1, -dy * api.C.perPixel(api.camera(), api.canvas.height), true);
  }
  return { start, ctrlDrag };
})());
