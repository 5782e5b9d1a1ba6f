"""volcast view with render.tolerance (docs/model.md 18.1): the settings chosen once at launch
(as `volcast render` chooses them), each full frame's error estimate in its header and the
page's status line (Debian's chromium, headless, selenium with real waits), and the passes
stopping (none run) once the estimate is under the tolerance, refining on where it is above.
"""
import asyncio
import json
import os

import pytest

from conftest import ML_SCENE, Viewer, wait_for
from test_view_server import next_frame, saved_scene, session

import volcast


def tolerance_scene(tmp_path, tolerance):
    path = tmp_path / f"tolerance-{tolerance:g}.json"
    path.write_text(json.dumps(dict(ML_SCENE, render=dict(ML_SCENE["render"], tolerance=tolerance))))
    return str(path)


def first_frames(v, until):
    """The headers of seq 1's frames at 48x48, until `until(header)` says stop, and the session"""
    async def run():
        s, ws, hello = await session(v)
        await ws.send_json({"type": "state", "seq": 1, "viewport": [48, 48]})
        got = []
        while not got or not until(got[-1]):
            h = await next_frame(ws)
            assert h["seq"] == 1, h
            got.append(h)
        saved = saved_scene(v, hello["session"])
        await ws.close()
        await s.close()
        return got, hello, saved
    return asyncio.run(run())


def test_an_estimate_under_the_tolerance_ends_the_frame_there_with_the_chosen_settings(tmp_path):
    path = tolerance_scene(tmp_path, 0.5)
    v = Viewer([path, "--passes", "3"], str(tmp_path))
    try:
        frames, hello, saved = first_frames(v, lambda h: h["kind"] == "full")
    finally:
        v.close()
    full = frames[-1]
    # -> estimated, met, and converged at once (without a tolerance, with passes, it is not)
    e = full["estimate"]
    assert e["tolerance"] == 0.5 and 0 <= e["rmse"] <= 0.5 and e["met"] is True and e["max"] >= e["rmse"], e
    assert full["converged"] is True
    # -> the settings are the ones volcast render would choose for the scene (on this renderer)
    choice = volcast.choose_settings_for_tolerance(volcast.load_scene(path), 0.5,
                                                   float_arithmetic=hello["device"] != "scalar")
    chosen = json.loads(choice["scene"].state_json())["render"]
    assert saved["render"]["step"] == chosen["step"] and saved["render"]["tolerance"] == 0.5
    assert chosen["step"] != 1.0  # (a loose tolerance grows the step: the choice took effect)


def test_an_estimate_above_the_tolerance_goes_on_refining(tmp_path):
    path = tolerance_scene(tmp_path, 1e-7)
    v = Viewer([path, "--passes", "2"], str(tmp_path))
    try:
        frames, _, _ = first_frames(v, lambda h: h["kind"] == "refine")
    finally:
        v.close()
    full = next(h for h in frames if h["kind"] == "full")
    assert full["estimate"]["met"] is False and full["estimate"]["rmse"] > 1e-7 and full["converged"] is False
    assert frames[-1]["kind"] == "refine" and frames[-1]["pass"] == 1


def test_the_page_shows_the_estimate_and_the_tolerance(tmp_path, browser):
    path = tolerance_scene(tmp_path, 0.5)
    v = Viewer([path, "--passes", "3"], str(tmp_path))
    try:
        browser.get(v.url + "&size=64")
        text = wait_for(lambda: (lambda t: t if "error estimate" in t else None)(
            browser.find_element("id", "state").text), what="the status line's estimate")
    finally:
        v.close()
    assert "error estimate RMSE " in text and "(tolerance 0.5: met)" in text, text
