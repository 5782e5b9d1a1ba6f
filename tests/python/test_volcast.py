"""The volcast Python module: closed forms, agreement with the CLI, reuse, the GIL, and bad input.

Run by ctest (tests/CMakeLists.txt) with PYTHONPATH at the built module, VOLCAST_CLI at the CLI
and VOLCAST_SOURCE_DIR at the checkout.
"""
import json
import math
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import volcast

# Set by ctest; by hand: PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python
SOURCE_DIR = os.environ.get("VOLCAST_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CLI = os.environ.get("VOLCAST_CLI", os.path.join(SOURCE_DIR, "build", "apps", "volcast"))
# Where a device is required (VOLCAST_REQUIRE_DEVICE=1 or CI=true, both set by .ci/run) the
# OpenCL cases are collected without a device too, and fail there instead of vanishing
DEVICE_REQUIRED = os.environ.get("VOLCAST_REQUIRE_DEVICE") == "1" or os.environ.get("CI") == "true"
BACKENDS = ["scalar"] + (["opencl"] if DEVICE_REQUIRED or volcast.devices() else [])


def looking_down(width=3, height=3, view_height=4.0):
    """An orthographic camera looking down -z at the centre of a 9^3 box of spacing 1."""
    return volcast.Camera(eye=(4, 4, 20), center=(4, 4, 4), up=(0, 1, 0), projection="orthographic",
                          view_height=view_height, width=width, height=height)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("spacing_z", [1.0, 2.0])
def test_homogeneous_slab_matches_the_closed_form(backend, spacing_z):
    # A = 1 - (1 - a)^(L / unit) through a constant medium of opacity a per unit length;
    # premultiplied colour = c A. The chord is L = 8 voxels x spacing along z.
    field = np.ones((9, 9, 9), dtype=np.float32)
    a, colour = 0.25, (0.5, 1.0, 2.0)
    transfer = [(0.0, *colour, a), (2.0, *colour, a)]
    camera = looking_down()
    camera.eye = (4, 4, 40)
    camera.center = (4, 4, 4 * spacing_z)
    image = volcast.render(field, spacing=(1, 1, spacing_z), transfer=transfer, camera=camera, backend=backend,
                           early_termination=1.0, step=0.37)
    assert image.shape == (3, 3, 4) and image.dtype == np.float32
    A = 1 - (1 - a) ** (8 * spacing_z)
    tol = 1e-5 if backend == "opencl" else 1e-6
    np.testing.assert_allclose(image[..., 3], A, rtol=tol)
    for c in range(3):
        np.testing.assert_allclose(image[..., c], colour[c] * A, rtol=tol)


def test_the_paper_scene_agrees_with_the_cli(tmp_path):
    cli = CLI
    out = tmp_path / "cli.exr"
    subprocess.run([cli, "render", "--size", "64x48", "--backend", "scalar", "--quiet", "-o", str(out)], check=True)
    scene = volcast.default_scene()
    scene.camera.width, scene.camera.height = 64, 48
    image = volcast.Renderer("scalar").render(scene)
    expected = volcast.read_exr(str(out))
    assert expected.shape == image.shape == (48, 64, 4)
    assert np.abs(image[..., 3]).max() > 0.5  # the cube is there
    np.testing.assert_array_equal(image, expected)


def test_the_module_version_is_the_cli_version():
    out = subprocess.run([CLI, "--version"], check=True, capture_output=True, text=True).stdout
    assert out == "volcast %s\n" % volcast.__version__


def test_a_scene_file_renders_as_through_the_cli(tmp_path):
    cli = CLI
    scene_file = tmp_path / "scene.json"
    scene_file.write_text('{"volume": {"generator": "sphere", "dims": [24, 24, 24], "dtype": "float32"},'
                          ' "camera": {"width": 40, "height": 30}, "render": {"step": 0.5}}')
    subprocess.run([cli, "render", str(scene_file), "--backend", "scalar", "--quiet", "-o", str(tmp_path / "a.exr")],
                   check=True)
    image = volcast.Renderer("scalar").render(volcast.load_scene(str(scene_file)))
    np.testing.assert_array_equal(image, volcast.read_exr(str(tmp_path / "a.exr")))


def test_arrays_are_wrapped_without_a_copy_and_touch_reuploads():
    field = np.zeros((16, 16, 16), dtype=np.uint8)
    volume = volcast.Volume(field, spacing=(1, 1, 1))
    assert volume.dims == (16, 16, 16) and volume.dtype == "uint8"
    assert np.shares_memory(volume.to_numpy(), field)
    assert not volume.to_numpy().flags.writeable
    scene = volcast.Scene(volume, transfer=[(0, 1, 1, 1, 0), (255, 1, 1, 1, 1)], camera={"width": 8, "height": 8},
                          early_termination=1.0)
    scene.set(lights=[])  # unlit (a scene without lights gets a headlight): no gradients uploaded
    for backend in BACKENDS:
        renderer = volcast.Renderer(backend)
        assert renderer.render(scene)[..., 3].max() == 0  # empty
        field[4:12, 4:12, 4:12] = 255  # the host changes its data in place
        volume.touch()
        assert renderer.render(scene)[..., 3].max() > 0.99
        if backend == "opencl":
            assert renderer.last_stats["upload_bytes"] == field.nbytes
            scene.camera.eye = (0, 0, 40)  # only the camera: the volume stays on the device
            renderer.render(scene)
            assert renderer.last_stats["upload_bytes"] == 0
        field[:] = 0
        volume.touch()


@pytest.mark.skipif("opencl" not in BACKENDS, reason="no OpenCL device")
@pytest.mark.skipif("opencl" not in BACKENDS, reason="no OpenCL device")
def test_a_volume_file_beyond_the_memory_budget_streams_and_counts_its_reads(tmp_path, monkeypatch):
    # 128^3 float32 voxels (8388608 bytes) under a budget of 6000000 (docs/model.md section 15.1)
    z, y, x = np.mgrid[0:128, 0:128, 0:128].astype(np.float32)
    field = np.exp(-((x - 60) ** 2 + (y - 70) ** 2 + (z - 40) ** 2) / 900.0).astype(np.float32)
    field.tofile(tmp_path / "v.raw")
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps({"volume": {"file": "v.raw", "dims": [128, 128, 128], "dtype": "float32"},
                                      "transfer": {"points": [[0.2, 0, 0, 0, 0], [1, 1, 0.5, 0.2, 0.6]]},
                                      "camera": {"width": 24, "height": 20}, "lights": []}))
    renderer = volcast.Renderer("opencl")
    whole = renderer.render(volcast.load_scene(str(scene_path)))
    assert renderer.last_stats["bricks_read"] == 0
    monkeypatch.setenv("VOLCAST_MAX_MEMORY_BYTES", "6000000")
    streamed = renderer.render(volcast.load_scene(str(scene_path)))
    stats = renderer.last_stats
    assert stats["bricks"] != ""
    assert stats["bricks_read"] > 0 and stats["bricks_skipped"] > 0  # (the corners beyond the blob are clear)
    assert stats["bytes_read"] > 0
    assert 0 < stats["cache_peak_bytes"] <= stats["cache_bytes"]
    assert whole[..., 3].max() > 0.3
    np.testing.assert_allclose(streamed, whole, atol=1e-5)
    with pytest.raises(volcast.InputError, match="the scalar renderer reads the volume whole"):
        volcast.Renderer("scalar").render(volcast.load_scene(str(scene_path)))


