"""What the bench scripts that write the README's pictures share: linear RGB to sRGB as
volcast's PNGs write it, and a scene file loaded at a square image size."""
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
