"""The frame batch on Dask (engine/python/volcast_batch.py): its shards write the frames of a
serial `volcast render --frames`, bit for bit, and a bad batch exits 1 with the CLI's error
and writes nothing.

Run by ctest with the Python tests (tests/CMakeLists.txt); Debian's python3-distributed
(installed by .ci/setup) provides the LocalCluster. Under CI=true a missing Dask fails.
"""
import os
import subprocess
import sys

import numpy as np
import pytest

import volcast

if os.environ.get("CI"):
    import distributed  # noqa: F401  (CI installs it: its absence is a failure there)
else:
    pytest.importorskip("distributed")

import volcast_batch

SOURCE_DIR = os.environ.get("VOLCAST_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CLI = os.environ.get("VOLCAST_CLI", os.path.join(SOURCE_DIR, "build", "apps", "volcast"))
RENDER = ["--backend", "scalar", "--size", "20x14", "-q"]


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def frames(path_stem, count):
    return [volcast.read_exr(f"{path_stem}_{i:04d}.exr", depth=True) for i in range(count)]


def test_dask_shards_equal_the_serial_frames_bit_for_bit(tmp_path, client):
    spec, count = "orbit:5:250", 5
    subprocess.run([CLI, "render", "--frames", spec, "-o", str(tmp_path / "serial.exr")] + RENDER, check=True)
    results = volcast_batch.render_batch(None, spec, str(tmp_path / "dask.exr"), client=client, tasks=3, volcast=CLI,
                                         render_args=RENDER)
    assert [r.shard for r in results] == [0, 1, 2] and all(r.shards == 3 for r in results)
    assert all(r.returncode == 0 for r in results), [r.log for r in results]
    serial, dask = frames(tmp_path / "serial", count), frames(tmp_path / "dask", count)
    for i, (s, d) in enumerate(zip(serial, dask)):
        assert np.array_equal(s[0], d[0]) and np.array_equal(s[1], d[1]), f"frame {i}"
    assert not np.array_equal(serial[0][0], serial[1][0])  # the frames differ from each other
    assert not (tmp_path / "dask_0005.exr").exists()


def test_the_command_line_on_a_local_cluster(tmp_path):
    # python3 -m volcast_batch ... -- RENDER ARGS, on its own LocalCluster of 2 workers
    env = dict(os.environ, VOLCAST_CLI=CLI)
    done = subprocess.run([sys.executable, "-m", "volcast_batch", "--frames", "step:3:1:3", "-o",
                           str(tmp_path / "iso.exr"), "--workers", "2", "--threads", "1", "--"] + RENDER,
                          env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    subprocess.run([CLI, "render", "--frames", "step:3:1:3", "-o", str(tmp_path / "serial.exr")] + RENDER, check=True)
    for d, s in zip(frames(tmp_path / "iso", 3), frames(tmp_path / "serial", 3)):
        assert np.array_equal(d[0], s[0])


@pytest.mark.parametrize("args, message", [
    (["--frames", "orbit:0"], "--frames 'orbit:0': the frame count N"),
    (["--frames", "nokey:1:2:3"], "'nokey' is not a render setting"),
    (["--frames", "orbit:2", "--", "--size", "0x0"], "--size"),
])
def test_a_bad_batch_exits_1_with_the_clis_error_and_writes_nothing(tmp_path, args, message):
    env = dict(os.environ, VOLCAST_CLI=CLI)
    out = tmp_path / "bad.exr"
    split = args.index("--") if "--" in args else len(args)
    command = [sys.executable, "-m", "volcast_batch"] + args[:split] + ["-o", str(out), "--workers", "1"] + args[split:]
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    assert done.returncode == 1
    assert message in done.stderr
    assert "failed" in done.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("flag", ["--workers", "--tasks", "--threads"])
def test_bad_counts_are_refused_before_any_cluster_starts(tmp_path, flag):
    done = subprocess.run([sys.executable, "-m", "volcast_batch", "--frames", "orbit:2", flag, "0", "-o",
                           str(tmp_path / "x.exr")], capture_output=True, text=True)
    assert done.returncode == 2
    assert f"{flag}: expected an integer >= 1, got 0" in done.stderr


def test_a_missing_executable_is_named(monkeypatch):
    monkeypatch.delenv("VOLCAST_CLI", raising=False)
    monkeypatch.setattr(volcast_batch, "__file__", "/nonexistent/python/volcast_batch.py")
    monkeypatch.setattr(volcast_batch.shutil, "which", lambda name: None)
    with pytest.raises(FileNotFoundError, match="no volcast executable found"):
        volcast_batch.find_volcast("/nonexistent/volcast")
    assert volcast_batch.find_volcast(CLI) == os.path.abspath(CLI)
