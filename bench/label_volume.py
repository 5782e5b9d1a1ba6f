#!/usr/bin/python3
"""A segmentation over a scan (docs/model.md section 5(g)): the README's picture
(docs/images/mri-labels.png) and the cost docs/performance.md gives for transfer functions by
label.

Usage: /usr/bin/python3 bench/label_volume.py BUILD_DIR [--picture OUT.png] [--time]

The scan is the MRI of bench/fetch_scan.sh (181 x 217 x 181 uint8, 1 mm). Its labels, written
beside it as BUILD_DIR/scan/ch2bet-labels.raw: 1 where the value is white matter's (>= 100) in
the left hemisphere (x < 0 in the template's frame), 2 inside a ball of radius 18 mm in the
right one (a region of interest, facing the default camera), 0 elsewhere. Two scenes, both with the default camera:

- ch2bet-points.json: the scan's own control points;
- ch2bet-labels.json: label 0 a faint grey of the same shape (the context), label 1 a cream
  white matter, label 2 the ball in red over the grey matter's values;
- ch2bet-labels-same.json: the scan's own control points for labels 0, 1 and 2, so the image
  is ch2bet-points' and the difference in time is what classifying by label costs.

--picture renders the two at 384^2 side by side (through sRGB, over a dark background).
--time times the three at 512^2, unshaded and shaded by a headlight, on one OpenCL renderer (five
alternating rounds after a warm-up, the median of the renderer's own seconds) and prints a
markdown table.
"""
import json
import os
import platform
import statistics
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from picture_common import load_sized, run, srgb  # noqa: E402

GREY = [0.75, 0.75, 0.78]
CREAM = [1.0, 0.93, 0.75]
RED = [1.0, 0.25, 0.2]


def write_scenes(build):
    here = os.path.dirname(os.path.abspath(__file__))
    subprocess.run(["sh", os.path.join(here, "fetch_scan.sh"), build], check=True)
    scan_dir = os.path.join(build, "scan")
    with open(os.path.join(scan_dir, "ch2bet.json")) as f:
        scan = json.load(f)
    v = scan["volume"]
    nx, ny, nz = v["dims"]
    data = np.fromfile(os.path.join(scan_dir, v["file"]), dtype=np.uint8).reshape(nz, ny, nx)
    ox, oy, oz = v["origin"]
    z, y, x = np.meshgrid(oz + np.arange(nz), oy + np.arange(ny), ox + np.arange(nx), indexing="ij")
    labels = np.zeros(data.shape, dtype=np.uint8)
    labels[(data >= 100) & (x < 0)] = 1
    labels[(x - 35) ** 2 + (y + 10) ** 2 + (z - 15) ** 2 <= 18 ** 2] = 2
    labels.tofile(os.path.join(scan_dir, "ch2bet-labels.raw"))
    label_volume = dict(v, file="ch2bet-labels.raw")
    points = {"volume": v, "transfer": scan["transfer"]}
    grey = [[0, *GREY, 0], [60, *GREY, 0], [80, *GREY, 0.006], [255, *GREY, 0.012]]
    by_label = {
        "volume": v,
        "label_volume": label_volume,
        "transfer": {"by_label": {
            "0": {"points": grey},
            "1": {"points": [[0, *CREAM, 0], [95, *CREAM, 0], [110, *CREAM, 0.12], [255, *CREAM, 0.12]]},
            "2": {"points": [[0, *RED, 0], [50, *RED, 0], [70, *RED, 0.05], [255, *RED, 0.05]]}}},
    }
    # The scan's own function for every label: the image of `points`, classified by label
    same = dict(by_label, transfer={"by_label": {k: {"points": scan["transfer"]["points"]} for k in ("0", "1", "2")}})
    paths = []
    for name, scene in (("ch2bet-points", points), ("ch2bet-labels", by_label), ("ch2bet-labels-same", same)):
        path = os.path.join(scan_dir, name + ".json")
        with open(path, "w") as f:
            json.dump(scene, f, indent=1)
        paths.append(path)
    return paths


def picture(volcast, paths, out):
    paths = paths[:2]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dark = np.array([0.02, 0.02, 0.03])
    images = []
    for path in paths:
        scene = load_sized(volcast, path, 384)
        rgba = np.asarray(volcast.Renderer().render(scene))
        images.append(srgb(rgba[..., :3] + (1 - rgba[..., 3:4]) * dark))
    plt.imsave(out, np.concatenate(images, axis=1))
    print("wrote", out)


def timings(volcast, paths):
    renderer = volcast.Renderer("opencl")
    rows = []
    for shaded in (False, True):
        scenes = []
        for path in paths:
            scene = load_sized(volcast, path, 512)
            camera = scene.camera
            # (unshaded: no lights, which a scene without them would get as a headlight since
            # the defaults, docs/model.md section 16)
            scene.set(lights=[{"type": "directional", "direction": list(np.subtract(camera.center, camera.eye))}]
                      if shaded else [])
            scenes.append(scene)
        seconds = [[] for _ in scenes]
        samples = [0 for _ in scenes]
        for i, scene in enumerate(scenes):
            renderer.render(scene)  # the program built, the volume and labels sent
        for _ in range(5):
            for i, scene in enumerate(scenes):
                renderer.render(scene)
                seconds[i].append(renderer.last_stats["seconds"])
                samples[i] = renderer.last_stats["samples"]
        for name, i in (("the scan's control points", 0), ("by label, the same control points for labels 0, 1, 2", 2),
                        ("by label, the picture's three functions", 1)):
            t = statistics.median(seconds[i])
            rows.append(("shaded, one headlight" if shaded else "unshaded", name, t, samples[i] / t / 1e6, t / statistics.median(seconds[0])))
    print(f"MRI {volcast.load_scene(paths[0]).volume.dims}, 512 x 512, default camera, trilinear; "
          f"{renderer.last_stats['backend']} on {renderer.last_stats['device']}; {platform.machine()}, "
          f"{os.cpu_count()} cores; median of 5 alternating rounds\n")
    print("| shading | transfer function | frame (s) | M samples/s | / control points |")
    print("|---|---|---|---|---|")
    for shading, name, t, rate, ratio in rows:
        print(f"| {shading} | {name} | {t:.3f} | {rate:.1f} | {ratio:.2f} |")


if __name__ == "__main__":
    run(write_scenes, picture, timings)
