#!/usr/bin/env bash
# Makes docs/figures/synth_views.jpg from the shipped cases: one PIV frame
# (examples/synth_piv_chute.toml), the PTV triplet of one instant and one calibration view
# (examples/synth_ptv_rig.toml), each as `chutelab synth` writes it.
#   docs/figures/make_synth_views.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$root/build}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$build/chutelab" --quiet synth piv "$root/examples/synth_piv_chute.toml" --out "$work/piv"
"$build/chutelab" --quiet synth ptv "$root/examples/synth_ptv_rig.toml" --out "$work/ptv"
"$build/chutelab" --quiet synth calib "$root/examples/synth_ptv_rig.toml" --out "$work/calib"
"$build/tools/stack_images" "$root/docs/figures/synth_views.jpg" \
  "PIV camera, frame A of pair 1 (1080 x 170 px, black base)=$work/piv/frame_000000.png" \
  "PTV upstream camera, frame 20 (1024 x 128 px, white base, blue tracers)=$work/ptv/upstream/frame_000020.png" \
  "PTV middle camera, frame 20=$work/ptv/middle/frame_000020.png" \
  "PTV downstream camera, frame 20=$work/ptv/downstream/frame_000020.png" \
  "Calibration plate at 9 mm, middle camera=$work/calib/middle/plate_000000.png"
echo "wrote $root/docs/figures/synth_views.jpg"
