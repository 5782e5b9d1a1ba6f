#!/usr/bin/python3
"""volcast against VTK's two volume mappers on the same machine, scene by scene
(bench/run_vtk_compare.sh drives it; bench/vtk_scenes.py defines the rows).

Run with Debian's /usr/bin/python3 (python3-vtk9, python3-numpy, python3-matplotlib).
Subcommands:

  vtk_compare.py vtk SCENE.json {fixed,gpu} OUT.npz [--size N] [--runs N] [--warmup N] [--threads N]
      Renders a volcast scene with vtkFixedPointVolumeRayCastMapper or
      vtkGPUVolumeRayCastMapper (needs an X display: run under xvfb-run), times --runs frames
      after --warmup frames and saves the last image (linear RGB in [0, 1], row 0 at the top,
      as volcast's) with the timings. --size N renders N x N instead of the scene's size.

  vtk_compare.py run WORK --build BUILD [--rows PATTERNS] [--sizes 512,1024] [--runs N]
                     [--rounds N] [--threads N] [--csv FILE] [--png FILE] [--no-convergence]
      For every selected row (WORK/ROW.json, written by vtk_scenes.py make) and size: the
      converged volcast reference, volcast's OpenCL and scalar images and steady-frame timings
      (BUILD/bench/volcast_bench_render), then both VTK mappers (this script's `vtk`, so run
      `run` under xvfb-run), then --rounds - 1 more rounds of volcast OpenCL and VTK
      fixed-point alternating; then `report`. Outputs under WORK/ROW/SIZE/.

  vtk_compare.py report WORK [--rows PATTERNS] [--sizes ...] [--threads N] [--csv FILE] [--png FILE]
      Reads WORK/ROW/SIZE/ for the rows and sizes given (those missing are skipped), prints a
      Markdown table on stdout, writes the CSV (every row) and a bar chart of the VTK / volcast
      steady-frame ratios.

The translation (`load_scene`) covers what the rows use and refuses the rest rather than
approximating it silently: raw `file` volumes (uint8, uint16, int16, float32; either byte
order), a `labels` or `points` transfer function with its opacity unit distance, an explicit
perspective camera, render.step and nearest or trilinear interpolation, composite mode, and
for shaded scenes one headlight (a directional light along the view direction) with the
Blinn-Phong material.

What is the same and what is not:
- Voxels, camera (eye, centre, up, vertical field of view), image size, sample distance (world
  units), opacity unit distance (VTK's ScalarOpacityUnitDistance is volcast's
  opacity_unit_distance: alpha = 1 - (1 - a)^(step / unit) in both), transfer-function control
  points (vtkPiecewiseFunction + vtkColorTransferFunction, clamped outside like volcast's),
  nearest or trilinear interpolation (SetInterpolationTypeToNearest / ToLinear), early ray
  termination (volcast 0.99; both VTK mappers stop at about 0.99 opacity), front-to-back
  compositing over black.
- Quadrature: VTK samples at the start of each step (volcast's `left` rule); volcast's default
  is the midpoint. The report also gives VTK's error against volcast rendered with `left`,
  which isolates the rule from real mismatches.
- Lookup tables: VTK classifies through tables (the fixed-point mapper over its scalars shifted
  and scaled to 16-bit integers where they are not 8- or 16-bit unsigned, the GPU mapper
  through 1D textures over the scalar range), volcast by default through its 4096-node table
  (the reference evaluates the control points exactly: --transfer-table 0).
- VTK's images are read back from an 8-bit framebuffer: the table gives volcast's image
  rounded to 8 bits as the error floor of any renderer read that way.
- Shading (rows named *-shaded): prop.ShadeOn() with Ambient ka, Diffuse kd, Specular ks,
  SpecularPower shininess taken from volcast's Blinn-Phong material, ambient Ia folded into
  Ambient, and one VTK headlight of the volcast light's intensity. The lighting models still
  differ, so the error column of shaded rows measures that difference, not accuracy:
    * volcast fades shading out where the gradient is weak (render.gradient_threshold: the
      colour goes to the unshaded one as |g| -> 0); VTK has no fade: a zero gradient gives the
      GPU mapper ambient only (ka * colour), the fixed-point mapper its zero-normal entry;
    * gradients: volcast takes central differences of the trilinear field one voxel apart in
      world units; the GPU mapper central differences of the texture in texture space (the
      CT's 1.5 mm slices weigh differently), the fixed-point mapper central differences of the
      voxels, quantised to a finite set of encoded normal directions;
    * light direction: volcast's light is directional along the central view direction; VTK's
      headlight in the GPU mapper points from each ray's entry point to the camera (up to
      15 degrees apart at the image corners for a 30 degree view), and VTK computes the
      half vector from that direction (volcast from the light and each ray's direction);
    * the GPU mapper adds the specular term also where N.L <= 0 (two-sided, |N.H|^shininess),
      volcast only where N.L > 0 after turning the normal towards the viewer.
  Timings of shaded rows are comparable (each renderer does its own full shading per sample);
  their images only roughly.
"""
import argparse
import csv
import glob
import json
import os
import re
import statistics
import struct
import subprocess
import sys
import time
import zlib

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in bench/
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vtk_scenes  # noqa: E402  (bench/vtk_scenes.py: the rows)

