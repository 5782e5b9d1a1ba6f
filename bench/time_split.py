#!/usr/bin/python3
"""Where volcast's frame time goes, row by row of the VTK comparison (docs/performance.md).

Usage: bench/time_split.py BUILD_DIR/vtk_compare [--sizes 512,1024] [--ghz F] [--cores N]

Reads each ROW/SIZE/timing.txt that bench/run_vtk_compare.sh left (volcast_bench_render's
output for the row's scene) and prints, for volcast OpenCL: the kernel's ms and the host's
(frame minus kernel: tables, skipping flags, buffers, read-back), the effective samples
(box chord / step over the pixels), the share the kernel took (skipping leaves the rest),
the kernel's ns per taken sample on one core, and how far that is from a load-bound limit:
a trilinear sample of the packet kernel reads its 8 voxels as 4 x-neighbour pairs and 2
transfer-table rows (6 loads; shaded, 8 more rows of precomputed gradients: 14), and a core
issues at most 2 loads per cycle, so a sample costs at least 3 (7) cycles at --ghz (default:
this machine's clock from /proc/cpuinfo).
"""
import argparse
import glob
import os
import re


def clock_ghz():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("cpu MHz"):
                    return float(line.split(":")[1]) / 1000
    except OSError:
        pass
    return 2.5


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("work")
    ap.add_argument("--ghz", type=float, default=None)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--sizes", default="512,1024")
    a = ap.parse_args()
    ghz = a.ghz or clock_ghz()
    rows = []
    for path in sorted(glob.glob(os.path.join(a.work, "*", "*", "timing.txt"))):
        row, size = path.split(os.sep)[-3], path.split(os.sep)[-2]
        if size not in a.sizes.split(","):
            continue
        with open(path) as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 8 and parts[0].endswith("/opencl"):
                    ms, kernel, msps, taken = float(parts[2]), float(parts[3]), float(parts[5]), float(parts[6])
                    effective = msps * ms / 1000  # millions
                    samples = effective * taken
                    ns = kernel * 1e6 * a.cores / (samples * 1e6)
                    loads = 14 if row.endswith("-shaded") else 6
                    bound = loads / 2 / ghz
                    rows.append((row, int(size), kernel, ms - kernel, effective, taken, ns, bound))
    # The comparison's row order: each scan unshaded, then shaded
    rows.sort(key=lambda r: (r[0].replace("-shaded", ""), r[0].endswith("-shaded"), r[1]))
    print(f"| row | size | kernel ms | host ms | effective M samples | taken | ns per taken sample (1 core) "
          f"| load-bound ns ({ghz:.2f} GHz) | x the bound |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for row, size, kernel, host, eff, taken, ns, bound in rows:
        print(f"| {row} | {size} | {kernel:.1f} | {host:.1f} | {eff:.1f} | {taken:.3f} | {ns:.1f} | {bound:.2f} "
              f"| {ns / bound:.1f} |")


if __name__ == "__main__":
    main()
