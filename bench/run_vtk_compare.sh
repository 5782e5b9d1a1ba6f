#!/usr/bin/env bash
# volcast against VTK's two volume mappers on one machine, row by row (bench/vtk_scenes.py):
# the paper label volume, the paper volume through control points with trilinear
# interpolation, a head CT in Hounsfield units (bone; skin over bone), a human T1 MRI and a
# macaque T1 MRI (float32), the scans unshaded and shaded, each at every --sizes. Same
# voxels, transfer function, camera and step for every renderer; steady-frame and first-frame
# ms, the VTK / volcast ratios, and the error of each image against a converged volcast
# reference (scalar, double, step 1/8 voxel, exact control points).
#
# Usage: bench/run_vtk_compare.sh BUILD_DIR [--runs N] [--rounds N] [--threads N] [--sizes LIST]
#                                 [--rows PATTERNS] [--results DIR] [--no-convergence]
#   BUILD_DIR  a volcast CMake build directory (configured as Release if it is empty)
#   --runs     timed frames per renderer after 3 warm-up frames, median reported (default 10)
#   --rounds   alternating rounds of volcast OpenCL and VTK fixed-point per row, each in a fresh
#              process; their steady frame is the median of the rounds' medians (default 1)
#   --threads  CPU threads for every renderer (default 2): PoCL (POCL_CPU_MAX_CU_NUM,
#              POCL_MAX_PTHREAD_COUNT), the scalar renderer (render.threads), the fixed-point
#              mapper (SetNumberOfThreads) and Mesa llvmpipe under the GPU mapper (LP_NUM_THREADS)
#   --sizes    square image sizes, comma-separated (default 512,1024)
#   --rows     rows by name or shell pattern, comma-separated (default all; list them with
#              /usr/bin/python3 bench/vtk_scenes.py list), e.g. --rows 'paper-*,ct-bone'
#   --results  where the CSV and the chart go (default bench/results)
#   --no-convergence  skip the reference's step-1/4 check image at the first size
# Installs python3-vtk9, python3-numpy, python3-matplotlib, xvfb, xauth, libgl1-mesa-dri and
# the data packages the rows read (invesalius-examples, mricron-data) with apt-get when
# missing (bench-only dependencies). Prints a Markdown table on stdout and writes
# RESULTS/vtk_compare.csv and RESULTS/vtk_compare.png (VTK / volcast steady-frame ratios);
# images, timings and logs stay in BUILD_DIR/vtk_compare/ROW/SIZE/.
set -euo pipefail

usage() { sed -n 10,28p "$0" | sed 's/^# \{0,1\}//'; exit 1; }
[[ $# -ge 1 ]] || usage
build=$(realpath -m "$1"); shift
root=$(cd "$(dirname "$0")/.." && pwd)
runs=10 rounds=1 threads=2 sizes=512,1024 rows="" results=$root/bench/results convergence=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --sizes) sizes=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    --results) results=$(realpath -m "$2"); shift 2 ;;
    --no-convergence) convergence=(--no-convergence); shift ;;
    *) usage ;;
  esac
done
py=/usr/bin/python3  # Debian's python: the one python3-vtk9 installs into
work=$build/vtk_compare
mkdir -p "$work" "$results"

# Bench-only Debian packages, and those holding the selected rows' volumes
"$root/bench/apt_install.sh" python3-vtk9 python3-numpy python3-matplotlib xvfb xauth libgl1-mesa-dri
row_list=$("$py" "$root/bench/vtk_scenes.py" list ${rows:+--rows "$rows"})
packages=$(cut -f2 <<<"$row_list" | { grep -v '^-$' || true; } | sort -u | tr '\n' ' ')
# shellcheck disable=SC2086 # the list splits into package names
[[ -z $packages ]] || "$root/bench/apt_install.sh" $packages
# Images that exclude /usr/share/doc from installs (dpkg path-exclude) lose invesalius-examples'
# only file: unpack the package there instead
cranium=/usr/share/doc/invesalius-examples/examples/Cranium.inv3
if [[ " $packages " == *" invesalius-examples "* && ! -f $cranium ]]; then
  echo "run_vtk_compare: $cranium excluded from the install; unpacking the package into $work/deb" >&2
  mkdir -p "$work/deb"
  (cd "$work/deb" && apt-get download invesalius-examples >&2 && dpkg -x invesalius-examples_*.deb root)
  export VOLCAST_CRANIUM=$work/deb/root$cranium
fi

# The three volcast tools
[[ -f $build/CMakeCache.txt ]] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$build" -j"${JOBS:-2}" --target volcast volcast_bench_render volcast_export_volume >&2

# The paper volume as raw bytes and a scene JSON reading them, then every row's scene: all
# renderers read these voxels
"$build/bench/volcast_export_volume" "$work" >&2
"$py" "$root/bench/vtk_scenes.py" make "$work" ${rows:+--rows "$rows"} --threads "$threads" >&2

# Same CPU threads for PoCL and llvmpipe as for the others
export POCL_CPU_MAX_CU_NUM=$threads POCL_MAX_PTHREAD_COUNT=$threads
export LP_NUM_THREADS=$threads LIBGL_ALWAYS_SOFTWARE=1 GALLIUM_DRIVER=llvmpipe

echo "run_vtk_compare: $(wc -l <<<"$row_list") rows x sizes $sizes, --runs $runs, --rounds $rounds, --threads $threads" >&2
# One virtual X server for every VTK process (offscreen rendering on Mesa's llvmpipe)
xvfb-run -a -s "-screen 0 1280x1024x24" \
  "$py" "$root/bench/vtk_compare.py" run "$work" --build "$build" ${rows:+--rows "$rows"} --sizes "$sizes" \
  --runs "$runs" --rounds "$rounds" --threads "$threads" "${convergence[@]}" \
  --csv "$results/vtk_compare.csv" --png "$results/vtk_compare.png"