HERE = os.path.abspath(__file__)
NP_TYPES = {"uint8": "u1", "uint16": "u2", "int16": "i2", "float32": "f4"}


# ---------------------------------------------------------------------------------------
# A minimal OpenEXR scanline reader: NONE, ZIPS and ZIP compression (what volcast writes
# through the OpenEXR library's default, ZIP), HALF and FLOAT channels.
# ---------------------------------------------------------------------------------------

_LINES_PER_CHUNK = {0: 1, 2: 1, 3: 16}


def read_exr(path):
    """Returns {channel name: float64 array (height, width)}, row 0 at the top."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError(f"{path}: not an OpenEXR file")
    if struct.unpack_from("<I", data, 4)[0] & 0x1E00:
        raise ValueError(f"{path}: tiled, deep or multi-part EXR is not supported")
    pos = 8
    channels, compression, window = [], None, None
    # Header attributes: name\0 type\0 int32 size, value; an empty name ends the header
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        pos = end + 1
        end = data.index(b"\0", pos)
        kind = data[pos:end].decode()
        pos = end + 1
        (size,) = struct.unpack_from("<i", data, pos)
        pos += 4
        value = data[pos:pos + size]
        pos += size
        if name == "channels" and kind == "chlist":
            p = 0
            while value[p] != 0:
                end = value.index(b"\0", p)
                ch = value[p:end].decode()
                pixel_type, _, xs, ys = struct.unpack_from("<iI ii", value, end + 1)
                if xs != 1 or ys != 1:
                    raise ValueError(f"{path}: subsampled channel {ch}")
                channels.append((ch, pixel_type))
                p = end + 1 + 16
        elif name == "compression":
            compression = value[0]
        elif name == "dataWindow":
            window = struct.unpack_from("<iiii", value)
    pos += 1
    if compression not in _LINES_PER_CHUNK:
        raise ValueError(f"{path}: compression {compression} not supported (only NONE, ZIPS, ZIP)")
    xmin, ymin, xmax, ymax = window
    width, height = xmax - xmin + 1, ymax - ymin + 1
    lines = _LINES_PER_CHUNK[compression]
    chunks = (height + lines - 1) // lines
    offsets = struct.unpack_from(f"<{chunks}Q", data, pos)
    dtypes = {1: np.dtype("<f2"), 2: np.dtype("<f4"), 0: np.dtype("<u4")}
    out = {ch: np.zeros((height, width)) for ch, _ in channels}
    for off in offsets:
        y, size = struct.unpack_from("<ii", data, off)
        raw = data[off + 8:off + 8 + size]
        n_lines = min(lines, ymax - y + 1)
        expected = n_lines * width * sum(dtypes[t].itemsize for _, t in channels)
        if compression != 0 and size < expected:
            # ZIP: zlib, then undo the byte predictor and the split into two halves
            t = np.frombuffer(zlib.decompress(raw), dtype=np.uint8).astype(np.int64)
            t[1:] -= 128
            t = (np.cumsum(t) & 0xFF).astype(np.uint8)
            buf = np.empty_like(t)
            half = (len(t) + 1) // 2
            buf[0::2] = t[:half]
            buf[1::2] = t[half:]
            raw = buf.tobytes()
        # Within a chunk: per scanline, each channel's row in header (alphabetical) order
        p = 0
        for line in range(n_lines):
            for ch, pixel_type in channels:
                dt = dtypes[pixel_type]
                row = np.frombuffer(raw, dtype=dt, count=width, offset=p)
                out[ch][y - ymin + line] = row
                p += width * dt.itemsize
    return out


def exr_rgb(path):
    c = read_exr(path)
    return np.stack([c["R"], c["G"], c["B"]], axis=-1), c.get("A")



# ---------------------------------------------------------------------------------------
# VTK rendering
# ---------------------------------------------------------------------------------------

def _refuse(path, what):
    raise SystemExit(f"vtk_compare: {path}: {what} is not translated to VTK")


def _rgb(value, default=1.0):
    if value is None:
        value = default
    return [float(value)] * 3 if isinstance(value, (int, float)) else [float(v) for v in value]


def load_scene(path, size=None):
    """The volcast scene as what VTK needs; refuses what it cannot reproduce."""
    with open(path) as f:
        scene = json.load(f)
    unknown = set(scene) - {"volume", "transfer", "camera", "render", "lights", "ambient", "material"}
    if unknown:
        _refuse(path, f"section {sorted(unknown)}")
    vol, tf, cam = scene["volume"], scene.get("transfer"), scene.get("camera", {})
    rnd, lights = scene.get("render", {}), scene.get("lights", [])
    if "file" not in vol or vol["file"].rsplit(".", 1)[-1] not in ("raw", "bin", "dat"):
        _refuse(path, "a volume other than a raw `file`")
    if vol.get("dtype") not in NP_TYPES or vol.get("offset", 0):
        _refuse(path, f"volume dtype {vol.get('dtype')} or a header offset")
    if tf is None or ("labels" not in tf and "points" not in tf):
        _refuse(path, "a scene without an explicit transfer function")
    if cam.get("projection", "perspective") != "perspective" or not all(k in cam for k in ("eye", "center")):
        _refuse(path, "a camera that is not perspective with explicit eye and center")
    if rnd.get("mode", "composite") != "composite" or rnd.get("classification", "post") != "post":
        _refuse(path, "a render mode other than composite with post-classification")
    if rnd.get("shadows"):
        _refuse(path, "shadows")
    interpolation = "nearest" if "labels" in tf else rnd.get("interpolation", "trilinear")
    if interpolation not in ("nearest", "trilinear"):
        _refuse(path, f"interpolation {interpolation}")
    endian = "<" if vol.get("endian", "little") == "little" else ">"
    raw = os.path.join(os.path.dirname(os.path.abspath(path)), vol["file"])
    nx, ny, nz = vol["dims"]
    voxels = np.fromfile(raw, dtype=endian + NP_TYPES[vol["dtype"]]).astype(NP_TYPES[vol["dtype"]])
    if voxels.size != nx * ny * nz:
        raise SystemExit(f"vtk_compare: {raw} holds {voxels.size} voxels, expected {nx * ny * nz}")
    spacing = vol.get("spacing", [1, 1, 1])
    s = {
        "voxels": voxels, "dims": (nx, ny, nz), "spacing": spacing, "origin": vol.get("origin", [0, 0, 0]),
        "unit": tf.get("opacity_unit_distance", 1.0), "interpolation": interpolation,
        "eye": cam["eye"], "center": cam["center"], "up": cam.get("up", [0, 0, 1]),
        "fov_y": cam.get("fov_y", 30.0), "width": cam.get("width", 512), "height": cam.get("height", 512),
        "step": rnd.get("step", min(spacing)), "background": rnd.get("background"),
        "labels": {int(k): v for k, v in tf["labels"].items()} if "labels" in tf else None,
        "points": tf.get("points"), "shaded": bool(lights) and rnd.get("shading", True),
    }
    if size:
        s["width"] = s["height"] = int(size)
    if s["points"] and any(c > 1 for p in s["points"] for c in p[1:4]):
        _refuse(path, "a colour above 1 (VTK's colour functions clamp to [0, 1])")
    if s["shaded"]:
        # One headlight: a directional light travelling along the view direction
        if len(lights) != 1 or lights[0].get("type", "point") != "directional":
            _refuse(path, "lighting other than one directional light")
        view = np.subtract(s["center"], s["eye"], dtype=float)
        d = np.array(lights[0]["direction"], float)
        if np.dot(view, d) < 0.9999 * np.linalg.norm(view) * np.linalg.norm(d):
            _refuse(path, "a directional light that is not along the view direction (a headlight)")
        mat = scene.get("material", {})
        if mat.get("model", "cook-torrance") != "blinn-phong":
            _refuse(path, "a material other than blinn-phong (VTK has no Cook-Torrance)")
        ambient = _rgb(scene.get("ambient"))
        if max(ambient) != min(ambient):
            _refuse(path, "a coloured ambient light")
        s["light"] = _rgb(lights[0].get("intensity"))
        s["ka"] = mat.get("ka", 0.2) * ambient[0]
        s["kd"], s["ks"], s["shininess"] = mat.get("kd", 0.7), mat.get("ks", 0.3), mat.get("shininess", 32)
    return s


def build_labels(vtk, labels, lo, hi):
    """Label map as plateaus: each integer v in [lo, hi] holds its label's colour and opacity
    (transparent black when unlisted) over [v - 0.4, v + 0.4]. Nearest sampling only reads
    integers; the plateaus keep a mapper's lookup-table resolution from blending labels."""
    color, opacity = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    color.SetColorSpaceToRGB()
    color.ClampingOn()
    opacity.ClampingOn()
    for v in range(int(lo), int(hi) + 1):
        r, g, b, a = labels.get(v, [0.0, 0.0, 0.0, 0.0])
        for x in (v - 0.4, v + 0.4):
            color.AddRGBPoint(x, r, g, b)
            opacity.AddPoint(x, a)
    return color, opacity


