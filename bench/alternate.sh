#!/bin/bash
# Two builds' kernel time on one scene, alternating: frame times of one binary on a shared
# 2-core machine move by up to 50% between runs minutes apart, so each round runs both
# binaries, each first in turn, and the medians over the rounds are compared
# (docs/performance.md).
#
# Usage: bench/alternate.sh [--frame] ROUNDS SCENE.json BENCH_A BENCH_B [SIZE]
#   --frame           compare the whole frame (ms/frame: dispatches, tables, read-back)
#                     instead of the kernels' time
#   BENCH_A, BENCH_B  two builds' bench/volcast_bench_render (copy one aside before rebuilding)
#   SIZE              square image size (default 512)
# Prints "SCENE A_ms B_ms A/B": the median kernel (or frame) ms of each (3 frames a round, the
# bench's median), and their ratio (above 1: B is faster).
set -euo pipefail
column=4
if [[ ${1:-} == --frame ]]; then
  column=3
  shift
fi
if [[ $# -lt 4 ]]; then
  sed -n '2,13p' "$0" >&2
  exit 2
fi
rounds=$1 scene=$2 a=$3 b=$4 size=${5:-512}
kernel_ms() {
  "$1" --scene "$scene" --sizes "$size" --backends opencl --runs 3 | awk -v c=$column 'END { print $c }'
}
for ((i = 0; i < rounds; ++i)); do
  # (in turn first: the first of two back-to-back processes was measured up to 12% faster)
  if ((i % 2 == 0)); then
    echo "a $(kernel_ms "$a")"
    echo "b $(kernel_ms "$b")"
  else
    echo "b $(kernel_ms "$b")"
    echo "a $(kernel_ms "$a")"
  fi
done | /usr/bin/python3 -c '
import statistics, sys
v = {"a": [], "b": []}
for line in sys.stdin:
    k, ms = line.split()
    v[k].append(float(ms))
a, b = statistics.median(v["a"]), statistics.median(v["b"])
print("%s %.1f %.1f %.3f" % (sys.argv[1], a, b, a / b))
' "$(basename "$scene" .json)"
