#!/usr/bin/env bash
# volcast-mpirun -np N VOLCAST_ARGS...: `volcast VOLCAST_ARGS` over N MPI ranks (docs/scaling.md,
# "Data-parallel frames over MPI"), with the Open MPI flags this machine needs, so the command
# the docs write works as written: --oversubscribe where N exceeds the cores Open MPI counts
# as slots, --allow-run-as-root as root, and shared memory without cross-memory attach (which
# containers often lack). The volcast run is the one beside this script.
#   volcast-mpirun -np 4 render SCENE.json -o out.exr
set -euo pipefail
me=volcast-mpirun
usage() { echo "usage: $me -np N VOLCAST_ARGS... (e.g. $me -np 4 render SCENE.json -o out.exr)" >&2; exit 2; }
[[ $# -ge 3 && ( $1 == -np || $1 == -n ) ]] || usage
np=$2
shift 2
[[ $np =~ ^[1-9][0-9]{0,3}$ ]] || { echo "$me: -np: expected a number of ranks from 1 to 9999, got '$np'" >&2; exit 2; }
volcast=$(dirname "$(realpath "$0")")/volcast
[[ -x $volcast ]] || { echo "$me: no volcast executable beside this script ($volcast)" >&2; exit 2; }
command -v mpirun >/dev/null ||
  { echo "$me: mpirun not found: install Open MPI (sudo apt-get install openmpi-bin libopenmpi-dev) and build volcast again" >&2; exit 2; }
flags=()
cores=$(nproc)
(( np > cores )) && flags+=(--oversubscribe)
[[ $(id -u) -eq 0 ]] && flags+=(--allow-run-as-root)
export OMPI_MCA_btl_vader_single_copy_mechanism=${OMPI_MCA_btl_vader_single_copy_mechanism:-none}
exec mpirun "${flags[@]}" -np "$np" "$volcast" "$@"
