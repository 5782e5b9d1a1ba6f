"""volcast view in a real browser (Debian's chromium, headless, driven by selenium): the page
draws the image, a drag changes it, editing a control point changes it, and the saved scene
rendered by `volcast render` is the viewer's full-quality frame.
"""
import json
import os
import subprocess
import urllib.request

import numpy as np
import pytest

from conftest import CLI, wait_for

import volcast

SIZE = 160  # the view's pixels a side (?size=), small for 2 cores


def canvas_pixels(browser):
    """The view canvas as an (h, w, 4) uint8 array, read back by the page itself"""
    data = browser.execute_script("""
        const c = document.getElementById('view');
        return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);""")
    return np.array(data, dtype=np.uint8).reshape(SIZE, SIZE, 4)


def stats(browser):
    return browser.execute_script("return window.volcastStats")


def converged(browser, after_frames=0):
    def done():
        s = stats(browser)
        return s if s and s["converged"] and s["frames"] > after_frames else None
    return wait_for(done, what="a converged frame of the newest view")


@pytest.fixture(scope="module")
def page(viewer, browser):
    browser.get(viewer.url + f"&size={SIZE}")
    converged(browser)
    return browser


def test_the_page_draws_the_image(page):
    s = stats(page)
    assert s["errors"] == []
    assert s["kinds"].get("full") == 1
    px = canvas_pixels(page).astype(float)
    # Not blank: the volume shows against the background (many distinct colours, a bright part)
    assert np.std(px[..., :3]) > 10
    assert len({tuple(p) for p in px.reshape(-1, 4)[::7]}) > 100
    assert "opencl" in page.find_element("id", "device").text or "scalar" in page.find_element("id", "device").text


def test_a_drag_orbits_and_changes_the_image(page):
    from selenium.webdriver.common.action_chains import ActionChains
    before = canvas_pixels(page).astype(float)
    frames = stats(page)["frames"]
    view = page.find_element("id", "view")
    chain = ActionChains(page).move_to_element(view).click_and_hold()
    for _ in range(8):
        chain = chain.move_by_offset(9, 3).pause(0.05)
    chain.release().perform()
    s = converged(page, frames)
    assert s["kinds"].get("draft", 0) >= 1  # drafts were shown while dragging
    after = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(after - before)) > 2


def test_editing_a_control_point_changes_the_image_and_the_scene(page, viewer):
    from selenium.webdriver.common.action_chains import ActionChains
    points = page.execute_script("return window.volcastView.points()")
    top = max(range(len(points)), key=lambda i: points[i][4])  # the most opaque point
    x, y = page.execute_script(f"return window.volcastView.pointOnPage({top})")
    before = canvas_pixels(page).astype(float)
    frames = stats(page)["frames"]
    tf = page.find_element("id", "tf")
    r = page.execute_script("const r = document.getElementById('tf').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]")
    # (offsets from the element's centre, as selenium's move_to_element_with_offset takes them)
    ox, oy = x - (r[0] + r[2] / 2), y - (r[1] + r[3] / 2)
    ActionChains(page).move_to_element_with_offset(tf, ox, oy).click_and_hold().move_by_offset(0, 60).pause(0.1) \
        .release().perform()
    converged(page, frames)
    after_points = page.execute_script("return window.volcastView.points()")
    assert after_points[top][4] < points[top][4] - 0.2
    after = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(after - before)) > 1
    saved = json.loads(urllib.request.urlopen(
        f"{viewer.base}/scene.json?token={viewer.token}&session={stats(page)['session']}", timeout=60).read())
    assert saved["transfer"]["points"][top][4] == pytest.approx(after_points[top][4])


def test_the_saved_scene_renders_the_viewers_converged_frame(page, viewer, tmp_path):
    converged(page)
    sid = stats(page)["session"]
    # The buttons download both files
    for button, name in (("save-scene", "volcast-scene.json"), ("save-exr", "volcast-frame.exr")):
        page.find_element("id", button).click()
        wait_for(lambda: os.path.exists(os.path.join(page.downloads, name)), 60, f"the download of {name}")
    scene = os.path.join(page.downloads, "volcast-scene.json")
    wait_for(lambda: os.path.getsize(scene) > 0 and not os.path.exists(scene + ".crdownload"), 30, "the scene file")
    saved = json.load(open(scene))
    assert saved["camera"]["width"] == SIZE and saved["camera"]["height"] == SIZE
    # -> the scene records the jittered passes the page averaged (volcast view --passes 3)
    shown_path = os.path.join(page.downloads, "volcast-frame.exr")
    wait_for(lambda: os.path.getsize(shown_path) > 0 and not os.path.exists(shown_path + ".crdownload"), 30, "the EXR")
    passes = volcast.read_exr_metadata(shown_path)["passes"]
    assert 1 <= saved["render"]["passes"] <= 3 and saved["render"]["passes"] == passes
    # -> `volcast render` of the saved scene is the converged frame on screen
    out = tmp_path / "render.exr"
    r = subprocess.run([CLI, "render", scene, "-q", "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = subprocess.run([CLI, "diff", str(out), shown_path, "--max-abs", "1e-6"], capture_output=True, text=True, timeout=60)
    assert d.returncode == 0, d.stdout + d.stderr
    # and the full-quality frame (the scene's own settings at full size, before the passes) is
    # the first frame of that mean: near it but not it
    full = tmp_path / "full.exr"
    full.write_bytes(urllib.request.urlopen(
        f"{viewer.base}/frame.exr?token={viewer.token}&session={sid}&which=full", timeout=120).read())
    difference = np.abs(volcast.read_exr(shown_path) - volcast.read_exr(str(full)))
    assert 0 < np.mean(difference) < 0.01
