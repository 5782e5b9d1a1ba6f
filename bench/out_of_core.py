#!/usr/bin/python3
"""Out-of-core rendering (docs/model.md section 15.1, docs/scaling.md "Out-of-core"): a real
scan upsampled past the memory cap, rendered from its raw file and from an OME-Zarr store
under VOLCAST_MAX_MEMORY_BYTES a quarter of the volume's bytes, against the same file read
whole (no cap).

Usage: /usr/bin/python3 bench/out_of_core.py BUILD_DIR [--factor 2] [--size 256] [--out FILE.md]

The MRI of bench/fetch_scan.sh (181 x 217 x 181 uint8 at 1 mm) upsampled `factor` times along
each axis by trilinear interpolation and stored as float32 (factor 2: 361 x 433 x 361, 226 MB),
written as BUILD_DIR/ooc/scan.raw and, by `volcast convert`, as BUILD_DIR/ooc/scan.ome.zarr
(chunks 64^3, zlib). Each case runs in a process of its own (its peak RSS is that process's
VmHWM, which ru_maxrss is not: it keeps the parent's high-water mark across exec): the scene loaded, a first frame (cold cache; the loading pass included in the
"load" column), then five steady frames (the median), at `size`^2, unshaded, the scan's transfer
function. Prints a markdown table (and writes it to --out): the case, the cap, the cache bound,
the bricks, the bricks read and skipped and the bytes read in the first and in a steady frame,
load, first and steady seconds, and the peak RSS, also less that of the runtime alone (the same
process rendering a 48^3 volume through device bricks: Python, the module, PoCL and its compiler),
with the CPU's lscpu model line and flags.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def upsample(v, factor):
    """Trilinear upsampling of a (z, y, x) array: (n - 1) factor + 1 samples an axis"""
    out = v.astype(np.float32)
    for axis in range(3):
        n = out.shape[axis]
        x = np.linspace(0, n - 1, (n - 1) * factor + 1)
        i = np.minimum(np.floor(x).astype(np.int64), n - 2)
        f = (x - i).astype(np.float32)
        shape = [1, 1, 1]
        shape[axis] = len(x)
        f = f.reshape(shape)
        out = np.take(out, i, axis=axis) * (1 - f) + np.take(out, i + 1, axis=axis) * f
    return out.astype(np.float32)


def write_inputs(build, factor):
    subprocess.run(["sh", os.path.join(HERE, "fetch_scan.sh"), build], check=True)
    with open(os.path.join(build, "scan", "ch2bet.json")) as f:
        mri = json.load(f)
    v = mri["volume"]
    dims = v["dims"]
    out_dir = os.path.join(build, "ooc")
    os.makedirs(out_dir, exist_ok=True)
    raw = os.path.join(out_dir, "scan.raw")
    zarr = os.path.join(out_dir, "scan.ome.zarr")
    vol = np.fromfile(os.path.join(build, "scan", v["file"]), dtype=np.uint8).reshape(dims[2], dims[1], dims[0])
    up = upsample(vol, factor)
    spacing = [s / factor for s in v.get("spacing", [1, 1, 1])]
    up_dims = [up.shape[2], up.shape[1], up.shape[0]]
    if not os.path.exists(raw) or os.path.getsize(raw) != up.nbytes:
        up.tofile(raw)
    volume = {"file": "scan.raw", "dims": up_dims, "dtype": "float32", "spacing": spacing}
    if "origin" in v:
        volume["origin"] = v["origin"]
    camera = {"width": 64, "height": 64}
    scenes = {}
    for name, vol_section in (("raw", volume), ("zarr", {"file": "scan.ome.zarr"})):
        scene = {"volume": vol_section, "transfer": mri["transfer"], "camera": camera, "lights": []}
        path = os.path.join(out_dir, name + ".json")
        with open(path, "w") as f:
            json.dump(scene, f, indent=1)
        scenes[name] = path
    # render.level auto (docs/model.md 15.2): chosen for the camera at the frame's size (the
    # case's camera is set before the level is read again: one_case's apply_level)
    for name, level in (("zarr-auto", "auto"), ("zarr-auto-2", {"auto": 2})):
        scene = {"volume": {"file": "scan.ome.zarr"}, "transfer": mri["transfer"], "camera": camera, "lights": [],
                 "render": {"level": level}}
        scenes[name] = os.path.join(out_dir, name + ".json")
        with open(scenes[name], "w") as f:
            json.dump(scene, f, indent=1)
    # The runtime alone (Python, the module, PoCL and its compiler, the bricks' kernel): a small
    # volume through device bricks
    tiny = {"volume": {"generator": "marschner-lobb", "dims": [48, 48, 48]},
            "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [1, 1, 1, 1, 0.5]]}, "camera": camera,
            "lights": [], "render": {"max_device_bytes": 150000}}
    scenes["runtime"] = os.path.join(out_dir, "runtime.json")
    with open(scenes["runtime"], "w") as f:
        json.dump(tiny, f, indent=1)
    if not os.path.exists(os.path.join(zarr, ".zattrs")) and not os.path.exists(os.path.join(zarr, "zarr.json")):
        # (the store from the raw file: `volcast convert` reads it whole, so without the cap)
        subprocess.run([os.path.join(build, "apps", "volcast"), "convert", scenes["raw"], zarr], check=True)
    return up.nbytes, up_dims, scenes


def one_case(build, scene_path, size):
    """Runs in the child: prints one JSON line of the case's numbers"""
    sys.path.insert(0, os.path.join(build, "python"))
    import volcast

    start = time.perf_counter()
    scene = volcast.load_scene(scene_path)
    load = time.perf_counter() - start
    camera = scene.camera
    camera.width = camera.height = size
    scene.camera = camera
    # (render.level auto follows the camera: the level for this size read now, in the load's time)
    start = time.perf_counter()
    scene.apply_level()
    load += time.perf_counter() - start
    renderer = volcast.Renderer("opencl")
    start = time.perf_counter()
    renderer.render(scene)
    first = time.perf_counter() - start
    first_stats = dict(renderer.last_stats)
    steady = []
    for _ in range(5):
        start = time.perf_counter()
        renderer.render(scene)
        steady.append(time.perf_counter() - start)
    print(json.dumps({"load": load, "first": first, "steady": statistics.median(steady), "first_stats": first_stats,
                      "steady_stats": dict(renderer.last_stats),
                      "rss": peak_rss(), "level": scene.level}))


