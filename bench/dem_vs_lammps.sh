#!/usr/bin/env bash
# Whole-run benchmark of the DEM against LAMMPS on the same case (not a test): the peer input
# ../shared/bench/peer_lammps_chute.in and its chutelab twin bench/dem_peer_chute.toml.
# Both settle 40 000 steps, then time 20 000 (LAMMPS's second `run`; chutelab restarts from
# the checkpoint taken at step 40 000 and reports the rate of those steps alone).
#
#   bench/dem_vs_lammps.sh [BUILD_DIR]        LAMMPS: Debian package lammps (binary lmp)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build=${1:-build}
exe="$build/chutelab"
peer="../shared/bench/peer_lammps_chute.in"
case_file="bench/dem_peer_chute.toml"
[ -x "$exe" ] || { echo "dem_vs_lammps: error: no $exe (run scripts/setup.sh)" >&2; exit 1; }
[ -f "$peer" ] || { echo "dem_vs_lammps: error: no peer input $peer" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

rate_of() { sed -n 's/.*: \([0-9.e+]*\) particle-steps\/s.*/\1/p' | tail -1; }

echo "chutelab: settling 40 000 steps (1 thread) ..."
"$exe" --threads 1 dem "$case_file" --duration 0.1 --out "$work/warm.h5" \
  --checkpoint "$work/warm.checkpoint.h5" 2>"$work/warm.log" || { cat "$work/warm.log"; exit 1; }
declare -A ours
for t in 1 2; do
  "$exe" --threads "$t" dem "$case_file" --duration 0.15 --restart "$work/warm.checkpoint.h5" \
    --out "$work/timed$t.h5" --checkpoint "$work/timed$t.checkpoint.h5" 2>"$work/timed$t.log"
  ours[$t]=$(rate_of <"$work/timed$t.log")
done

lammps="n/a"
if command -v lmp >/dev/null 2>&1; then
  echo "LAMMPS: 40 000 + 20 000 steps (1 process) ..."
  cp "$peer" "$work/in.peer"
  (cd "$work" && OMP_NUM_THREADS=1 lmp -in in.peer -log lmp.log -screen none)
  # "Loop time of T on 1 procs for 20000 steps with 32400 atoms" — the second, timed run.
  lammps=$(grep "^Loop time" "$work/lmp.log" | tail -1 |
           awk '{print $12 * $9 / $4}')
else
  echo "LAMMPS not found (apt-get install lammps): its column stays empty"
fi

printf '\n%-34s %s\n' "peer case, steps 40 000-60 000" "particle-steps/s"
printf '%-34s %.3g\n' "chutelab, 1 thread" "${ours[1]}"
printf '%-34s %.3g\n' "chutelab, 2 threads" "${ours[2]}"
printf '%-34s %s\n' "LAMMPS gran/hooke/history, 1 core" "$lammps"
if [ "$lammps" != "n/a" ]; then
  awk -v a="${ours[1]}" -v b="${ours[2]}" -v l="$lammps" \
    'BEGIN { printf "per core vs LAMMPS: %.2fx; 1 -> 2 threads: %.2fx\n", a / l, b / a }'
fi
