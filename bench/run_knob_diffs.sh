#!/usr/bin/env bash
# Image differences of issue 13's two model knobs on the VTK comparison's scenes
# (docs/accuracy.md): the transfer table (default 4096 nodes) against the exact control
# points (render.transfer_table 0) on the unshaded rows, and precomputed gradients against
# on-the-fly ones on the shaded rows; volcast OpenCL (the default device) at 512^2.
#
# Usage: bench/run_knob_diffs.sh BUILD_DIR   (the scenes: BUILD_DIR/vtk_compare/*.json, made by
#        bench/run_vtk_compare.sh BUILD_DIR; images in BUILD_DIR/knob_diffs/)
set -euo pipefail
build=$(realpath -m "${1:?usage: bench/run_knob_diffs.sh BUILD_DIR}")
volcast=$build/apps/volcast
scenes=$build/vtk_compare
out=$build/knob_diffs
mkdir -p "$out"
[[ -x $volcast ]] || { echo "run_knob_diffs: $volcast not found: build it first" >&2; exit 1; }
diff_row() {  # ROW KNOB_A KNOB_B FLAGS_A FLAGS_B
  local row=$1
  # shellcheck disable=SC2086 # the flags split into arguments
  "$volcast" render "$scenes/$row.json" --size 512x512 --quiet -o "$out/$row-a.exr" $4
  # shellcheck disable=SC2086
  "$volcast" render "$scenes/$row.json" --size 512x512 --quiet -o "$out/$row-b.exr" $5
  local d
  d=$("$volcast" diff "$out/$row-a.exr" "$out/$row-b.exr" | awk '{printf "%s ", $2}')
  read -r max rmse _ <<<"$d"
  echo "| $row | $2 against $3 | $max | $rmse |"
}
echo "| row | images | max abs | RMSE |"
echo "|---|---|---:|---:|"
for row in paper-points ct-bone ct-skin mri-brain mri-macaque; do
  [[ -f $scenes/$row.json ]] && diff_row "$row" "table (4096 nodes)" "exact" "" "--transfer-table 0"
done
for row in ct-bone-shaded ct-skin-shaded mri-brain-shaded mri-macaque-shaded; do
  [[ -f $scenes/$row.json ]] && diff_row "$row" "precomputed gradients" "on-the-fly" "--gradients precomputed" "--gradients on-the-fly"
done