def build_points(vtk, points):
    """Control points as VTK functions, linear in RGB and clamped outside like volcast's. A
    step (two points at one value: the later wins at and above it) becomes two points a hair
    apart, since a VTK function holds one point per value."""
    color, opacity = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    color.SetColorSpaceToRGB()
    color.ClampingOn()
    opacity.ClampingOn()
    span = max(1e-30, float(points[-1][0]) - float(points[0][0]))
    previous = None
    for x, r, g, b, a in points:
        x = float(x)
        if previous is not None and x <= previous:
            x = previous + 1e-6 * span
        color.AddRGBPoint(x, r, g, b)
        opacity.AddPoint(x, a)
        previous = x
    return color, opacity


def vtk_pipeline(s, mapper_kind, threads):
    """The VTK pipeline of a loaded scene (load_scene): a dict of the window, camera, image data,
    volume property, its colour and opacity functions and the mapper (vtk_moments.py reuses it)."""
    import vtk
    from vtk.util import numpy_support

    nx, ny, nz = s["dims"]

    # The volume: voxel (i, j, k) at origin + (i, j, k) * spacing, x fastest (as volcast)
    image = vtk.vtkImageData()
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(*s["spacing"])
    image.SetOrigin(*s["origin"])
    scalars = numpy_support.numpy_to_vtk(s["voxels"], deep=True)
    scalars.SetName("scalars")
    image.GetPointData().SetScalars(scalars)

    if s["labels"] is not None:
        color, opacity = build_labels(vtk, s["labels"], int(s["voxels"].min()), int(s["voxels"].max()))
    else:
        color, opacity = build_points(vtk, s["points"])
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(s["unit"])
    if s["interpolation"] == "nearest":
        prop.SetInterpolationTypeToNearest()
    else:
        prop.SetInterpolationTypeToLinear()
    prop.IndependentComponentsOn()
    if s["shaded"]:
        prop.ShadeOn()
        prop.SetAmbient(s["ka"])
        prop.SetDiffuse(s["kd"])
        prop.SetSpecular(s["ks"])
        prop.SetSpecularPower(s["shininess"])
    else:
        prop.ShadeOff()

    step = float(s["step"])
    if mapper_kind == "fixed":
        mapper = vtk.vtkFixedPointVolumeRayCastMapper()
        mapper.SetNumberOfThreads(threads)
        mapper.SetInteractiveSampleDistance(step)
        mapper.SetImageSampleDistance(1.0)
        mapper.SetMinimumImageSampleDistance(1.0)
        mapper.SetMaximumImageSampleDistance(1.0)
    else:
        mapper = vtk.vtkGPUVolumeRayCastMapper()
        mapper.UseJitteringOff()
        mapper.SetImageSampleDistance(1.0)
    mapper.SetInputData(image)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.LockSampleDistanceToInputSpacingOff()
    mapper.SetSampleDistance(step)
    mapper.SetBlendModeToComposite()

    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    renderer = vtk.vtkRenderer()
    renderer.SetBackground(*(s["background"] or [0, 0, 0]))
    renderer.AddVolume(volume)
    if s["shaded"]:
        # One headlight (volcast's directional light along the view direction); the GPU
        # mapper takes its cheapest lighting path for exactly this case
        renderer.AutomaticLightCreationOff()
        renderer.RemoveAllLights()
        light = vtk.vtkLight()
        light.SetLightTypeToHeadlight()
        peak = max(s["light"]) or 1.0
        light.SetColor(*(c / peak for c in s["light"]))
        light.SetIntensity(peak)
        renderer.AddLight(light)
        renderer.TwoSidedLightingOn()
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(s["width"], s["height"])
    window.AddRenderer(renderer)

    # The camera: volcast's eye, center, up and vertical fov_y (docs/model.md section 2)
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOff()
    camera.SetPosition(*s["eye"])
    camera.SetFocalPoint(*s["center"])
    camera.SetViewUp(*s["up"])
    camera.SetViewAngle(s["fov_y"])
    camera.UseHorizontalViewAngleOff()
    renderer.ResetCameraClippingRange()

    return {"vtk": vtk, "window": window, "camera": camera, "image": image, "property": prop, "color": color,
            "opacity": opacity, "mapper": mapper}