def test_a_volume_beyond_max_device_bytes_renders_brick_by_brick():
    z, y, x = np.mgrid[0:40, 0:40, 0:40].astype(np.float32)
    field = np.exp(-((x - 20) ** 2 + (y - 17) ** 2 + (z - 22) ** 2) / 120.0).astype(np.float32)
    scene = volcast.Scene(volcast.Volume(field), transfer=[(0.1, 1, 1, 1, 0), (1, 1, 0.5, 0.2, 0.6)],
                          camera={"width": 32, "height": 24}, step=0.7)
    scene.set(lights=[])  # unlit, as this test was written (a scene without lights gets a headlight)
    renderer = volcast.Renderer("opencl")
    whole = renderer.render(scene)
    assert renderer.last_stats["bricks"] == ""
    scene.set(max_device_bytes=60000)  # 40^3 float32 voxels take 256000 bytes
    bricked = renderer.render(scene)
    assert renderer.last_stats["bricks"] == "2x2x2"
    assert whole[..., 3].max() > 0.3
    np.testing.assert_allclose(bricked, whole, atol=1e-5)
    with pytest.raises(volcast.InputError, match="max_device_bytes"):
        scene.set(max_device_bytes=-1)


def test_a_wrapped_array_outlives_its_python_name():
    volume = volcast.Volume(np.full((4, 5, 6), 7, dtype=np.int16))
    assert volume.dims == (6, 5, 4)  # (nx, ny, nz) from a (z, y, x) array
    assert volume.range() == (7.0, 7.0)
    assert volume.to_numpy().sum() == 7 * 120


