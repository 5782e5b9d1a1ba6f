#!/usr/bin/python3
"""Summarises a `volcast check -v` results file (bench/run_check.sh) as the markdown table of
docs/performance.md, "Device portability": per device and kernel driver, the cases, the
largest error over its limit, the range of limit / error (errors taken as at least 6e-8 max
abs and 1e-8 RMSE, below which float output cannot measure), and the outliers used.

Usage: bench/check_summary.py [bench/results/check-pocl.txt]
"""
import re
import sys

CASE = re.compile(r"^\s+(ok  |FAIL) (\S+)( \[one ray\])?\s+max abs (\S+) \(limit (\S+?)\), rmse (\S+) \(limit (\S+?)\), "
                  r"outliers (\d+) \(limit (\d+), largest (\S+), cap (\S+?)\), depth (\S+) \(limit (\S+?), largest (\S+), "
                  r"cap (\S+?)\), depth mismatch (\S+)")
DEVICE = re.compile(r"^(PASS|FAIL) (\d+): ([^:(]+)")


def main(path):
    lines = open(path).read().splitlines()
    devices, cases, current = [], [], []
    for line in lines:
        m = CASE.match(line)
        if m:
            current.append(m)
            continue
        d = DEVICE.match(line)
        if d:
            devices.append(d)
    # The verbose lines come case by case, each device in turn; the verdicts at the end
    n = len(devices)
    print("| device | driver | cases | passed | worst error / limit | limit / error, max abs | limit / error, RMSE | outlier pixels |")
    print("|---|---|---|---|---|---|---|---|")
    for k, d in enumerate(devices):
        mine = [m for i, m in enumerate(current) if (i // 2) % n == k] if n else []
        for driver, one in (("default (packets)", False), ("one ray", True)):
            rows = [m for m in mine if bool(m.group(3)) == one]
            if not rows:
                continue
            f = lambda m, i: float(m.group(i))
            worst = max(rows, key=lambda m: max(f(m, 4) / f(m, 5), f(m, 6) / f(m, 7)))
            ratio_abs = [f(m, 5) / max(f(m, 4), 6e-8) for m in rows]
            ratio_rmse = [f(m, 7) / max(f(m, 6), 1e-8) for m in rows]
            outliers = sum(int(m.group(8)) for m in rows)
            print("| %s | %s | %d | %d | %.2f (%s) | %.1f-%.1f | %.1f-%.1f | %d |" % (
                d.group(3).strip(), driver, len(rows), sum(m.group(1) == "ok  " for m in rows),
                max(f(worst, 4) / f(worst, 5), f(worst, 6) / f(worst, 7)), worst.group(2),
                min(ratio_abs), max(ratio_abs), min(ratio_rmse), max(ratio_rmse), outliers))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench/results/check-pocl.txt")
