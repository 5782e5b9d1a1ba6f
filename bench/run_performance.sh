#!/bin/sh
# Every measurement of docs/performance.md in one command, one after the other (the machine
# should be otherwise idle): volcast against VTK's two mappers, the frame times of the
# paper scene and of the real scan, the cost of each feature, the scaling curves, and the
# per-frame cost for a host application with one renderer (docs/api.md).
#
# Usage: bench/run_performance.sh [BUILD_DIR]     (output: bench/results/performance.txt)
set -eu
cd "$(dirname "$0")/.."
build=${1:-build}
out=bench/results/performance.txt
cmake --build "$build" -j"${JOBS:-2}" --target volcast volcast_bench_render volcast_bench_features \
  volcast_bench_scaling volcast_export_volume volcast_bench_frames >&2
mkdir -p bench/results
{
  echo "# bench/run_performance.sh $build: $(nproc) cores of $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1), $(date -u +%Y-%m-%dT%H:%MZ)"
  echo
  echo "## volcast against VTK (bench/run_vtk_compare.sh)"
  bench/run_vtk_compare.sh "$build" 2>/dev/null
  echo
  echo "## Where volcast's time goes (bench/time_split.py)"
  /usr/bin/python3 bench/time_split.py "$build/vtk_compare"
  echo
  echo "## The transfer table and precomputed gradients on the scans (bench/run_knob_diffs.sh)"
  bench/run_knob_diffs.sh "$build"
  echo
  echo "## Frame times (volcast_bench_render)"
  "$build/bench/volcast_bench_render" --sizes 512,1024
  bench/fetch_scan.sh "$build" >&2
  "$build/bench/volcast_bench_render" --sizes 512,1024 --backends scalar,opencl,opencl-noskip,opencl-nopackets,opencl-exact --scene "$build/scan/ch2bet.json"
  echo
  echo "## The cost of each feature (volcast_bench_features)"
  "$build/bench/volcast_bench_features" --runs 5 --scalar
  echo
  echo "## Scaling (bench/run_scaling.sh)"
  bench/run_scaling.sh "$build" --runs 5
  echo
  echo "## Frames with one renderer (volcast_bench_frames, docs/api.md)"
  "$build/bench/volcast_bench_frames" --size 512
  "$build/bench/volcast_bench_frames" --size 256
  "$build/bench/volcast_bench_frames" --size 512 --volume 128 --frames 6 --backend scalar
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "run_performance: wrote $out" >&2
