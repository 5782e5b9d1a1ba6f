#!/usr/bin/env bash
# Data-parallel frames over MPI (docs/scaling.md, "MPI"): `mpirun -np N volcast render` at 1,
# 2, 3 and 4 ranks (oversubscribed: this machine may have fewer cores) against the same scene
# rendered by one process, within 1e-5 on every channel with early termination off (each rank
# terminates on its own transmittance: with the default 0.99, within 1 - 0.99); the EXR's
# volcast:ranks and volcast:bricks; errors on any rank end every rank with status 1 and
# leave an existing output as it was.
#
# Usage: tests/mpi_render.sh VOLCAST WORK_DIR
set -euo pipefail
volcast=$1 work=$2
mkdir -p "$work"
cd "$work"
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
export OMPI_MCA_btl_vader_single_copy_mechanism=none  # (containers without cross-memory attach)
fail() { echo "mpi_render: $*" >&2; exit 1; }

ml='"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]}'
light='"lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}]'
declare -A scenes=(
  [shaded]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"background\": [0.1, 0.1, 0.2]}}"
  [orthographic]="{$ml, \"camera\": {\"width\": 48, \"height\": 40, \"projection\": \"orthographic\"}, \"render\": {\"step\": 0.6, \"early_termination\": 1}}"
  [inside]="{$ml, \"camera\": {\"width\": 48, \"height\": 40, \"eye\": [17, 22, 25], \"center\": [40, 0, 3], \"fov_y\": 80}, \"render\": {\"step\": 0.5, \"early_termination\": 1}}"
  [catmull-rom]="{$ml, $light, \"camera\": {\"width\": 40, \"height\": 32}, \"render\": {\"step\": 0.8, \"interpolation\": \"catmull-rom\", \"early_termination\": 1}}"
  [labels]="{\"volume\": {\"generator\": \"paper\", \"dims\": [45, 37, 41]}, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.6, \"early_termination\": 1}}"
  [terminating]="{$ml, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.6}}"
)
for name in "${!scenes[@]}"; do
  echo "${scenes[$name]}" >"$name.json"
  "$volcast" render "$name.json" --backend opencl -q -o "$name-single.exr"
  limit=1e-5
  [[ $name == terminating ]] && limit=0.011
  for np in 1 2 3 4; do
    "${mpi[@]}" -np "$np" "$volcast" render "$name.json" -q -o "$name-$np.exr" >"$name-$np.log" 2>&1 ||
      { cat "$name-$np.log" >&2; fail "$name at $np ranks failed"; }
    "$volcast" diff "$name-single.exr" "$name-$np.exr" --max-abs "$limit" >"$name-$np.diff" ||
      { cat "$name-$np.diff" >&2; fail "$name at $np ranks differs from one process by more than $limit"; }
    if command -v exrheader >/dev/null; then
      exrheader "$name-$np.exr" | grep -q "volcast:ranks (type double): $np\$" || fail "$name-$np.exr: no volcast:ranks $np"
      exrheader "$name-$np.exr" | grep -q "volcast:bricks (type string)" || fail "$name-$np.exr: no volcast:bricks"
    fi
    echo "mpi_render: $name, $np ranks: $(head -1 "$name-$np.diff")"
  done
done

# An error on the ranks (a mode bricks do not serve) ends them all with status 1; the existing
# output stays as it was
echo "keep me" >kept.exr
if "${mpi[@]}" -np 2 "$volcast" render shaded.json --mode mip -o kept.exr >mip.log 2>&1; then fail "mode mip over MPI succeeded"; fi
grep -q "do not serve mode mip" mip.log || { cat mip.log >&2; fail "no reason in the error"; }
[[ $(cat kept.exr) == "keep me" ]] || fail "the failed run changed kept.exr"
# An output rank 0 refuses (a directory) ends every rank too
mkdir -p a_directory
if "${mpi[@]}" -np 3 "$volcast" render shaded.json -o a_directory >dir.log 2>&1; then fail "a directory output succeeded"; fi
grep -q "is a directory" dir.log || { cat dir.log >&2; fail "no reason for the directory"; }
# More ranks than the volume has bricks of 8 voxels
echo '{"volume": {"generator": "sphere", "dims": [12, 12, 12]}}' >small.json
if "${mpi[@]}" -np 4 "$volcast" render small.json -o small.exr >small.log 2>&1; then
  fail "4 ranks over a 12^3 volume succeeded"
fi
grep -q "use fewer processes" small.log || { cat small.log >&2; fail "no reason for too many ranks"; }
[[ ! -e small.exr ]] || fail "small.exr was written"
echo "mpi_render: passed"
