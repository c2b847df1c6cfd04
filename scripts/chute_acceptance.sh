#!/usr/bin/env bash
# The chute issue's steady-run checks (not a CI test: about 10 minutes on 2 cores), recorded in
# docs/dem_chute_acceptance.md. Runs the chapter 3 base case at 30 deg for 0 and 16 rpm and reads
# their measurements:
#   - 0 rpm: the drained mass rate equals the feed within 5 % over the steady window, and the bed
#     height on the centreline decreases along the chute;
#   - 16 rpm: downstream of z = 0.3 m the bed is higher on the right (−x) than on the left (§3.5).
#   scripts/chute_acceptance.sh [BUILD_DIR] [DURATION_S]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build=${1:-build}
duration=${2:-2.0}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for rpm in 0 16; do
  echo "== cases/ch3_rect_30deg_${rpm}rpm.toml, ${duration} s"
  "$build/chutelab" dem "cases/ch3_rect_30deg_${rpm}rpm.toml" --duration "$duration" \
    --out "$work/run$rpm.h5" 2>&1 | grep -v '%)' | sed 's/^/  /'
done
/usr/bin/python3 - "$work" <<'PY'
import sys, h5py, numpy as np
work = sys.argv[1]
ok = True
def check(name, cond, text):
    global ok
    ok &= bool(cond)
    print(("PASS " if cond else "FAIL ") + name + ": " + text)
with h5py.File(f"{work}/run0.h5") as f:
    m = f["measurements"]
    fed, drained = m.attrs["fed_kg_s"], m.attrs["drained_kg_s"]
    check("0 rpm steady", m.attrs["steady"] == 1,
          f"window {m.attrs['t0_s']:.3g}-{m.attrs['t1_s']:.3g} s")
    check("0 rpm drained = fed [5 %]", abs(drained - fed) <= 0.05 * fed,
          f"fed {fed:.4g} kg/s, drained {drained:.4g} kg/s ({100 * (drained / fed - 1):+.2f} %)")
    z, x = m["column_z"][:], m["column_x"][:]
    h = m["bed_height"][:]
    centre = np.argmin(abs(x))
    stations = [0.2, 0.4, 0.6, 0.8]
    hs = [np.nanmean(h[(z > s - 0.025) & (z < s + 0.025), centre]) for s in stations]
    check("0 rpm bed height decreases", all(a > b for a, b in zip(hs, hs[1:])),
          "centreline " + ", ".join(f"{s:.1f} m: {v * 1000:.2f} mm" for s, v in zip(stations, hs)))
with h5py.File(f"{work}/run16.h5") as f:
    m = f["measurements"]
    z, x = m["column_z"][:], m["column_x"][:]
    h = m["bed_height"][:]
    down = z > 0.3
    left = np.nanmean(h[down][:, x > 0.02])    # +x: the left wall, looking downstream
    right = np.nanmean(h[down][:, x < -0.02])
    check("16 rpm higher on the right", right > left,
          f"z > 0.3 m, |x| > 0.02 m: right {right * 1000:.2f} mm, left {left * 1000:.2f} mm")
sys.exit(0 if ok else 1)
PY
