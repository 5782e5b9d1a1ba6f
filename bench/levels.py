#!/usr/bin/env python3
"""Levels of detail (docs/model.md section 15.2): each level's error against level 0 and its cost.

For each scan row (bench/vtk_scenes.py's scenes in ROWS, unshaded and shaded), the volume is
written as an OME-Zarr store with its pyramid (`volcast convert`), then rendered at every level
(`render.level N`) and at `render.level auto` at the given size, each a fresh `volcast render`
process (OpenCL, no error estimate). Against level 0's EXR: `volcast diff`'s RMSE and max over
R, G, B, A; the frame's render time from the EXR header (median of --rounds processes), the
samples, and the whole process's wall time (median).

  /usr/bin/python3 bench/levels.py ROWS --build build --size 512 --rounds 3 --out bench/results/levels-<commit>-<cpu>.md
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def diff(cli, a, b):
    out = run([cli, "diff", a, b]).stdout.split()
    values = dict(zip(out[0::2], out[1::2]))
    return float(values["rmse"]), float(values["max_abs"])


def render(cli, scene_path, exr, extra):
    start = time.perf_counter()
    r = run([cli, "render", scene_path, "-o", exr, "--backend", "opencl", "--no-estimate"] + extra)
    wall = time.perf_counter() - start
    line = [l for l in r.stderr.splitlines() if " s (kernel" in l or "M samples/s" in l][-1]
    # "WxH, opencl on DEVICE, 0.073 s (kernel 0.012 s, build 0.05 s), 15.5 M samples/s"
    frame = float(line.split(", ")[2].split(" s")[0]) if " s (kernel" in line else float("nan")
    level = [l for l in r.stderr.splitlines() if ": level " in l]
    return wall, frame, (level[-1].split(": ", 2)[-1] if level else "level 0 of 1")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("rows", help="the directory of bench/vtk_scenes.py's scenes")
    p.add_argument("--build", default="build")
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--scenes", default="ct-bone,ct-skin-shaded,mri-brain,mri-brain-shaded,mri-macaque")
    p.add_argument("--out", default="")
    a = p.parse_args()
    cli = os.path.abspath(os.path.join(a.build, "apps", "volcast"))
    lines = []
    cpu = [l for l in run(["lscpu"]).stdout.splitlines() if l.startswith("Model name")]
    flags = [l for l in run(["lscpu"]).stdout.splitlines() if l.startswith("Flags")]
    lines.append(f"# Levels of detail: each level against level 0\n")
    lines.append(f"`/usr/bin/python3 bench/levels.py {a.rows} --build {a.build} --size {a.size} --rounds {a.rounds}`\n")
    lines.append(f"CPU: {cpu[0].split(':', 1)[1].strip() if cpu else '?'}; flags with avx: "
                 f"{' '.join(f for f in (flags[0].split(':', 1)[1].split() if flags else []) if 'avx' in f or f == 'fma')}\n")
    lines.append(f"{a.size}x{a.size}, OpenCL (PoCL), each render a fresh process without the error estimate; "
                 f"median of {a.rounds} processes. RMSE and max over R, G, B, A against level 0's image (`volcast diff`).\n")
    lines.append("| scene | level | grid | voxel on screen | RMSE vs level 0 | max vs level 0 | frame (s) | process (s) |")
    lines.append("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        stores = {}
        for name in a.scenes.split(","):
            src = os.path.join(a.rows, name + ".json")
            scene = json.load(open(src))
            vol = scene["volume"]
            key = vol["file"]
            if key not in stores:
                store = os.path.join(tmp, os.path.splitext(os.path.basename(key))[0] + ".ome.zarr")
                run([cli, "convert", src, store])
                stores[key] = store
            store = stores[key]
            levels = len([d for d in os.listdir(store) if d.isdigit()])
            scene["volume"] = {"file": store}
            scene.setdefault("camera", {})
            scene["camera"]["width"] = scene["camera"]["height"] = a.size
            reference = None
            for level in list(range(levels)) + ["auto"]:
                s = json.loads(json.dumps(scene))
                s.setdefault("render", {})["level"] = level
                s["render"].pop("step", None)  # (the level's voxel: the default step follows it)
                path = os.path.join(tmp, f"{name}-{level}.json")
                json.dump(s, open(path, "w"))
                exr = os.path.join(tmp, f"{name}-{level}.exr")
                walls, frames = [], []
                for _ in range(a.rounds):
                    wall, frame, what = render(cli, path, exr, [])
                    walls.append(wall)
                    frames.append(frame)
                if level == 0:
                    reference = exr
                rmse, mx = diff(cli, reference, exr)
                info = run([cli, "info", path]).stdout
                dims = [l for l in info.splitlines() if l.strip().startswith("dims:")][0].split(":", 1)[1].split("(")[0].strip()
                shown = what.split("(auto", 1)
                screen = shown[1].split("its voxel ")[1].rstrip(")") if len(shown) > 1 else ""
                lines.append(f"| {name} | {level if level != 'auto' else 'auto: ' + what.split(' of ')[0]} | {dims} | "
                             f"{screen} | {rmse:.3g} | {mx:.3g} | {statistics.median(frames):.3f} | "
                             f"{statistics.median(walls):.3f} |")
                print(lines[-1], file=sys.stderr)
    text = "\n".join(lines) + "\n"
    if a.out:
        open(a.out, "w").write(text)
    print(text)


if __name__ == "__main__":
    main()
