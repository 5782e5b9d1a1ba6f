#!/usr/bin/env python3
"""The contact sheet of volcast's transfer-function presets (docs/images/presets.png).

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/preset_sheet.py BUILD_DIR OUT.png

Each preset (`volcast presets`) rendered at its own window and level, shaded (one headlight,
as bench/vtk_scenes.py's shaded rows): the CT presets on the head CT and the MRI presets on the
T1 brain of the VTK comparison (bench/run_vtk_compare.sh writes their scenes and voxels to
BUILD_DIR/vtk_compare; run it first, or `bench/vtk_scenes.py make BUILD_DIR/vtk_compare`), the
colour maps on the Marschner-Lobb test signal. Images are composited over black and written
through sRGB as volcast's PNGs are.
"""
import json
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import volcast

SIZE = 256


def srgb(rgba):
    c = np.clip(rgba[..., :3], 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def render(scene_path, preset, tmp_dir):
    with open(scene_path) as f:
        scene = json.load(f)
    scene["transfer"] = {"preset": preset}
    scene["camera"]["width"] = scene["camera"]["height"] = SIZE
    if "volume" in scene and "file" in scene["volume"]:
        scene["volume"]["file"] = os.path.join(os.path.dirname(os.path.abspath(scene_path)), scene["volume"]["file"])
    path = os.path.join(tmp_dir, "preset-%s.json" % preset)
    with open(path, "w") as f:
        json.dump(scene, f)
    return volcast.Renderer().render(volcast.load_scene(path))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    build, out = sys.argv[1], sys.argv[2]
    work = os.path.join(build, "vtk_compare")
    ml = os.path.join(work, "preset-ml.json")
    with open(ml, "w") as f:
        json.dump({"volume": {"generator": "marschner-lobb", "dims": [96, 96, 96]},
                   "camera": {"width": SIZE, "height": SIZE},
                   "lights": [{"type": "directional", "direction": [-1, -0.75, -0.6]}]}, f)
    sources = {"ct": os.path.join(work, "ct-skin-shaded.json"), "mri": os.path.join(work, "mri-brain-shaded.json")}
    names = [line.split()[0] for line in os.popen(os.path.join(build, "apps", "volcast") + " presets").read().splitlines()
             if line and not line.startswith("use:")]
    fig, axes = plt.subplots(2, (len(names) + 1) // 2, figsize=(2.2 * ((len(names) + 1) // 2), 4.8), facecolor="black")
    for ax in axes.flat:
        ax.axis("off")
    for ax, name in zip(axes.flat, names):
        src = sources["ct"] if name.startswith("ct-") else sources["mri"] if name.startswith("mri-") else ml
        ax.imshow(srgb(render(src, name, work)))
        ax.set_title(name, color="white", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100, facecolor="black")
    print("wrote", out)


if __name__ == "__main__":
    main()
