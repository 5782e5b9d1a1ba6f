#!/usr/bin/python3
"""Plots bench/results/accuracy.csv: a Pareto plot per scene (kernel time against max abs
error, log-log, one marker per knob family, the front highlighted) and a convergence plot
(error against step for left and midpoint quadrature, with the observed orders).

Usage: bench/plot_accuracy.py [CSV] [OUTDIR]   (defaults bench/results/accuracy.csv, bench/results)
Needs matplotlib (Debian: python3-matplotlib)."""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

path = sys.argv[1] if len(sys.argv) > 1 else "bench/results/accuracy.csv"
outdir = sys.argv[2] if len(sys.argv) > 2 else "bench/results"
rows = list(csv.DictReader(open(path)))
markers = {"default": "*", "step": "o", "interpolation": "s", "early_termination": "^", "quadrature": "v",
           "accumulation": "D", "kernel_math": "P", "factorial": ".", "convergence": "x"}

for scene in sorted({r["scene"] for r in rows}):
    pts = [r for r in rows if r["scene"] == scene and float(r["max_abs"]) > 0 and r["family"] != "convergence"]
    fig, ax = plt.subplots(figsize=(7, 5))
    for family in markers:
        fam = [r for r in pts if r["family"] == family]
        if fam:
            ax.scatter([float(r["kernel_ms"]) for r in fam], [float(r["max_abs"]) for r in fam],
                       marker=markers[family], label=family, s=60 if family == "default" else 30)
    # The Pareto front: no other run is both faster and more accurate
    front = sorted(pts, key=lambda r: float(r["kernel_ms"]))
    best, line = math.inf, []
    for r in front:
        if float(r["max_abs"]) < best:
            best = float(r["max_abs"])
            line.append(r)
    ax.plot([float(r["kernel_ms"]) for r in line], [float(r["max_abs"]) for r in line], "k-", lw=1, label="front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("kernel time per frame (ms)")
    ax.set_ylabel("max abs error against the reference")
    ax.set_title(f"{scene}: speed against accuracy")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, f"pareto-{scene}.png"), dpi=110)
    plt.close(fig)

conv = [r for r in rows if r["family"] == "convergence"]
for scene in sorted({r["scene"] for r in conv}):
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for q in ("left", "midpoint"):
        pts = sorted([r for r in conv if r["scene"] == scene and r["quadrature"] == q],
                     key=lambda r: float(r["step_voxels"]))
        steps = [float(r["step_voxels"]) for r in pts]
        errs = [max(float(r["rmse"]), 1e-12) for r in pts]
        if len(pts) >= 2:
            order = math.log(errs[-1] / errs[-2]) / math.log(steps[-1] / steps[-2])
            ax.plot(steps, errs, "o-", label=f"{q} (observed order {order:.2f} at the coarsest steps)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("step (voxels)")
    ax.set_ylabel("RMSE against the reference")
    ax.set_title(f"{scene}: convergence")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, f"convergence-{scene}.png"), dpi=110)
    plt.close(fig)
print("plots written to", outdir)
