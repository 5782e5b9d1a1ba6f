"""What numpy users expect of the module: other dtypes converted with a warning, sRGB bytes and
PNGs of a rendered array, reprs that say what an object is, FileNotFoundError for a missing file.

Run by ctest with the module on PYTHONPATH (tests/CMakeLists.txt, test `python`).
"""
import errno
import json
import math
import os
import warnings

import numpy as np
import pytest

import volcast


def srgb8_closed_form(linear):
    """IEC 61966-2-1's curve of a linear value clamped to [0, 1], rounded to 8 bits."""
    x = min(max(linear, 0.0), 1.0)
    s = 12.92 * x if x <= 0.0031308 else 1.055 * x ** (1 / 2.4) - 0.055
    return int(math.floor(s * 255 + 0.5))


def ramp(dtype, lo=0, hi=200):
    """A (4, 5, 6) ramp of integers from lo to hi, exact in every dtype below."""
    values = np.linspace(lo, hi, 4 * 5 * 6).round().reshape(4, 5, 6)
    return values.astype(dtype)


# ---- other dtypes: converted, as the CLI converts a file's voxels, with a warning --------

@pytest.mark.parametrize("dtype, kept", [
    (np.float64, "float32"), (np.float16, "float32"), (np.int32, "float32"), (np.uint32, "float32"),
    (np.int64, "float32"), (np.uint64, "float32"), (np.int8, "int16"), (">u2", "uint16"), (">f4", "float32"),
])
def test_other_dtypes_are_converted_with_a_warning(dtype, kept):
    lo = -100 if np.dtype(dtype).kind in "if" else 0
    array = ramp(dtype, lo, 100)
    with pytest.warns(UserWarning, match=r"voxels \(values %d to 100\) are kept as %s" % (lo, kept)):
        volume = volcast.Volume(array)
    assert volume.dtype == kept
    np.testing.assert_array_equal(volume.to_numpy(), array.astype(kept))
    # The render of the converted array is the render of the array converted by hand
    transfer = [(lo, 1, 1, 1, 0), (100, 1, 0.5, 0.2, 0.8)]
    with pytest.warns(UserWarning):
        image = volcast.render(array, transfer=transfer, camera={"width": 8, "height": 8}, backend="scalar")
    expected = volcast.render(np.ascontiguousarray(array.astype(kept)), transfer=transfer,
                              camera={"width": 8, "height": 8}, backend="scalar")
    np.testing.assert_array_equal(image, expected)


def test_a_bool_mask_is_kept_as_uint8():
    mask = np.zeros((3, 3, 3), dtype=np.bool_)
    mask[1, 1, 1] = True
    with pytest.warns(UserWarning, match=r"bool voxels \(values 0 to 1\) are kept as uint8"):
        volume = volcast.Volume(mask)
    assert volume.dtype == "uint8" and volume.range() == (0.0, 1.0)


def test_a_converted_copy_need_not_be_contiguous():
    array = ramp(np.float64).transpose()
    with pytest.warns(UserWarning, match="kept as float32"):
        volume = volcast.Volume(array)
    np.testing.assert_array_equal(volume.to_numpy(), array.astype(np.float32))


def test_native_arrays_are_wrapped_without_a_warning_or_a_copy():
    array = ramp(np.uint16)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        volume = volcast.Volume(array)
    assert np.shares_memory(volume.to_numpy(), array)


@pytest.mark.parametrize("array, message", [
    (np.full((2, 2, 2), 1e300), r"float64 values in \[1e\+300, 1e\+300\] exceed float32"),
    (np.zeros((2, 2, 2), dtype=np.complex64), "dtype complex64 is not supported"),
    (np.array([[[np.nan, 1.0]]]), "must be finite"),
])
def test_what_cannot_be_converted_is_refused(array, message):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(volcast.InputError, match=message):
            volcast.Volume(array)


# ---- sRGB bytes and PNGs of a rendered array ---------------------------------------------

