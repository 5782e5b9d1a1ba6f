#!/usr/bin/python3
"""The rows of the volcast-vs-VTK comparison (bench/run_vtk_compare.sh): one volcast scene per
row, each a raw volume plus a scene JSON that both volcast and bench/vtk_compare.py read.

Usage:
  vtk_scenes.py list [--rows PATTERNS]
      Prints the selected rows, one per line: name, Debian package, description.
  vtk_scenes.py make DIR [--rows PATTERNS] [--threads N]
      Writes DIR/ROW.json (and the raw volumes they read, DIR/*.raw) for the selected rows.
      The paper rows need DIR/paper256.raw and DIR/paper256.json from
      build/bench/volcast_export_volume DIR; the scans read the Debian packages' files
      (installed by the caller: bench/apt_install.sh PACKAGE).

--rows is a comma-separated list of row names or shell patterns (`ct-*`, `*-shaded`,
`paper-labels,mri-brain`); default all. --threads goes to render.threads (the scalar
renderer's worker threads; PoCL takes POCL_CPU_MAX_CU_NUM from the environment).

The volumes (all Debian 12 "bookworm" main):
  paper        the paper's label volume, 256^3 uint8 (volcast_export_volume: the built-in generator)
  ct           invesalius-examples: /usr/share/doc/invesalius-examples/examples/Cranium.inv3, an
               InVesalius 3 project (a gzipped tar: main.plist + matrix.dat, the voxels as a C-order
               int16 (z, y, x) array) of a head CT ("ProMED CT 0051"), 256 x 256 x 108 int16 in
               Hounsfield units (-1024 to 2986), spacing 0.957 x 0.957 x 1.5 mm
  mri-brain    mricron-data: /usr/share/mricron/templates/ch2bet.nii.gz, the Colin27 ("ch2") T1
               MRI template with the skull removed, 181 x 217 x 181 uint8 (0-133), 1 mm
  mri-macaque  mricron-data: /usr/share/mricron/templates/inia19-t1-brain.nii.gz, the INIA19
               rhesus macaque T1 MRI template, brain only, 168 x 206 x 128 float32 (0-383), 0.5 mm

Every row has an explicit perspective camera (30 degrees, square; the image size is set per
run), step one voxel of the finest spacing, early termination 0.99 (VTK's mappers stop at
about the same opacity), no background (premultiplied RGB over black, as VTK's black
background). Shaded rows (`-shaded`) add one directional light along the view direction
(a headlight, VTK's default light) and volcast's Blinn-Phong material with VTK's default
coefficients' roles: ka 0.2, kd 0.7, ks 0.3, shininess 32 (bench/vtk_compare.py gives VTK the
same numbers; the comments there list where the two lighting models still differ).
"""
import argparse
import fnmatch
import json
import math
import os
import plistlib
import sys
import tarfile

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in bench/
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import nifti_to_raw  # noqa: E402  (bench/nifti_to_raw.py: the NIfTI-1 header parser)

# (VOLCAST_CRANIUM: where run_vtk_compare.sh unpacked the package when dpkg excludes /usr/share/doc)
CRANIUM = os.environ.get("VOLCAST_CRANIUM", "/usr/share/doc/invesalius-examples/examples/Cranium.inv3")
CH2BET = "/usr/share/mricron/templates/ch2bet.nii.gz"
INIA19 = "/usr/share/mricron/templates/inia19-t1-brain.nii.gz"

# The paper rows' second transfer function: the label values as control points, so the
# trilinear blend between labels shows (white 0.006, red 0.04, yellow 0.3 as in the paper)
PAPER_POINTS = {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 0.006], [2, 1, 0, 0, 0.04], [3, 1, 1, 0, 0.3]]}

