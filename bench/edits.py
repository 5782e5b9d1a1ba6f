#!/usr/bin/python3
"""What a transfer-function edit costs against a steady frame on one OpenCL renderer (issue 33:
"a transfer-function edit at most 1.5x a steady frame"), as the viewer or a Python session meets
it: the same volume, camera and renderer, a new transfer function, render again.

Scenes: the T1 MRI of bench/fetch_scan.sh (181 x 217 x 181 uint8; BUILD_DIR/scan is used where it
is there, else /work/main/build/scan, else fetched) and, where its Debian package's file is
there, the head CT of bench/vtk_scenes.py (256 x 256 x 108 int16); 512 x 512, vtk_scenes.py's
camera, each shaded (one directional light along the view, precomputed gradients as `gradients
auto` chooses) and unshaded (`"lights": []`). Edits, each alternating with the scene's own
function so every edit is a change:

- points: the control points moved (the transparent ramp starts higher), so the blocks' flags
  change;
- opacity: every point's opacity halved (the flags stay, the table changes).

One round renders, per edit kind, for each of the two functions: the edit frame (the function
just changed) and then a steady frame (nothing changed). The first round warms the program
cache (an edit may need another specialisation) and is not counted. Times are the renderer's
own frame seconds (last_stats['seconds']) and the wall time of the render() call, medians of
ROUNDS rounds, milliseconds.

Usage: bench/edits.py BUILD_DIR [--rounds R] [--scans mri,ct]
Prints a markdown table.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # no __pycache__ in bench/
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import vtk_scenes  # noqa: E402  (the CT's reader and the scans' cameras)


def mri_scan(build):
    """The MRI's raw file and scene of bench/fetch_scan.sh: BUILD_DIR/scan, /work/main/build/scan, or fetched."""
    for d in (os.path.join(build, "scan"), "/work/main/build/scan"):
        if os.path.exists(os.path.join(d, "ch2bet.json")) and os.path.exists(os.path.join(d, "ch2bet.raw")):
            return d
    subprocess.run(["sh", os.path.join(HERE, "fetch_scan.sh"), build], check=True, stdout=subprocess.DEVNULL)
    return os.path.join(build, "scan")


def scenes(build, work, which):
    """{name: (scene path, the scene's transfer dict, the moved points' dict)} for each scan, shaded and not."""
    out = {}
    if "mri" in which:
        d = mri_scan(build)
        with open(os.path.join(d, "ch2bet.json")) as f:
            s = json.load(f)
        vol = dict(s["volume"], file=os.path.join(d, s["volume"]["file"]))
        # (moved: clear below 85 instead of 60, so the grey matter's blocks turn transparent)
        moved = {"points": [[0, 0, 0, 0, 0], [85, 0.6, 0.3, 0.3, 0], [95, 0.9, 0.6, 0.5, 0.05],
                            [110, 1.0, 1.0, 0.9, 0.25], [255, 1.0, 1.0, 0.9, 0.25]]}
        out["MRI"] = (vol, s["transfer"], moved, (1.0, 0.75, 0.6))
    if "ct" in which and os.path.exists(vtk_scenes.CRANIUM):
        voxels, dims, dtype, spacing, origin = vtk_scenes.read_inv3(vtk_scenes.CRANIUM)
        raw = os.path.join(work, "ct.raw")
        vtk_scenes.write_raw(raw, voxels)
        vol = {"file": raw, "dims": dims, "dtype": dtype, "spacing": spacing, "origin": origin}
        # (moved: bone from 300 HU instead of 150)
        moved = {"points": [[-1024, 0, 0, 0, 0], [300, 0.9, 0.8, 0.65, 0], [500, 0.95, 0.88, 0.75, 0.3],
                            [800, 1, 0.96, 0.88, 0.75], [3071, 1, 1, 0.95, 0.8]], "opacity_unit_distance": 1}
        out["CT"] = (vol, vtk_scenes.CT_BONE, moved, (0.5, 1.0, 0.3))
    paths = {}
    for name, (vol, transfer, moved, view) in out.items():
        cam = vtk_scenes.camera_for(vol["dims"], vol["spacing"], vol["origin"], view, (0, 0, 1), 0.75)
        direction = [c - e for c, e in zip(cam["center"], cam["eye"])]
        for shaded in (True, False):
            scene = {"volume": vol, "transfer": transfer, "camera": cam,
                     "render": {"step": min(vol["spacing"]), "interpolation": "trilinear"},
                     "lights": [{"type": "directional", "direction": direction}] if shaded else []}
            path = os.path.join(work, f"{name}-{'shaded' if shaded else 'unshaded'}.json")
            with open(path, "w") as f:
                json.dump(scene, f)
            paths[(name, shaded)] = (path, transfer, moved)
    return paths


def transfer_of(volcast, d, opacity=1.0):
    unit = d.get("opacity_unit_distance", 1.0)
    return volcast.TransferFunction.points([(p[0], p[1], p[2], p[3], p[4] * opacity) for p in d["points"]], unit)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--scans", default="mri,ct")
    args = ap.parse_args()
    build = os.path.abspath(args.build_dir)
    sys.path.insert(0, os.path.join(build, "python"))
    import volcast

    work = tempfile.mkdtemp(prefix="volcast-edits-")
    rows = []
    for (name, shaded), (path, transfer, moved) in scenes(build, work, args.scans.split(",")).items():
        scene = volcast.load_scene(path)
        own = transfer_of(volcast, transfer)
        edits = {"points": transfer_of(volcast, moved), "opacity": transfer_of(volcast, transfer, 0.5)}
        r = volcast.Renderer("opencl")
        r.render(scene)
        for kind, other in edits.items():
            t = {"edit": [], "steady": [], "edit wall": [], "steady wall": []}
            for rnd in range(args.rounds + 1):
                for tf in (other, own):
                    scene.transfer = tf
                    for what in ("edit", "steady"):
                        t0 = time.monotonic()
                        r.render(scene)
                        wall = time.monotonic() - t0
                        if rnd > 0:
                            t[what].append(r.last_stats["seconds"])
                            t[what + " wall"].append(wall)
            m = {k: 1e3 * statistics.median(v) for k, v in t.items()}
            rows.append((name, "shaded" if shaded else "unshaded", kind, m))
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"512 x 512, OpenCL ({r.last_stats['device']}), {cpu}, {os.cpu_count()} CPUs; medians of {args.rounds} "
          f"rounds, ms (frame: the renderer's frame seconds; wall: the render() call)\n")
    print("| scan | lights | edit | edit frame | steady frame | ratio | edit wall | steady wall | ratio (wall) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, lights, kind, m in rows:
        print(f"| {name} | {lights} | {kind} | {m['edit']:.1f} | {m['steady']:.1f} | {m['edit'] / m['steady']:.2f} | "
              f"{m['edit wall']:.1f} | {m['steady wall']:.1f} | {m['edit wall'] / m['steady wall']:.2f} |")


if __name__ == "__main__":
    main()