def read_back_rgb(window):
    """The window's RGB, 8 bits per channel (the framebuffer's), as an (H, W, 3) uint8 array with
    row 0 at the top (VTK's row 0 is the bottom)."""
    import vtk
    from vtk.util import numpy_support

    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOff()
    grab.Update()
    out = grab.GetOutput()
    w, h, _ = out.GetDimensions()
    return numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 3)[::-1]


def render_vtk(args):
    import vtk

    s = load_scene(args.scene, args.size)
    p = vtk_pipeline(s, args.mapper, args.threads)
    window, camera, mapper = p["window"], p["camera"], p["mapper"]

    # First frame (data upload, tables, gradients, shader build), then warm-up and timed
    # frames; camera.Modified() makes every frame a full re-render, WaitForCompletion a
    # finished one
    t0 = time.perf_counter()
    window.Render()
    window.WaitForCompletion()
    first = time.perf_counter() - t0
    times = []
    for i in range(args.warmup + args.runs):
        camera.Modified()
        t0 = time.perf_counter()
        window.Render()
        window.WaitForCompletion()
        if i >= args.warmup:
            times.append(time.perf_counter() - t0)

    rgb = read_back_rgb(window).astype(np.float64) / 255.0
    h, w, _ = rgb.shape

    caps = window.ReportCapabilities() or ""
    m = re.search(r"OpenGL renderer string:\s*(.*)", caps)
    gl_renderer = m.group(1).strip() if m else "?"
    info = {
        "mapper": mapper.GetClassName(), "vtk": vtk.vtkVersion.GetVTKVersion(), "gl_renderer": gl_renderer,
        "first_ms": first * 1e3, "median_ms": statistics.median(times) * 1e3,
        "min_ms": min(times) * 1e3, "runs": len(times), "warmup": args.warmup, "size": [w, h],
        "shaded": s["shaded"], "interpolation": s["interpolation"],
        "threads": args.threads if args.mapper == "fixed" else os.environ.get("LP_NUM_THREADS", "?"),
    }
    np.savez(args.out, rgb=rgb, info=json.dumps(info))
    print(json.dumps(info))


# ---------------------------------------------------------------------------------------
# Running the rows
# ---------------------------------------------------------------------------------------

def parse_sizes(text):
    sizes = [int(v) for v in str(text).split(",") if v.strip()]
    if not sizes or min(sizes) < 1:
        raise SystemExit(f"vtk_compare: --sizes: expected sizes like 512,1024, got '{text}'")
    return sizes