# CT in Hounsfield units. Bone: transparent below 150 HU, cortical bone (700 HU and up) nearly
# opaque ivory; what a user picks to see the skull.
CT_BONE = {"points": [[-1024, 0, 0, 0, 0], [150, 0.9, 0.8, 0.65, 0], [400, 0.95, 0.88, 0.75, 0.25],
                      [700, 1, 0.96, 0.88, 0.7], [3071, 1, 1, 0.95, 0.8]], "opacity_unit_distance": 1}
# Skin over bone: a translucent shell where air (-1000) meets soft tissue (0 to 80): the band
# -700 to -50 HU, which the trilinear field crosses at the skin (and at the sinuses' walls);
# soft tissue clear, bone as above but lighter, so the skull shows through the skin
CT_SKIN = {"points": [[-1024, 0, 0, 0, 0], [-700, 0.95, 0.7, 0.55, 0], [-450, 0.95, 0.7, 0.55, 0.15],
                      [-200, 0.95, 0.7, 0.55, 0.15], [-50, 0.95, 0.7, 0.55, 0], [200, 1, 1, 0.9, 0],
                      [500, 1, 0.97, 0.9, 0.45], [3071, 1, 1, 0.95, 0.7]], "opacity_unit_distance": 1}
# T1 brain (values as bench/fetch_scan.sh): clear below the cerebrospinal fluid (< 60), grey
# matter (70-95) translucent pink, white matter (100-120) denser cream
MRI_BRAIN = {"points": [[0, 0, 0, 0, 0], [60, 0.6, 0.3, 0.3, 0], [80, 0.9, 0.45, 0.4, 0.06],
                        [95, 0.9, 0.6, 0.5, 0.02], [110, 1, 1, 0.9, 0.2], [255, 1, 1, 0.9, 0.2]],
             "opacity_unit_distance": 1}
# The macaque template's intensities (float): grey matter about 70-90, white matter 95-118;
# the opacity unit is its 0.5 mm voxel, so a voxel is as dense as a human template's 1 mm one
MRI_MACAQUE = {"points": [[0, 0, 0, 0, 0], [45, 0.6, 0.3, 0.3, 0], [75, 0.9, 0.45, 0.4, 0.06],
                          [90, 0.9, 0.6, 0.5, 0.02], [105, 1, 1, 0.9, 0.2], [384, 1, 1, 0.9, 0.2]],
               "opacity_unit_distance": 0.5}

# name: (source, package, transfer (None: the paper's labels), interpolation, shaded,
#        view direction from the centre, up, distance factor, description)
# Views: the NIfTI templates are RAS (x right, y anterior, z superior): seen from the right,
# in front and above. The CT's index frame: z the slice axis (superior up), y the image rows
# (the head holder behind the skull at low y, the face at high y), x the columns; seen from
# the front, off to one side and slightly above.
_ROWS = [
    ("paper-labels", "paper", None, None, "nearest", False, None, None, None,
     "paper label volume 256^3 uint8, labels, nearest, unshaded (the existing comparison)"),
    ("paper-points", "paper", None, PAPER_POINTS, "trilinear", False, None, None, None,
     "paper volume 256^3 uint8, 4 control points, trilinear, unshaded"),
]
_SCANS = [
    ("ct-bone", "ct", "invesalius-examples", CT_BONE, (0.5, 1.0, 0.3), "head CT 256x256x108 int16 HU, bone"),
    ("ct-skin", "ct", "invesalius-examples", CT_SKIN, (0.5, 1.0, 0.3),
     "head CT 256x256x108 int16 HU, skin over bone"),
    ("mri-brain", "mri-brain", "mricron-data", MRI_BRAIN, (1.0, 0.75, 0.6),
     "T1 MRI ch2bet 181x217x181 uint8, brain tissue"),
    ("mri-macaque", "mri-macaque", "mricron-data", MRI_MACAQUE, (1.0, 0.75, 0.6),
     "macaque T1 MRI inia19 168x206x128 float32, brain tissue"),
]
for _name, _src, _pkg, _tf, _view, _txt in _SCANS:
    for _shaded in (False, True):
        _ROWS.append((_name + ("-shaded" if _shaded else ""), _src, _pkg, _tf, "trilinear", _shaded, _view,
                      (0, 0, 1), 0.75, _txt + ", trilinear, " + ("shaded (headlight)" if _shaded else "unshaded")))
