#!/usr/bin/env bash
# Every shipped case (cases/*.toml) starts and runs --duration 0.005 without error (the chute
# issue's check; CI runs it on the Release build). The test suite runs each for two steps.
#   scripts/check_cases.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build=${1:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0
count=0
for f in cases/*.toml; do
  count=$((count + 1))
  if ! "$build/chutelab" --quiet dem "$f" --duration 0.005 --out "$work/run.h5" 2>"$work/err"; then
    echo "check_cases: $f: $(cat "$work/err")" >&2
    failed=$((failed + 1))
  fi
done
echo "check_cases: $count cases, $failed failed"
[ "$failed" -eq 0 ]
