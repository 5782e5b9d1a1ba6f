#!/usr/bin/python3
"""What moving between the steps of a time series costs (README, "Time series"; docs/model.md
section 13), on a real scan: the MRI of bench/fetch_scan.sh (181 x 217 x 181 uint8, 1 mm), made
into STEPS different volumes (step t = the scan's values x (1 + 0.03 t), clipped to 255) and
stored three ways: one NRRD file a step (volume.files as a pattern), one 4D .nii and one 4D
.nii.gz (volume.file). For each, the scene's control-point transfer function, trilinear,
unshaded, 512 x 512, the default camera, on one renderer:

- steady: the same step rendered again (the voxels stay on the device);
- read: `scene.time = t`, reading step t from its file;
- render after the switch: the first frame of step t (its voxels sent to the device again).

Usage: bench/time_series.py BUILD_DIR [--steps N] [--backend opencl|scalar] [--repeats R]
Prints a markdown table (the medians over steps 1..N-1, R passes) to stdout.
"""
import argparse
import gzip
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--backend", default="opencl")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    build = os.path.abspath(args.build_dir)
    sys.path.insert(0, os.path.join(build, "python"))
    import volcast

    here = os.path.dirname(os.path.abspath(__file__))
    subprocess.run(["sh", os.path.join(here, "fetch_scan.sh"), build], check=True)
    with open(os.path.join(build, "scan", "ch2bet.json")) as f:
        scan = json.load(f)
    v = scan["volume"]
    nx, ny, nz = v["dims"]
    data = np.fromfile(os.path.join(build, "scan", v["file"]), dtype=np.uint8).reshape(nz, ny, nx)

    work = tempfile.mkdtemp(prefix="volcast-series-")
    steps = [np.clip(data.astype(np.float32) * (1 + 0.03 * t), 0, 255).astype(np.uint8) for t in range(args.steps)]
    spacing = v.get("spacing", [1, 1, 1])
    for t, s in enumerate(steps):
        volcast.write_volume(volcast.Volume(s, spacing=spacing), os.path.join(work, f"mri_{t:02d}.nrrd"))
    # A 4D NIfTI: the writer's 3D file with dim[0] = 4, dim[4] = STEPS and the steps appended
    first = os.path.join(work, "first.nii")
    volcast.write_volume(volcast.Volume(steps[0], spacing=spacing), first)
    with open(first, "rb") as f:
        header = bytearray(f.read())
    header[40:42] = np.int16(4).tobytes()
    header[48:50] = np.int16(args.steps).tobytes()
    body = bytes(header) + b"".join(s.tobytes() for s in steps[1:])
    with open(os.path.join(work, "mri4d.nii"), "wb") as f:
        f.write(body)
    with gzip.open(os.path.join(work, "mri4d.nii.gz"), "wb", compresslevel=6) as f:
        f.write(body)

    forms = [
        ("one NRRD file a step (volume.files)", {"files": "mri_%02d.nrrd"}),
        ("4D .nii (volume.file)", {"file": "mri4d.nii"}),
        ("4D .nii.gz (volume.file)", {"file": "mri4d.nii.gz"}),
    ]
    renderer = volcast.Renderer(args.backend)
    rows = []
    for name, volume in forms:
        path = os.path.join(work, "scene.json")
        with open(path, "w") as f:
            json.dump({"volume": volume, "transfer": scan["transfer"], "camera": {"width": 512, "height": 512},
                       "lights": []}, f)  # (unlit: without lights one volume gets a headlight, model 16)
        scene = volcast.load_scene(path)
        assert scene.time_steps == args.steps, scene.time_steps
        for _ in range(3):
            renderer.render(scene)  # the program built, step 0 uploaded, the machine warm
        steady, read, switched, upload = [], [], [], 0
        for _ in range(args.repeats):
            for t in range(1, args.steps):
                start = time.perf_counter()
                scene.time = t
                read.append(time.perf_counter() - start)
                start = time.perf_counter()
                renderer.render(scene)
                switched.append(time.perf_counter() - start)
                upload = renderer.last_stats["upload_bytes"]
                start = time.perf_counter()
                renderer.render(scene)
                steady.append(time.perf_counter() - start)
                assert renderer.last_stats["upload_bytes"] == 0
            scene.time = 0
            renderer.render(scene)
        rows.append((name, statistics.median(steady), statistics.median(read), statistics.median(switched), upload))
    device = renderer.last_stats["device"]
    print(f"MRI time series, {args.steps} steps of {nx} x {ny} x {nz} uint8; control points, trilinear, unshaded, "
          f"512 x 512; {renderer.last_stats['backend']} on {device}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores; medians of {args.repeats * (args.steps - 1)} step changes\n")
    print("| series stored as | steady frame (s) | read a step (s) | first frame of a step (s) | bytes sent a step |")
    print("|---|---|---|---|---|")
    for name, st, rd, sw, up in rows:
        print(f"| {name} | {st:.3f} | {rd:.3f} | {sw:.3f} | {up} |")
    subprocess.run(["rm", "-rf", work])


if __name__ == "__main__":
    main()