ROWS = {}
for _r in _ROWS:
    ROWS[_r[0]] = {"name": _r[0], "source": _r[1], "package": _r[2], "transfer": _r[3], "interpolation": _r[4],
                   "shaded": _r[5], "view": _r[6], "up": _r[7], "distance": _r[8], "description": _r[9]}


def select(patterns):
    """The rows whose names match any of the comma-separated patterns, in table order."""
    if not patterns:
        return list(ROWS)
    pats = [p.strip() for p in patterns.split(",") if p.strip()]
    for p in pats:
        if not any(fnmatch.fnmatchcase(n, p) for n in ROWS):
            raise SystemExit(f"vtk_scenes: --rows: '{p}' matches no row (rows: {', '.join(ROWS)})")
    return [n for n in ROWS if any(fnmatch.fnmatchcase(n, p) for p in pats)]


# ---------------------------------------------------------------------------------------
# Sources: each returns (voxels as a little-endian numpy array in x-fastest order, dims,
# dtype name, spacing, origin)
# ---------------------------------------------------------------------------------------

def read_inv3(path):
    """An InVesalius 3 project: main.plist names matrix.dat, its dtype and its shape
    (z, y, x), and the spacing (x, y, z); matrix.dat is the raw C-order array (numpy memmap)."""
    with tarfile.open(path, "r:gz") as tar:
        members = {os.path.basename(m.name): m for m in tar.getmembers() if m.isfile()}
        if "main.plist" not in members:
            raise SystemExit(f"vtk_scenes: {path}: no main.plist: not an InVesalius 3 project")
        main = plistlib.loads(tar.extractfile(members["main.plist"]).read())
        matrix = main["matrix"]
        nz, ny, nx = (int(v) for v in matrix["shape"])
        dtype = np.dtype(matrix["dtype"]).newbyteorder("<")  # written on x86 by numpy: little endian
        data = tar.extractfile(members[matrix["filename"]]).read()
    voxels = np.frombuffer(data, dtype=dtype)
    if voxels.size != nx * ny * nz:
        raise SystemExit(f"vtk_scenes: {path}: {voxels.size} voxels in {matrix['filename']}, expected {nx * ny * nz}")
    names = {np.dtype("<i2"): "int16", np.dtype("<u2"): "uint16", np.dtype("u1"): "uint8", np.dtype("<f4"): "float32"}
    if dtype not in names:
        raise SystemExit(f"vtk_scenes: {path}: matrix dtype {dtype} not handled")
    return voxels, [nx, ny, nz], names[dtype], [float(s) for s in main["spacing"]], [0.0, 0.0, 0.0]


def read_nifti(path):
    nii = nifti_to_raw.read_nifti(path)
    if nii["dtype"] is None or nii["slope"] not in (0.0, 1.0) or (nii["slope"] != 0.0 and nii["inter"] != 0.0):
        raise SystemExit(f"vtk_scenes: {path}: scaled or converted NIfTI types are not used by these rows")
    np_type = {"uint8": "u1", "int16": "i2", "uint16": "u2", "float32": "f4"}[nii["dtype"]]
    voxels = np.frombuffer(nii["voxels"], dtype=nii["endian"] + np_type).astype("<" + np_type)
    return voxels, nii["dims"], nii["dtype"], nii["spacing"], nii["origin"]


def write_raw(path, voxels):
    if not os.path.exists(path) or os.path.getsize(path) != voxels.nbytes:
        with open(path + ".tmp", "wb") as f:
            f.write(voxels.tobytes())
        os.replace(path + ".tmp", path)


