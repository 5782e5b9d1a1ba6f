#!/usr/bin/python3
"""A fresh renderer's first frame and the steady frame, two builds alternating (issue 33: the
first frame). Each run is a fresh process of BUILD/bench/volcast_bench_render (--runs 3) on one
scene: its first_ms (the first render of a new renderer: upload, derived data, program) and its
ms/frame (the median of 3 after 3 warm-ups). Rounds alternate the builds' order; the first
round warms the disk caches (PoCL's, volcast's program store) and is not counted.

Usage: bench/first_frames.py OLD_BUILD NEW_BUILD SCENE.json [SCENE.json ...] [--size 512] [--rounds 5]
Prints a markdown table of medians (ms) and the machine.
"""
import argparse
import os
import statistics
import subprocess


def one(build, scene, size):
    out = subprocess.run([os.path.join(build, "bench", "volcast_bench_render"), "--scene", scene, "--sizes", str(size),
                          "--backends", "opencl", "--runs", "3"], check=True, capture_output=True, text=True).stdout
    line = [l for l in out.splitlines() if "/opencl" in l][-1].split()
    return float(line[1]), float(line[2])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    got = {}
    for rnd in range(a.rounds + 1):
        for scene in a.scenes:
            order = ("old", "new") if rnd % 2 == 0 else ("new", "old")
            for who in order:
                first, steady = one(a.old if who == "old" else a.new, scene, a.size)
                if rnd > 0:
                    got.setdefault((scene, who), []).append((first, steady))
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"# {cpu}, {os.cpu_count()} CPUs; {a.size}^2; medians of {a.rounds} alternating rounds (a warm-up round "
          f"not counted); old {a.old}, new {a.new}\n")
    print("| scene | old first | new first | old / new first | old steady | new steady | old / new steady |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for scene in a.scenes:
        o, n = got[(scene, "old")], got[(scene, "new")]
        of, nf = statistics.median(x[0] for x in o), statistics.median(x[0] for x in n)
        os_, ns = statistics.median(x[1] for x in o), statistics.median(x[1] for x in n)
        print(f"| {os.path.basename(scene)[:-5]} | {of:.1f} | {nf:.1f} | {of / nf:.2f} | {os_:.1f} | {ns:.1f} | {os_ / ns:.2f} |")


if __name__ == "__main__":
    main()
