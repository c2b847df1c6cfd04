#!/usr/bin/env bash
# Whole-run benchmark of the DEM against LAMMPS on the same cases (not a test), side by side:
#   chute: ../shared/bench/peer_lammps_chute.in and its twin bench/dem_peer_chute.toml
#          (a flowing layer on a smooth base at 30 degrees);
#   dense: ../shared/bench/peer_lammps_dense.in and its twin bench/dem_peer_dense.toml
#          (a dense bed at rest at 20 degrees, friction 0.5, about 7 contacts per bead).
# Each settles 40 000 steps, then times 20 000 (LAMMPS's second `run`; chutelab restarts from
# the checkpoint taken at step 40 000 and reports the rate of those steps alone).
#
#   bench/dem_vs_lammps.sh [BUILD_DIR] [chute|dense|both]   LAMMPS: Debian package lammps (lmp)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build=${1:-build}
which_cases=${2:-both}
exe="$build/chutelab"
[ -x "$exe" ] || { echo "dem_vs_lammps: error: no $exe (run scripts/setup.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

rate_of() { sed -n 's/.*: \([0-9.e+]*\) particle-steps\/s.*/\1/p' | tail -1; }

compare() {
  local name=$1 case_file=$2 peer=$3
  [ -f "$peer" ] || { echo "dem_vs_lammps: error: no peer input $peer" >&2; exit 1; }
  echo "$name: chutelab settling 40 000 steps (1 thread) ..."
  "$exe" --threads 1 dem "$case_file" --duration 0.1 --out "$work/$name.warm.h5" \
    --checkpoint "$work/$name.warm.checkpoint.h5" 2>"$work/$name.warm.log" ||
    { cat "$work/$name.warm.log"; exit 1; }
  local -A ours
  for t in 1 2; do
    "$exe" --threads "$t" dem "$case_file" --duration 0.15 \
      --restart "$work/$name.warm.checkpoint.h5" --out "$work/$name.timed$t.h5" \
      --checkpoint "$work/$name.timed$t.checkpoint.h5" 2>"$work/$name.timed$t.log"
    ours[$t]=$(rate_of <"$work/$name.timed$t.log")
  done
  local lammps="n/a"
  if command -v lmp >/dev/null 2>&1; then
    echo "$name: LAMMPS 40 000 + 20 000 steps (1 process) ..."
    mkdir -p "$work/$name.lmp"
    cp "$peer" "$work/$name.lmp/in.peer"
    (cd "$work/$name.lmp" && OMP_NUM_THREADS=1 lmp -in in.peer -log lmp.log -screen none)
    # "Loop time of T on 1 procs for 20000 steps with 32400 atoms": the second, timed run.
    lammps=$(grep "^Loop time" "$work/$name.lmp/lmp.log" | tail -1 | awk '{print $12 * $9 / $4}')
  else
    echo "LAMMPS not found (apt-get install lammps): its column stays empty"
  fi
  printf '\n%-34s %s\n' "$name case, steps 40 000-60 000" "particle-steps/s"
  printf '%-34s %.3g\n' "chutelab, 1 thread" "${ours[1]}"
  printf '%-34s %.3g\n' "chutelab, 2 threads" "${ours[2]}"
  printf '%-34s %s\n' "LAMMPS gran/hooke/history, 1 core" "$lammps"
  if [ "$lammps" != "n/a" ]; then
    awk -v a="${ours[1]}" -v b="${ours[2]}" -v l="$lammps" \
      'BEGIN { printf "per core vs LAMMPS: %.2fx; 1 -> 2 threads: %.2fx\n\n", a / l, b / a }'
  fi
}

case $which_cases in
  chute | both) compare chute bench/dem_peer_chute.toml ../shared/bench/peer_lammps_chute.in ;;&
  dense | both) compare dense bench/dem_peer_dense.toml ../shared/bench/peer_lammps_dense.in ;;
  chute) ;;
  *) echo "dem_vs_lammps: error: cases are chute, dense or both, not '$which_cases'" >&2; exit 1 ;;
esac
