"""The module's views and colour maps (engine/python/volcast_looks.cpp), the engine functions of
the CLI's --view and --colormap/--window/--level that the browser viewer calls: a file's patient
frame, the directions and views in it (closed forms), a map's transfer function as cmap= makes it.

Run by ctest with the module on PYTHONPATH (tests/CMakeLists.txt, test `python`).
"""
import numpy as np
import pytest

import volcast


def nrrd(tmp_path, space):
    """A 4^3 uint8 NRRD whose header says `space` (or none)"""
    path = tmp_path / "v.nrrd"
    header = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
    if space:
        header += f"space: {space}\nspace directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: (0,0,0)\n"
    path.write_bytes((header + "\n").encode() + bytes(range(64)))
    return str(path)


@pytest.mark.parametrize("space, frame", [("left-posterior-superior", "LPS"), ("RAS", "RAS"), (None, "")])
def test_a_files_patient_frame_is_the_one_view_reads(tmp_path, space, frame):
    assert volcast.patient_frame(volcast.load_scene(nrrd(tmp_path, space))) == frame


@pytest.mark.parametrize("frame, toward", [
    ("RAS", {"R": [1, 0, 0], "L": [-1, 0, 0], "A": [0, 1, 0], "P": [0, -1, 0], "S": [0, 0, 1], "I": [0, 0, -1]}),
    ("LPS", {"R": [-1, 0, 0], "L": [1, 0, 0], "A": [0, -1, 0], "P": [0, 1, 0], "S": [0, 0, 1], "I": [0, 0, -1]}),
    ("", {"R": [1, 0, 0], "L": [-1, 0, 0], "A": [0, 1, 0], "P": [0, -1, 0], "S": [0, 0, 1], "I": [0, 0, -1]}),
])
def test_the_anatomical_directions_of_a_frame(frame, toward):
    for letter, vector in toward.items():
        assert volcast.anatomical_direction(frame, letter) == vector, letter


def test_a_view_puts_the_eye_on_its_side_at_the_cameras_distance():
    camera = volcast.Camera(eye=(3, 4, 12), center=(1, 2, 3), up=(0, 1, 0))
    distance = np.linalg.norm(np.subtract(camera.eye, camera.center))
    for name, eye_toward, up in (("anterior", "A", "S"), ("posterior", "P", "S"), ("left", "L", "S"),
                                 ("right", "R", "S"), ("superior", "S", "A"), ("inferior", "I", "A")):
        view = volcast.anatomical_view(camera, name, "LPS")
        assert np.subtract(view.eye, view.center) == pytest.approx(
            distance * np.array(volcast.anatomical_direction("LPS", eye_toward)))
        assert list(view.center) == [1, 2, 3] and list(view.up) == volcast.anatomical_direction("LPS", up)


@pytest.mark.parametrize("call, message", [
    (lambda: volcast.anatomical_direction("", "X"), "unknown anatomical direction 'X'"),
    (lambda: volcast.anatomical_direction("", "RA"), "direction: expected one of R, L, A, P, S, I"),
    (lambda: volcast.anatomical_view(volcast.Camera(eye=(0, 0, 1), center=(0, 0, 0)), "front"), "unknown view 'front'"),
    (lambda: volcast.colormap_transfer("labels", 0, 1, volcast.TransferFunction.points([(0, 1, 1, 1, 1)])),
     "categorical"),
    (lambda: volcast.colormap_transfer("viridis", 1, 1, volcast.TransferFunction.points([(0, 1, 1, 1, 1)])),
     "expected finite ends with lo < hi"),
    (lambda: volcast.colormap_transfer("viridis", 0, 1, volcast.TransferFunction.labels({1: (1, 0, 0, 1)})),
     "takes its opacity from control points"),
])
def test_bad_views_and_maps_are_refused(call, message):
    with pytest.raises(volcast.InputError, match=message):
        call()


def test_a_maps_transfer_function_is_cmaps():
    field = np.linspace(0, 200, 64).reshape(4, 4, 4).astype(np.float32)
    opacity = volcast.TransferFunction.points([(0, 1, 1, 1, 0), (120, 1, 1, 1, 0.3), (200, 1, 1, 1, 0.6)])
    mapped = volcast.colormap_transfer("inferno", 20, 180, opacity)
    assert mapped.control_points == volcast.Scene(field, transfer=opacity, cmap="inferno", clim=(20, 180)).transfer.control_points
    # -> the opacity is the given points' at every value, the colour the map's
    for v in (0, 20, 77, 120, 180, 200):
        assert mapped.lookup(v)[3] == pytest.approx(opacity.lookup(v)[3])