def test_to_srgb8_is_the_srgb_curve_over_the_background():
    rgba = np.array([[[0.5, 0.5, 0.5, 1.0], [0.0, 0.0, 0.0, 0.0], [0.25, 0.0, 2.0, 0.5],
                      [0.002, 0.01, 0.2, 1.0]]], dtype=np.float32)
    out = volcast.to_srgb8(rgba)
    assert out.shape == (1, 4, 3) and out.dtype == np.uint8
    # composited over the default near-black (0.02, 0.02, 0.03): C + (1 - A) * bg, clamped,
    # through the curve
    bg = (0.02, 0.02, 0.03)
    expected = [[srgb8_closed_form(float(c) + (1 - float(p[3])) * b) for c, b in zip(p[:3], bg)] for p in rgba[0]]
    assert out[0].tolist() == expected
    assert out[0, 0].tolist() == [188, 188, 188] and out[0, 1].tolist() == [srgb8_closed_form(0.02)] * 2 + [
        srgb8_closed_form(0.03)]
    white = volcast.to_srgb8(rgba, background=(1, 1, 1))
    assert white[0, 1].tolist() == [255, 255, 255]
    black = volcast.to_srgb8(rgba, background=(0, 0, 0))
    assert black[0, 1].tolist() == [0, 0, 0]
    assert black[0, 2].tolist() == [srgb8_closed_form(0.25), 0, 255]


def test_save_png_writes_what_to_srgb8_gives(tmp_path):
    Image = pytest.importorskip("PIL.Image")  # python3-pil, installed by .ci/setup
    rng = np.random.default_rng(7)
    alpha = rng.random((5, 7, 1), dtype=np.float32)
    rgba = np.concatenate([rng.random((5, 7, 3), dtype=np.float32) * alpha, alpha], axis=2)
    path = str(tmp_path / "frame.png")
    volcast.save_png(rgba, path, background=(0.1, 0.2, 0.3))
    with Image.open(path) as png:
        assert png.size == (7, 5) and png.mode == "RGB"
        np.testing.assert_array_equal(np.asarray(png), volcast.to_srgb8(rgba, background=(0.1, 0.2, 0.3)))


def test_a_bad_image_or_path_is_refused_and_nothing_is_damaged(tmp_path):
    with pytest.raises(volcast.InputError, match=r"to_srgb8: expected an \(height, width, 4\) array, got shape \(4, 4\)"):
        volcast.to_srgb8(np.zeros((4, 4), dtype=np.float32))
    with pytest.raises(volcast.InputError, match="background"):
        volcast.to_srgb8(np.zeros((1, 1, 4), dtype=np.float32), background=(1, 1))
    kept = tmp_path / "kept.png"
    kept.write_bytes(b"not touched")
    with pytest.raises(volcast.InputError, match=r"save_png: expected an \(height, width, 4\) array"):
        volcast.save_png(np.zeros((2, 2, 3), dtype=np.float32), str(kept))
    assert kept.read_bytes() == b"not touched"
    with pytest.raises(volcast.Error):
        volcast.save_png(np.zeros((2, 2, 4), dtype=np.float32), str(tmp_path))  # a directory
    assert os.path.isdir(tmp_path)


# ---- reprs ------------------------------------------------------------------------------

def test_reprs_say_what_an_object_is():
    camera = volcast.Camera(eye=(4, 4, 20), center=(4, 4, 4), projection="orthographic", view_height=8,
                            width=16, height=12)
    assert repr(camera) == ("volcast.Camera(eye=(4, 4, 20), center=(4, 4, 4), up=(0, 1, 0), "
                            "projection='orthographic', view_height=8, width=16, height=12)")
    transfer = volcast.TransferFunction.points([(0, 1, 1, 1, 0), (1, 1, 0, 0, 1)], opacity_unit_distance=2)
    assert repr(transfer) == "volcast.TransferFunction(2 control points, opacity_unit_distance=2)"
    scene = volcast.Scene(np.zeros((3, 4, 5), dtype=np.uint8), transfer=transfer, camera=camera, mode="mip")
    assert repr(scene) == ("volcast.Scene(volume=(5, 4, 3) uint8, transfer=" + repr(transfer) +
                           ", mode='mip', lights=1, camera=" + repr(camera) + ")")  # (the default headlight)
    assert "labels" in repr(volcast.TransferFunction.labels({1: (1, 0, 0, 1), 2: (0, 1, 0, 1)}))


# ---- a missing file -------------------------------------------------------------------

@pytest.mark.parametrize("read, name", [
    (volcast.read_volume, "head.nii.gz"), (volcast.load_scene, "scene.json"), (volcast.read_exr, "frame.exr"),
])
def test_a_missing_file_is_a_file_not_found_error(tmp_path, read, name):
    path = str(tmp_path / name)
    with pytest.raises(FileNotFoundError) as caught:
        read(path)
    assert caught.value.errno == errno.ENOENT and caught.value.filename == path
    assert isinstance(caught.value, volcast.InputError) and path in str(caught.value)


# ---- batches of frames: the CLI's --frames, bit for bit ----------------------------------

CLI = os.environ.get("VOLCAST_CLI", os.path.join(os.path.dirname(__file__), "..", "..", "build", "apps", "volcast"))