def test_the_gil_is_released_while_rendering():
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 160
    renderer = volcast.Renderer("scalar")
    start = time.perf_counter()
    renderer.render(scene)
    alone = time.perf_counter() - start
    # Python code in this thread keeps running while another thread renders
    ticks = []
    worker = threading.Thread(target=renderer.render, args=(scene,))
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    gaps = np.diff(ticks)
    assert alone > 0.05 and len(ticks) > 10
    assert gaps.max() < alone / 2, f"the main thread stalled {gaps.max():.3f} s of a {alone:.3f} s render"


def test_progress_reaches_one_and_its_exceptions_propagate():
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 32
    renderer = volcast.Renderer("scalar")
    seen = []
    renderer.render(scene, progress=seen.append)
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)

    def fail(fraction):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        renderer.render(scene, progress=fail)

    with pytest.raises(volcast.Cancelled):
        renderer.render(scene, progress=lambda f: renderer.cancel())


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_host_surface_ends_the_rays_and_its_colour_shows_behind(backend):
    # The slab above, cut by a host surface at z = 2 (t = 38 from the eye plane): L = 6 - 0
    # voxels from the top face at z = 8; the host colour shows through the rest (model 10)
    field = np.ones((9, 9, 9), dtype=np.float32)
    a, colour = 0.25, (0.5, 1.0, 2.0)
    scene = volcast.Scene(field, transfer=[(0.0, *colour, a), (2.0, *colour, a)], camera=looking_down(),
                          early_termination=1.0, step=0.37)
    scene.camera.eye = (4, 4, 40)
    depth_in = np.full((3, 3), 38.0, dtype=np.float32)
    depth_in[0, 0] = np.inf  # nothing drawn there: the whole chord
    colour_in = np.zeros((3, 3, 4), dtype=np.float32)
    colour_in[..., 1], colour_in[..., 3] = 0.5, 0.5
    renderer = volcast.Renderer(backend)
    rgba, depth = renderer.render(scene, depth=True, depth_in=depth_in, colour_in=colour_in)
    tol = 1e-5 if backend == "opencl" else 1e-6
    A = 1 - (1 - a) ** 6
    np.testing.assert_allclose(rgba[1, 1, 0], colour[0] * A, rtol=tol)
    np.testing.assert_allclose(rgba[1, 1, 1], colour[1] * A + (1 - A) * 0.5, rtol=tol)
    np.testing.assert_allclose(rgba[1, 1, 3], 1 - (1 - A) * 0.5, rtol=tol)
    np.testing.assert_allclose(rgba[0, 0, 3], 1 - (1 - (1 - (1 - a) ** 8)) * 0.5, rtol=tol)
    assert np.all(depth <= 38.0)
    with pytest.raises(volcast.InputError, match=r"depth_in must be a \(3, 3\) array"):
        renderer.render(scene, depth_in=np.zeros((2, 3), dtype=np.float32))
    with pytest.raises(volcast.InputError, match=r"depth -1.000000 at pixel \(0, 0\)"):
        renderer.render(scene, depth_in=np.full((3, 3), -1.0, dtype=np.float32))
    with pytest.raises(volcast.InputError, match="colour_in needs depth_in"):
        renderer.render(scene, colour_in=colour_in)


def test_depth_and_exr_round_trip(tmp_path):
    scene = volcast.default_scene()
    scene.camera.width, scene.camera.height = 20, 10
    rgba, depth = volcast.Renderer("scalar").render(scene, depth=True)
    assert depth.shape == (10, 20)
    assert np.isinf(depth[0, 0]) and np.isfinite(depth[5, 10])
    path = str(tmp_path / "x.exr")
    volcast.write_exr(rgba, path, depth=depth)
    back, back_depth = volcast.read_exr(path, depth=True)
    np.testing.assert_array_equal(back, rgba)
    np.testing.assert_array_equal(back_depth, depth)


