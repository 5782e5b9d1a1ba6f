"""volcast view's anatomical views and colour map in a real browser (Debian's chromium,
headless, driven by selenium with real waits): each view button gives the frame `volcast render
--view NAME` gives of the same scene, within 1e-6; the colour-map menu, window and level give
the frame of `volcast render --colormap NAME --window W --level L`, and the saved scene renders
the converged frame on screen.
"""
import itertools
import json
import os
import subprocess
import urllib.request

import numpy as np
import pytest

from conftest import CLI, ML_SCENE, Viewer
from test_view_controls import SIZE, canvas_pixels, converged, drag, saved_scene, stats, view

import volcast

VIEWS = ("anterior", "posterior", "left", "right", "superior", "inferior")


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    """The controls' scene with its camera given (the CLI reframes a default camera after
    --view and --colormap; a given one it keeps), SIZE pixels a side"""
    d = tmp_path_factory.mktemp("looks")
    path = d / "ml-camera.json"
    path.write_text(json.dumps(ML_SCENE))
    cam = json.loads(volcast.load_scene(str(path)).state_json())["camera"]
    cam.update(width=SIZE, height=SIZE, up=[0, 1, 0])  # (not S: after a view button the turntable turns about S)
    path.write_text(json.dumps(dict(ML_SCENE, camera=cam)))
    return str(path)


@pytest.fixture(scope="module")
def looks_viewer(scene_file):
    v = Viewer([scene_file, "--passes", "2"], os.path.dirname(scene_file))
    yield v
    v.close()


@pytest.fixture(scope="module")
def page(looks_viewer, browser):
    browser.get(looks_viewer.url + f"&size={SIZE}")
    converged(browser)
    return browser


def full_frame(page, viewer, path):
    path.write_bytes(urllib.request.urlopen(
        f"{viewer.base}/frame.exr?token={viewer.token}&session={stats(page)['session']}&which=full", timeout=120).read())
    return str(path)


def cli_frame(args, path):
    r = subprocess.run([CLI, "render", *args, "-q", "-o", str(path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return str(path)


def same(a, b):
    d = subprocess.run([CLI, "diff", a, b, "--max-abs", "1e-6"], capture_output=True, text=True, timeout=60)
    assert d.returncode == 0, d.stdout + d.stderr


def test_each_view_button_gives_the_clis_view(page, looks_viewer, scene_file, tmp_path):
    images = {}
    for name in VIEWS:
        frames = stats(page)["frames"]
        page.find_element("id", f"view-{name}").click()
        converged(page, frames)
        viewer_exr = full_frame(page, looks_viewer, tmp_path / f"viewer-{name}.exr")
        same(viewer_exr, cli_frame([scene_file, "--view", name], tmp_path / f"cli-{name}.exr"))
        images[name] = volcast.read_exr(viewer_exr)
        # (the grid's axes taken as RAS: the generator gives no patient frame; the eye at the
        # centre's distance, up toward S, A for superior and inferior)
        cam = view(page, "camera")
        offset = np.array(cam["eye"]) - np.array(cam["center"])
        toward = {"anterior": [0, 1, 0], "posterior": [0, -1, 0], "left": [-1, 0, 0], "right": [1, 0, 0],
                  "superior": [0, 0, 1], "inferior": [0, 0, -1]}[name]
        assert offset / np.linalg.norm(offset) == pytest.approx(toward, abs=1e-12)
        assert cam["up"] == pytest.approx([0, 1, 0] if name in ("superior", "inferior") else [0, 0, 1])
    # -> every view is another image
    for a, b in itertools.combinations(VIEWS, 2):
        assert np.mean(np.abs(images[a] - images[b])) > 1e-3, (a, b)
    assert stats(page)["errors"] == []


def test_after_a_view_button_a_drag_turns_the_eye_about_the_patients_long_axis(page):
    frames = stats(page)["frames"]
    page.find_element("id", "view-anterior").click()
    converged(page, frames)
    frames = stats(page)["frames"]
    drag(page, [(10, 0)] * 6)
    converged(page, frames)
    cam = view(page, "camera")
    offset = np.array(cam["eye"]) - np.array(cam["center"])
    # -> about S (z here): the eye stays on S's horizon, the up S, the turn 60 px of 0.008 rad
    assert cam["up"] == pytest.approx([0, 0, 1]) and offset[2] == pytest.approx(0, abs=1e-9 * np.linalg.norm(offset))
    assert abs(np.degrees(np.arctan2(offset[0], offset[1]))) == pytest.approx(np.degrees(60 * 0.008), abs=0.5)


def test_the_colour_map_window_and_level_give_the_clis_transfer_function(page, looks_viewer, scene_file, tmp_path):
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select
    frames = stats(page)["frames"]
    page.find_element("id", "reset-view").click()
    converged(page, frames)
    before = canvas_pixels(page).astype(float)
    frames = stats(page)["frames"]
    Select(page.find_element("id", "colormap")).select_by_visible_text("viridis")
    converged(page, frames)
    viridis = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(viridis - before)) > 1
    same(full_frame(page, looks_viewer, tmp_path / "viridis.exr"),
         cli_frame([scene_file, "--colormap", "viridis"], tmp_path / "cli-viridis.exr"))
    # -> a window and level typed in
    for field, value in (("window", "0.4"), ("level", "0.62")):
        box = page.find_element("id", field)
        box.clear()
        frames = stats(page)["frames"]
        box.send_keys(value + Keys.TAB)
        converged(page, frames)
    narrow = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(narrow - viridis)) > 1
    same(full_frame(page, looks_viewer, tmp_path / "narrow.exr"),
         cli_frame([scene_file, "--colormap", "viridis", "--window", "0.4", "--level", "0.62"], tmp_path / "cli-narrow.exr"))
    # -> another map over the same window and level: its opacity is still the scene's control points'
    frames = stats(page)["frames"]
    Select(page.find_element("id", "colormap")).select_by_visible_text("hot")
    converged(page, frames)
    assert np.mean(np.abs(canvas_pixels(page).astype(float) - narrow)) > 1
    same(full_frame(page, looks_viewer, tmp_path / "hot.exr"),
         cli_frame([scene_file, "--colormap", "hot", "--window", "0.4", "--level", "0.62"], tmp_path / "cli-hot.exr"))
    # -> the saved scene renders the converged frame on screen (the full frame and its passes)
    sid = stats(page)["session"]
    shown = tmp_path / "shown.exr"
    shown.write_bytes(urllib.request.urlopen(
        f"{looks_viewer.base}/frame.exr?token={looks_viewer.token}&session={sid}&which=shown", timeout=120).read())
    saved = tmp_path / "saved.json"
    saved.write_text(json.dumps(saved_scene(page, looks_viewer)))
    same(cli_frame([str(saved)], tmp_path / "cli-saved.exr"), str(shown))
    assert stats(page)["errors"] == []
