#!/usr/bin/python3
"""The moments a user meets, volcast against VTK's fixed-point mapper on the same rows and cores
(issue 33 item 5): the whole first image as a fresh process, the first frame of a fresh renderer,
a steady frame, a transfer-function edit and a time series' new step.

Rows are bench/vtk_scenes.py's (WORK/ROW.json, `vtk_scenes.py make WORK`), the VTK pipeline is
bench/vtk_compare.py's (the same translation of voxels, camera, transfer function, step and
headlight). Run with Debian's /usr/bin/python3 under xvfb-run (python3-vtk9, python3-numpy) and
the build's Python module (BUILD/python).

What each column is, for both renderers:
- process: a fresh process's wall time from start to exit, the image made and kept: `volcast
  render ROW.json --size NxN --backend opencl --no-estimate --quiet -o OUT.exr` (reading the
  volume, PoCL's start-up, the frame, the EXR written); for VTK `vtk_moments.py vtk-process`
  (Python's start-up, `import vtk`, reading the voxels, the pipeline, the first frame, the
  image read back and saved as .npy).
- first: in one process, the volume already read: a new renderer made and its first frame
  rendered (volcast: `volcast.Renderer("opencl")` and `render`; VTK: the first
  `window.Render()`, which makes the GL context, the mapper's tables and gradients).
- steady: the same frame again (VTK: `camera.Modified()`), median of --frames.
- edit: the transfer function's opacity halved, then restored, each a frame (median of
  2 --frames): volcast `scene.transfer = ...`; VTK the opacity function's nodes set again.
- step: a new time step of the same shape: the voxels swapped between the scan and a changed
  copy (each voxel + 1 in its type, clipped to its range), each a frame (median of 2 --frames):
  volcast `scene.volume = volcast.Volume(array)` (a new volume: sent and derived again); VTK
  the image data's scalars replaced and marked modified.

Usage:
  vtk_moments.py run WORK --build BUILD [--rows PATTERNS] [--sizes 512,1024] [--rounds 3]
                 [--frames 5] [--threads 2] [--out FILE.md]
      Every row and size, --rounds rounds; in each round volcast's and VTK's process and
      moments alternate (volcast first in odd rounds, VTK first in even ones). Prints (and
      writes to --out) a markdown table of medians over rounds and the ratios.
  vtk_moments.py volcast-moments ROW.json --build BUILD --size N --frames F
  vtk_moments.py vtk-moments ROW.json --size N --frames F --threads T
  vtk_moments.py vtk-process ROW.json OUT.npy --size N --threads T
      One measurement in this process (what `run` starts), printed as one JSON line.
"""
import argparse
import fnmatch
import glob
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
import numpy as np  # noqa: E402

import vtk_compare  # noqa: E402  (load_scene, vtk_pipeline)


def changed_copy(voxels):
    """The voxels + 1 in their type, clipped to the type's range (floats: + 1% of their span)."""
    if voxels.dtype.kind == "f":
        span = float(voxels.max() - voxels.min()) or 1.0
        return (voxels + np.float32(0.01 * span)).astype(voxels.dtype)
    info = np.iinfo(voxels.dtype)
    return np.clip(voxels.astype(np.int64) + 1, info.min, info.max).astype(voxels.dtype)


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) * 1e3


# ---------------------------------------------------------------------------------------
# volcast, in one process
# ---------------------------------------------------------------------------------------

def volcast_transfer(volcast, transfer, factor):
    unit = transfer.get("opacity_unit_distance", 1.0)
    if "labels" in transfer:
        return volcast.TransferFunction.labels(
            {int(k): (v[0], v[1], v[2], v[3] * factor) for k, v in transfer["labels"].items()}, unit)
    return volcast.TransferFunction.points([(p[0], p[1], p[2], p[3], p[4] * factor) for p in transfer["points"]], unit)


