#!/usr/bin/python3
"""Two volumes in one scene (docs/model.md section 14): the README's picture
(docs/images/two-volumes.png) and what a second volume costs (docs/performance.md).

Usage: /usr/bin/python3 bench/volumes.py BUILD_DIR [--picture OUT.png] [--time]

The MRI of bench/fetch_scan.sh (181 x 217 x 181 uint8 at 1 mm) in a faint grey, and over it a
field of its own grid as a dose distribution would be: a Gaussian blob (volcast's generator) on
41^3 voxels 2.5 mm apart, centred in the right hemisphere, through the `inferno` preset with
its low values clear. Both scenes use the default camera (the union of the boxes):

- mri-alone.json: the MRI in the same grey, for the cost of one volume;
- mri-dose.json: the MRI and the blob ("volumes").

--picture renders mri-dose at 384^2 (through sRGB, over a dark background). --time times the
two at 512^2, unshaded, on one OpenCL renderer (five alternating rounds after a warm-up, the
median of the renderer's own seconds) and prints a markdown table.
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

GREY = [0.8, 0.8, 0.85]


def write_scenes(build):
    here = os.path.dirname(os.path.abspath(__file__))
    subprocess.run(["sh", os.path.join(here, "fetch_scan.sh"), build], check=True)
    scan_dir = os.path.join(build, "scan")
    with open(os.path.join(scan_dir, "ch2bet.json")) as f:
        mri = json.load(f)["volume"]
    grey = {"points": [[0, *GREY, 0], [60, *GREY, 0], [80, *GREY, 0.005], [255, *GREY, 0.01]]}
    # The blob: 41^3 at 2.5 mm is 100 mm wide, centred at (35, -10, 15) in the template's frame
    dose = {"generator": "gaussian", "dims": [41, 41, 41], "sigma": 0.35, "spacing": [2.5, 2.5, 2.5],
            "origin": [35 - 50, -10 - 50, 15 - 50]}
    colours = {"points": [[0, 0, 0, 0, 0], [0.3, 0.5, 0.05, 0.3, 0], [0.5, 0.85, 0.2, 0.3, 0.04],
                          [0.8, 0.98, 0.55, 0.05, 0.08], [1, 1, 1, 0.6, 0.2]]}
    # (unlit, "lights": []: without lights one volume is lit by a headlight, docs/model.md
    # section 16, and several volumes are not)
    scenes = {
        "mri-alone": {"volume": mri, "transfer": grey, "lights": []},
        "mri-dose": {"volumes": [{"volume": mri, "transfer": grey}, {"volume": dose, "transfer": colours}], "lights": []},
    }
    paths = []
    for name, scene in scenes.items():
        path = os.path.join(scan_dir, name + ".json")
        with open(path, "w") as f:
            json.dump(scene, f, indent=1)
        paths.append(path)
    return paths


def picture(volcast, paths, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rgba = np.asarray(volcast.Renderer().render(load_sized(volcast, paths[1], 384)))
    plt.imsave(out, srgb(rgba[..., :3] + (1 - rgba[..., 3:4]) * np.array([0.02, 0.02, 0.03])))
    print("wrote", out)


def timings(volcast, paths):
    renderer = volcast.Renderer("opencl")
    scenes = [load_sized(volcast, p, 512) for p in paths]
    for s in scenes:
        renderer.render(s)
    seconds = [[] for _ in scenes]
    samples = [0 for _ in scenes]
    for _ in range(5):
        for i, s in enumerate(scenes):
            renderer.render(s)
            seconds[i].append(renderer.last_stats["seconds"])
            samples[i] = renderer.last_stats["samples"]
    print(f"512 x 512, default camera (the union of the boxes), trilinear, unshaded; {renderer.last_stats['backend']} "
          f"on {renderer.last_stats['device']}; {platform.machine()}, {os.cpu_count()} cores; median of 5 "
          f"alternating rounds\n")
    print("| scene | frame (s) | M samples/s |")
    print("|---|---|---|")
    for name, i in (("the MRI alone (one volume, the packet kernel)", 0),
                    ("the MRI and the 41^3 blob (volumes, the shared march)", 1)):
        t = statistics.median(seconds[i])
        print(f"| {name} | {t:.3f} | {samples[i] / t / 1e6:.1f} |")


if __name__ == "__main__":
    run(write_scenes, picture, timings)