def test_read_volume_and_write_volume(tmp_path):
    src = SOURCE_DIR + "/tests/data/nrrd"
    files = sorted(f for f in os.listdir(src) if f.endswith(".nrrd"))
    volume = volcast.read_volume(os.path.join(src, files[0]))
    written = volcast.write_volume(volume, str(tmp_path / "v.mha"))
    again = volcast.read_volume(written[0])
    assert again.dims == volume.dims
    np.testing.assert_array_equal(again.to_numpy(), volume.to_numpy())


def test_equivalent_dtypes_and_numpy_values_are_accepted():
    for dt in [np.dtype("u2").newbyteorder("="), np.dtype(np.float32, metadata={"unit": "HU"}), np.dtype("<i2")]:
        assert volcast.Volume(np.zeros((2, 2, 2), dtype=dt)).dims == (2, 2, 2)
    image = volcast.render(np.ones((4, 4, 4), np.float32), step=np.float32(0.5), camera={"width": np.int64(5), "height": 4},
                           transfer=np.array([[0, 1, 1, 1, 0.5], [2, 1, 1, 1, 0.5]]))
    assert image.shape == (4, 5, 4) and image[..., 3].max() > 0


def test_scene_set_changes_only_the_given_keys():
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 24
    renderer = volcast.Renderer("scalar")
    before = renderer.render(scene)
    scene.set(step=1.0)  # the default scene's step: nothing changes (background, shadows kept)
    np.testing.assert_array_equal(renderer.render(scene), before)
    scene.set(mode="mip")
    assert not np.array_equal(renderer.render(scene), before)
    with pytest.raises(volcast.InputError, match="render.step"):
        scene.set(step=0)


def test_lights_ambient_and_material_are_scene_keys():
    field = np.zeros((24, 24, 24), np.float32)
    field[6:18, 6:18, 6:18] = 1
    args = dict(transfer=[(0, 1, 1, 1, 0), (1, 1, 1, 1, 1)], camera={"width": 16, "height": 16}, backend="scalar")
    unlit = volcast.render(field, **args)
    lit = volcast.render(field, lights=[{"type": "directional", "direction": [-1, -1, -1], "intensity": 2}],
                         ambient=0.1, material={"kd": 0.9}, **args)
    assert unlit[..., 3].max() > 0.9
    assert not np.allclose(lit[..., :3], unlit[..., :3])
    with pytest.raises(volcast.InputError, match="lights"):
        volcast.render(field, lights=[{"type": "spot"}], **args)


def test_pre_classification_and_ambient_occlusion_are_settings(tmp_path):
    # docs/model.md 5(e) and 7: the keyword settings render exactly what the same settings in a
    # scene file render (whose closed forms the C++ suites hold), and each changes the image
    field = np.zeros((24, 24, 24), np.float32)
    field[6:18, 6:18, 6:18] = 1
    volcast.write_volume(volcast.Volume(field), str(tmp_path / "f.nrrd"))
    # Not linear in the value (a linear one commutes with the interpolation: pre = post)
    points = [(0, 0, 0, 1, 0), (0.5, 1, 0.5, 0.2, 0.8), (1, 0.2, 1, 0.2, 0.3)]
    args = dict(transfer=points, camera={"width": 16, "height": 16}, backend="scalar")
    light = [{"type": "directional", "direction": [-1, -1, -1]}]

    def from_file(render, lights=None):
        scene = {"volume": {"file": "f.nrrd"}, "transfer": {"points": [list(p) for p in points]},
                 "camera": {"width": 16, "height": 16}, "render": render}
        if lights:
            scene["lights"] = lights
        (tmp_path / "s.json").write_text(json.dumps(scene))
        return volcast.Renderer("scalar").render(volcast.load_scene(str(tmp_path / "s.json")))

    post = volcast.render(field, **args)
    np.testing.assert_array_equal(post, from_file({}))
    for classification in ("pre", "pre-weighted"):
        image = volcast.render(field, classification=classification, **args)
        np.testing.assert_array_equal(image, from_file({"classification": classification}))
        # At the cube's faces the classified colours blend: the silhouette's pixels differ by
        # far more than rounding
        assert np.abs(image - post).max() > 1e-2
    lit = volcast.render(field, lights=light, **args)
    occluded = volcast.render(field, lights=light, ambient_occlusion={"radius": 4, "directions": 8}, **args)
    np.testing.assert_array_equal(occluded, from_file({"ambient_occlusion": {"radius": 4, "directions": 8}}, light))
    # Occlusion only takes ambient light away (model 7): never brighter, and darker somewhere
    assert (occluded[..., :3] <= lit[..., :3] + 1e-6).all() and np.abs(occluded - lit).max() > 1e-3
    with pytest.raises(volcast.InputError, match="render.ambient_occlusion.directions"):
        volcast.render(field, lights=light, ambient_occlusion={"radius": 4, "directions": 0}, **args)
    with pytest.raises(volcast.InputError, match="render.mode: mip with pre cannot be"):
        volcast.render(field, classification="pre", mode="mip", **args)