def _run(cmd, log, stdout=None, env=None):
    """Runs a command, its stderr to the log; returns seconds taken. Exits on failure."""
    t0 = time.perf_counter()
    with open(log, "a") as err:
        err.write("$ " + " ".join(cmd) + "\n")
        err.flush()
        r = subprocess.run(cmd, stdout=stdout or err, stderr=err, env=env)
    if r.returncode != 0:
        with open(log) as f:
            tail = f.read()[-2000:]
        raise SystemExit(f"vtk_compare: exit {r.returncode} from {' '.join(cmd)}; the end of {log}:\n{tail}")
    return time.perf_counter() - t0


def run(args):
    work, build = os.path.abspath(args.work), os.path.abspath(args.build)
    volcast = os.path.join(build, "apps", "volcast")
    bench = os.path.join(build, "bench", "volcast_bench_render")
    rows, sizes = vtk_scenes.select(args.rows), parse_sizes(args.sizes)
    t_start = time.perf_counter()
    total = len(rows) * len(sizes)
    done = 0
    for row in rows:
        scene = os.path.join(work, f"{row}.json")
        with open(scene) as f:
            step = float(json.load(f)["render"]["step"])
        for size in sizes:
            done += 1
            d = os.path.join(work, row, str(size))
            os.makedirs(d, exist_ok=True)
            log = os.path.join(d, "log.txt")
            open(log, "w").close()
            geom = f"{size}x{size}"
            say = lambda what, t: print(f"vtk_compare: [{done}/{total}] {row} {geom}: {what} {t:.1f} s "
                                        f"(total {time.perf_counter() - t_start:.0f} s)", file=sys.stderr)
            # The converged reference: scalar, double, step 1/8 voxel, no early termination,
            # control points evaluated exactly (no transfer table); its step-1/4 neighbour at the
            # first size shows how far from converged it is
            t = _run([volcast, "render", scene, "--size", geom, "--backend", "scalar", "--step", repr(step / 8),
                      "--early-termination", "1", "--transfer-table", "0", "-o", f"{d}/reference.exr", "--quiet"], log)
            say("reference", t)
            if args.convergence and size == sizes[0]:
                t = _run([volcast, "render", scene, "--size", geom, "--backend", "scalar", "--step", repr(step / 4),
                          "--early-termination", "1", "--transfer-table", "0", "-o", f"{d}/reference_quarter.exr",
                          "--quiet"], log)
                say("reference at step 1/4", t)
            # volcast's images as a user gets them (the scene's settings), and OpenCL with the
            # left rule (VTK's) to separate the quadrature from real mismatches
            _run([volcast, "render", scene, "--size", geom, "--backend", "opencl", "-o", f"{d}/opencl.exr", "--quiet"],
                 log)
            _run([volcast, "render", scene, "--size", geom, "--backend", "opencl", "--quadrature", "left",
                  "-o", f"{d}/opencl_left.exr", "--quiet"], log)
            _run([volcast, "render", scene, "--size", geom, "--backend", "scalar", "-o", f"{d}/scalar.exr",
                  "--quiet"], log)
            with open(f"{d}/volcast_diff.txt", "w") as out:  # checks the report's EXR reader
                _run([volcast, "diff", f"{d}/opencl.exr", f"{d}/reference.exr"], log, stdout=out)
            # Steady frames: 3 warm-ups, the median of --runs; OpenCL first, so its first frame is
            # the process's first (upload, program build, skipping tables)
            with open(f"{d}/timing.txt", "w") as out:
                t = _run([bench, "--scene", scene, "--sizes", str(size), "--backends", "opencl,scalar",
                          "--runs", str(args.runs)], log, stdout=out)
            say("volcast timing", t)
            for mapper in ("fixed", "gpu"):
                t = _run([sys.executable, HERE, "vtk", scene, mapper, f"{d}/vtk_{mapper}.npz", "--size", str(size),
                          "--runs", str(args.runs), "--warmup", "3", "--threads", str(args.threads)], log)
                say(f"VTK {mapper}", t)
            # More rounds of the two steady frames the goal compares, volcast OpenCL and VTK
            # fixed-point alternating, each in a fresh process: on a shared machine the load
            # moves between minutes, and alternating puts both renderers under each part of it
            for k in range(2, args.rounds + 1):
                with open(f"{d}/timing_round{k}.txt", "w") as out:
                    t = _run([bench, "--scene", scene, "--sizes", str(size), "--backends", "opencl",
                              "--runs", str(args.runs)], log, stdout=out)
                say(f"volcast timing, round {k}", t)
                t = _run([sys.executable, HERE, "vtk", scene, "fixed", f"{d}/vtk_fixed_round{k}.npz", "--size",
                          str(size), "--runs", str(args.runs), "--warmup", "3", "--threads", str(args.threads)], log)
                say(f"VTK fixed, round {k}", t)
            for k, timing, fixed in round_files(d):  # a previous run's rounds beyond this one's
                if k > args.rounds:
                    for stale in (timing, fixed):
                        if os.path.exists(stale):
                            os.remove(stale)
    print(f"vtk_compare: rendering took {time.perf_counter() - t_start:.0f} s", file=sys.stderr)
    report(args)


# ---------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------

def round_files(d):
    """The alternating rounds after the first in a row's directory (run --rounds), by round:
    [(k, volcast timing file, VTK fixed-point npz)]."""
    found = []
    for timing in glob.glob(os.path.join(d, "timing_round*.txt")):
        k = int(re.search(r"round(\d+)\.txt$", timing).group(1))
        found.append((k, timing, os.path.join(d, f"vtk_fixed_round{k}.npz")))
    return sorted(found)