def volcast_moments(args):
    sys.path.insert(0, os.path.join(os.path.abspath(args.build), "python"))
    import volcast

    with open(args.scene) as f:
        row = json.load(f)
    scene = volcast.load_scene(args.scene)
    scene.camera.width = scene.camera.height = args.size
    arrays = [scene.volume.to_numpy().copy()]
    arrays.append(changed_copy(arrays[0]))
    spacing, origin = scene.volume.spacing, scene.volume.origin
    steps = [volcast.Volume(a, spacing=spacing, origin=origin) for a in arrays]
    scene.volume = steps[0]
    own, halved = volcast_transfer(volcast, row["transfer"], 1.0), volcast_transfer(volcast, row["transfer"], 0.5)
    scene.transfer = own
    holder = {}

    def first():
        holder["r"] = volcast.Renderer("opencl")
        holder["r"].render(scene)
    out = {"first": timed(first)}
    r = holder["r"]
    out["steady"] = statistics.median(timed(lambda: r.render(scene)) for _ in range(args.frames))
    edits = []
    for i in range(2 * args.frames):
        scene.transfer = halved if i % 2 == 0 else own
        edits.append(timed(lambda: r.render(scene)))
    scene.transfer = own
    out["edit"] = statistics.median(edits)
    news = []
    for i in range(2 * args.frames):
        scene.volume = steps[(i + 1) % 2]
        news.append(timed(lambda: r.render(scene)))
    out["step"] = statistics.median(news)
    out["device"] = r.last_stats["device"]
    print(json.dumps(out))


# ---------------------------------------------------------------------------------------
# VTK, in one process
# ---------------------------------------------------------------------------------------

def scale_opacity(function, nodes, factor):
    """Sets the piecewise function's nodes to `nodes` (x, y, midpoint, sharpness) with y * factor."""
    function.RemoveAllPoints()
    for x, y, mid, sharp in nodes:
        function.AddPoint(x, y * factor, mid, sharp)


def opacity_nodes(function):
    nodes = []
    for i in range(function.GetSize()):
        node = [0.0] * 4
        function.GetNodeValue(i, node)
        nodes.append(tuple(node))
    return nodes


def render(window):
    window.Render()
    window.WaitForCompletion()


def vtk_moments(args):
    from vtk.util import numpy_support

    s = vtk_compare.load_scene(args.scene, args.size)
    p = vtk_compare.vtk_pipeline(s, "fixed", args.threads)
    window, camera, image, opacity = p["window"], p["camera"], p["image"], p["opacity"]
    out = {"first": timed(lambda: render(window))}

    def steady():
        camera.Modified()
        render(window)
    out["steady"] = statistics.median(timed(steady) for _ in range(args.frames))
    nodes = opacity_nodes(opacity)
    edits = []
    for i in range(2 * args.frames):
        scale_opacity(opacity, nodes, 0.5 if i % 2 == 0 else 1.0)
        edits.append(timed(lambda: render(window)))
    out["edit"] = statistics.median(edits)
    arrays = [s["voxels"], changed_copy(s["voxels"])]
    scalars = []
    for a in arrays:
        v = numpy_support.numpy_to_vtk(a, deep=True)
        v.SetName("scalars")
        scalars.append(v)
    news = []
    for i in range(2 * args.frames):
        def step():
            image.GetPointData().SetScalars(scalars[(i + 1) % 2])
            image.Modified()
            render(window)
        news.append(timed(step))
    out["step"] = statistics.median(news)
    out["vtk"] = p["vtk"].vtkVersion.GetVTKVersion()
    print(json.dumps(out))


def vtk_process(args):
    """A VTK script as a user runs it: read, build, render once, keep the image."""
    s = vtk_compare.load_scene(args.scene, args.size)
    p = vtk_compare.vtk_pipeline(s, "fixed", args.threads)
    render(p["window"])
    np.save(args.out, vtk_compare.read_back_rgb(p["window"]))


# ---------------------------------------------------------------------------------------
# The rows
# ---------------------------------------------------------------------------------------

def process_ms(cmd, env):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return (time.perf_counter() - t0) * 1e3