def camera_for(dims, spacing, origin, view, up, factor):
    """volcast's default framing (README "camera"): the eye along `view` from the box centre at
    `factor` times the distance where a 30 degree view frames the box's bounding sphere."""
    lo = np.array(origin, float)
    hi = lo + (np.array(dims, float) - 1) * np.array(spacing, float)
    center = (lo + hi) / 2
    radius = np.linalg.norm(hi - lo) / 2
    d = np.array(view, float)
    d /= np.linalg.norm(d)
    eye = center + d * factor * radius / math.sin(math.radians(15))
    return {"eye": [round(float(v), 6) for v in eye], "center": [round(float(v), 6) for v in center],
            "up": list(up), "projection": "perspective", "fov_y": 30, "width": 512, "height": 512}


def make(args):
    out = os.path.abspath(args.dir)
    os.makedirs(out, exist_ok=True)
    cache = {}
    for name in select(args.rows):
        row = ROWS[name]
        src = row["source"]
        if src == "paper":
            base_path = os.path.join(out, "paper256.json")
            if not os.path.exists(base_path):
                raise SystemExit(f"vtk_scenes: {base_path} missing: run volcast_export_volume {out} first")
            with open(base_path) as f:
                scene = json.load(f)
            if row["transfer"] is not None:
                scene["transfer"] = dict(row["transfer"], opacity_unit_distance=scene["transfer"].get(
                    "opacity_unit_distance", 1))
            scene["render"]["interpolation"] = row["interpolation"]
        else:
            if src not in cache:
                path = {"ct": CRANIUM, "mri-brain": CH2BET, "mri-macaque": INIA19}[src]
                if not os.path.exists(path):
                    raise SystemExit(f"vtk_scenes: {path} missing: apt-get install {row['package']}")
                voxels, dims, dtype, spacing, origin = read_inv3(path) if src == "ct" else read_nifti(path)
                raw = f"{src}.raw"
                write_raw(os.path.join(out, raw), voxels)
                cache[src] = ({"file": raw, "dims": dims, "dtype": dtype, "spacing": spacing, "origin": origin},
                              path, float(voxels.min()), float(voxels.max()))
                print(f"{path}: {dims[0]}x{dims[1]}x{dims[2]} {dtype}, spacing {spacing}, values "
                      f"[{voxels.min()}, {voxels.max()}] -> {os.path.join(out, raw)}", file=sys.stderr)
            vol, path, lo, hi = cache[src]
            scene = {
                "volume": dict(vol),
                "transfer": row["transfer"],
                "camera": camera_for(vol["dims"], vol["spacing"], vol["origin"], row["view"], row["up"],
                                     row["distance"]),
                "render": {"step": min(vol["spacing"]), "interpolation": row["interpolation"],
                           "early_termination": 0.99},
            }
        scene["render"]["threads"] = args.threads
        if row["shaded"]:
            cam = scene["camera"]
            direction = [c - e for c, e in zip(cam["center"], cam["eye"])]
            scene["lights"] = [{"type": "directional", "direction": direction, "intensity": 1}]
            scene["ambient"] = 1
            scene["material"] = {"model": "blinn-phong", "ka": 0.2, "kd": 0.7, "ks": 0.3, "shininess": 32}
            scene["render"]["shading"] = True
        else:
            scene["lights"] = []  # (unlit: a scene without lights gets a headlight, docs/model.md section 16)
        path = os.path.join(out, f"{name}.json")
        text = "{\n" + ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in scene.items()) + "\n}\n"
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
        print(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    ls = sub.add_parser("list")
    ls.add_argument("--rows")
    mk = sub.add_parser("make")
    mk.add_argument("dir")
    mk.add_argument("--rows")
    mk.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    if a.cmd == "list":
        for n in select(a.rows):
            r = ROWS[n]
            print(f"{n}\t{r['package'] or '-'}\t{r['description']}")
    else:
        make(a)


if __name__ == "__main__":
    main()