def test_orbit_renders_the_frames_of_the_cli(tmp_path):
    import subprocess
    subprocess.run([CLI, "render", "--size", "16x16", "--frames", "orbit:4:180", "--backend", "scalar",
                    "-o", str(tmp_path / "o.exr")], check=True, capture_output=True)
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 16
    eye = scene.camera.eye
    renderer = volcast.Renderer("scalar")
    frames = volcast.orbit(scene, frames=4, degrees=180, renderer=renderer)
    assert len(frames) == 4
    seen = []
    for i, image in frames:
        seen.append(i)
        np.testing.assert_array_equal(image, volcast.read_exr(str(tmp_path / ("o_%04d.exr" % i))))
    assert seen == [0, 1, 2, 3] and scene.camera.eye == eye  # the scene itself is not turned
    batch = volcast.FrameBatch("orbit:4:180", scene)
    assert len(batch) == 4 and batch.describe(2) == "orbit 90 degrees"
    assert repr(batch) == "volcast.FrameBatch('orbit:4:180', 4 frames)"


@pytest.mark.parametrize("call, message", [
    (lambda s: volcast.frames(s, "orbit:0"), "frames"),
    (lambda s: volcast.frames(s, "spin:4"), "frames"),
    (lambda s: volcast.orbit(s, frames=0), "orbit: frames must be at least 1, got 0"),
    (lambda s: volcast.FrameBatch("orbit:4", s).apply(s, 4), "frame 4 is not in the batch's 0 to 3"),
])
def test_bad_batches_are_refused(call, message):
    scene = volcast.default_scene()
    with pytest.raises(volcast.InputError, match=message):
        call(scene)


# ---- the EXR header: the CLI's volcast:* attributes from Python ---------------------------

def test_a_frames_metadata_is_written_and_read_as_the_cli_writes_it(tmp_path):
    renderer = volcast.Renderer("scalar")
    scene = volcast.default_scene()
    scene.camera.width = scene.camera.height = 8
    image = renderer.render(scene)
    meta = renderer.last_metadata
    assert meta["renderer"].startswith("volcast scalar") and meta["width"] == 8 and meta["step"] > 0
    path = str(tmp_path / "f.exr")
    volcast.write_exr(image, path, metadata=dict(meta, passes=3))
    assert volcast.read_exr_metadata(path) == dict(meta, passes=3.0)
    kept = tmp_path / "kept.exr"
    kept.write_bytes(b"not touched")
    for bad, message in (({"a b": 1}, "is not a name"), ({"k": [1]}, "metadata.k: expected a string or a number, got list"),
                         ({"k": True}, "got bool"), ([1], "expected a dict")):
        with pytest.raises(volcast.InputError, match=message):
            volcast.write_exr(image, str(kept), metadata=bad)
        assert kept.read_bytes() == b"not touched"


def test_passes_average_the_frame_and_its_jittered_passes():
    field = ramp(np.float32) / 200
    kwargs = dict(transfer=[(0, 1, 1, 1, 0), (1, 1, 0.5, 0.2, 0.9)], camera={"width": 12, "height": 10},
                  backend="scalar", step=0.7)
    averaged = volcast.render(field, passes=3, **kwargs)
    frames = [volcast.render(field, **kwargs)] + [volcast.render(field, quadrature="jittered", seed=k, **kwargs)
                                                  for k in (1, 2, 3)]
    mean = frames[0].astype(np.float64)
    for k, x in enumerate(frames[1:], start=1):
        mean += (x - mean) / (k + 1)
    assert np.max(np.abs(frames[1] - frames[0])) > 1e-4  # (the passes differ: the mean is none of them)
    np.testing.assert_array_equal(averaged, mean.astype(np.float32))
    with pytest.raises(volcast.InputError, match="render.passes: 2 jittered passes"):
        volcast.render(field, passes=2, classification="preintegrated", **kwargs)


# ---- cmap= and clim=: the CLI's --colormap and --window/--level --------------------------

