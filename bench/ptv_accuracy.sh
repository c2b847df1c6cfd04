#!/usr/bin/env bash
# The accuracy table of docs/ptv.md: the rig case of examples/synth_ptv_rig.toml, calibrated by
# `chutelab calib` from `synth calib` views, at 200 tracers per frame (the shipped case, 40
# frames) and 400, 1000 and 2000 (100 frames), scored by tools/ptv_score: found within 0.3 mm,
# as triangulated, within 1 mm, ghosts, RMS error per axis, true tracks recovered, swaps.
#
#   bench/ptv_accuracy.sh          (needs build/chutelab and build/tools; about a minute)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
work=$(mktemp -d /tmp/chutelab_ptv_accuracy.XXXXXX)
trap 'rm -rf "$work"' EXIT
build/chutelab --quiet synth calib examples/synth_ptv_rig.toml --out "$work/views"
build/chutelab --quiet calib "$work/views/manifest.toml" --out "$work/calib.h5" --no-figures > /dev/null
# A figure of ptv_score's text, or "?" if its wording changed (set -e must not end the table).
percent() { grep -o "$1 [0-9]* ([0-9.]* %)" | head -1 | grep -o '[0-9.]* %' || echo "?"; }
echo "| tracers per frame | found ≤ 0.3 mm | as triangulated | found ≤ 1 mm | ghosts | RMS x / y / z (mm) | true tracks recovered | swaps |"
echo "|---|---|---|---|---|---|---|---|"
for case in "200 0.0333 40 shipped case," "400 0.0667 100" "1000 0.1667 100" "2000 0.3333 100"; do
  read -r tracers fraction frames label <<< "$case"
  sed -e "s/^tracer_fraction = 0.0333/tracer_fraction = $fraction/" -e "s/^frames = 40/frames = $frames/" \
    examples/synth_ptv_rig.toml > "$work/rig.toml"
  rm -rf "$work/seq"
  build/chutelab --quiet synth ptv "$work/rig.toml" --out "$work/seq"
  cams=""
  for c in upstream middle downstream; do cams="$cams --cam $c=$work/seq/$c"; done
  build/chutelab --quiet ptv --calib "$work/calib.h5" $cams --fps 2000 --height-offset 0.426e-3 \
    --out "$work/tracks.h5"
  score=$(build/tools/ptv_score "$work/seq/truth.h5" "$work/tracks.h5")
  triangulated=$(build/tools/ptv_score "$work/seq/truth.h5" "$work/tracks.h5" --triangulated)
  coarse=$(build/tools/ptv_score "$work/seq/truth.h5" "$work/tracks.h5" --tolerance 0.001)
  rms=$(echo "$score" | grep -o 'x [0-9.]*, y [0-9.]*, z [0-9.]*' | head -1 |
    sed 's/[xyz] //g; s/, / \/ /g' || echo "?")
  swaps=$(echo "$score" | grep -o 'with an identity swap [0-9]*' | grep -o '[0-9]*$' || echo "?")
  echo "| $tracers (${label:+$label }$frames frames) | $(echo "$score" | percent found) | $(echo "$triangulated" | percent found) |" \
       "$(echo "$coarse" | percent found) | $(echo "$score" | percent ghosts) | $rms |" \
       "$(echo "$score" | percent recovered) | $swaps |"
done
