"""volcast.estimate_error (engine/python/volcast_estimate.cpp): the engine's error estimate
(docs/model.md section 18) from Python, the numbers `volcast info --estimate` prints, and its
refusals.

Run by ctest with the module on PYTHONPATH (tests/CMakeLists.txt, test `python`).
"""
import os
import re
import subprocess

import pytest

import volcast

SCENE = """{"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21], "dtype": "float32"},
  "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]},
  "camera": {"width": 32, "height": 24}, "render": {"step": 0.8, "transfer_table": 64}}"""


def test_the_estimate_is_the_one_volcast_info_prints(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(SCENE)
    e = volcast.estimate_error(volcast.load_scene(str(path)))
    for key in ("step", "early_termination", "transfer_table", "storage", "precision"):
        assert set(e[key]) == {"rmse", "max"}
    assert e["rays"] == 270  # (256 asked: an 18 x 15 grid over 32 x 24)
    assert e["step"]["rmse"] > 0 and e["transfer_table"]["rmse"] > 0
    assert 0 < e["early_termination_bound"] <= 1 - 0.99
    out = subprocess.run([os.environ["VOLCAST_CLI"], "info", str(path), "--estimate"], capture_output=True, text=True,
                         check=True).stdout
    printed = re.search(r"estimate: +RMSE (\S+), max (\S+) ", out)
    assert printed.group(1) == "%.3e" % e["rmse"]
    assert printed.group(2) == "%.3e" % e["max"]
    # In double, as the scalar renderer computes the frame: no precision part
    assert volcast.estimate_error(volcast.load_scene(str(path)), float_arithmetic=False)["precision"]["rmse"] == 0


def test_bad_options_are_refused():
    with pytest.raises(volcast.InputError, match=r"estimate\.rays: 4 pixels; expected 16 to 65536 \(or 0: the mode's default\)"):
        volcast.estimate_error(volcast.default_scene(), rays=4)


def test_a_tolerance_chooses_the_settings_volcast_render_would(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(SCENE)
    scene = volcast.load_scene(str(path))
    c = volcast.choose_settings_for_tolerance(scene, 3e-3, float_arithmetic=False)
    # The scene gives step and transfer_table: both kept; early termination chosen
    assert c["kept"] == ["render.step", "render.transfer_table"]
    assert "step 0.8 (kept)" in c["choice"] and "transfer_table 64 (kept)" in c["choice"]
    assert c["rounds"] >= 1
    # The returned scene's estimate is the one reported
    e = volcast.estimate_error(c["scene"], float_arithmetic=False)
    assert e["rmse"] == c["rmse"]
    with pytest.raises(volcast.InputError, match=r"render\.tolerance: must be a finite number > 0"):
        volcast.choose_settings_for_tolerance(scene, -1)


def test_render_with_a_tolerance_renders_the_settings_chosen_for_it(tmp_path):
    # (the scene file without render settings: volcast.render's scene from the same parts)
    path = tmp_path / "plain.json"
    path.write_text("""{"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21], "dtype": "float32"},
      "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 0.6, 0.2, 0.5]]}, "camera": {"width": 32, "height": 24}}""")
    scene = volcast.load_scene(str(path))
    parts = dict(transfer=scene.transfer, camera=scene.camera, backend="scalar")
    c = volcast.choose_settings_for_tolerance(scene, 0.02, float_arithmetic=False)
    chosen = volcast.Renderer("scalar").render(c["scene"])
    got = volcast.render(scene.volume, tolerance=0.02, **parts)
    assert (got == chosen).all()
    # -> the choice took effect: the scene's own settings render another image
    assert not (volcast.render(scene.volume, **parts) == chosen).all()
    assert "(was 1)" in c["choice"]  # (the step was chosen)