def test_cmap_and_clim_colour_the_transfer_function_as_the_cli_does(tmp_path):
    import subprocess
    field = ramp(np.uint8, 0, 200)
    names = [c["name"] for c in volcast.colormaps()]
    assert {"grey", "bone", "hot", "viridis", "inferno", "cool-warm", "labels"} <= set(names)
    transfer = [(0, 1, 1, 1, 0), (200, 1, 1, 1, 0.6)]
    scene = volcast.Scene(field, transfer=transfer, cmap="viridis", clim=(20, 180))
    # -> the opacity is the given function's; the colour the map's: viridis is dark blue-purple at
    # its low end and yellow at its top (red and green high, blue low)
    lo, hi = scene.transfer.lookup(20), scene.transfer.lookup(180)
    assert lo[3] == pytest.approx(0.6 * 20 / 200) and hi[3] == pytest.approx(0.6 * 180 / 200)
    assert lo[2] > lo[0] and hi[0] > 0.5 and hi[1] > 0.5 and hi[2] < 0.2
    # -> the CLI's --colormap --window --level on the same scene gives the same image
    path = tmp_path / "ramp.raw"
    field.tofile(path)
    scene_file = tmp_path / "s.json"
    scene_file.write_text(json.dumps({"volume": {"file": str(path), "dims": [6, 5, 4], "dtype": "uint8"},
                                      "transfer": {"points": [list(p) for p in transfer]},
                                      "camera": {"width": 8, "height": 8}}))
    out = tmp_path / "cli.exr"
    subprocess.run([CLI, "render", str(scene_file), "--colormap", "viridis", "--window", "160", "--level", "100",
                    "--backend", "scalar", "-q", "-o", str(out)], check=True)
    image = volcast.render(field, transfer=transfer, cmap="viridis", clim=(20, 180), camera={"width": 8, "height": 8},
                           backend="scalar")
    np.testing.assert_allclose(image, volcast.read_exr(str(out)), atol=1e-6)


def test_a_categorical_cmap_colours_each_label():
    labels = np.zeros((3, 3, 3), dtype=np.uint8)
    labels[1, 1, 1], labels[0, 0, 0] = 3, 1
    scene = volcast.Scene(labels, cmap="labels")
    assert scene.transfer.kind == "labels"
    assert scene.transfer.lookup(0)[3] == 0 and scene.transfer.lookup(3)[3] > 0
    assert scene.transfer.lookup(1)[:3] != scene.transfer.lookup(3)[:3]


@pytest.mark.parametrize("kwargs, message", [
    ({"cmap": "plasma-ish"}, "plasma-ish"),
    ({"cmap": 3}, "cmap: expected a colour map's name"),
    ({"cmap": "viridis", "clim": (5, 5)}, "clim: expected \\(lo, hi\\)"),
    ({"cmap": "viridis", "clim": (1, float("nan"))}, "clim: expected"),
    ({"cmap": "viridis", "clim": "0 1"}, "clim: expected"),
    ({"cmap": "labels", "clim": (0, 1)}, "takes no clim"),
])
def test_bad_cmap_and_clim_are_refused(kwargs, message):
    with pytest.raises(volcast.InputError, match=message):
        volcast.Scene(ramp(np.uint8), **kwargs)


def test_a_categorical_cmap_of_a_float_volume_is_refused():
    with pytest.raises(volcast.InputError, match="colours integer labels; the volume is float32"):
        volcast.Scene(ramp(np.float32), cmap="labels")


def test_a_prefetched_step_renders_as_without_the_prefetch():
    # (Renderer.prefetch: the host's derivations of a volume made ahead of its frame)
    steps = [np.ascontiguousarray(np.tile(ramp(np.uint8), (3, 3, 3)) // (t + 1)) for t in range(3)]
    scene = volcast.Scene(steps[0])
    scene.set_time_series([volcast.Volume(s) for s in steps])
    scene.set(shading=True, gradients="precomputed")
    backend = "opencl" if os.environ.get("CI") or volcast.devices() else "scalar"
    ahead, plain = volcast.Renderer(backend), volcast.Renderer(backend)
    ahead.render(scene)
    for t in (2, 1):
        scene.time = t
        ahead.prefetch(scene)
        assert np.array_equal(ahead.render(scene), plain.render(scene))


def test_the_scenes_preset_is_named_while_its_transfer_function_is_the_presets(tmp_path):
    volcast.write_volume(volcast.Volume(np.tile(ramp(np.uint8), (2, 2, 2))), str(tmp_path / "v.nrrd"))
    (tmp_path / "p.json").write_text(json.dumps({"volume": {"file": "v.nrrd"}, "transfer": {"preset": "mri-brain"}}))
    (tmp_path / "c.json").write_text(json.dumps({"volume": {"file": "v.nrrd"},
                                                 "transfer": {"points": [[0, 1, 1, 1, 0], [200, 1, 1, 1, 1]]}}))
    scene = volcast.load_scene(str(tmp_path / "p.json"))
    assert scene.transfer_preset == "mri-brain"
    assert volcast.load_scene(str(tmp_path / "c.json")).transfer_preset is None
    scene.transfer = volcast.load_scene(str(tmp_path / "c.json")).transfer
    assert scene.transfer_preset is None  # (no longer what the preset made)
