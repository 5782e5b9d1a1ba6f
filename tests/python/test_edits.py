# A transfer-function edit from Python (docs/model.md section 17): one Renderer that renders a
# scene and then the scene with other control points, opacities or functions by label renders
# what a fresh Renderer renders, bit for bit, and sends nothing of the volume again.
import os

import numpy as np
import pytest

import volcast

DEVICE_REQUIRED = os.environ.get("VOLCAST_REQUIRE_DEVICE") == "1" or os.environ.get("CI") == "true"
HAS_OPENCL = DEVICE_REQUIRED or bool(volcast.devices())


def blob():
    z, y, x = np.mgrid[0:33, 0:33, 0:33].astype(np.float32)
    return np.exp(-((x - 16) ** 2 + (y - 15) ** 2 + (z - 17) ** 2) / 90.0).astype(np.float32)


POINTS = [(0, 0, 0, 0, 0), (0.2, 0, 0, 0, 0), (0.5, 1, 0.6, 0.2, 0.3), (1, 1, 1, 1, 0.7)]
MOVED = [(0, 0, 0, 0, 0), (0.45, 0, 0, 0, 0), (0.7, 0.2, 0.6, 1, 0.5), (1, 1, 1, 1, 0.9)]


@pytest.mark.skipif(not HAS_OPENCL, reason="no OpenCL device")
@pytest.mark.parametrize("lights", [[], [{"type": "directional", "direction": [-1, -0.4, -0.8]}]])
@pytest.mark.parametrize("table", [4096, 0])
def test_an_edit_renders_what_a_fresh_renderer_renders(lights, table):
    scene = volcast.Scene(blob(), transfer=POINTS, camera={"width": 40, "height": 36}, step=0.7,
                          transfer_table=table)
    scene.set(lights=lights)
    kept = volcast.Renderer("opencl")
    first = kept.render(scene)
    for points in (MOVED, [(p[0], p[1], p[2], p[3], p[4] / 2) for p in POINTS], POINTS):
        scene.transfer = volcast.TransferFunction.points(points)
        after = kept.render(scene)
        assert kept.last_stats["upload_bytes"] == 0
        fresh = volcast.Renderer("opencl")
        expected = fresh.render(scene)
        assert np.array_equal(after, expected)
        assert kept.last_stats["samples"] == fresh.last_stats["samples"]
    assert np.array_equal(after, first)  # (back to the first function)


@pytest.mark.skipif(not HAS_OPENCL, reason="no OpenCL device")
@pytest.mark.parametrize("table", [4096, 0])
def test_an_edit_by_label_renders_what_a_fresh_renderer_renders(table):
    # set_label_transfer replaces the functions (twice between frames here: the last frame's go)
    labels = (np.arange(33)[None, None, :] > 16).astype(np.uint8) * np.ones((33, 33, 1), dtype=np.uint8)
    scene = volcast.Scene(blob(), camera={"width": 40, "height": 36}, step=0.7, transfer_table=table)
    scene.set(lights=[])
    kept = volcast.Renderer("opencl")
    for at in (0.2, 0.6, 0.3, 0.7):
        for first in (True, False):
            scene.set_label_transfer(labels, {0: volcast.TransferFunction.points(POINTS if first else MOVED),
                                              1: volcast.TransferFunction.points([(0, 0, 0, 0, 0), (at, 0, 1, 0, 0),
                                                                                  (1, 0, 1, 0, 0.8)])})
        after = kept.render(scene)
        fresh = volcast.Renderer("opencl")
        assert np.array_equal(after, fresh.render(scene))
        assert kept.last_stats["samples"] == fresh.last_stats["samples"]