def test_a_failing_callback_stops_only_its_own_render():
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 64
    renderer = volcast.Renderer("scalar")
    expected = renderer.render(scene)
    started = threading.Event()
    results = {}

    def steady():
        results["b"] = renderer.render(scene, progress=lambda f: started.set())

    def failing(f):
        started.wait(5)
        raise ValueError("A")

    b = threading.Thread(target=steady)
    b.start()
    with pytest.raises(ValueError, match="A"):
        renderer.render(scene, progress=failing)
    b.join()
    np.testing.assert_array_equal(results["b"], expected)


# ---- bad input: a clear volcast.InputError (also a ValueError), nothing rendered ----------

@pytest.mark.parametrize("array, message", [
    (np.zeros((4, 4, 4), dtype=np.complex128), "dtype complex128 is not supported"),
    (np.zeros((4, 4), dtype=np.float32), "expected a 3-D array"),
    (np.zeros((2, 4, 4, 4), dtype=np.float32), "got 4 dimensions"),
    (np.zeros((4, 5, 6), dtype=np.float32).transpose(), "not C-contiguous"),
    (np.zeros((8, 8, 8), dtype=np.uint16)[::2], "not C-contiguous"),
    (np.zeros((0, 4, 4), dtype=np.uint8), "dims"),
    (np.array([[[np.nan]]], dtype=np.float32), "must be finite"),
    (np.zeros((2, 2, 2), dtype=np.str_), "dtype <U1 is not supported"),
    ([[[1.0]]], "expected a numpy.ndarray, got list"),
])
def test_bad_arrays_are_refused(array, message):
    if isinstance(array, list):
        with pytest.raises(volcast.InputError, match=message):
            volcast.Volume(array)
        return
    with pytest.raises(volcast.InputError, match=message):
        volcast.Volume(array)
    with pytest.raises(ValueError, match=message):
        volcast.render(array)


@pytest.mark.parametrize("kwargs, message", [
    ({"step": -1}, "render.step"),
    ({"stepp": 1}, "stepp"),
    ({"interpolation": "bicubic"}, "render.interpolation"),
    ({"transfer": [(1, 1, 1, 1, 1), (0, 1, 1, 1, 1)]}, "transfer"),
    ({"transfer": [(0, 1, 1, 1)]}, "transfer.points\\[0\\]"),
    ({"camera": {"width": 0}}, "camera.width"),
    ({"camera": {"fov_y": 180}}, "camera.fov_y"),
    ({"spacing": (1, 0, 1)}, "spacing"),
    ({"spacing": (1, 1)}, "spacing: expected 3 numbers"),
    ({"origin": "abc"}, "origin: expected 3 numbers"),
    ({"backend": "cuda"}, "cuda"),
    ({"background": object()}, "cannot be written as scene JSON"),
    ({"step": float("nan")}, "NaN and infinity are not valid settings"),
    ({"early_termination": float("inf")}, "NaN and infinity"),
])
def test_bad_arguments_name_the_key(kwargs, message):
    with pytest.raises(volcast.InputError, match=message):
        volcast.render(np.zeros((4, 4, 4), dtype=np.float32), **kwargs)