def errors(rgb, ref):
    d = rgb - ref
    return float(np.abs(d).max()), float(np.sqrt(np.mean(d * d)))


def parse_bench(path):
    """volcast_bench_render's table, read by its header (name ... device; the columns have
    changed over time): {backend: {ms, first_ms, device}} from names SCENE/WxH/BACKEND."""
    header, out = None, {}
    with open(path) as f:
        for line in f:
            if line.startswith("name "):
                header = line.split()
            elif header and not line.startswith("#") and line.strip():
                parts = line.split(None, len(header) - 1)
                row = dict(zip(header, parts))
                out[row["name"].rsplit("/", 1)[-1]] = {
                    "ms": float(row["ms/frame"]),
                    "first_ms": float(row["first_ms"]) if "first_ms" in row else None,
                    "device": row.get("device", "?").strip()}
    if not out:
        raise SystemExit(f"vtk_compare: no header and result rows in {path}")
    return out


def _fmt(v, spec):
    return "" if v is None else format(v, spec)


def collect(work, row, size):
    """One row at one size from WORK/ROW/SIZE/, or None when it was not rendered."""
    d = os.path.join(work, row, str(size))
    if not os.path.exists(os.path.join(d, "timing.txt")) or not os.path.exists(os.path.join(d, "reference.exr")):
        return None
    ref, ref_a = exr_rgb(os.path.join(d, "reference.exr"))
    ocl, ocl_a = exr_rgb(os.path.join(d, "opencl.exr"))
    # The EXR reader checked against volcast's own: `volcast diff` over R, G, B, A
    with open(os.path.join(d, "volcast_diff.txt")) as f:
        m = re.search(r"max_abs\s+([0-9.eE+-]+)", f.read())
    mine = max(float(np.abs(ocl - ref).max()), float(np.abs(ocl_a - ref_a).max()))
    if not m or abs(float(m.group(1)) - mine) > 1e-6:
        raise SystemExit(f"vtk_compare: {d}: EXR reader disagrees with volcast diff ({mine} vs {m and m.group(1)})")
    bench = parse_bench(os.path.join(d, "timing.txt"))
    # The alternating rounds (run --rounds): each renderer's steady frame is the median of its
    # rounds' medians; the first round's is in timing.txt and vtk_fixed.npz
    rounds = round_files(d)
    opencl_rounds = [bench["opencl"]["ms"]] + [parse_bench(timing)["opencl"]["ms"] for _, timing, _ in rounds]
    fixed_rounds = []
    for path in [os.path.join(d, "vtk_fixed.npz")] + [fixed for _, _, fixed in rounds]:
        if not os.path.exists(path):
            if rounds:
                raise SystemExit(f"vtk_compare: {path} missing: the rounds of {d} are incomplete")
            break
        fixed_rounds.append(json.loads(str(np.load(path)["info"]))["median_ms"])
    meta = vtk_scenes.ROWS[row]
    with open(os.path.join(work, f"{row}.json")) as f:
        vol = json.load(f)["volume"]
    r = {"row": row, "description": meta["description"], "size": size, "shaded": meta["shaded"],
         "interpolation": meta["interpolation"], "dtype": vol["dtype"], "dims": "x".join(map(str, vol["dims"])),
         "package": meta["package"] or "volcast (generator)",
         "opencl_ms": float(np.median(opencl_rounds)), "opencl_first_ms": bench["opencl"]["first_ms"],
         "rounds": len(opencl_rounds), "opencl_ms_rounds": " ".join(f"{v:.1f}" for v in opencl_rounds),
         "fixed_ms_rounds": " ".join(f"{v:.1f}" for v in fixed_rounds),
         "scalar_ms": bench["scalar"]["ms"], "scalar_first_ms": bench["scalar"]["first_ms"],
         "opencl_device": bench["opencl"]["device"]}
    r["max_opencl"], r["rmse_opencl"] = errors(ocl, ref)
    r["max_scalar"], r["rmse_scalar"] = errors(exr_rgb(os.path.join(d, "scalar.exr"))[0], ref)
    # The error floor of 8-bit read-back: volcast's own image rounded to 8 bits
    r["max_8bit"], r["rmse_8bit"] = errors(np.round(np.clip(ocl, 0, 1) * 255) / 255, ref)
    quarter = os.path.join(d, "reference_quarter.exr")
    r["rmse_ref_quarter"] = errors(exr_rgb(quarter)[0], ref)[1] if os.path.exists(quarter) else None
    left = exr_rgb(os.path.join(d, "opencl_left.exr"))[0] if os.path.exists(os.path.join(d, "opencl_left.exr")) else None
    for key in ("fixed", "gpu"):
        path = os.path.join(d, f"vtk_{key}.npz")
        for k in ("ms", "first_ms", "max", "rmse", "rmse_vs_left"):
            r[f"{key}_{k}"] = None
        if not os.path.exists(path):
            print(f"vtk_compare: {path} missing, VTK {key} skipped", file=sys.stderr)
            continue
        z = np.load(path)
        info = json.loads(str(z["info"]))
        r[f"{key}_ms"], r[f"{key}_first_ms"] = info["median_ms"], info["first_ms"]
        if key == "fixed":
            r["fixed_ms"] = float(np.median(fixed_rounds))
        r[f"{key}_max"], r[f"{key}_rmse"] = errors(z["rgb"], ref)
        if left is not None:
            r[f"{key}_rmse_vs_left"] = errors(z["rgb"], left)[1]
        r["vtk"] = info["vtk"]
        if key == "gpu":
            r["gl_renderer"] = info["gl_renderer"]
        r[f"{key}_threads"] = info["threads"]
        r["runs"] = info["runs"]
    for key in ("fixed", "gpu"):
        r[f"{key}_ratio"] = r[f"{key}_ms"] / r["opencl_ms"] if r[f"{key}_ms"] else None
        r[f"{key}_ratio_scalar"] = r[f"{key}_ms"] / r["scalar_ms"] if r[f"{key}_ms"] else None
    return r


