#!/bin/bash
# The packet kernel's instruction count per row of the VTK comparison (docs/performance.md),
# counted by callgrind: deterministic where frame times on a shared 2-core machine move by
# up to 50% between runs, so a kernel change is judged by these first and timed after.
#
# Usage: bench/kernel_instructions.sh BENCH_BINARY SCENE_DIR [SIZE] [ROW...]
#   BENCH_BINARY  a build's bench/volcast_bench_render (copy it aside to compare two builds)
#   SCENE_DIR     the scenes bench/run_vtk_compare.sh wrote (BUILD_DIR/vtk_compare)
#   SIZE          square image size (default 256: 4 frames, the 3 warm-ups and 1 timed)
#   ROW...        rows (default: every ROW.json in SCENE_DIR)
# Prints "ROW SIZE INSTRUCTIONS_M", the instructions inside the kernel's work-group function
# (vc_raycast_packets, the CPU default) summed over the 4 frames. Needs valgrind
# (bench/apt_install.sh valgrind).
set -euo pipefail
if [[ $# -lt 2 ]]; then
  sed -n '2,14p' "$0" >&2
  exit 2
fi
bench=$1 scenes=$2 size=${3:-256}
shift $(($# < 3 ? $# : 3))
command -v valgrind > /dev/null || "$(dirname "$0")/apt_install.sh" valgrind
rows=("$@")
if [[ ${#rows[@]} -eq 0 ]]; then
  for f in "$scenes"/*.json; do
    r=$(basename "$f" .json)
    [[ $r == paper256 ]] || rows+=("$r")
  done
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for r in "${rows[@]}"; do
  [[ -f $scenes/$r.json ]] || { echo "kernel_instructions: no scene $scenes/$r.json" >&2; exit 1; }
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" \
    --toggle-collect='_pocl_kernel_vc_raycast_packets_workgroup' \
    "$bench" --scene "$scenes/$r.json" --sizes "$size" --backends opencl --runs 1 > /dev/null 2> "$out/log" ||
    { cat "$out/log" >&2; exit 1; }
  n=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out/log")
  [[ -n $n && $n -gt 0 ]] || { echo "kernel_instructions: $r: no instructions counted (not the packet kernel?)" >&2; exit 1; }
  awk -v r="$r" -v s="$size" -v n="$n" 'BEGIN { printf "%s %s %.1f\n", r, s, n / 1e6 }'
done
