#!/usr/bin/env python3
"""The README's 1D-against-2D transfer-function picture (docs/images/ct-2d-transfer.png) and the
two scenes docs/performance.md times for the cost of 2D transfer functions.

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/transfer_2d_picture.py BUILD_DIR [OUT.png]

Reads BUILD_DIR/vtk_compare/ct-skin-shaded.json (the head CT of the VTK comparison, shaded by
one headlight: bench/run_vtk_compare.sh writes it, or `bench/vtk_scenes.py make
BUILD_DIR/vtk_compare --rows ct-skin-shaded`) and writes beside it ct-1d.json (control points
over two value bands: skin -700 to -100 HU at opacity 0.25, bone from 250 HU at 0.9) and
ct-2d.json (the same bands as boxes that keep only steep gradients, plus bone at low gradient
faintly), both at the comparison's 512^2. With OUT.png it renders both at 384^2 over a dark
background, side by side, through sRGB as volcast's PNGs are.
"""
import json
import os
import sys

import numpy as np

SKIN = [0.95, 0.7, 0.55]
BONE = [1.0, 0.97, 0.9]

# Control points: steps at the band edges (two points at one value are a step)
POINTS = [[-1024, 0, 0, 0, 0], [-700, *SKIN, 0], [-700, *SKIN, 0.25], [-100, *SKIN, 0.25], [-100, *SKIN, 0],
          [250, *BONE, 0], [250, *BONE, 0.9], [3071, *BONE, 0.9]]
# The same bands over (value, gradient magnitude in HU per mm): the skin only where the field
# is steep (the air/skin boundary, not the noise in the air), bone at its edges opaque and in
# its flat interior faint
BOXES = [{"value": [-700, -100], "gradient": [150, 1e9], "rgba": [*SKIN, 0.25]},
         {"value": [250, 3071], "gradient": [300, 1e9], "rgba": [*BONE, 0.9]},
         {"value": [250, 3071], "gradient": [0, 300], "rgba": [*BONE, 0.02]}]


def write_scenes(work):
    with open(os.path.join(work, "ct-skin-shaded.json")) as f:
        base = json.load(f)
    paths = []
    for name, transfer in (("ct-1d", {"points": POINTS}), ("ct-2d", {"boxes": BOXES})):
        scene = dict(base, transfer=dict(transfer, opacity_unit_distance=1))
        path = os.path.join(work, name + ".json")
        with open(path, "w") as f:
            json.dump(scene, f, indent=1)
        print(path)
        paths.append(path)
    return paths


def srgb(rgb):
    c = np.clip(rgb, 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def picture(paths, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import volcast

    size, dark = 384, np.array([0.02, 0.02, 0.03])
    images = []
    for path in paths:
        with open(path) as f:
            scene = json.load(f)
        scene["camera"]["width"] = scene["camera"]["height"] = size
        tmp = path + ".picture.json"
        with open(tmp, "w") as f:
            json.dump(scene, f)
        rgba = np.asarray(volcast.Renderer().render(volcast.load_scene(tmp)))
        os.remove(tmp)
        images.append(srgb(rgba[..., :3] + (1 - rgba[..., 3:4]) * dark))
    plt.imsave(out, np.concatenate(images, axis=1))
    print("wrote", out)


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    paths = write_scenes(os.path.join(sys.argv[1], "vtk_compare"))
    if len(sys.argv) == 3:
        picture(paths, sys.argv[2])


if __name__ == "__main__":
    main()
