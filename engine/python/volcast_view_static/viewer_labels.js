// volcast view's label list, a part of the page (viewer.js hands it its api): for a scene
// whose transfer function is a label map (transfer.labels), each label with a checkbox (shown
// or hidden: its opacity the scene's or 0) and its colour. Each change sends the whole map,
// {"transfer": {"labels": {label: [r, g, b, a], ...}}}; the saved scene holds it.
'use strict';
(window.volcastParts = window.volcastParts || []).push((() => {
  let api = null, labels = [];  // [label, r, g, b, a (the scene's)], and whether each is shown
  const $ = (id) => document.getElementById(id);
  const toSrgb = (x) => (x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055);
  const toLinear = (s) => (s <= 0.04045 ? s / 12.92 : Math.pow((s + 0.055) / 1.055, 2.4));
  const hex = (l) => '#' + [1, 2, 3].map((c) => Math.round(255 * Math.min(1, Math.max(0, toSrgb(l[c]))))
    .toString(16).padStart(2, '0')).join('');

  function send() {
    const map = {};
    for (const l of labels) map[String(l[0])] = [l[1], l[2], l[3], l.shown ? l[4] : 0];
    api.send('transfer', { labels: map });
    api.schedule(false);
  }

  function start(a, h) {
    api = a;
    labels = (h.labels || []).map((l) => Object.assign(l.slice(), { shown: l[4] > 0 }));
    // (a label the scene leaves transparent is shown, when checked, opaque)
    labels.forEach((l) => { if (!(l[4] > 0)) l[4] = 1; });
    $('labels-section').hidden = !labels.length;
    for (const l of labels) {
      const row = document.createElement('label');
      row.className = 'label-row';
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.id = `label-${l[0]}`;
      box.checked = l.shown;
      box.addEventListener('change', () => { l.shown = box.checked; send(); });
      const colour = document.createElement('input');
      colour.type = 'color';
      colour.id = `label-colour-${l[0]}`;
      colour.value = hex(l);
      colour.addEventListener('input', () => {
        [1, 3, 5].forEach((o, k) => { l[k + 1] = toLinear(parseInt(colour.value.substr(o, 2), 16) / 255); });
        send();
      });
      row.append(box, ` ${l[0]} `, colour);
      $('labels').appendChild(row);
    }
  }
  return { start };
})());
