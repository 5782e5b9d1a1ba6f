#!/usr/bin/env bash
# The viewer's interaction latency (docs/performance.md, "volcast view"): bench/view_latency.py
# for the paper scene and a shaded MRI with its control points (bench/vtk_scenes.py's
# mri-brain-shaded), at 512x512 in Debian's chromium headless, a drag of 10 s each. Prints a
# Markdown table.
#
# Usage: bench/run_view.sh BUILD_DIR [--size S] [--drag SECONDS]
set -euo pipefail
[[ $# -ge 1 ]] || { sed -n 2,7p "$0" | sed 's/^# \{0,1\}//'; exit 1; }
build=$(realpath -m "$1"); shift
root=$(cd "$(dirname "$0")/.." && pwd)
size=512 drag=10
while [[ $# -gt 0 ]]; do
  case "$1" in
    --size) size=$2; shift 2 ;;
    --drag) drag=$2; shift 2 ;;
    *) echo "run_view: unknown argument $1" >&2; exit 1 ;;
  esac
done
py=/usr/bin/python3
"$root/bench/apt_install.sh" python3-numpy python3-aiohttp python3-pil chromium chromium-driver python3-selenium mricron-data
work=$build/view_bench
mkdir -p "$work"
"$py" "$root/bench/vtk_scenes.py" make "$work" --rows mri-brain-shaded --threads 2 >&2
export PYTHONPATH=$build/python
echo "| scene | view | device | drafts a second while dragging | input to display, median ms | 90th percentile ms | draft width, median | full frame after release, ms | release to last pass, ms | passes |"
echo "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"
"$py" "$root/bench/view_latency.py" "$build/apps/volcast" --size "$size" --drag "$drag" --label "paper scene (shadows)" 2>/dev/null
"$py" "$root/bench/view_latency.py" "$build/apps/volcast" "$work/mri-brain-shaded.json" --size "$size" --drag "$drag" --label "mri-brain-shaded" 2>/dev/null
