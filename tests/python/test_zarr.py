"""OME-Zarr against an independent implementation, the `zarr` package (Debian's python3-zarr,
which .ci/setup installs): a store volcast convert writes opens in zarr with the same voxels
and each pyramid level the 2x2x2 mean of the one before, and stores zarr writes (every codec
numcodecs has that volcast reads) read and render in volcast.

Run by ctest (tests/CMakeLists.txt, test `python`) with VOLCAST_CLI at the CLI. Skipped, with the
reason, only where zarr is not installed outside CI; under CI (CI=true) a missing zarr fails.
"""
import json
import os
import subprocess

import numpy as np
import pytest

SOURCE_DIR = os.environ.get("VOLCAST_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CLI = os.environ.get("VOLCAST_CLI", os.path.join(SOURCE_DIR, "build", "apps", "volcast"))

try:
    import numcodecs
    import zarr
except ImportError as e:  # pragma: no cover (CI installs python3-zarr)
    if os.environ.get("CI") == "true":
        raise
    pytest.skip("the zarr package is not installed (Debian's python3-zarr, which .ci/setup installs): %s" % e,
                allow_module_level=True)


def run(*args):
    done = subprocess.run([CLI] + list(args), capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    return done


def test_a_store_volcast_writes_opens_in_zarr_with_the_same_voxels_and_the_mean_pyramid(tmp_path):
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps({"volume": {"generator": "marschner-lobb", "dims": [131, 20, 9], "dtype": "uint16",
                                            "spacing": [0.5, 1, 2], "origin": [1, 2, 3]}}))
    run("convert", str(scene), str(tmp_path / "v.raw"))
    run("convert", str(scene), str(tmp_path / "v.ome.zarr"))
    expected = np.fromfile(tmp_path / "v.raw", dtype="<u2").reshape(9, 20, 131)
    group = zarr.open_group(str(tmp_path / "v.ome.zarr"), mode="r")
    ms = group.attrs["multiscales"][0]
    assert ms["version"] == "0.4"
    assert [a["name"] for a in ms["axes"]] == ["z", "y", "x"]
    # 131 x 20 x 9, 65 x 10 x 4, then 32 x 5 x 2 (its largest axis <= 64: the last)
    assert [d["path"] for d in ms["datasets"]] == ["0", "1", "2"]
    assert group["2"].shape == (2, 5, 32)
    level0 = group["0"]
    assert level0.dtype == np.dtype("<u2") and level0.chunks == (9, 20, 64)
    assert isinstance(level0.compressor, numcodecs.Zlib)
    np.testing.assert_array_equal(level0[:], expected)
    level1 = group["1"][:]
    assert level1.shape == (4, 10, 65)
    z, y, x = level1.shape
    blocks = expected[:2 * z, :2 * y, :2 * x].astype(np.float64).reshape(z, 2, y, 2, x, 2)
    np.testing.assert_array_equal(level1, np.floor(blocks.mean(axis=(1, 3, 5)) + 0.5).astype("<u2"))
    t0 = ms["datasets"][0]["coordinateTransformations"]
    assert t0 == [{"type": "scale", "scale": [2.0, 1.0, 0.5]}, {"type": "translation", "translation": [3.0, 2.0, 1.0]}]
    t1 = ms["datasets"][1]["coordinateTransformations"]
    assert t1[0]["scale"] == [4.0, 2.0, 1.0] and t1[1]["translation"] == [4.0, 2.5, 1.25]


@pytest.mark.parametrize("compressor", [None, numcodecs.Zlib(level=3), numcodecs.GZip(), numcodecs.Zstd(),
                                        numcodecs.Blosc(cname="lz4", shuffle=numcodecs.Blosc.SHUFFLE),
                                        numcodecs.Blosc(cname="zstd", shuffle=numcodecs.Blosc.BITSHUFFLE)],
                         ids=["raw", "zlib", "gzip", "zstd", "blosc-lz4", "blosc-zstd"])
@pytest.mark.parametrize("separator", [".", "/"])
def test_a_store_zarr_writes_reads_and_renders_in_volcast(tmp_path, compressor, separator):
    rng = np.random.default_rng(7)
    data = rng.integers(-3000, 3000, size=(2, 13, 10, 17)).astype(">i2")  # c, z, y, x; big endian
    store = tmp_path / "z.ome.zarr"
    group = zarr.open_group(str(store), mode="w")
    group.create_dataset("0", data=data, chunks=(1, 4, 3, 8), compressor=compressor, dimension_separator=separator,
                         fill_value=0)
    group.attrs["multiscales"] = [{
        "version": "0.4",
        "axes": [{"name": "c", "type": "channel"}, {"name": "z", "type": "space", "unit": "micrometer"},
                 {"name": "y", "type": "space", "unit": "micrometer"}, {"name": "x", "type": "space", "unit": "micrometer"}],
        "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [1, 0.5, 1, 2]},
                                                                  {"type": "translation", "translation": [0, 5, 6, 7]}]}],
    }]
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({"volume": {"file": "z.ome.zarr", "channel": 1}}))
    run("convert", str(scene), str(tmp_path / "c1.raw"))
    np.testing.assert_array_equal(np.fromfile(tmp_path / "c1.raw", dtype="<i2").reshape(13, 10, 17), data[1])
    sidecar = json.loads((tmp_path / "c1.raw.json").read_text())["volume"]
    assert sidecar["dims"] == [17, 10, 13] and sidecar["spacing"] == [2, 1, 0.5] and sidecar["origin"] == [7, 6, 5]
    done = run("render", str(store), "--size", "16x12", "-o", str(tmp_path / "z.exr"))
    assert "channel 0 of 2 is read" in done.stderr
    assert (tmp_path / "z.exr").stat().st_size > 0
