"""volcast view's overlays in a real browser (Debian's chromium, headless, driven by selenium
with real waits): the orientation marker's letters follow the camera (after each view button,
the expected letter on the expected side), the scale bar's drawn length is the world length it
states for the camera within a pixel, and each toggles without touching the frames or the
saved scene.
"""
import numpy as np
import pytest

from test_view_controls import SIZE, canvas_pixels, converged, saved_scene, stats, view

# The letter on the image's right and at its top for each view, in the grid's axes taken as RAS
# (the image's right is up x (eye - centre), its top the camera's up)
SIDES = {"anterior": ("L", "S"), "posterior": ("R", "S"), "left": ("P", "S"), "right": ("A", "S"),
         "superior": ("R", "A"), "inferior": ("L", "A")}
OPPOSITE = {"R": "L", "L": "R", "A": "P", "P": "A", "S": "I", "I": "S"}


def overlay_pixels(browser):
    data = browser.execute_script("""
        const c = document.getElementById('overlay');
        return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);""")
    return np.array(data, dtype=np.uint8).reshape(SIZE, SIZE, 4)


@pytest.fixture(scope="module")
def page(viewer, browser):
    browser.get(viewer.url + f"&size={SIZE}")
    converged(browser)
    return browser


def test_the_orientation_marker_follows_the_view(page):
    for name, (right, top) in SIDES.items():
        frames = stats(page)["frames"]
        page.find_element("id", f"view-{name}").click()
        converged(page, frames)
        marker = view(page, "marker")
        assert marker[right][0] > marker[OPPOSITE[right]][0] + 10, (name, marker)
        assert marker[top][1] < marker[OPPOSITE[top]][1] - 10, (name, marker)
        # -> the letters are drawn where the marker says (the overlay has ink there)
        px = overlay_pixels(page)
        for letter in (right, top):
            x, y = round(marker[letter][0]), round(marker[letter][1])
            assert px[max(0, y - 4):y + 5, max(0, x - 4):x + 5, 3].max() > 128, (name, letter)
    assert stats(page)["errors"] == []


def measured_bar(page, bar):
    """The columns of the bar's middle row drawn white"""
    row = overlay_pixels(page)[int(bar["row"])]
    white = np.where((row[:, 0] > 200) & (row[:, 3] > 200))[0]
    return white.max() - white.min() + 1


def test_the_scale_bar_is_the_length_it_states(page):
    from selenium.webdriver.support.ui import Select
    frames = stats(page)["frames"]
    page.find_element("id", "reset-view").click()
    converged(page, frames)
    for projection in ("perspective", "orthographic"):
        if projection == "orthographic":
            frames = stats(page)["frames"]
            Select(page.find_element("id", "projection")).select_by_visible_text("orthographic")
            converged(page, frames)
        bar, cam = view(page, "scaleBar"), view(page, "camera")
        if projection == "perspective":
            distance = np.linalg.norm(np.array(cam["center"]) - np.array(cam["eye"]))
            per_pixel = 2 * distance * np.tan(np.radians(cam["fov_y"]) / 2) / SIZE
        else:
            per_pixel = cam["view_height"] / SIZE
        # -> a length of 1, 2 or 5 x 10^k world units, over 0.1 to 0.25 of the view's width
        mantissa = bar["length"] / 10 ** np.floor(np.log10(bar["length"]))
        assert min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-9, bar
        assert 0.1 * SIZE <= bar["length"] / per_pixel <= 0.25 * SIZE + 1e-9, bar
        assert abs(measured_bar(page, bar) - bar["length"] / per_pixel) <= 1, (projection, bar)
    frames = stats(page)["frames"]
    Select(page.find_element("id", "projection")).select_by_visible_text("perspective")
    converged(page, frames)


def test_the_overlays_toggle_and_leave_the_frames_and_the_saved_scene(page, viewer):
    converged(page)
    frames, sent = stats(page)["frames"], stats(page)["sent"]
    image, scene = canvas_pixels(page), saved_scene(page, viewer)
    bar = view(page, "scaleBar")
    assert overlay_pixels(page)[int(bar["row"]), :, 3].max() > 0
    page.find_element("id", "show-scale").click()
    assert view(page, "scaleBar") is None
    assert overlay_pixels(page)[int(bar["row"]) - 3:, SIZE // 2:, 3].max() == 0  # (the bar's corner: empty)
    page.find_element("id", "show-marker").click()
    assert view(page, "marker") == {} and overlay_pixels(page)[..., 3].max() == 0
    # -> no frame was asked for, the image and the saved scene are as they were
    assert stats(page)["frames"] == frames and stats(page)["sent"] == sent
    assert np.array_equal(canvas_pixels(page), image)
    assert saved_scene(page, viewer) == scene
    page.find_element("id", "show-scale").click()
    page.find_element("id", "show-marker").click()
    assert view(page, "scaleBar") == bar and set(view(page, "marker")) == set("RLAPSI")