CSV_FIELDS = [
    ("row", "row", None), ("description", "description", None), ("package", "debian_package", None),
    ("dims", "dims", None), ("dtype", "dtype", None), ("interpolation", "interpolation", None),
    ("shaded", "shaded", None), ("size", "image_size", None),
    ("opencl_ms", "volcast_opencl_ms", ".2f"), ("opencl_first_ms", "volcast_opencl_first_ms", ".2f"),
    ("scalar_ms", "volcast_scalar_ms", ".2f"), ("scalar_first_ms", "volcast_scalar_first_ms", ".2f"),
    ("fixed_ms", "vtk_fixed_ms", ".2f"), ("fixed_first_ms", "vtk_fixed_first_ms", ".2f"),
    ("gpu_ms", "vtk_gpu_ms", ".2f"), ("gpu_first_ms", "vtk_gpu_first_ms", ".2f"),
    ("fixed_ratio", "vtk_fixed_over_volcast_opencl", ".3f"), ("gpu_ratio", "vtk_gpu_over_volcast_opencl", ".3f"),
    ("fixed_ratio_scalar", "vtk_fixed_over_volcast_scalar", ".3f"),
    ("gpu_ratio_scalar", "vtk_gpu_over_volcast_scalar", ".3f"),
    ("rmse_opencl", "rmse_volcast_opencl", ".6f"), ("rmse_scalar", "rmse_volcast_scalar", ".6f"),
    ("fixed_rmse", "rmse_vtk_fixed", ".6f"), ("gpu_rmse", "rmse_vtk_gpu", ".6f"),
    ("max_opencl", "max_abs_volcast_opencl", ".6f"), ("max_scalar", "max_abs_volcast_scalar", ".6f"),
    ("fixed_max", "max_abs_vtk_fixed", ".6f"), ("gpu_max", "max_abs_vtk_gpu", ".6f"),
    ("rmse_8bit", "rmse_volcast_opencl_8bit", ".6f"),
    ("fixed_rmse_vs_left", "rmse_vtk_fixed_vs_volcast_left", ".6f"),
    ("gpu_rmse_vs_left", "rmse_vtk_gpu_vs_volcast_left", ".6f"),
    ("rmse_ref_quarter", "rmse_reference_step_quarter", ".6f"),
    ("runs", "runs", None), ("rounds", "rounds", None), ("opencl_ms_rounds", "volcast_opencl_ms_per_round", None),
    ("fixed_ms_rounds", "vtk_fixed_ms_per_round", None), ("opencl_device", "opencl_device", None), ("fixed_threads", "vtk_fixed_threads", None),
    ("vtk", "vtk_version", None), ("gl_renderer", "vtk_gpu_gl_renderer", None),
    ("gpu_threads", "lp_num_threads", None),
]


