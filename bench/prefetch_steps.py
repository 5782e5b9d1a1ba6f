#!/usr/bin/python3
"""A time series' new step made ahead (Renderer.prefetch) against the same step unprepared and a
steady frame, without a frame beside the prefetch (what a device that is not the host's CPU
gets: the host is idle while it renders). The scenes are bench/time_steps.py's (8 MRI steps,
512^2, shaded by one directional light and unshaded), written by it into WORK.

Usage: bench/prefetch_steps.py BUILD_DIR WORK_DIR [--rounds R]
Prints a markdown table of medians over steps 1..3 and R rounds, seconds.
"""
import argparse
import os
import statistics
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("work_dir")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(os.path.abspath(args.build_dir), "python"))
    import volcast

    print("| scene | new step, unprepared (s) | prefetch (s) | new step after the prefetch (s) | steady frame (s) |")
    print("|---|---|---|---|---|")
    for name in ("shaded", "unshaded"):
        cold, made, warm, steady = [], [], [], []
        scene = volcast.load_scene(os.path.join(args.work_dir, f"{name}.json"))
        r = volcast.Renderer("opencl")
        r.render(scene)
        for _ in range(args.rounds):
            for t in (1, 2, 3):
                scene.time = t
                t0 = time.monotonic()
                r.render(scene)
                cold.append(time.monotonic() - t0)
                scene.time = 0
                r.render(scene)
                scene.time = t
                t0 = time.monotonic()
                r.prefetch(scene)
                t1 = time.monotonic()
                r.render(scene)
                t2 = time.monotonic()
                r.render(scene)
                t3 = time.monotonic()
                made.append(t1 - t0), warm.append(t2 - t1), steady.append(t3 - t2)
                scene.time = 0
                r.render(scene)
        m = statistics.median
        print(f"| {name} | {m(cold):.3f} | {m(made):.3f} | {m(warm):.3f} | {m(steady):.3f} |")


if __name__ == "__main__":
    main()
