"""What the bench scripts that write the README's pictures share: linear RGB to sRGB as
volcast's PNGs write it, a scene file loaded at a square image size, and the command line
`SCRIPT BUILD_DIR [--picture OUT.png] [--time]`."""
import argparse
import os
import sys

import numpy as np


def srgb(rgb):
    c = np.clip(rgb, 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def load_sized(volcast, path, size):
    scene = volcast.load_scene(path)
    camera = scene.camera
    camera.width = camera.height = size
    scene.camera = camera
    return scene


def run(write_scenes, picture, timings):
    """Parses BUILD_DIR [--picture OUT.png] [--time], imports BUILD_DIR's volcast module, writes the
    scenes and calls picture(volcast, paths, out) and timings(volcast, paths) as asked."""
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("--picture")
    ap.add_argument("--time", action="store_true")
    args = ap.parse_args()
    build = os.path.abspath(args.build_dir)
    sys.path.insert(0, os.path.join(build, "python"))
    import volcast

    paths = write_scenes(build)
    if args.picture:
        picture(volcast, paths, args.picture)
    if args.time:
        timings(volcast, paths)
