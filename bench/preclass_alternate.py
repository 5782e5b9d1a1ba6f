#!/usr/bin/python3
"""Pre- against post-classification frames (docs/model.md 5(e), issue 32), alternating.

Usage:
  bench/preclass_alternate.py BUILD DIR [--rounds N] [--rows ROWS] [--size N] [--runs N]

DIR holds the VTK comparison scenes (bench/vtk_scenes.py make DIR; the paper rows need
BUILD/bench/volcast_export_volume DIR first). For each row (default
paper-labels,paper-points,ct-bone) it writes DIR/ROW.CLASSIFICATION.json for post, pre and
pre-weighted, all trilinear (post-classified labels are sampled nearest whatever the
interpolation, so paper-labels' post frame is the label scene's), then runs
BUILD/bench/volcast_bench_render --backends opencl on each, and on pre with
--backends opencl-nopackets (one ray per work-item, as pre-classification ran before issue 32),
one process per frame kind, ROUNDS times, the order rotated each round so that the load of a
shared machine falls on every kind alike. Prints each row's medians over the rounds of the steady frame (the bench's median of
--runs after 3 warm-ups, ms/frame) and of the first frame (a fresh renderer in a fresh process:
upload, program build from PoCL's disk cache, skipping flags), the ratios of those medians to
post's, and the median over the rounds of each round's ratio to post's frame of the same round
(paired: on a shared machine whose load moves between rounds, the steadier figure).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

CLASSIFICATIONS = ["post", "pre", "pre-weighted"]
# The frame kinds: (name, classification, bench backend)
KINDS = [("post", "post", "opencl"), ("pre", "pre", "opencl"), ("pre-weighted", "pre-weighted", "opencl"),
         ("pre/one-ray", "pre", "opencl-nopackets")]


def variants(dir_, row):
    """DIR/ROW.KIND.json for each kind, from DIR/ROW.json"""
    with open(os.path.join(dir_, row + ".json")) as f:
        scene = json.load(f)
    paths = {}
    for kind in CLASSIFICATIONS:
        scene["render"]["classification"] = kind
        scene["render"]["interpolation"] = "trilinear"
        path = os.path.join(dir_, f"{row}.{kind}.json")
        with open(path, "w") as f:
            json.dump(scene, f, indent=1)
        paths[kind] = path
    return paths


def frame(bench, scene, backend, size, runs):
    """(first ms, steady ms/frame, device) of one process"""
    out = subprocess.run([bench, "--scene", scene, "--sizes", str(size), "--backends", backend, "--runs", str(runs)],
                         check=True, capture_output=True, text=True).stdout
    fields = [l for l in out.splitlines() if l and not l.startswith(("#", "name"))][-1].split()
    return float(fields[1]), float(fields[2]), " ".join(fields[8:])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build")
    ap.add_argument("dir")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--rows", default="paper-labels,paper-points,ct-bone")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    bench = os.path.join(a.build, "bench", "volcast_bench_render")
    rows = a.rows.split(",")
    scenes = {row: variants(a.dir, row) for row in rows}
    names = [k[0] for k in KINDS]
    first = {(r, k): [] for r in rows for k in names}
    steady = {(r, k): [] for r in rows for k in names}
    device = ""
    for i in range(a.rounds):
        for row in rows:
            # Rotate the order: each kind runs first, second, ... in turn
            n = i % len(KINDS)
            for kind, classification, backend in KINDS[n:] + KINDS[:n]:
                f, s, device = frame(bench, scenes[row][classification], backend, a.size, a.runs)
                first[(row, kind)].append(f)
                steady[(row, kind)].append(s)
                print(f"# round {i + 1} {row} {kind}: first {f:.1f} ms, steady {s:.1f} ms", file=sys.stderr)
    print(f"# bench/preclass_alternate.py {a.build} DIR --rounds {a.rounds} --rows {a.rows} --size {a.size} "
          f"--runs {a.runs}")
    print(f"# {a.size}^2, medians over {a.rounds} rounds (order rotated each round); device: {device}")
    print("# row kind first_ms steady_ms first/post steady/post paired_first/post paired_steady/post"
          " | steady ms of every round")
    for row in rows:
        post_f, post_s = statistics.median(first[(row, "post")]), statistics.median(steady[(row, "post")])
        for kind in names:
            f, s = statistics.median(first[(row, kind)]), statistics.median(steady[(row, kind)])
            pf = statistics.median(x / y for x, y in zip(first[(row, kind)], first[(row, "post")]))
            ps = statistics.median(x / y for x, y in zip(steady[(row, kind)], steady[(row, "post")]))
            every = " ".join(f"{x:.1f}" for x in steady[(row, kind)])
            print(f"{row} {kind} {f:.1f} {s:.1f} {f / post_f:.2f} {s / post_s:.2f} {pf:.2f} {ps:.2f} | {every}")


if __name__ == "__main__":
    main()
