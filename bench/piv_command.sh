#!/usr/bin/env bash
# The whole `chutelab piv --sequence` command, start-up, TIFF loading and the HDF5 output
# included, on 100 pairs of 1080 x 170 px 16-bit TIFFs at the defaults (32 -> 16 px, 50 %, one
# repeat, uncertainty on): pairs per second on 1 and 2 threads, and the start-up alone. The
# frames are written twice: uncompressed, as cameras write them, and LZW-compressed with the
# horizontal predictor, as OpenCV writes them (decoding those costs about 1.3 ms a frame).
#
#   bench/piv_command.sh [PAIRS]      (default 100; needs build/chutelab and build/bench/piv_bench)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
pairs=${1:-100}
work=$(mktemp -d /tmp/chutelab_piv_command.XXXXXX)
trap 'rm -rf "$work"' EXIT
build/bench/piv_bench --write-frames "$work/raw" "$pairs"
build/bench/piv_bench --write-frames "$work/lzw" "$pairs" --lzw
seconds() { local start end; start=$(date +%s.%N); "$@" > /dev/null; end=$(date +%s.%N); echo "$end - $start" | bc -l; }
best=1000000000
for k in 1 2 3 4 5; do
  t=$(seconds build/chutelab --version)
  best=$(echo "if ($t < $best) $t else $best" | bc -l)
done
printf 'start-up (chutelab --version, best of 5): %.0f ms\n' "$(echo "$best * 1000" | bc -l)"
for format in raw lzw; do
  for threads in 1 2; do
    for run in 1 2; do
      t=$(seconds build/chutelab --quiet --threads "$threads" piv --sequence "$work/$format/frame_*.tif" \
        --out "$work/piv.h5")
      printf 'piv command, %d pairs, %s TIFFs, %d thread(s), run %d: %.1f pairs/s (%.2f s)\n' \
        "$pairs" "$format" "$threads" "$run" "$(echo "$pairs / $t" | bc -l)" "$t"
    done
  done
done
