#!/usr/bin/env bash
# Bricked against whole frames on one device (docs/model.md section 15, docs/scaling.md):
# steady frames of bench/vtk_scenes.py rows rendered whole (the packet kernel, and one ray per
# work-item as the bricks run) and brick by brick under render.max_device_bytes caps of 1/4
# and 1/32 of the volume's device bytes, each bricked image compared with the whole one
# (volcast diff: it must be 0). Prints a Markdown table.
#
# Usage: bench/run_bricks.sh BUILD_DIR [--size S] [--runs R] [--rows LIST]
#   --size  square image size (default 512)
#   --runs  timed frames, median reported (default 5, after 3 warm-up frames)
#   --rows  bench/vtk_scenes.py rows (default mri-brain,mri-brain-shaded,ct-bone)
set -euo pipefail

usage() { sed -n 8,11p "$0" | sed 's/^# \{0,1\}//'; exit 1; }
[[ $# -ge 1 ]] || usage
build=$(realpath -m "$1"); shift
root=$(cd "$(dirname "$0")/.." && pwd)
size=512 runs=5 rows=mri-brain,mri-brain-shaded,ct-bone
while [[ $# -gt 0 ]]; do
  case "$1" in
    --size) size=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    *) usage ;;
  esac
done
py=/usr/bin/python3
work=$build/bricks_bench
mkdir -p "$work"
"$root/bench/apt_install.sh" python3-numpy mricron-data invesalius-examples
[[ -f $build/CMakeCache.txt ]] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$build" -j"${JOBS:-2}" --target volcast volcast_bench_render >&2
"$py" "$root/bench/vtk_scenes.py" make "$work" --rows "$rows" --threads 2 >&2
volcast=$build/apps/volcast

echo "run_bricks: $(nproc) cores, ${size}x$size, steady frames: median of $runs after 3 warm-up" >&2
echo "| row | voxels on the device | configuration | bricks | ms/frame | kernel ms | vs whole, one ray a work-item | image vs whole |"
echo "|---|---:|---|---|---:|---:|---:|---|"
IFS=, read -ra row_list <<<"$rows"
for row in "${row_list[@]}"; do
  scene=$work/$row.json
  # The voxels' device bytes (uint8 1, int16 2, ...; under a cap, shaded rows' automatic
  # gradients go on the fly, docs/model.md section 7, so they add nothing)
  bytes=$("$py" -c "
import json, sys
s = json.load(open(sys.argv[1]))
v = s['volume']; n = v['dims'][0] * v['dims'][1] * v['dims'][2]
print(n * {'uint8': 1, 'uint16': 2, 'int16': 2, 'float32': 4}[v.get('dtype', 'uint8')])" "$scene")
  quarter=$((bytes / 4)) small=$((bytes / 32))
  out=$("$build/bench/volcast_bench_render" --scene "$scene" --sizes "$size" --runs "$runs" \
    --backends "opencl,opencl-nopackets,opencl-bricks=$quarter,opencl-bricks=$small")
  echo "$out" >&2
  base=$(echo "$out" | awk '/opencl-nopackets/ {print $3}')
  # Each bricked image against the whole one, bit for bit
  "$volcast" render "$scene" --size "${size}x$size" -q -o "$work/$row-whole.exr"
  for cap in $quarter $small; do
    "$volcast" render "$scene" --size "${size}x$size" -q --max-device-bytes "$cap" -o "$work/$row-$cap.exr"
  done
  diff_of() { "$volcast" diff "$work/$row-whole.exr" "$work/$row-$1.exr" | awk '/max_abs/ {print "max abs " $2}'; }
  echo "$out" | awk -v row="$row" -v bytes="$bytes" -v base="$base" -v q="$quarter" -v s="$small" \
    -v dq="$(diff_of "$quarter")" -v ds="$(diff_of "$small")" '
    $1 ~ /\/opencl/ {
      name = $1; split(name, part, "/"); cfg = part[3]; bricks = "1"; ms = $3; kms = $4
      if (cfg ~ /^opencl-bricks=/) { bricks = $2; gsub(/[()]/, "", bricks); ms = $4; kms = $5 }
      label = cfg == "opencl" ? "whole, packets" : cfg == "opencl-nopackets" ? "whole, one ray a work-item" : \
              cfg == "opencl-bricks=" q ? "max_device_bytes " q : "max_device_bytes " s
      d = cfg == "opencl-bricks=" q ? dq : cfg == "opencl-bricks=" s ? ds : "-"
      printf "| %s | %.1f MB | %s | %s | %.1f | %.1f | %.2fx | %s |\n", row, bytes / 1e6, label, bricks, ms, kms, ms / base, d
    }'
done
