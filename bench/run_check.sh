#!/bin/sh
# `volcast check -v` on PoCL's pthread and basic devices, with the machine named, into a
# results file: every portability case's error beside its limit, on both kernel drivers
# (docs/performance.md, "Device portability"; the cases' recorded measurements in
# engine/src/check/cases.cpp come from such a run).
#
# Usage: bench/run_check.sh [BUILD_DIR] [OUT]   (default build, bench/results/check-pocl.txt)
set -eu
build=${1:-build}
out=${2:-bench/results/check-pocl.txt}
tmp=$out.tmp
{
  echo "# volcast check -v, POCL_DEVICES='pthread basic', $(date -u +%Y-%m-%d) at $(git rev-parse --short HEAD 2>/dev/null || echo '?')"
  echo "# CPU: $(lscpu | sed -n 's/^Model name: *//p')"
  echo "# flags: $(lscpu | sed -n 's/^Flags: *//p' | tr ' ' '\n' | grep -E '^(avx|avx2|avx512f|fma)$' | tr '\n' ' ')"
  echo "# PoCL: $(dpkg-query -W -f='${Version}' pocl-opencl-icd 2>/dev/null || echo '?')"
  status=0
  POCL_DEVICES="pthread basic" "$build/apps/volcast" check -v || status=$?
  echo "# exit status $status"
} > "$tmp" 2>&1
mv "$tmp" "$out"
tail -3 "$out"
