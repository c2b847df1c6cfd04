#!/usr/bin/env bash
# The rig's synthetic PIV run (examples/synth_piv_chute.toml with 30 pairs) processed at the
# defaults, with the median test alone, and both with the dry mask; each scored against the
# render's truth.h5 over the seeded windows (docs/piv_validation.md). Not a test: it renders
# 60 frames. Needs build/chutelab, h5dump (Debian hdf5-tools) and Debian's python3 with numpy
# (python3-numpy; PYTHON=... for another interpreter).
#
#   bench/piv_rig_check.sh [PAIRS]      (default 30)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
pairs=${1:-30}
work=$(mktemp -d /tmp/chutelab_piv_rig.XXXXXX)
trap 'rm -rf "$work"' EXIT
sed "s/^pairs = .*/pairs = $pairs/" examples/synth_piv_chute.toml > "$work/case.toml"
build/chutelab --quiet synth piv "$work/case.toml" --out "$work/frames"
run() {
  local name=$1; shift
  build/chutelab --quiet piv --sequence "$work/frames/frame_*.png" --pairing ab "$@" \
    --out "$work/$name.h5"
}
run defaults
run median_alone --no-local-fit
run dry_mask --dry-mask pair
run dry_mask_median_alone --dry-mask pair --no-local-fit
python=${PYTHON:-/usr/bin/python3}
"$python" bench/piv_rig_score.py "$work/frames/truth.h5" "$work"/defaults.h5 "$work"/median_alone.h5 \
  "$work"/dry_mask.h5 "$work"/dry_mask_median_alone.h5