def one_json(cmd, env):
    done = subprocess.run(cmd, check=True, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def run(args):
    work, build = os.path.abspath(args.work), os.path.abspath(args.build)
    import vtk_scenes  # (the comparison's rows; WORK also holds the paper rows' base scene)
    rows = sorted(os.path.basename(p)[:-5] for p in glob.glob(os.path.join(work, "*.json"))
                  if os.path.basename(p)[:-5] in vtk_scenes.ROWS)
    if args.rows:
        rows = [r for r in rows if any(fnmatch.fnmatch(r, pat) for pat in args.rows.split(","))]
    sizes = [int(x) for x in args.sizes.split(",")]
    env = dict(os.environ, POCL_CPU_MAX_CU_NUM=str(args.threads))
    me = [sys.executable, os.path.abspath(__file__)]
    tmp = tempfile.mkdtemp(prefix="volcast-moments-")
    got = {}  # (row, size, renderer) -> {column: [ms, ...]}
    for rnd in range(args.rounds):
        for row in rows:
            scene = os.path.join(work, row + ".json")
            for size in sizes:
                def volcast_round():
                    t = got.setdefault((row, size, "volcast"), {})
                    t.setdefault("process", []).append(process_ms(
                        [os.path.join(build, "apps", "volcast"), "render", scene, "--size", f"{size}x{size}",
                         "--backend", "opencl", "--no-estimate", "--quiet", "-o", os.path.join(tmp, "v.exr")], env))
                    m = one_json(me + ["volcast-moments", scene, "--build", build, "--size", str(size),
                                       "--frames", str(args.frames)], env)
                    for k in ("first", "steady", "edit", "step"):
                        t.setdefault(k, []).append(m[k])
                    t["device"] = m["device"]

                def vtk_round():
                    t = got.setdefault((row, size, "vtk"), {})
                    t.setdefault("process", []).append(process_ms(
                        me + ["vtk-process", scene, os.path.join(tmp, "k.npy"), "--size", str(size),
                              "--threads", str(args.threads)], env))
                    m = one_json(me + ["vtk-moments", scene, "--size", str(size), "--frames", str(args.frames),
                                       "--threads", str(args.threads)], env)
                    for k in ("first", "steady", "edit", "step"):
                        t.setdefault(k, []).append(m[k])
                    t["vtk"] = m["vtk"]

                for fn in ((volcast_round, vtk_round) if rnd % 2 == 0 else (vtk_round, volcast_round)):
                    fn()
                print(f"round {rnd + 1}/{args.rounds} {row} {size} done", file=sys.stderr, flush=True)
    cols = ("process", "first", "steady", "edit", "step")
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    flags = next((l.split(":", 1)[1].split() for l in open("/proc/cpuinfo") if l.startswith("flags")), [])
    lines = [f"# {cpu}, {os.cpu_count()} CPUs ({' '.join(f for f in flags if f in ('avx2', 'fma', 'avx512f', 'avx512bw', 'avx512vl'))}); "
             f"volcast OpenCL on {next(v['device'] for k, v in got.items() if k[2] == 'volcast')}, "
             f"POCL_CPU_MAX_CU_NUM={args.threads}; VTK {next(v['vtk'] for k, v in got.items() if k[2] == 'vtk')} "
             f"vtkFixedPointVolumeRayCastMapper, {args.threads} threads; medians of {args.rounds} rounds "
             f"(steady of {args.frames} frames a round, edit and step of {2 * args.frames}), ms; "
             f"`{' '.join(['bench/vtk_moments.py'] + sys.argv[1:])}`", "",
             "| row | size | " + " | ".join(f"volcast {c}" for c in cols) + " | " + " | ".join(f"VTK {c}" for c in cols) +
             " | " + " | ".join(f"VTK / volcast {c}" for c in cols) + " | volcast step / steady | volcast edit / steady |",
             "|---|---:|" + "---:|" * (3 * len(cols) + 2)]
    for row in rows:
        for size in sizes:
            v, k = got[(row, size, "volcast")], got[(row, size, "vtk")]
            mv = {c: statistics.median(v[c]) for c in cols}
            mk = {c: statistics.median(k[c]) for c in cols}
            lines.append(f"| {row} | {size} | " + " | ".join(f"{mv[c]:.1f}" for c in cols) + " | " +
                         " | ".join(f"{mk[c]:.1f}" for c in cols) + " | " +
                         " | ".join(f"{mk[c] / mv[c]:.2f}" for c in cols) +
                         f" | {mv['step'] / mv['steady']:.2f} | {mv['edit'] / mv['steady']:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
        with open(os.path.splitext(args.out)[0] + ".json", "w") as f:
            json.dump({f"{r}/{s}/{who}": t for (r, s, who), t in got.items()}, f, indent=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("work")
    r.add_argument("--build", required=True)
    r.add_argument("--rows", default="")
    r.add_argument("--sizes", default="512,1024")
    r.add_argument("--rounds", type=int, default=3)
    r.add_argument("--frames", type=int, default=5)
    r.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    r.add_argument("--out", default="")
    vm = sub.add_parser("volcast-moments")
    vm.add_argument("scene")
    vm.add_argument("--build", required=True)
    vm.add_argument("--size", type=int, default=512)
    vm.add_argument("--frames", type=int, default=5)
    km = sub.add_parser("vtk-moments")
    km.add_argument("scene")
    km.add_argument("--size", type=int, default=512)
    km.add_argument("--frames", type=int, default=5)
    km.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    kp = sub.add_parser("vtk-process")
    kp.add_argument("scene")
    kp.add_argument("out")
    kp.add_argument("--size", type=int, default=512)
    kp.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    {"run": run, "volcast-moments": volcast_moments, "vtk-moments": vtk_moments, "vtk-process": vtk_process}[args.cmd](args)


if __name__ == "__main__":
    main()
