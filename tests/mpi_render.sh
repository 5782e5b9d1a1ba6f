#!/usr/bin/env bash
# Data-parallel frames over MPI (docs/scaling.md, "MPI"): `mpirun -np N volcast render` at 1,
# 2, 3 and 4 ranks (oversubscribed: this machine may have fewer cores) against the same scene
# rendered by one process, within 1e-5 on every channel with early termination off (each rank
# terminates on its own transmittance: with the default 0.99, within 1 - 0.99), composite and
# mip, minip, average, isosurface, pre-integrated (unshaded and shaded) and by-label scenes,
# composite, mip and average, with labels of 2D boxes and label maps (model 15: the extreme, the
# sums of the clipped intervals, the nearest hit, segments by their back sample, each brick's
# label slots, the slot of the extreme's or the midpoint's label), a shaded image-sampler
# scene (each rank's brick its own 3D image), and shadow rays and ambient occlusion, composite
# and isosurface (each rank holding the volume whole, marching its brick); the EXR's volcast:ranks and volcast:bricks; errors
# on any rank end every rank with status 1 and leave an existing output as it was.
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
# A transfer function that shows low values too (minip, average)
low='"transfer": {"points": [[0, 0.2, 0.4, 1, 0.9], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.8]]}'
# The paper phantom's labels over it, each label's function (label 0 not listed: transparent)
by_label='"label_volume": {"generator": "paper", "dims": [41, 41, 41]}, "transfer": {"by_label": {"1": {"points": [[0, 1, 1, 1, 0.1], [1, 1, 1, 1, 0.6]]}, "2": {"points": [[0, 1, 0, 0, 0.3], [1, 1, 0.5, 0, 0.6]]}, "3": {"points": [[0, 0, 0, 1, 0.4], [1, 1, 1, 0, 0.9]]}}}'
# A label's 2D boxes (gradients on the fly: a rank's brick has no whole-volume scale) and a label
# map inside a ball of label 2 over the paper phantom's integers (model 5(g))
by_kinds='"transfer": {"by_label": {"1": {"boxes": [{"value": [0.3, 1], "gradient": [0.02, 1], "rgba": [1, 1, 1, 0.3]}]}, "2": {"points": [[0, 1, 0, 0, 0.3], [1, 1, 0.5, 0, 0.6]]}, "3": {"boxes": [{"value": [0, 0.6], "rgba": [0, 0, 1, 0.5]}]}}}'
by_map='"volume": {"generator": "paper", "dims": [41, 41, 41]}, "label_volume": {"generator": "sphere", "dims": [41, 41, 41], "dtype": "uint8", "value": 2}, "transfer": {"by_label": {"0": {"points": [[0, 0, 0, 0, 0], [3, 0.6, 0.6, 0.6, 0.3]]}, "2": {"labels": {"1": [1, 1, 1, 0.1], "2": [1, 0.3, 0.2, 0.4], "3": [0.2, 0.4, 1, 0.9]}}}}'
declare -A scenes=(
  [by-label-boxes]="{$ml, \"label_volume\": {\"generator\": \"paper\", \"dims\": [41, 41, 41]}, $by_kinds, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"gradients\": \"on-the-fly\"}}"
  [by-label-map]="{$by_map, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"gradients\": \"on-the-fly\"}}"
  [by-label-map-mip]="{$by_map, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"mode\": \"mip\", \"early_termination\": 1}}"
  [shaded]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"background\": [0.1, 0.1, 0.2]}}"
  [orthographic]="{$ml, \"camera\": {\"width\": 48, \"height\": 40, \"projection\": \"orthographic\"}, \"render\": {\"step\": 0.6, \"early_termination\": 1}}"
  [inside]="{$ml, \"camera\": {\"width\": 48, \"height\": 40, \"eye\": [17, 22, 25], \"center\": [40, 0, 3], \"fov_y\": 80}, \"render\": {\"step\": 0.5, \"early_termination\": 1}}"
  [catmull-rom]="{$ml, $light, \"camera\": {\"width\": 40, \"height\": 32}, \"render\": {\"step\": 0.8, \"interpolation\": \"catmull-rom\", \"early_termination\": 1}}"
  [labels]="{\"volume\": {\"generator\": \"paper\", \"dims\": [45, 37, 41]}, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.6, \"early_termination\": 1}}"
  [terminating]="{$ml, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.6}}"
  [mip]="{$ml, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"mode\": \"mip\", \"early_termination\": 1, \"background\": [0.1, 0.1, 0.2]}}"
  [minip]="{$ml, $low, \"camera\": {\"width\": 48, \"height\": 40, \"projection\": \"orthographic\"}, \"render\": {\"step\": 0.6, \"mode\": \"minip\", \"early_termination\": 1}}"
  [isosurface]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"mode\": \"isosurface\", \"iso_value\": 0.5, \"max_depth\": 0, \"early_termination\": 1, \"background\": [0.1, 0.1, 0.2]}}"
  [preintegrated]="{$ml, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.8, \"classification\": \"preintegrated\", \"early_termination\": 1}}"
  [preintegrated-shaded]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.9, \"classification\": \"preintegrated\", \"gradients\": \"on-the-fly\", \"early_termination\": 1}}"
  [by-label]="{$ml, \"label_volume\": {\"generator\": \"paper\", \"dims\": [41, 41, 41]}, \"transfer\": {\"by_label\": {\"1\": {\"points\": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 0.2]]}, \"2\": {\"points\": [[0, 1, 0, 0, 0.1], [1, 1, 0.5, 0, 0.6]]}, \"3\": {\"points\": [[0, 0, 0, 1, 0.4], [1, 1, 1, 0, 0.9]]}}}, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1}}"
  [by-label-mip]="{$ml, $by_label, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"mode\": \"mip\", \"early_termination\": 1}}"
  [by-label-average]="{$ml, $by_label, \"camera\": {\"width\": 48, \"height\": 40, \"projection\": \"orthographic\"}, \"render\": {\"step\": 0.6, \"mode\": \"average\", \"early_termination\": 1, \"clip_planes\": [{\"point\": [20, 20, 20], \"normal\": [0.3, 1, 0.2]}]}}"
  [image-sampler]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"sampler\": \"image\", \"gradients\": \"on-the-fly\", \"early_termination\": 1}}"
  [shadows]="{$ml, \"lights\": [{\"type\": \"directional\", \"direction\": [-1, -0.4, -0.8]}, {\"type\": \"point\", \"position\": [60, 50, 70], \"intensity\": 2000}], \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"shadows\": true, \"early_termination\": 1, \"background\": [0.1, 0.1, 0.2]}}"
  [occlusion]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40, \"eye\": [17, 22, 25], \"center\": [40, 0, 3], \"fov_y\": 80}, \"render\": {\"step\": 0.7, \"ambient_occlusion\": {\"radius\": 4, \"directions\": 6}, \"shadows\": true, \"early_termination\": 1}}"
  [isosurface-shadows]="{$ml, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"mode\": \"isosurface\", \"iso_value\": 0.5, \"max_depth\": 0, \"shadows\": true, \"early_termination\": 1}}"
  [average]="{$ml, $low, \"camera\": {\"width\": 48, \"height\": 40, \"eye\": [17, 22, 25], \"center\": [40, 0, 3], \"fov_y\": 80}, \"render\": {\"step\": 0.5, \"mode\": \"average\", \"early_termination\": 1, \"clip_planes\": [{\"point\": [20, 20, 20], \"normal\": [0.3, 1, 0.2]}]}}"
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

# docs/scaling.md's command as written (volcast-mpirun, beside the CLI: mpirun with the flags
# this machine needs) renders the frame of one process; its bad -np is refused
docs=$(dirname "$(realpath "$0")")/../docs/scaling.md
line=$(grep -m1 -o 'build/apps/volcast-mpirun -np 4 render SCENE.json -o out.exr' "$docs") ||
  fail "docs/scaling.md no longer writes the command this test runs"
wrapper=$(dirname "$volcast")/volcast-mpirun
cp shaded.json SCENE.json && rm -f out.exr
"$wrapper" ${line#build/apps/volcast-mpirun} -q >docs-command.log 2>&1 || { cat docs-command.log >&2; fail "the docs' command failed"; }
"$volcast" diff shaded-single.exr out.exr --max-abs 1e-5 >docs-command.diff ||
  { cat docs-command.diff >&2; fail "the docs' command differs from one process"; }
for bad in 0 x -3; do
  if "$wrapper" -np "$bad" render SCENE.json -o bad.exr 2>bad.err; then fail "volcast-mpirun -np $bad ran"; fi
  grep -q "expected a number of ranks from 1 to 9999, got '$bad'" bad.err || fail "volcast-mpirun -np $bad: $(cat bad.err)"
done
[[ ! -e bad.exr ]] || fail "volcast-mpirun wrote bad.exr"
echo "mpi_render: the docs' volcast-mpirun command equals one process"

# A raw, NRRD, NIfTI, OME-Zarr or DICOM volume with a given transfer function: each rank reads only its
# brick (the log says so), and the frame is one process's; the paper labels (uint8) converted
# to raw and NRRD, and the Marschner-Lobb field as raw (also in half storage), gzip NIfTI,
# OME-Zarr and a DICOM series
"$volcast" convert shaded.json ml.raw >/dev/null 2>&1
"$volcast" convert labels.json paper.raw >/dev/null 2>&1
"$volcast" convert shaded.json ml.nii.gz >/dev/null 2>&1
"$volcast" convert labels.json paper.nrrd >/dev/null 2>&1
# (an OME-Zarr store of 16^3 chunks, so that a rank's brick crosses several, and leaves others unread)
rm -rf ml.ome.zarr && "$volcast" convert shaded.json ml.ome.zarr --chunk 16 >/dev/null 2>&1
# The field as a DICOM series of int16 slices, 1000 x the value (bench/raw_to_dicom.py)
rm -rf ml-dicom && /usr/bin/python3 "$(dirname "$(realpath "$0")")/../bench/raw_to_dicom.py" ml.raw 41 41 41 1 1.2 0.9 ml-dicom
tf='"transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]], "opacity_unit_distance": 3}'
raw_ml='"volume": {"file": "ml.raw", "dims": [41, 41, 41], "dtype": "float32", "spacing": [1, 1.2, 0.9]}'
declare -A raw_scenes=(
  [raw-shaded]="{$raw_ml, $tf, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"gradients\": \"on-the-fly\"}}"
  [raw-half]="{$raw_ml, $tf, \"camera\": {\"width\": 48, \"height\": 40, \"projection\": \"orthographic\"}, \"render\": {\"early_termination\": 1, \"storage\": \"half\"}}"
  [raw-labels]="{\"volume\": {\"file\": \"paper.raw\", \"dims\": [45, 37, 41], \"dtype\": \"uint8\"}, \"transfer\": {\"labels\": {\"1\": [1, 1, 1, 0.05], \"2\": [1, 0, 0, 0.3], \"3\": [1, 1, 0, 0.9]}}, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.6, \"early_termination\": 1}}"
  [nifti-gz-shaded]="{\"volume\": {\"file\": \"ml.nii.gz\"}, $tf, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"gradients\": \"on-the-fly\"}}"
  [zarr-shaded]="{\"volume\": {\"file\": \"ml.ome.zarr\"}, $tf, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"gradients\": \"on-the-fly\"}}"
  [dicom-shaded]="{\"volume\": {\"file\": \"ml-dicom\"}, \"transfer\": {\"points\": [[0, 0, 0, 0, 0], [450, 0, 0, 0, 0], [600, 1, 0.6, 0.2, 0.3], [1000, 1, 1, 1, 0.7]], \"opacity_unit_distance\": 3}, $light, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.7, \"early_termination\": 1, \"gradients\": \"on-the-fly\"}}"
  [nrrd-labels]="{\"volume\": {\"file\": \"paper.nrrd\"}, \"transfer\": {\"labels\": {\"1\": [1, 1, 1, 0.05], \"2\": [1, 0, 0, 0.3], \"3\": [1, 1, 0, 0.9]}}, \"camera\": {\"width\": 48, \"height\": 40}, \"render\": {\"step\": 0.6, \"early_termination\": 1}}"
)
for name in "${!raw_scenes[@]}"; do
  echo "${raw_scenes[$name]}" >"$name.json"
  "$volcast" render "$name.json" --backend opencl -q -o "$name-single.exr"
  for np in 1 2 3 4; do
    "${mpi[@]}" -np "$np" "$volcast" render "$name.json" -o "$name-$np.exr" >"$name-$np.log" 2>&1 ||
      { cat "$name-$np.log" >&2; fail "$name at $np ranks failed"; }
    grep -q "each rank its brick" "$name-$np.log" || { cat "$name-$np.log" >&2; fail "$name at $np ranks: the ranks read the whole volume"; }
    "$volcast" diff "$name-single.exr" "$name-$np.exr" --max-abs 1e-5 >"$name-$np.diff" ||
      { cat "$name-$np.diff" >&2; fail "$name at $np ranks differs from one process by more than 1e-5"; }
    echo "mpi_render: $name, $np ranks, each reading its brick: $(head -1 "$name-$np.diff")"
  done
done
# A volume beyond one process's memory budget (VOLCAST_MAX_MEMORY_BYTES: 96^3 float32 voxels
# take 3.5 MB, the budget is 2 MB) is refused by one process and renders over 4 ranks, each
# holding its brick (about 1 MB), as one process without the budget renders it
echo '{"volume": {"generator": "marschner-lobb", "dims": [96, 96, 96]}}' >big-gen.json
"$volcast" convert big-gen.json big.raw >/dev/null 2>&1
# (unlit: "lights": [], the default being a headlight, whose shading under gradients auto
# precomputes in one process and goes on the fly on ranks)
echo "{\"volume\": {\"file\": \"big.raw\", \"dims\": [96, 96, 96], \"dtype\": \"float32\"}, $tf, \"camera\": {\"width\": 40, \"height\": 32}, \"lights\": [], \"render\": {\"early_termination\": 1}}" >big.json
"$volcast" render big.json --backend opencl -q -o big-single.exr
if VOLCAST_MAX_MEMORY_BYTES=2000000 "$volcast" render big.json --backend opencl -q -o big-budget.exr >big-budget.log 2>&1; then
  fail "one process rendered 3.5 MB of voxels within a 2 MB budget"
fi
grep -q "VOLCAST_MAX_MEMORY_BYTES" big-budget.log || { cat big-budget.log >&2; fail "no budget in the error"; }
"${mpi[@]}" -np 4 -x VOLCAST_MAX_MEMORY_BYTES=2000000 "$volcast" render big.json -o big-4.exr >big-4.log 2>&1 ||
  { cat big-4.log >&2; fail "4 ranks over the 2 MB budget failed"; }
"$volcast" diff big-single.exr big-4.exr --max-abs 1e-5 >big.diff || { cat big.diff >&2; fail "big over 4 ranks differs"; }
echo "mpi_render: 96^3 over 4 ranks within a 2 MB budget a rank: $(head -1 big.diff)"

# A scene a rank cannot read by bricks (its transfer function a default) is read whole, and says why
"${mpi[@]}" -np 2 "$volcast" render ml.raw.json -o whole.exr >whole.log 2>&1 || { cat whole.log >&2; fail "ml.raw.json over MPI failed"; }
grep -q "every rank the whole volume: its transfer function is not given" whole.log || { cat whole.log >&2; fail "no reason for reading whole"; }
# A non-finite voxel in a brick read alone is an error naming its byte offset
cp ml.raw nan.raw
printf '\x00\x00\xc0\x7f' | dd of=nan.raw bs=1 seek=40000 conv=notrunc status=none
sed 's/ml.raw/nan.raw/' raw-half.json >nan.json
if "${mpi[@]}" -np 2 "$volcast" render nan.json -o nan.exr >nan.log 2>&1; then fail "a NaN voxel over MPI succeeded"; fi
grep -q "non-finite value at byte offset 40000" nan.log || { cat nan.log >&2; fail "no offset for the NaN"; }
[[ ! -e nan.exr ]] || fail "nan.exr was written"

# A raw file's scene with shadow rays: every rank reads the volume whole, and says why (the
# image is one process's: the scenes above)
sed 's/"render": {/"render": {"shadows": true, /' raw-shaded.json >raw-shadows.json
grep -q '"shadows": true' raw-shadows.json || fail "raw-shadows.json has no shadow rays"
"$volcast" render raw-shadows.json --backend opencl -q -o raw-shadows-single.exr
"${mpi[@]}" -np 3 "$volcast" render raw-shadows.json -o raw-shadows-3.exr >raw-shadows.log 2>&1 ||
  { cat raw-shadows.log >&2; fail "raw-shadows.json over MPI failed"; }
grep -q "every rank the whole volume: its shadow rays or ambient occlusion cross every brick" raw-shadows.log ||
  { cat raw-shadows.log >&2; fail "no reason for reading whole for shadow rays"; }
"$volcast" diff raw-shadows-single.exr raw-shadows-3.exr --max-abs 1e-5 >raw-shadows.diff ||
  { cat raw-shadows.diff >&2; fail "raw-shadows over 3 ranks differs"; }

# An error on the ranks (several volumes, which bricks do not serve) ends them all with status
# 1; the existing output stays as it was
echo "{\"volumes\": [{$ml}, {\"volume\": {\"generator\": \"gaussian\", \"dims\": [21, 21, 21], \"origin\": [10, 10, 10]}}], \"camera\": {\"width\": 16, \"height\": 16}}" >several.json
echo "keep me" >kept.exr
if "${mpi[@]}" -np 2 "$volcast" render several.json -o kept.exr >refused.log 2>&1; then fail "several volumes over MPI succeeded"; fi
grep -q "several volumes with bricks is not supported yet" refused.log || { cat refused.log >&2; fail "no reason in the error"; }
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
# Ranks given other arguments (one command line a rank, MPMD) fail promptly, every rank, with
# what differs and nothing written: another --frames used to hang in a collective, other volume
# dims to composite a wrong image with exit 0 (timeout: a hang fails rather than blocks)
sed 's/41, 41, 41/41, 41, 40/' shaded.json >other-dims.json
for case in frames dims; do
  if [[ $case == frames ]]; then
    args=(-np 1 "$volcast" render shaded.json --frames orbit:4 -o differ.exr : -np 1 "$volcast" render shaded.json --frames orbit:5 -o differ.exr)
    expect="frames (--frames, --time, --shard), this rank's --frames 'orbit:"
  else
    args=(-np 1 "$volcast" render shaded.json -o differ.exr : -np 1 "$volcast" render other-dims.json -o differ.exr)
    expect="volume dims, spacing, origin and type, this rank's 41 x 41 x 4"
  fi
  status=0
  timeout 120 "${mpi[@]}" "${args[@]}" >"differ-$case.log" 2>&1 || status=$?
  [[ $status -ne 124 ]] || fail "ranks given different $case hung (killed after 120 s)"
  [[ $status -ne 0 ]] || fail "ranks given different $case succeeded"
  { grep -qF "were not given the same scene and arguments" "differ-$case.log" && grep -qF "$expect" "differ-$case.log"; } ||
    { cat "differ-$case.log" >&2; fail "no reason for ranks given different $case"; }
  [[ -z $(ls differ*.exr 2>/dev/null) ]] || fail "ranks given different $case wrote output"
  echo "mpi_render: ranks given different $case fail (status $status) naming it"
done
echo "mpi_render: passed"
