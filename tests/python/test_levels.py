"""render.level from Python (docs/model.md 15.2): a store's level set by keyword, auto chosen for
the camera the scene has and followed by apply_level, the level in the frame's metadata, and a
level a host's volume does not have refused with volcast's error.

Run by ctest (tests/CMakeLists.txt, test `python`) with VOLCAST_CLI at the CLI.
"""
import json
import os
import subprocess

import numpy as np
import pytest

import volcast

SOURCE_DIR = os.environ.get("VOLCAST_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CLI = os.environ.get("VOLCAST_CLI", os.path.join(SOURCE_DIR, "build", "apps", "volcast"))


def test_levels_by_keyword_auto_follows_the_camera_and_a_host_volume_has_one(tmp_path):
    gen = tmp_path / "gen.json"
    gen.write_text(json.dumps({"volume": {"generator": "sphere", "dims": [132, 132, 132], "dtype": "uint8"}}))
    subprocess.run([CLI, "convert", str(gen), str(tmp_path / "s.ome.zarr")], check=True, capture_output=True)
    # Orthographic over 132 units: a level l voxel covers 2^l height / 132 pixels
    scene = {"volume": {"file": "s.ome.zarr"}, "transfer": {"points": [[0, 0, 0, 0, 0], [255, 1, 1, 1, 0.5]]},
             "camera": {"projection": "orthographic", "eye": [65.5, 65.5, 400], "center": [65.5, 65.5, 65.5],
                        "up": [0, 1, 0], "view_height": 132, "width": 32, "height": 32}, "lights": []}
    (tmp_path / "s.json").write_text(json.dumps(scene))
    s = volcast.load_scene(str(tmp_path / "s.json"))
    assert (s.level_count, s.level) == (3, 0)
    s.set(level=1)
    assert s.level == 1 and s.volume.dims == (66, 66, 66)
    s.set(level="auto")
    assert s.level == 2
    assert s.describe_level().startswith("level 2 of 3 (auto, at most 1 pixel: its voxel 0.97")
    cam = s.camera
    cam.width = cam.height = 132
    s.camera = cam
    assert s.level == 2  # (the camera alone reads nothing)
    s.apply_level()
    assert s.level == 0 and s.volume.dims == (132, 132, 132)
    r = volcast.Renderer("scalar")
    s.set(level={"auto": 4})
    assert s.level == 2
    image = r.render(s)
    assert image.shape == (132, 132, 4) and float(image[..., 3].max()) > 0.1
    assert r.last_metadata["level"].startswith("level 2 of 3 (auto, at most 4 pixels")
    with pytest.raises(volcast.InputError, match="render.level: level 3 is past the last"):
        s.set(level=3)
    assert s.level == 2
    host = volcast.Scene(np.zeros((8, 8, 8), np.uint8))
    with pytest.raises(volcast.InputError, match="cannot be read here: the volume is the host's"):
        host.set(level=1)
    host.set(level="auto")
    assert host.level == 0
