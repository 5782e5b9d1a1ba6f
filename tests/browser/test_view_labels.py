"""volcast view's label list in a real browser (Debian's chromium, headless, driven by selenium
with real waits), on a label map of three balls coloured red, green and blue: unchecking a
label removes its colour from the image and checking it brings it back, a new colour shows,
the saved scene renders the viewer's converged frame, and bad label messages are refused.
"""
import json
import os
import subprocess
import urllib.request

import numpy as np
import pytest

from conftest import CLI, Viewer
from test_view_controls import SIZE, canvas_pixels, converged, saved_scene, stats

import volcast

COLOURS = {"1": [1, 0, 0, 1], "2": [0, 1, 0, 1], "3": [0, 0, 1, 1]}


@pytest.fixture(scope="module")
def label_scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("labels")
    z, y, x = np.mgrid[0:32, 0:32, 0:32]
    labels = np.zeros((32, 32, 32), np.uint8)
    for label, (cx, cy, cz) in ((1, (9, 16, 16)), (2, (16, 16, 16)), (3, (23, 16, 16))):
        labels[(x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 <= 16] = label
    volcast.write_volume(volcast.Volume(labels), str(d / "balls.nrrd"))
    path = d / "balls.json"
    path.write_text(json.dumps({"volume": {"file": "balls.nrrd"}, "transfer": {"labels": COLOURS},
                                "lights": [], "render": {"background": [0, 0, 0]}}))
    return str(path)


@pytest.fixture(scope="module")
def page(label_scene, browser):
    v = Viewer([label_scene, "--passes", "2"], os.path.dirname(label_scene))
    browser.get(v.url + f"&size={SIZE}")
    converged(browser)
    browser.viewer = v
    yield browser
    v.close()


def share(image, channel):
    """The pixels where `channel` (0 red, 1 green, 2 blue) is bright and the others dark"""
    rgb = image[..., :3].astype(float)
    others = [c for c in range(3) if c != channel]
    return int(np.sum((rgb[..., channel] > 60) & (rgb[..., others].max(axis=-1) < 0.5 * rgb[..., channel])))


def test_unchecking_a_label_removes_its_colour_and_checking_brings_it_back(page):
    before = canvas_pixels(page)
    assert all(share(before, c) > 20 for c in range(3))  # (the three balls)
    box = page.find_element("id", "label-2")
    assert box.is_selected()
    frames = stats(page)["frames"]
    box.click()
    converged(page, frames)
    hidden = canvas_pixels(page)
    assert share(hidden, 1) == 0 and share(hidden, 0) > 20 and share(hidden, 2) > 20
    assert saved_scene(page, page.viewer)["transfer"]["labels"]["2"][3] == 0
    frames = stats(page)["frames"]
    box.click()
    converged(page, frames)
    assert share(canvas_pixels(page), 1) > 20
    assert saved_scene(page, page.viewer)["transfer"]["labels"]["2"] == [0, 1, 0, 1]
    assert stats(page)["errors"] == []


def test_a_labels_new_colour_shows_and_the_saved_scene_renders_the_frame(page, tmp_path):
    frames = stats(page)["frames"]
    # (a colour input's value set as its picker sets it, then its input event)
    page.execute_script("""const c = document.getElementById('label-colour-1');
        c.value = '#ffff00'; c.dispatchEvent(new Event('input'));""")
    converged(page, frames)
    image = canvas_pixels(page)[..., :3].astype(float)
    yellow = np.sum((image[..., 0] > 60) & (image[..., 1] > 0.8 * image[..., 0]) & (image[..., 2] < 0.3 * image[..., 0]))
    assert yellow > 20 and share(canvas_pixels(page), 0) == 0
    saved = saved_scene(page, page.viewer)
    assert saved["transfer"]["labels"]["1"] == pytest.approx([1, 1, 0, 1])
    v = page.viewer
    shown = tmp_path / "shown.exr"
    shown.write_bytes(urllib.request.urlopen(
        f"{v.base}/frame.exr?token={v.token}&session={stats(page)['session']}&which=shown", timeout=120).read())
    (tmp_path / "saved.json").write_text(json.dumps(saved))
    r = subprocess.run([CLI, "render", str(tmp_path / "saved.json"), "-q", "-o", str(tmp_path / "cli.exr")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = subprocess.run([CLI, "diff", str(tmp_path / "cli.exr"), str(shown), "--max-abs", "1e-6"],
                       capture_output=True, text=True, timeout=60)
    assert d.returncode == 0, d.stdout + d.stderr


def test_bad_label_messages_are_refused_with_the_key(page):
    def send(message):
        return page.execute_async_script("""
            const done = arguments[arguments.length - 1];
            const ws = new WebSocket(`ws://${location.host}/ws?token=${new URLSearchParams(location.search).get('token')}`);
            ws.onmessage = (e) => {
              if (typeof e.data !== 'string') return;
              const m = JSON.parse(e.data);
              if (m.type === 'hello') ws.send(arguments[0]);
              else if (m.type === 'error') { ws.close(); done(m.message); }
            };""", json.dumps(message))
    page.set_script_timeout(120)
    for labels, expected in ((["1"], "transfer.labels: expected an object"),
                             ({"7": [1, 0, 0, 1]}, 'transfer.labels: "7" is not one of this scene\'s labels (1, 2, 3)'),
                             ({"1": [1, 0, 0, 2]}, 'transfer.labels."1": expected [r, g, b, a]'),
                             ({"1": [-1, 0, 0, 1]}, 'transfer.labels."1": expected [r, g, b, a]'),
                             ({"1": [1, 0, 0]}, 'transfer.labels."1": expected [r, g, b, a]')):
        message = send({"type": "state", "transfer": {"labels": labels}})
        assert message.startswith(expected), (labels, message)