def write_chart(results, path, threads):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{r['row']}\n{r['size']}^2" for r in results]
    fixed = [r["fixed_ratio"] or 0 for r in results]
    gpu = [r["gpu_ratio"] or 0 for r in results]
    x = np.arange(len(results))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(results) + 2), 4.8))
    w = 0.38
    b1 = ax.bar(x - w / 2, fixed, w, label="VTK FixedPointVolumeRayCast / volcast OpenCL", color="#4c72b0")
    b2 = ax.bar(x + w / 2, gpu, w, label="VTK GPUVolumeRayCast (llvmpipe) / volcast OpenCL", color="#dd8452")
    for bars in (b1, b2):
        for b in bars:
            if b.get_height() > 0:
                ax.annotate(f"{b.get_height():.1f}", (b.get_x() + b.get_width() / 2, b.get_height()),
                            ha="center", va="bottom", fontsize=7)
    ax.axhline(1.0, color="black", linewidth=0.8)
    ax.set_xticks(x)
    ax.set_xticklabels(labels, fontsize=7, rotation=60, ha="right")
    ax.set_ylabel("steady frame time / volcast's (higher: volcast faster)")
    r0 = results[0]
    ax.set_title(f"volcast (PoCL, {threads} CUs) vs VTK {r0.get('vtk', '?')}: steady-frame ratio, "
                 f"median of {r0.get('runs', '?')}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=110)
    plt.close(fig)
    os.replace(path + ".tmp.png", path)


def report(args):
    work = os.path.abspath(args.work)
    results = []
    for row in vtk_scenes.select(args.rows):
        for size in parse_sizes(args.sizes):
            r = collect(work, row, size)
            if r is None:
                print(f"vtk_compare: {row} at {size}x{size} not rendered, skipped", file=sys.stderr)
            else:
                results.append(r)
    if not results:
        raise SystemExit(f"vtk_compare: no rendered rows under {work}")
    r0 = results[0]
    print(f"# volcast OpenCL on {r0['opencl_device']}, POCL_CPU_MAX_CU_NUM={args.threads}; volcast scalar "
          f"{args.threads} threads; VTK {r0.get('vtk', '?')} vtkFixedPointVolumeRayCastMapper with "
          f"{r0.get('fixed_threads', '?')} threads and vtkGPUVolumeRayCastMapper on {r0.get('gl_renderer', '?')} "
          f"(LP_NUM_THREADS={r0.get('gpu_threads', '?')}), offscreen under Xvfb.")
    if r0.get("rounds", 1) > 1:
        print(f"# volcast OpenCL and VTK fixed-point: {r0['rounds']} alternating rounds per row (volcast OpenCL, "
              f"VTK fixed, ..., each a fresh process); their ms is the median of the rounds' medians (per round in "
              f"the CSV); the other columns are the first round's.")
    print(f"# ms per frame: median of {r0.get('runs', '?')} after 3 warm-ups; first: the first frame of a fresh "
          f"renderer in a fresh process (upload, program or shader build with the disk caches PoCL and Mesa "
          f"keep, tables, gradients); ratios: VTK's steady frame / volcast OpenCL's (above 1: volcast is faster).")
    print("# RMSE on RGB in [0, 1] against volcast scalar in double at step 1/8 voxel, early termination 1, "
          "exact control points (--transfer-table 0); VTK reads back 8 bits: '8-bit floor' is volcast's own image "
          "rounded to 8 bits. Shaded rows (*): VTK's lighting model differs from volcast's (vtk_compare.py's "
          "docstring), so their VTK errors measure that difference, not accuracy; only unshaded rows compare images.")
    conv = [r for r in results if r["rmse_ref_quarter"] is not None]
    if conv:
        print("# reference convergence (its step-1/4 image's RMSE against it): " +
              ", ".join(f"{r['row']} {r['size']}: {r['rmse_ref_quarter']:.5f}" for r in conv))
    print()
    print("| row | size | volcast OpenCL ms | first ms | volcast scalar ms | VTK fixed ms | first ms | VTK GPU ms | "
          "first ms | fixed / volcast | GPU / volcast | RMSE volcast OpenCL | RMSE scalar | RMSE VTK fixed | "
          "RMSE VTK GPU | 8-bit floor |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        star = " *" if r["shaded"] else ""
        print(f"| {r['row']} | {r['size']} | {r['opencl_ms']:.1f} | {_fmt(r['opencl_first_ms'], '.0f')} | "
              f"{r['scalar_ms']:.1f} | {_fmt(r['fixed_ms'], '.1f')} | {_fmt(r['fixed_first_ms'], '.0f')} | "
              f"{_fmt(r['gpu_ms'], '.1f')} | {_fmt(r['gpu_first_ms'], '.0f')} | {_fmt(r['fixed_ratio'], '.2f')} | "
              f"{_fmt(r['gpu_ratio'], '.2f')} | {r['rmse_opencl']:.5f} | {r['rmse_scalar']:.5f} | "
              f"{_fmt(r['fixed_rmse'], '.5f')}{star if r['fixed_rmse'] is not None else ''} | "
              f"{_fmt(r['gpu_rmse'], '.5f')}{star if r['gpu_rmse'] is not None else ''} | {r['rmse_8bit']:.5f} |")
    csv_path = args.csv or os.path.join(work, "vtk_compare.csv")
    with open(csv_path + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([name for _, name, _ in CSV_FIELDS])
        for r in results:
            w.writerow(["" if r.get(k) is None else (format(r[k], spec) if spec else r[k]) for k, _, spec in CSV_FIELDS])
    os.replace(csv_path + ".tmp", csv_path)
    png_path = args.png or os.path.join(work, "vtk_compare.png")
    write_chart(results, png_path, args.threads)
    print(f"\nwrote {csv_path} and {png_path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("vtk")
    v.add_argument("scene")
    v.add_argument("mapper", choices=["fixed", "gpu"])
    v.add_argument("out")
    v.add_argument("--size", type=int)
    v.add_argument("--runs", type=int, default=10)
    v.add_argument("--warmup", type=int, default=3)
    v.add_argument("--threads", type=int, default=2)
    for name in ("run", "report"):
        p = sub.add_parser(name)
        p.add_argument("work")
        p.add_argument("--rows")
        p.add_argument("--sizes", default="512,1024")
        p.add_argument("--threads", type=int, default=2, help="the CPU threads every renderer was given")
        p.add_argument("--csv")
        p.add_argument("--png")
        if name == "run":
            p.add_argument("--build", required=True)
            p.add_argument("--runs", type=int, default=10)
            p.add_argument("--rounds", type=int, default=1,
                           help="alternating rounds of volcast OpenCL and VTK fixed-point steady frames")
            p.add_argument("--no-convergence", dest="convergence", action="store_false",
                           help="skip the step-1/4 reference at the first size")
    a = ap.parse_args()
    {"vtk": render_vtk, "run": run, "report": report}[a.cmd](a)


if __name__ == "__main__":
    main()