def peak_rss():
    """This process's peak resident set (VmHWM): ru_maxrss would carry the parent's over exec"""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def run_case(build, scene_path, size, cap):
    env = dict(os.environ)
    env.pop("VOLCAST_MAX_MEMORY_BYTES", None)
    if cap:
        env["VOLCAST_MAX_MEMORY_BYTES"] = str(cap)
    out = subprocess.run([sys.executable, os.path.abspath(__file__), build, "--one", scene_path, "--size", str(size)],
                         env=env, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"out_of_core: {scene_path} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def lscpu():
    text = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    lines = {line.split(":", 1)[0].strip(): line.split(":", 1)[1].strip() for line in text.splitlines() if ":" in line}
    flags = lines.get("Flags", "").split()
    keep = [f for f in flags if f.startswith(("avx", "sse4", "fma"))]
    return lines.get("Model name", platform.processor()), " ".join(keep)


def mb(x):
    return f"{x / 1e6:.1f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("--factor", type=int, default=2)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--one")
    ap.add_argument("--out")
    args = ap.parse_args()
    build = os.path.abspath(args.build_dir)
    if args.one:
        one_case(build, args.one, args.size)
        return
    nbytes, dims, scenes = write_inputs(build, args.factor)
    cap = nbytes // 4
    model, flags = lscpu()
    lines = [f"Out-of-core: the ch2bet MRI upsampled {args.factor}x to {dims[0]} x {dims[1]} x {dims[2]} float32 "
             f"({mb(nbytes)} MB), {args.size}^2, unshaded; cap VOLCAST_MAX_MEMORY_BYTES = {cap} (a quarter of the "
             f"voxels); {os.cpu_count()} cores, {model} ({flags}); one process a case, median of 5 steady frames",
             "",
             "| case | level | cap (MB) | cache (MB) | bricks | read / skipped, first frame | MB read, first / steady | "
             "load (s) | first frame (s) | steady frame (s) | peak RSS (MB) | above the runtime's (MB) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    runtime = None
    # The cache's bound against bytes read and frame time: an eighth, a quarter (the default) and
    # three eighths of the cap (near the most allowed: half of what the cap leaves beside the frame)
    for eighths in (1, 3):
        with open(scenes["raw"]) as f:
            scene = json.load(f)
        scene["render"] = {"cache_bytes": cap * eighths // 8}
        scenes[f"raw/{eighths}"] = os.path.join(os.path.dirname(scenes["raw"]), f"raw-cache-{eighths}-8.json")
        with open(scenes[f"raw/{eighths}"], "w") as f:
            json.dump(scene, f, indent=1)
    for name, path, with_cap in (("the runtime alone (48^3 in device bricks)", scenes["runtime"], False),
                                 ("raw, read whole", scenes["raw"], False),
                                 ("raw, streamed, cache 1/8 of the cap", scenes["raw/1"], True),
                                 ("raw, streamed (cache 1/4 of the cap, the default)", scenes["raw"], True),
                                 ("raw, streamed, cache 3/8 of the cap", scenes["raw/3"], True),
                                 ("OME-Zarr, read whole", scenes["zarr"], False),
                                 ("OME-Zarr, streamed", scenes["zarr"], True),
                                 ("OME-Zarr, level auto (1 pixel)", scenes["zarr-auto"], True),
                                 ("OME-Zarr, level auto (2 pixels)", scenes["zarr-auto-2"], True)):
        r = run_case(build, path, args.size, cap if with_cap else 0)
        f, s = r["first_stats"], r["steady_stats"]
        streamed = bool(f.get("cache_bytes"))
        lines.append(f"| {name} | {r['level']} | {mb(cap) if with_cap else '-'} | {mb(f['cache_bytes']) if streamed else '-'} | "
                     f"{f['bricks'] or 'whole'} | "
                     f"{str(f['bricks_read']) + ' / ' + str(f['bricks_skipped']) if streamed else '-'} | "
                     f"{mb(f['bytes_read']) + ' / ' + mb(s['bytes_read']) if streamed else '-'} | {r['load']:.2f} | "
                     f"{r['first']:.2f} | {r['steady']:.2f} | {mb(r['rss'])} | "
                     f"{'-' if runtime is None else mb(r['rss'] - runtime)} |")
        if runtime is None:
            runtime = r["rss"]
        print(lines[-1], file=sys.stderr)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
