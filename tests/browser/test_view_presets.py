"""volcast view's preset menu in a real browser (Debian's chromium, headless, driven by selenium
with real waits): a scene loaded with a preset shows that preset's name, not "-", and a scene of
control points shows "-".
"""
import json
import os

import numpy as np
import pytest

from conftest import Viewer
from test_view_controls import SIZE, converged

import volcast


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    d = tmp_path_factory.mktemp("presets")
    z, y, x = np.mgrid[0:24, 0:24, 0:24]
    ball = (100 * np.exp(-((x - 12) ** 2 + (y - 12) ** 2 + (z - 12) ** 2) / 40.0)).astype(np.uint8)
    volcast.write_volume(volcast.Volume(ball), str(d / "ball.nrrd"))
    paths = {}
    for name, transfer in (("preset", {"preset": "mri-brain"}),
                           ("points", {"points": [[0, 1, 1, 1, 0], [100, 1, 1, 1, 0.5]]})):
        p = d / f"{name}.json"
        p.write_text(json.dumps({"volume": {"file": "ball.nrrd"}, "transfer": transfer, "lights": []}))
        paths[name] = str(p)
    return paths


@pytest.mark.parametrize("which, shown", [("preset", "mri-brain"), ("points", "")])
def test_the_preset_menu_shows_the_scenes_preset(scenes, browser, which, shown):
    v = Viewer([scenes[which]], os.path.dirname(scenes[which]))
    try:
        browser.get(v.url + f"&size={SIZE}")
        converged(browser)
        assert browser.execute_script("return document.getElementById('preset').value") == shown
    finally:
        v.close()
