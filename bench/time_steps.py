#!/usr/bin/python3
"""What a new time step costs against a steady frame, as `volcast render --time all` meets it
(issue 33: "a shaded time series' new step costs at most 1.2x a steady frame").

The MRI of bench/fetch_scan.sh (181 x 217 x 181 uint8, 1 mm) made into STEPS different volumes
(step t = the scan's values x (1 + 0.03 t), clipped to 255), one NRRD file a step, its
control-point transfer function, shaded by one directional light (precomputed gradients, as
`gradients auto` chooses) or unshaded, 512 x 512, the default camera, OpenCL. Each command is a
whole process (PoCL's start-up and the program build included), so a frame's cost is taken as a
difference of two runs:

- a new step: (`--time all` of STEPS steps) - (`--time 0`), over STEPS - 1 frames: each frame
  reads its step, sends it and builds what it derives (gradients, skipping ranges), less what
  the read-ahead of render_frames overlapped with the frame before;
- a steady frame: (`--frames orbit:STEPS`, at step 0) - (`--time 0`), over STEPS - 1 frames: the
  camera moves, the volume stays.

Usage: bench/time_steps.py BUILD_DIR [--old OLD_BUILD_DIR] [--steps N] [--rounds R]
Runs every command of every build in turn, R rounds (alternating builds and commands, so a
drift of the machine's speed falls on all alike), and prints a markdown table of medians.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


def write_series(build, steps, work):
    here = os.path.dirname(os.path.abspath(__file__))
    subprocess.run(["sh", os.path.join(here, "fetch_scan.sh"), build], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(build, "scan", "ch2bet.json")) as f:
        scan = json.load(f)
    v = scan["volume"]
    nx, ny, nz = v["dims"]
    data = np.fromfile(os.path.join(build, "scan", v["file"]), dtype=np.uint8).reshape(nz, ny, nx)
    sys.path.insert(0, os.path.join(build, "python"))
    import volcast

    spacing = v.get("spacing", [1, 1, 1])
    for t in range(steps):
        s = np.clip(data.astype(np.float32) * (1 + 0.03 * t), 0, 255).astype(np.uint8)
        volcast.write_volume(volcast.Volume(s, spacing=spacing), os.path.join(work, f"mri_{t:02d}.nrrd"))
    scenes = {}
    for name, lights in (("shaded", [{"type": "directional", "direction": [-1, -0.4, -0.8]}]), ("unshaded", [])):
        path = os.path.join(work, f"{name}.json")
        with open(path, "w") as f:
            json.dump({"volume": {"files": "mri_%02d.nrrd"}, "transfer": scan["transfer"], "lights": lights,
                       "camera": {"width": 512, "height": 512}}, f)
        scenes[name] = path
    return scenes


def timed(cmd):
    start = time.monotonic()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("--old", help="a build of another commit, timed in the same rounds")
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    builds = {"new": os.path.abspath(args.build_dir)}
    if args.old:
        builds["old"] = os.path.abspath(args.old)
    work = tempfile.mkdtemp(prefix="volcast-steps-")
    scenes = write_series(builds["new"], args.steps, work)
    out = os.path.join(work, "out.exr")
    forms = {
        "all": lambda s: ["--time", "all"],
        "one": lambda s: ["--time", "0"],
        "orbit": lambda s: ["--frames", f"orbit:{args.steps}"],
    }
    times = {}
    for r in range(args.rounds + 1):  # (the first round warms the caches and is not counted)
        for build, path in builds.items():
            cli = os.path.join(path, "apps", "volcast")
            for name, scene in scenes.items():
                for form, extra in forms.items():
                    t = timed([cli, "render", scene, "--backend", "opencl", "-q", "-o", out] + extra(scene))
                    if r > 0:
                        times.setdefault((build, name, form), []).append(t)
    med = {k: statistics.median(v) for k, v in times.items()}
    n = args.steps - 1
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    print(f"{args.steps} steps, 512 x 512, OpenCL (PoCL), {cpu}, {os.cpu_count()} CPUs; medians of {args.rounds} "
          f"alternating rounds of whole processes, seconds\n")
    print("| build | scene | new step (s) | steady frame (s) | new step / steady |")
    print("|---|---|---|---|---|")
    for build in builds:
        for name in scenes:
            step = (med[(build, name, "all")] - med[(build, name, "one")]) / n
            steady = (med[(build, name, "orbit")] - med[(build, name, "one")]) / n
            print(f"| {build} | {name} | {step:.3f} | {steady:.3f} | {step / steady:.2f} |")


if __name__ == "__main__":
    main()
