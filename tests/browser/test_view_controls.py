"""volcast view's camera and lighting controls in a real browser (Debian's chromium, headless,
driven by selenium with real waits): the turntable keeps the horizon level through a whole
turn, Reset view goes back to the scene's camera, shading and the headlight change the image
and the saved scene, Save PNG downloads what the page shows, and the saved EXR carries the
CLI's volcast:* header with the passes it averages.
"""
import json
import os
import urllib.request

import numpy as np
import pytest

from conftest import wait_for

import volcast

SIZE = 128  # the view's pixels a side (?size=), small for 2 cores


def canvas_pixels(browser):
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


def view(browser, what):
    return browser.execute_script(f"return window.volcastView.{what}()")


def drag(browser, moves):
    """Holds the mouse on the view and moves it by each (dx, dy) in turn"""
    from selenium.webdriver.common.action_chains import ActionChains
    chain = ActionChains(browser).move_to_element(browser.find_element("id", "view")).click_and_hold()
    for dx, dy in moves:
        chain = chain.move_by_offset(dx, dy).pause(0.02)
    chain.release().perform()


def saved_scene(browser, viewer):
    return json.loads(urllib.request.urlopen(
        f"{viewer.base}/scene.json?token={viewer.token}&session={stats(browser)['session']}", timeout=60).read())


@pytest.fixture(scope="module")
def page(viewer, browser):
    browser.get(viewer.url + f"&size={SIZE}")
    converged(browser)
    return browser


def test_a_horizontal_drag_through_a_whole_turn_keeps_the_horizon_level(page):
    start, before = view(page, "camera"), view(page, "elevation")
    drag(page, [(0, 8)] * 5)  # raise the eye: 40 px of 0.008 rad, 18.3 degrees
    elevation = view(page, "elevation")
    assert elevation - before == pytest.approx(18.33, abs=0.5)
    seen = []
    for _ in range(10):  # 10 drags of 80 px sideways (with a little vertical jitter): 6.4 rad
        drag(page, [(10, 1), (10, -1)] * 4)
        seen.append((view(page, "elevation"), view(page, "roll")))
    # -> the elevation stays within 1 degree (the jitter cancels) and the horizon level
    assert all(abs(e - elevation) < 1 for e, _ in seen), seen
    assert all(abs(r) < 1e-6 for _, r in seen), seen
    # -> a whole turn and 6.6 degrees: the eye is back near where it was, the same distance off
    eye = np.array(view(page, "camera")["eye"]) - np.array(start["center"])
    assert np.linalg.norm(eye) == pytest.approx(np.linalg.norm(np.array(start["eye"]) - start["center"]), rel=1e-6)
    converged(page)


def test_reset_view_goes_back_to_the_scenes_camera(page):
    page.find_element("id", "reset-view").click()
    s = converged(page, stats(page)["frames"])
    cam = view(page, "camera")
    hello_camera = page.execute_script("return window.volcastView.sceneCamera()")
    for key in ("eye", "center", "up"):
        assert cam[key] == pytest.approx(hello_camera[key])
    assert s["errors"] == []


def test_shading_and_the_headlight_change_the_image_and_the_saved_scene(page, viewer):
    from selenium.webdriver.support.ui import Select
    converged(page)
    lit = canvas_pixels(page).astype(float)
    assert page.find_element("id", "shading").is_selected()  # (the scene has a light)
    page.find_element("id", "shading").click()
    converged(page, stats(page)["frames"])
    flat = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(flat - lit)) > 1
    assert saved_scene(page, viewer)["render"]["shading"] is False
    page.find_element("id", "shading").click()
    Select(page.find_element("id", "light")).select_by_visible_text("headlight")
    converged(page, stats(page)["frames"])
    headlit = canvas_pixels(page).astype(float)
    assert np.mean(np.abs(headlit - lit)) > 1
    saved = saved_scene(page, viewer)
    cam = view(page, "camera")
    along = np.array(cam["center"]) - np.array(cam["eye"])
    assert saved["render"]["shading"] is True and len(saved["lights"]) == 1
    assert np.array(saved["lights"][0]["direction"]) / np.linalg.norm(saved["lights"][0]["direction"]) == \
        pytest.approx(along / np.linalg.norm(along))
    # -> the headlight turns with the eye
    drag(page, [(15, 0)] * 3)
    converged(page, stats(page)["frames"])
    turned = saved_scene(page, viewer)["lights"][0]["direction"]
    cam = view(page, "camera")
    along = np.array(cam["center"]) - np.array(cam["eye"])
    assert np.array(turned) / np.linalg.norm(turned) == pytest.approx(along / np.linalg.norm(along))
    Select(page.find_element("id", "light")).select_by_visible_text("none")
    converged(page, stats(page)["frames"])
    assert saved_scene(page, viewer)["lights"] == []
    Select(page.find_element("id", "light")).select_by_visible_text("the scene's")
    converged(page, stats(page)["frames"])
    assert saved_scene(page, viewer)["lights"][0]["direction"] == pytest.approx([-1, -0.4, -0.8])


def test_save_png_and_exr_download_the_frame_on_screen_with_its_header(page):
    from PIL import Image
    converged(page)
    for button, name in (("save-png", "volcast-frame.png"), ("save-exr", "volcast-frame.exr")):
        path = os.path.join(page.downloads, name)
        if os.path.exists(path):
            os.remove(path)
        page.find_element("id", button).click()
        wait_for(lambda: os.path.exists(path) and os.path.getsize(path) > 0 and
                 not os.path.exists(path + ".crdownload"), 60, f"the download of {name}")
    with Image.open(os.path.join(page.downloads, "volcast-frame.png")) as png:
        shown = np.asarray(png.convert("RGB")).astype(float)
    assert shown.shape == (SIZE, SIZE, 3)
    # (within the page's JPEG rounding, where it showed a frame as JPEG: about 1 a channel)
    assert np.mean(np.abs(shown - canvas_pixels(page)[..., :3].astype(float))) < 3
    header = volcast.read_exr_metadata(os.path.join(page.downloads, "volcast-frame.exr"))
    assert header["renderer"].startswith(("volcast opencl", "volcast scalar")) and header["width"] == SIZE and header["step"] > 0
    assert 0 <= header["passes"] <= 3  # the jittered passes averaged with the full frame: volcast view --passes 3
