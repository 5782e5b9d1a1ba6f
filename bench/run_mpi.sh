#!/usr/bin/env bash
# Data-parallel frames over MPI, measured (docs/scaling.md, "Data-parallel frames over MPI"):
# `mpirun -np N volcast render` of bench/vtk_scenes.py rows at N = 1, 2, 4 and 8 ranks on this
# machine (oversubscribed where N exceeds its cores: each rank's PoCL gets cores / N threads,
# at least 1), with each phase's time as rank 0 prints it and every rank's peak memory, and the
# image against one process's (volcast diff). Prints a Markdown table.
#
# Usage: bench/run_mpi.sh BUILD_DIR [--size S] [--rows LIST] [--ranks LIST]
#   --size   square image size (default 512)
#   --rows   bench/vtk_scenes.py rows (default mri-brain,mri-brain-shaded), and ml-256: a
#            Marschner-Lobb field of 256^3 float32 voxels (64 MiB) as a raw file, where each
#            rank's share of the memory shows; ml-256-nrrd, ml-256-nii-gz and ml-256-dicom:
#            the same field as a raw NRRD, a gzip NIfTI and a DICOM series of int16 slices,
#            1000 x the value (what each format costs a rank to read)
#   --ranks  rank counts (default 1,2,4,8)
set -euo pipefail

usage() { sed -n 8,11p "$0" | sed 's/^# \{0,1\}//'; exit 1; }
[[ $# -ge 1 ]] || usage
build=$(realpath -m "$1"); shift
root=$(cd "$(dirname "$0")/.." && pwd)
size=512 rows=mri-brain,mri-brain-shaded,ml-256,ml-256-nrrd,ml-256-nii-gz,ml-256-dicom ranks=1,2,4,8
while [[ $# -gt 0 ]]; do
  case "$1" in
    --size) size=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    *) usage ;;
  esac
done
py=/usr/bin/python3
work=$build/mpi_bench
mkdir -p "$work"
"$root/bench/apt_install.sh" python3-numpy python3-pydicom mricron-data libopenmpi-dev openmpi-bin
[[ -f $build/CMakeCache.txt ]] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$build" -j"${JOBS:-2}" --target volcast >&2
vtk_rows=$(echo "$rows" | tr , '\n' | { grep -v '^ml-256' || true; } | paste -sd, -)
[[ -z $vtk_rows ]] || "$py" "$root/bench/vtk_scenes.py" make "$work" --rows "$vtk_rows" --threads 2 >&2
if [[ ,$rows, == *,ml-256* ]]; then
  echo '{"volume": {"generator": "marschner-lobb", "dims": [256, 256, 256]}}' >"$work/ml-256-gen.json"
  ml_tf='"transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]], "opacity_unit_distance": 8}'
  for f in raw:ml-256.raw nrrd:ml-256.nrrd nii-gz:ml-256.nii.gz; do
    kind=${f%%:*} file=${f#*:}
    [[ -f $work/$file ]] || "$build/apps/volcast" convert "$work/ml-256-gen.json" "$work/$file" >&2
    volume="{\"file\": \"$file\"}"
    [[ $kind == raw ]] && volume="{\"file\": \"$file\", \"dims\": [256, 256, 256], \"dtype\": \"float32\"}"
    name=ml-256; [[ $kind == raw ]] || name=ml-256-$kind
    echo "{\"volume\": $volume, $ml_tf, \"camera\": {\"width\": 512, \"height\": 512}}" >"$work/$name.json"
  done
  if [[ ! -d $work/ml-256-dicom ]]; then
    "$py" "$root/bench/raw_to_dicom.py" "$work/ml-256.raw" 256 256 256 1 1 1 "$work/ml-256-dicom.tmp" && mv "$work/ml-256-dicom.tmp" "$work/ml-256-dicom"
  fi
  dicom_tf='"transfer": {"points": [[0, 0, 0, 0, 0], [450, 0, 0, 0, 0], [600, 1, 0.6, 0.2, 0.3], [1000, 1, 1, 1, 0.7]], "opacity_unit_distance": 8}'
  echo "{\"volume\": {\"file\": \"ml-256-dicom\"}, $dicom_tf, \"camera\": {\"width\": 512, \"height\": 512}}" >"$work/ml-256-dicom.json"
fi
volcast=$build/apps/volcast
cores=$(nproc)
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
export OMPI_MCA_btl_vader_single_copy_mechanism=none
now() { date +%s.%N; }

echo "run_mpi: $cores cores, ${size}x$size, one frame a run (the second of two: the first builds the programs)" >&2
echo "| row | ranks | bricks | a rank reads | wall s | read s | render s | of which upload s | march s | composite s | gather s | finish s | write s | peak MiB a rank (max) | image vs one process |"
echo "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"
IFS=, read -ra row_list <<<"$rows"
IFS=, read -ra rank_list <<<"$ranks"
for row in "${row_list[@]}"; do
  scene=$work/$row.json
  "$volcast" render "$scene" --backend opencl --size "${size}x$size" -q -o "$work/$row-single.exr"
  for n in "${rank_list[@]}"; do
    threads=$((cores / n > 0 ? cores / n : 1))
    run() {
      "${mpi[@]}" -np "$n" -x POCL_CPU_MAX_CU_NUM="$threads" -x POCL_MAX_PTHREAD_COUNT="$threads" \
        "$volcast" render "$scene" --size "${size}x$size" -o "$work/$row-$n.exr" 2>"$work/$row-$n.log"
    }
    run  # (the programs built, the pages warm)
    start=$(now)
    run
    end=$(now)
    d=$("$volcast" diff "$work/$row-single.exr" "$work/$row-$n.exr" | awk '/max_abs/ {print "max abs " $2}')
    awk -v row="$row" -v n="$n" -v wall="$(awk -v a="$start" -v b="$end" 'BEGIN {print b - a}')" -v d="$d" '
      /mpi: .*read/ { match($0, /read [0-9.]+/); read = substr($0, RSTART + 5, RLENGTH - 5); reads = /each rank its brick/ ? "its brick" : "the whole volume" }
      /mpi: .*bricks/ {
        match($0, /bricks [0-9x]+/); bricks = substr($0, RSTART + 7, RLENGTH - 7)
        match($0, /render [0-9.]+/); render = substr($0, RSTART + 7, RLENGTH - 7)
        match($0, /upload [0-9.]+/); upload = substr($0, RSTART + 7, RLENGTH - 7)
        match($0, /march [0-9.]+/); march = substr($0, RSTART + 6, RLENGTH - 6)
        match($0, /composite [0-9.]+/); comp = substr($0, RSTART + 10, RLENGTH - 10)
        match($0, /gather [0-9.]+/); gather = substr($0, RSTART + 7, RLENGTH - 7)
        match($0, /finish [0-9.]+/); finish = substr($0, RSTART + 7, RLENGTH - 7)
        sub(/.*rank:/, ""); sub(/ MiB.*/, ""); peak = 0
        for (i = 1; i <= NF; ++i) if ($i + 0 > peak) peak = $i + 0
      }
      /mpi: write/ { match($0, /write [0-9.]+/); write = substr($0, RSTART + 6, RLENGTH - 6) }
      END { printf "| %s | %d | %s | %s | %.2f | %s | %s | %s | %s | %s | %s | %s | %s | %d | %s |\n", row, n, bricks, reads, wall, read, render, upload, march, comp, gather, finish, write, peak, d }
    ' "$work/$row-$n.log"
  done
done
