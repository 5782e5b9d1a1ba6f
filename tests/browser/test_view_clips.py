"""volcast view's clip planes in a real browser (Debian's chromium, headless, driven by selenium
with real waits): Add clip plane cuts the volume at the camera's centre facing away from the
eye, a ctrl-drag moves it along its normal by the world length of the pixels dragged, the saved
scene renders the viewer's converged frame, removing it gives the first image back, and the
button stops at 8 planes.
"""
import json
import subprocess
import urllib.request

import numpy as np
import pytest

from conftest import CLI
from test_view_controls import SIZE, canvas_pixels, converged, saved_scene, stats, view


@pytest.fixture(scope="module")
def page(viewer, browser):
    browser.get(viewer.url + f"&size={SIZE}")
    converged(browser)
    return browser


def test_add_drag_and_remove_a_clip_plane(page, viewer, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys
    whole = canvas_pixels(page).astype(float)
    cam = view(page, "camera")
    frames = stats(page)["frames"]
    page.find_element("id", "add-clip").click()
    converged(page, frames)
    cut = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(cut - whole)) > 1
    # -> the plane through the camera's centre, its normal from the eye to the centre
    centre, eye = np.array(cam["center"]), np.array(cam["eye"])
    normal = (centre - eye) / np.linalg.norm(centre - eye)
    plane = saved_scene(page, viewer)["render"]["clip_planes"]
    assert len(plane) == 1
    assert plane[0]["point"] == pytest.approx(centre, abs=1e-9) and plane[0]["normal"] == pytest.approx(normal, abs=1e-12)
    # -> a ctrl-drag 30 pixels up moves it 30 pixels' world length along its normal
    frames = stats(page)["frames"]
    chain = ActionChains(page).key_down(Keys.CONTROL).move_to_element(page.find_element("id", "view")).click_and_hold()
    for _ in range(3):
        chain = chain.move_by_offset(0, -10).pause(0.05)
    chain.release().key_up(Keys.CONTROL).perform()
    converged(page, frames)
    assert view(page, "camera") == cam  # (not an orbit)
    per_pixel = 2 * np.linalg.norm(centre - eye) * np.tan(np.radians(cam["fov_y"]) / 2) / SIZE
    moved = saved_scene(page, viewer)["render"]["clip_planes"][0]
    assert moved["point"] == pytest.approx(centre + 30 * per_pixel * normal, abs=1e-9)
    deeper = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(deeper - cut)) > 1
    # -> the saved scene renders the converged frame on screen
    sid = stats(page)["session"]
    shown = tmp_path / "shown.exr"
    shown.write_bytes(urllib.request.urlopen(
        f"{viewer.base}/frame.exr?token={viewer.token}&session={sid}&which=shown", timeout=120).read())
    (tmp_path / "saved.json").write_text(json.dumps(saved_scene(page, viewer)))
    r = subprocess.run([CLI, "render", str(tmp_path / "saved.json"), "-q", "-o", str(tmp_path / "cli.exr")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = subprocess.run([CLI, "diff", str(tmp_path / "cli.exr"), str(shown), "--max-abs", "1e-6"],
                       capture_output=True, text=True, timeout=60)
    assert d.returncode == 0, d.stdout + d.stderr
    # -> removed: the whole volume again
    frames = stats(page)["frames"]
    page.find_element("id", "clip-remove-0").click()
    converged(page, frames)
    assert saved_scene(page, viewer)["render"]["clip_planes"] == []
    assert np.mean(np.abs(canvas_pixels(page).astype(float) - whole)) < 0.5
    assert stats(page)["errors"] == []


def test_the_button_stops_at_eight_planes(page, viewer):
    add = page.find_element("id", "add-clip")
    for i in range(8):
        assert add.is_enabled(), i
        frames = stats(page)["frames"]
        add.click()
        converged(page, frames)
    assert not add.is_enabled() and len(view(page, "clipPlanes")) == 8
    assert len(saved_scene(page, viewer)["render"]["clip_planes"]) == 8
    frames = stats(page)["frames"]
    for i in reversed(range(8)):
        page.find_element("id", f"clip-remove-{i}").click()
    converged(page, frames)
    assert add.is_enabled() and view(page, "clipPlanes") == []
    assert saved_scene(page, viewer)["render"]["clip_planes"] == []
    assert stats(page)["errors"] == []
