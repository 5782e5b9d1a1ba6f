"""volcast view's source and frames: the scene it was started on (with the scene-file
sections a saved view goes beside, and the volume's histogram), and frames encoded as the
page draws them (engine/python/volcast_view.py uses them).
"""
import io
import json
import os

import numpy as np
from PIL import Image

import volcast
from volcast_view_checks import histogram

DISPLAY_BACKGROUND = 0.08      # linear grey under transparent pixels on the page


def is_scene_file(path):
    """A scene file is JSON text (an object); anything else load_scene reads as a volume file"""
    if os.path.isdir(path):
        return False
    with open(path, "rb") as f:
        head = f.read(64).lstrip()
    return head.startswith(b"{")


def absolute_paths(section, base_dir):
    """A volume section with its file paths made absolute (the saved scene may be anywhere)"""
    if not isinstance(section, dict):
        return section
    out = dict(section)
    if isinstance(out.get("file"), str):
        out["file"] = os.path.join(base_dir, out["file"])
    if isinstance(out.get("files"), str):
        out["files"] = os.path.join(base_dir, out["files"])
    elif isinstance(out.get("files"), list):
        out["files"] = [os.path.join(base_dir, f) if isinstance(f, str) else f for f in out["files"]]
    return out


class Source:
    """What the viewer was started on: the scene, and the scene-file sections the view's
    state_json() goes beside when it is saved"""

    def __init__(self, arg):
        if arg is None:
            self.scene = volcast.default_scene()
            self.base = {}  # the built-in paper volume is what a scene without "volume" gets
            self.name = "the paper scene"
        else:
            path = os.path.abspath(arg)
            if not os.path.exists(path):
                raise SystemExit(f"volcast view: '{arg}' does not exist")
            self.scene = volcast.load_scene(path)
            self.name = os.path.basename(path.rstrip("/"))
            if is_scene_file(path):
                with open(path, "rb") as f:
                    original = json.load(f)
                base_dir = os.path.dirname(path)
                self.base = {}
                for key in ("volume", "label_volume"):
                    if key in original:
                        self.base[key] = absolute_paths(original[key], base_dir)
                if "volumes" in original:
                    self.base["volumes"] = [dict(v, volume=absolute_paths(v.get("volume"), base_dir))
                                            for v in original["volumes"]]
                if isinstance(original.get("transfer"), dict) and "by_label" in original["transfer"]:
                    self.base["transfer"] = original["transfer"]
            else:
                self.base = {"volume": {"file": path}}
        volume = self.scene.volume
        lo, hi = volume.range()
        self.range = (float(lo), float(hi))
        self.histogram = histogram(volume.to_numpy(), lo, hi)
        # The transfer function is edited as control points where the scene's is one
        # (a label map or boxes is replaced by the control points the user starts)
        self.editable = self.scene.volume_count == 1 and self.scene.label_volume is None
        # A label map's labels, each with its colour and opacity as the scene gives them (the
        # page shows, hides and recolours each): {label: [r, g, b, a]}
        own = json.loads(self.scene.state_json()).get("transfer", {})
        self.labels = ({int(k): v for k, v in own["labels"].items()} if self.editable and self.scene.transfer.kind == "labels"
                       else {})

    def saved(self, scene):
        """The scene file of `scene` (a view of this source)"""
        state = json.loads(scene.state_json())
        if "transfer" in self.base or "volumes" in self.base:
            state.pop("transfer", None)  # (functions by label, several volumes: the scene's own)
        out = dict(self.base)
        out.update(state)
        return out


def display_image(rgba):
    """The premultiplied linear RGBA frame over the page's grey, sRGB-encoded (the engine's
    sRGB bytes, as the CLI's --png writes them)"""
    return Image.fromarray(volcast.to_srgb8(rgba, background=(DISPLAY_BACKGROUND,) * 3), "RGB")


def image_bytes(image, fmt):
    out = io.BytesIO()
    if fmt == "jpeg":
        image.save(out, "JPEG", quality=88)
    else:
        image.save(out, "PNG", compress_level=1)
    return out.getvalue()


def display_bytes(rgba, fmt):
    """The frame as display_image shows it, as JPEG or PNG"""
    return image_bytes(display_image(rgba), fmt)


def encode(rgba, draft):
    """JPEG or PNG, chosen by size: drafts as JPEG; other frames as PNG (lossless) unless
    the PNG is more than 1.5 times the JPEG (the sRGB bytes made once for both)"""
    image = display_image(rgba)
    jpeg = image_bytes(image, "jpeg")
    if draft:
        return "jpeg", jpeg
    png = image_bytes(image, "png")
    return ("png", png) if len(png) <= 1.5 * len(jpeg) else ("jpeg", jpeg)
