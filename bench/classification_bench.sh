#!/usr/bin/env bash
# Issue 14: error against run time of point-sampled and pre-integrated classification on narrow
# transfer functions (three peaks 1% of the range wide and a one-texel spike), on a generated
# 128^3 blob and on the Colin27 head (`make data`), against the converged reference (its own
# error estimate in every row), and pre-integration refined along the trilinear field at rates 1
# and 2. Results, CSV/JSON and plots: out/bench/classification/<name>/.
#
#   SIZE=256 bench/classification_bench.sh        # image size (default 256; 512 takes hours)
set -euo pipefail
cd "$(dirname "$0")/.."
V=${VOXFLOW:-build/release/apps/voxflow/voxflow}
SIZE=${SIZE:-256}
OUT=${OUT:-out/bench/classification}
DATA=${VOXFLOW_DATA:-$HOME/.cache/voxflow/data}
for w in narrow_peaks_generated narrow_peaks_mri; do
  if [[ $w == narrow_peaks_mri && ! -f "$DATA/ch2.nii.gz" ]]; then
    echo "skipping $w: run 'make data' for ch2.nii.gz"
    continue
  fi
  echo "== $w at ${SIZE}x${SIZE}"
  "$V" bench "bench/workspaces/$w.vfw" --set "eep.imageSize=[$SIZE,$SIZE]" \
    --sweep raycaster.samplingRate=1,2,4,8,16 \
    --sweep raycaster.classification=pointwise,preintegrated \
    --frames "${FRAMES:-1}" --reference-rate "${REF_RATE:-8}" \
    --reference-max-rate "${REF_MAX:-64}" -o "$OUT/$w"
  # Refined pre-integration at rate 1 against plain at 1, 8 and 16, four ray casters side by side
  # in one workspace (2048-entry tables).
  r=refined_${w#narrow_peaks_}
  echo "== $r at ${SIZE}x${SIZE}"
  "$V" bench "bench/workspaces/$r.vfw" --set "eep.imageSize=[$SIZE,$SIZE]" \
    --frames "${FRAMES:-3}" --reference-rate "${REF_RATE_REFINED:-4}" \
    --reference-max-rate "${REF_MAX:-64}" -o "$OUT/$r"
done
