#!/usr/bin/env bash
# chutelab ptv beside MyPTV (github:ronshnapp/MyPTV, run as its docs say, never copied here) on
# the same synthetic sequence: the rig's three cameras, 400 tracers per frame, FRAMES frames.
# MyPTV is calibrated on the true dot centres (its Tsai model from a DLT start); chutelab by
# `chutelab calib` from the plate images. Both are scored against the same truth: tracers
# each camera sees half of or more, found within 0.3 and 1 mm, ghosts with no tracer within
# d/2. Figures of a run: bench/baselines/ptv_vs_myptv_2vcpu.txt.
#
#   bench/myptv/run.sh MYPTV_SRC [FRAMES]     (MYPTV_SRC: a checkout of MyPTV; FRAMES: 20)
#
# Needs build/chutelab and build/tools/ptv_score, and the Debian packages python3-numpy
# python3-scipy python3-pandas python3-matplotlib python3-yaml python3-tqdm python3-h5py
# python3-pil python3-skimage (the system /usr/bin/python3).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
export MYPTV_SRC=$(cd "$1" && pwd)
frames=${2:-20}
py=/usr/bin/python3
work=$(mktemp -d /tmp/chutelab_vs_myptv.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
sed -e 's/^tracer_fraction = 0.0333/tracer_fraction = 0.0667/' -e "s/^frames = 40/frames = $frames/" \
  "$root/examples/synth_ptv_rig.toml" > rig400.toml
"$root/build/chutelab" --quiet synth calib rig400.toml --out views
"$root/build/chutelab" --quiet synth ptv rig400.toml --out seq

echo "== chutelab"
"$root/build/chutelab" --quiet calib views/manifest.toml --out calib.h5 --no-figures > /dev/null
cams=""
for c in upstream middle downstream; do cams="$cams --cam $c=seq/$c"; done
t0=$(date +%s.%N)
"$root/build/chutelab" --quiet ptv --calib calib.h5 $cams --fps 2000 --min-length 5 \
  --height-offset 0.426e-3 --out tracks.h5
t1=$(date +%s.%N)
echo "whole command, $frames frames: $(echo "$t1 - $t0" | bc) s"
"$root/build/tools/ptv_score" seq/truth.h5 tracks.h5
"$root/build/tools/ptv_score" seq/truth.h5 tracks.h5 --tolerance 0.001 | sed -n 2p

echo "== MyPTV $(git -C "$MYPTV_SRC" rev-parse HEAD 2>/dev/null || echo '(not a git checkout)')"
mkdir -p run
$py "$here/convert.py"
$py "$here/calibrate.py" | grep -E "^cam|after fine" | tail -3
$py "$here/make_params.py" 30 0.4 0.5
cp "$MYPTV_SRC/example/workflow.py" run/
cd run
export PYTHONPATH=$MYPTV_SRC
t0=$(date +%s.%N)
for i in 1 2 3; do $py workflow.py params_seg_cam$i.yml segmentation > seg_cam$i.log 2>&1; done
t1=$(date +%s.%N)
$py workflow.py params_file.yml matching > match.log 2>&1
t2=$(date +%s.%N)
echo "segmentation (3 cameras) $(echo "$t1 - $t0" | bc) s, matching $(echo "$t2 - $t1" | bc) s, $frames frames, Python start-up included"
mv particles particles_raw && $py "$here/dedupe.py" particles_raw particles > /dev/null
cd ..
$py "$here/score_particles.py" run/particles | tail -2
$py "$here/error_axes.py" run/particles
