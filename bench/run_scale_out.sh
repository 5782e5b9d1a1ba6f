#!/usr/bin/env bash
# Scale-out, measured (docs/scaling.md): a batch of frames (an orbit) rendered serially by one
# `volcast render --frames`, split into --shard processes started together, and on a Dask
# LocalCluster of 1 and 2 workers (python3 -m volcast_batch); every run's frames compared with
# the serial run's (they must be equal bit for bit). Rows: the T1 MRI of bench/vtk_scenes.py
# (mricron-data's ch2bet, 181x217x181 uint8, control points, trilinear), unshaded and shaded.
# Then bricked frames on one device (bench/run_bricks.sh) and data-parallel frames over MPI
# (bench/run_mpi.sh), each its own table.
#
# Usage: bench/run_scale_out.sh BUILD_DIR [--frames N] [--size S] [--runs R] [--rows LIST]
#   --frames  frames of the orbit (default 16)
#   --size    square image size (default 512)
#   --runs    timed runs a configuration, median reported (default 3, after one warm-up)
#   --rows    bench/vtk_scenes.py rows (default mri-brain,mri-brain-shaded)
# Installs python3-distributed and mricron-data with apt-get when missing. Prints a Markdown
# table: wall seconds for the whole batch, frames per second, speed-up over serial.
set -euo pipefail

usage() { sed -n 10,16p "$0" | sed 's/^# \{0,1\}//'; exit 1; }
[[ $# -ge 1 ]] || usage
build=$(realpath -m "$1"); shift
root=$(cd "$(dirname "$0")/.." && pwd)
frames=16 size=512 runs=3 rows=mri-brain,mri-brain-shaded
while [[ $# -gt 0 ]]; do
  case "$1" in
    --frames) frames=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    *) usage ;;
  esac
done
py=/usr/bin/python3
work=$build/scale_out
mkdir -p "$work"
"$root/bench/apt_install.sh" python3-distributed python3-numpy mricron-data
[[ -f $build/CMakeCache.txt ]] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$build" -j"${JOBS:-2}" --target volcast volcast_python >&2
"$py" "$root/bench/vtk_scenes.py" make "$work" --rows "$rows" --threads 2 >&2
volcast=$build/apps/volcast
cores=$(nproc)
export PYTHONPATH=$build/python VOLCAST_CLI=$volcast

now() { date +%s.%N; }
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }

# One configuration of one row: NAME, then the command line run once per timing (a string
# for bash -c, with $OUT the output name); prints the median wall seconds
time_config() {
  local name=$1 cmd=$2 t=()
  for ((r = 0; r <= runs; ++r)); do
    rm -f "$work/$name"_*.exr
    local start end
    start=$(now)
    OUT=$work/$name.exr bash -c "$cmd" >"$work/$name.log" 2>&1 || { cat "$work/$name.log" >&2; exit 1; }
    end=$(now)
    ((r == 0)) || t+=("$(awk -v a="$start" -v b="$end" 'BEGIN {print b - a}')")
  done
  printf '%s\n' "${t[@]}" | median
}

# Every frame of NAME equal to the serial run's (max abs 0)
same_frames() {
  local name=$1 f
  for ((f = 0; f < frames; ++f)); do
    local n
    n=$(printf '%04d' "$f")
    "$volcast" diff "$work/serial_$n.exr" "$work/${name}_$n.exr" --max-abs 0 >/dev/null ||
      { echo "run_scale_out: $name frame $f differs from the serial frame" >&2; exit 1; }
  done
}

echo "run_scale_out: $(nproc) cores, orbit:$frames at ${size}x$size, median of $runs runs after a warm-up" >&2
echo "| row | configuration | wall s | frames/s | speed-up |"
echo "|---|---|---:|---:|---:|"
IFS=, read -ra row_list <<<"$rows"
for row in "${row_list[@]}"; do
  scene=$work/$row.json
  common="--frames orbit:$frames --size ${size}x$size -q"
  pocl() { echo "POCL_CPU_MAX_CU_NUM=$1 POCL_MAX_PTHREAD_COUNT=$1"; }
  serial=$(time_config serial "$(pocl "$cores") '$volcast' render '$scene' $common -o \"\$OUT\"")
  shards=$(time_config shards "for k in 0 1; do $(pocl $((cores / 2 > 0 ? cores / 2 : 1))) '$volcast' render '$scene' $common --shard \$k/2 -o \"\$OUT\" & done; wait")
  same_frames shards
  dask1=$(time_config dask1 "'$py' -m volcast_batch '$scene' --frames orbit:$frames -o \"\$OUT\" --workers 1 --threads $cores -- --size ${size}x$size -q")
  same_frames dask1
  dask2=$(time_config dask2 "'$py' -m volcast_batch '$scene' --frames orbit:$frames -o \"\$OUT\" --workers 2 --threads $((cores / 2 > 0 ? cores / 2 : 1)) -- --size ${size}x$size -q")
  same_frames dask2
  for config in "serial:one process, $cores threads:$serial" "shards:--shard 0/2 and 1/2, 2 processes of $((cores / 2)) thread(s):$shards" \
                "dask1:Dask LocalCluster, 1 worker, $cores threads:$dask1" "dask2:Dask LocalCluster, 2 workers, $((cores / 2)) thread(s) each:$dask2"; do
    IFS=: read -r _ label seconds <<<"$config"
    awk -v row="$row" -v label="$label" -v s="$seconds" -v base="$serial" -v n="$frames" \
      'BEGIN {printf "| %s | %s | %.2f | %.2f | %.2f |\n", row, label, s, n / s, base / s}'
  done
done

# Bricked against whole frames on one device (docs/scaling.md, "Bricks on one device")
echo
"$root/bench/run_bricks.sh" "$build" --size "$size" --rows "$rows"

# Data-parallel frames over MPI at 1, 2, 4 and 8 ranks (docs/scaling.md, "Data-parallel frames over MPI")
echo
"$root/bench/run_mpi.sh" "$build" --size "$size" --rows "$rows"
