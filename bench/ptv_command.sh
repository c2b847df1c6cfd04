#!/usr/bin/env bash
# The whole `chutelab ptv` command, PNG decoding, background, detection, matching, tracking and
# output included, on the rig's three cameras at 400 tracers per frame (the case of
# tests/ptv/acceptance_test.cpp): frame-triplets per second on 1 and 2 threads.
#
#   bench/ptv_command.sh [FRAMES]      (default 400; needs build/chutelab and build/tools)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
frames=${1:-400}
work=$(mktemp -d /tmp/chutelab_ptv_command.XXXXXX)
trap 'rm -rf "$work"' EXIT
sed -e 's/^tracer_fraction = 0.0333/tracer_fraction = 0.0667/' -e "s/^frames = 40/frames = $frames/" \
  examples/synth_ptv_rig.toml > "$work/rig400.toml"
build/chutelab --quiet synth calib "$work/rig400.toml" --out "$work/views"
build/chutelab --quiet calib "$work/views/manifest.toml" --out "$work/calib.h5" --no-figures > /dev/null
build/chutelab --quiet synth ptv "$work/rig400.toml" --out "$work/seq"
cams=""
for c in upstream middle downstream; do cams="$cams --cam $c=$work/seq/$c"; done
for threads in 1 2; do
  start=$(date +%s.%N)
  build/chutelab --quiet --threads "$threads" ptv --calib "$work/calib.h5" $cams --fps 2000 \
    --height-offset 0.426e-3 --out "$work/tracks.h5"
  end=$(date +%s.%N)
  echo "ptv command, $frames frames, $threads thread(s): $(echo "$frames / ($end - $start)" | bc -l | xargs printf '%.1f') frame-triplets/s"
done
build/tools/ptv_score "$work/seq/truth.h5" "$work/tracks.h5"
