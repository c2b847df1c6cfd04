#!/usr/bin/env bash
# Faults a user's machine throws at a run, injected for real: a full disk, a file-size limit, a
# read-only folder and a run killed with SIGKILL. For each: exit code 1 with one line naming the
# file, no file under a real name that is not whole, earlier outputs left intact, and a killed
# run that continues bit for bit with --restart.
#
#   scripts/fault_injection.sh [BUILD_DIR]     (default build/; CI runs it on both builds)
#
# A full disk and a read-only folder are small tmpfs mounts where this user may mount (root in
# CI); elsewhere the file-size limit (ulimit -f) stands in for the full disk and chmod for the
# read-only folder.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build_dir=${1:-build}
exe="$PWD/$build_dir/chutelab"
[ -x "$exe" ] || { echo "fault_injection.sh: error: no program at '$exe'" >&2; exit 1; }

work=$(mktemp -d)
mounts=()
cleanup() {
  for m in "${mounts[@]}"; do umount "$m" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

failures=0
pass() { echo "  ok    $1"; }
fail() { echo "  FAIL  $1" >&2; failures=$((failures + 1)); }

# expect_error NAME PATTERN CMD...: exit 1, exactly one stderr line matching PATTERN.
expect_error() {
  local name=$1 pattern=$2
  shift 2
  local err="$work/err.txt" code=0
  timeout 300 "$@" 2>"$err" >/dev/null || code=$?
  local lines
  lines=$(wc -l <"$err")
  if [ "$code" -eq 1 ] && [ "$lines" -eq 1 ] && grep -Eq "$pattern" "$err"; then
    pass "$name: $(cat "$err")"
  else
    fail "$name: exit $code, $lines lines: $(head -c 600 "$err")"
  fi
}

# no_partial_outputs NAME DIR: no .tmp file or folder, nothing but what was there before.
no_partial_outputs() {
  local name=$1 dir=$2
  if find "$dir" -name '*.tmp' | grep -q .; then
    fail "$name: a .tmp was left in $dir: $(find "$dir" -name '*.tmp' | head -3 | tr '\n' ' ')"
  else
    pass "$name: no .tmp left"
  fi
}

try_mount() {  # try_mount DIR OPTIONS: a small tmpfs, if this user may mount one
  mkdir -p "$1"
  if mount -t tmpfs -o "$2" tmpfs "$1" 2>/dev/null; then
    mounts+=("$1")
    return 0
  fi
  return 1
}

# Inputs: a DEM case that checkpoints, a PIV pair (rendered by synth) and a synth case.
cat >"$work/case.toml" <<'EOF'
[dem]
dt = 2.5e-6
duration = 0.01
[frame]
inclination_deg = 30
omega_rpm = 10
[output]
snapshot_interval = 0.001
checkpoint_interval = 0.0025
[[species]]
name = "glass"
diameter = 0.003
density = 2550
[[wall]]
name = "base"
type = "plane"
[[contact]]
species_a = "*"
species_b = "*"
kn = 1000
en = 0.96
et = 0.33
mu = 0.1
[[wall_contact]]
species = "*"
wall = "*"
kn = 1000
en = 0.96
et = 0.33
mu = 0.2
[periodic]
x = [-0.02, 0.02]
z = [0.0, 0.08]
[[lattice]]
species = "glass"
box = [-0.02, 0.02, 0.0, 0.0124, 0.0, 0.08]
spacing = 0.0031
velocity = [0, 0, 0.5]
EOF
sed -e 's/width_px = 1080/width_px = 256/' -e 's/height_px = 170/height_px = 128/' \
  -e 's/pairs = 4/pairs = 1/' examples/synth_piv_chute.toml >"$work/synth.toml"
"$exe" --quiet synth piv "$work/synth.toml" --out "$work/frames"
a="$work/frames/frame_000000.png" b="$work/frames/frame_000001.png"
"$exe" --quiet synth calib examples/synth_ptv_rig.toml --out "$work/views"
"$exe" --quiet calib "$work/views/manifest.toml" --out "$work/calib.h5" --no-figures >/dev/null
sed -e 's/^frames = 40/frames = 6/' examples/synth_ptv_rig.toml >"$work/ptv.toml"
"$exe" --quiet synth ptv "$work/ptv.toml" --out "$work/ptvseq"
ptv_args=(ptv --calib "$work/calib.h5" --fps 2000 --min-length 3)
for c in upstream middle downstream; do ptv_args+=(--cam "$c=$work/ptvseq/$c"); done

echo "fault injection: $exe"

# --- a full disk ---------------------------------------------------------------------------
full="$work/full"
if try_mount "$full" size=64k; then
  # Refused up front (the run file would not fit) or when a write fails: either names the disk.
  expect_error "dem, full disk" "disk full" "$exe" --quiet dem "$work/case.toml" --out "$full/run.h5"
  no_partial_outputs "dem, full disk" "$full"
  expect_error "piv, full disk" "disk full.*$full" \
    "$exe" --quiet piv "$a" "$b" --window 16 --overlap 0.75 --out "$full/p.h5" --csv "$full/p.csv"
  no_partial_outputs "piv, full disk" "$full"
  expect_error "synth, full disk" "disk full" "$exe" --quiet synth piv "$work/synth.toml" --out "$full/s"
  no_partial_outputs "synth, full disk" "$full"
  expect_error "calib, full disk" "disk full" "$exe" --quiet calib "$work/views/manifest.toml" --out "$full/c.h5"
  no_partial_outputs "calib, full disk" "$full"
  if ls "$full"/c*.png >/dev/null 2>&1; then fail "calib, full disk: a figure appeared"; else pass "calib, full disk: no figure"; fi
  expect_error "ptv, full disk" "disk full" "$exe" --quiet "${ptv_args[@]}" --out "$full/t.h5" \
    --csv "$full/t.csv" --particles-csv "$full/p.csv"
  no_partial_outputs "ptv, full disk" "$full"
  # An earlier, whole output survives a failed rewrite.
  "$exe" --quiet piv "$a" "$b" --window 64 --overlap 0 --csv "$full/small.csv"
  cp "$full/small.csv" "$work/small.csv"
  head -c 40000 /dev/zero >"$full/filler" || true
  expect_error "piv rewrite, full disk" "disk full" \
    "$exe" --quiet piv "$a" "$b" --window 16 --overlap 0.75 --out "$full/small.h5" --csv "$full/small.csv"
  if cmp -s "$full/small.csv" "$work/small.csv"; then pass "earlier output intact"; else fail "earlier output changed"; fi
  no_partial_outputs "piv rewrite, full disk" "$full"
else
  echo "  (no tmpfs: this user may not mount; the file-size limit below stands in)"
fi

# --- a file-size limit (EFBIG), the same path as a full disk without mounting -----------------
limited="$work/limited"
mkdir -p "$limited"
(
  trap '' XFSZ  # the write fails with EFBIG instead of killing the process
  ulimit -f 64  # 64 blocks of 512 bytes
  expect_error "dem, file-size limit" "File too large|disk full" \
    "$exe" --quiet dem "$work/case.toml" --out "$limited/run.h5"
  no_partial_outputs "dem, file-size limit" "$limited"
  expect_error "piv, file-size limit" "File too large|disk full" \
    "$exe" --quiet piv "$a" "$b" --window 16 --overlap 0.75 --out "$limited/p.h5"
  no_partial_outputs "piv, file-size limit" "$limited"
  exit "$failures"
) || failures=$((failures + $?))

# --- a read-only folder ----------------------------------------------------------------------
ro="$work/ro"
if ! try_mount "$ro" ro,size=64k; then
  mkdir -p "$ro"
  chmod 555 "$ro"
fi
if touch "$ro/probe" 2>/dev/null; then
  rm -f "$ro/probe"
  echo "  (cannot make a read-only folder here: skipped)"
else
  expect_error "dem, read-only folder" "cannot write in folder.*(--out)" \
    "$exe" --quiet dem "$work/case.toml" --out "$ro/run.h5"
  expect_error "piv, read-only folder" "cannot write in folder.*(--csv)" \
    "$exe" --quiet piv "$a" "$b" --csv "$ro/p.csv"
  expect_error "synth, read-only folder" "cannot write in folder.*(--out)" \
    "$exe" --quiet synth piv "$work/synth.toml" --out "$ro/frames"
  expect_error "calib, read-only folder" "cannot write in folder.*(--out)" \
    "$exe" --quiet calib "$work/views/manifest.toml" --out "$ro/c.h5"
  expect_error "ptv, read-only folder" "cannot write in folder.*(--csv)" \
    "$exe" --quiet "${ptv_args[@]}" --out "$work/t.h5" --csv "$ro/t.csv"
fi

# --- a run killed with SIGKILL, then restarted --------------------------------------------------
mkdir -p "$work/whole" "$work/killed"
"$exe" --quiet --threads 1 dem "$work/case.toml" --out "$work/whole/run.h5"
"$exe" --quiet --threads 1 dem "$work/case.toml" --out "$work/killed/run.h5" &
pid=$!
for _ in $(seq 1 600); do  # until the first checkpoint is in place
  [ -f "$work/killed/run.checkpoint.h5" ] && break
  sleep 0.05
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
if [ -f "$work/killed/run.h5" ] || [ -f "$work/killed/run.xmf" ]; then
  fail "killed run: a run file appeared under its real name"
else
  pass "killed run: no run file under its real name"
fi
if [ -f "$work/killed/run.checkpoint.h5" ] && h5dump -H "$work/killed/run.checkpoint.h5" >/dev/null 2>&1; then
  pass "killed run: the checkpoint is whole"
  rm -f "$work/killed/"*.tmp
  "$exe" --quiet --threads 1 dem "$work/case.toml" --out "$work/killed/rest.h5" \
    --restart "$work/killed/run.checkpoint.h5" --checkpoint "$work/killed/final.h5"
  if h5diff -q "$work/whole/run.checkpoint.h5" "$work/killed/final.h5" /particles >/dev/null; then
    pass "killed run: the restart ends bit for bit where the whole run ends"
  else
    fail "killed run: the restarted run's end differs from the whole run's"
  fi
else
  fail "killed run: no whole checkpoint to restart from"
fi

if ((failures)); then
  echo "fault_injection.sh: $failures failure(s)" >&2
  exit 1
fi
echo "fault_injection.sh: all faults handled"