def test_bad_files_name_the_file(tmp_path):
    missing = str(tmp_path / "missing.json")
    with pytest.raises(volcast.InputError, match="missing.json"):
        volcast.load_scene(missing)
    bad = tmp_path / "bad.json"
    bad.write_text('{"camera": {"width": "wide"}}')
    with pytest.raises(volcast.InputError, match="bad.json: camera.width"):
        volcast.load_scene(str(bad))
    truncated = tmp_path / "t.nrrd"
    truncated.write_bytes(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n" + bytes(10))
    with pytest.raises(volcast.InputError, match="t.nrrd"):
        volcast.read_volume(str(truncated))
    with pytest.raises(volcast.InputError, match="no_such.exr"):
        volcast.read_exr(str(tmp_path / "no_such.exr"))


def test_a_time_series_moves_between_steps(tmp_path):
    # Three constant cubes as NRRD files c_0.nrrd ... : each step renders as its own volume
    for t, value in enumerate([40, 120, 240]):
        volcast.write_volume(volcast.Volume(np.full((9, 9, 9), value, dtype=np.uint8)), str(tmp_path / f"c_{t}.nrrd"))
    (tmp_path / "s.json").write_text(json.dumps({
        "volume": {"files": "c_%d.nrrd", "time": 1},
        "transfer": {"points": [[0, 1, 1, 1, 0], [255, 1, 1, 1, 0.5]]},
        "camera": {"width": 8, "height": 8}}))
    scene = volcast.load_scene(str(tmp_path / "s.json"))
    assert scene.time_steps == 3 and scene.time == 1
    assert scene.time_step_files[2] == str(tmp_path / "c_2.nrrd")
    assert scene.volume.to_numpy().max() == 120
    renderer = volcast.Renderer("scalar")
    alphas = []
    for t in range(3):
        scene.time = t
        assert scene.volume.to_numpy().max() == [40, 120, 240][t]
        alphas.append(renderer.render(scene)[4, 4, 3])
    assert alphas[0] < alphas[1] < alphas[2]
    with pytest.raises(volcast.InputError, match="time step 3 is outside the series' steps 0 to 2"):
        scene.time = 3
    assert scene.time == 2
    one = volcast.Scene(np.zeros((4, 4, 4), dtype=np.float32))
    assert one.time_steps == 1
    with pytest.raises(volcast.InputError, match="the volume is one step"):
        one.time = 1


def test_a_time_series_of_arrays():
    steps = [np.full((6, 6, 6), v, dtype=np.float32) for v in (0.2, 0.5, 0.9)]
    scene = volcast.Scene(steps[0], transfer=[(0, 1, 1, 1, 0), (1, 1, 1, 1, 0.3)],
                          camera={"width": 4, "height": 4})
    scene.set_time_series(steps, time=1)
    assert scene.time_steps == 3 and scene.time == 1
    renderer = volcast.Renderer("scalar")
    alphas = []
    for t in range(3):
        scene.time = t
        assert scene.volume.to_numpy()[0, 0, 0] == pytest.approx(steps[t][0, 0, 0])
        alphas.append(renderer.render(scene)[2, 2, 3])
    assert alphas[0] < alphas[1] < alphas[2]
    with pytest.raises(volcast.InputError, match="time step 1 .* is not on step 0's grid"):
        scene.set_time_series([steps[0], np.zeros((6, 6, 5), dtype=np.float32)])


def test_several_volumes_composite_where_they_overlap():
    # Two constant blocks overlapping over 4 of their 8 along x, seen along -x
    camera = volcast.Camera(eye=(40, 4, 4), center=(4, 4, 4), up=(0, 0, 1), projection="orthographic",
                            view_height=0.01, width=1, height=1)
    scene = volcast.Scene(np.ones((9, 9, 9), dtype=np.float32), transfer=[(0, 1, 0, 0, 0.1)], camera=camera,
                          step=0.7, early_termination=1.0)
    scene.add_volume(np.ones((9, 9, 9), dtype=np.float32), volcast.TransferFunction.points([(0, 0, 0, 1, 0.2)]),
                     origin=(4, 0, 0))
    assert scene.volume_count == 2
    alpha = volcast.Renderer("scalar").render(scene)[0, 0, 3]
    assert alpha == pytest.approx(1 - 0.8 ** 8 * 0.9 ** 8, rel=1e-5)
    # A label map is a volume's function as control points are (model 14); a float entry is refused
    scene.add_volume(np.ones((4, 4, 4), dtype=np.uint8), volcast.TransferFunction.labels({1: (1, 1, 1, 1)}),
                     origin=(40, 40, 40))
    assert scene.volume_count == 3
    with pytest.raises(volcast.InputError, match="a label map needs an integer volume"):
        scene.add_volume(np.ones((4, 4, 4), dtype=np.float32), volcast.TransferFunction.labels({1: (1, 1, 1, 1)}))


def test_a_label_volume_picks_each_samples_transfer_function():
    # A constant field; labels 1 for x <= 7 and 2 beyond, seen along -x: 8.5 of label 2, then 7.5 of label 1
    field = np.full((17, 17, 17), 100, dtype=np.uint8)
    labels = np.where(np.arange(17)[None, None, :] <= 7, 1, 2).astype(np.uint8) * np.ones((17, 17, 1), dtype=np.uint8)
    camera = volcast.Camera(eye=(40, 8, 8), center=(8, 8, 8), up=(0, 0, 1), projection="orthographic",
                            view_height=0.01, width=1, height=1)
    scene = volcast.Scene(field, camera=camera, step=0.5, early_termination=1.0)
    scene.set_label_transfer(labels, {1: volcast.TransferFunction.points([(0, 1, 0, 0, 0.1)]),
                                      2: volcast.TransferFunction.points([(0, 0, 0, 1, 0.05)])})
    assert scene.label_volume.dims == (17, 17, 17)
    pixel = volcast.Renderer("scalar").render(scene)[0, 0]
    t2, t1 = 0.95 ** 8.5, 0.9 ** 7.5
    assert pixel[3] == pytest.approx(1 - t1 * t2, rel=1e-5)
    assert pixel[2] == pytest.approx(1 - t2, rel=1e-5)
    with pytest.raises(volcast.InputError, match="label_volume: has dims"):
        scene.set_label_transfer(labels[:8], {1: volcast.TransferFunction.points([(0, 1, 0, 0, 0.1)])})
    with pytest.raises(volcast.InputError, match="float32"):
        scene.set_label_transfer(labels.astype(np.float32), {1: volcast.TransferFunction.points([(0, 1, 0, 0, 0.1)])})


def test_a_failed_write_leaves_an_existing_file_intact(tmp_path):
    path = tmp_path / "keep.exr"
    path.write_bytes(b"precious")
    with pytest.raises(volcast.InputError):
        volcast.write_exr(np.zeros((2, 2, 3), dtype=np.float32), str(path))
    assert path.read_bytes() == b"precious"


def test_errors_form_one_hierarchy():
    assert issubclass(volcast.InputError, volcast.Error) and issubclass(volcast.InputError, ValueError)
    assert issubclass(volcast.RuntimeError, volcast.Error) and issubclass(volcast.RuntimeError, RuntimeError)
    assert issubclass(volcast.Cancelled, volcast.Error)


@pytest.mark.parametrize("doc", ["README.md", "docs/api.md"])
def test_the_documented_python_example_runs(doc, tmp_path):
    # The ```python blocks of the docs, run as a new user would run them
    text = open(os.path.join(SOURCE_DIR, doc)).read()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert blocks, f"{doc} has no Python example"
    for code in blocks:
        env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.abspath(volcast.__file__)))  # this module
        subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True, env=env)
        written = [f for f in os.listdir(tmp_path) if f.endswith(".exr")]
        assert written, "the example wrote no EXR"
        image = volcast.read_exr(str(tmp_path / written[0]))
        assert image[..., 3].max() > 0.1  # something is visible


def test_ctrl_c_interrupts_a_render_without_a_callback():
    import _thread
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 1024  # seconds of work
    renderer = volcast.Renderer("scalar")
    timer = threading.Timer(0.2, _thread.interrupt_main)  # as Ctrl-C does, while rendering
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        renderer.render(scene)
    timer.join()
    assert renderer.last_stats == {}  # raised from inside the render, not after it finished
