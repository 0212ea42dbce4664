#!/usr/bin/env bash
# Octree against brute force (issue 4): 512x512, a 36-step orbit, the thin-strand and the
# dense-blob generators, brick sizes 8 to 64, side by side in one run per volume. Images are
# compared with the brute-force ray caster's (max |octree - brute|), not with the reference
# renderer: the octree takes the same samples, so "equal error" is checked directly.
#
#   bench/octree_bench.sh [SIZES...]      # default: 256 512; results in out/bench/octree/
# Environment: VIEWS (default 36), BRICKS (default 8,16,32,64), GL (default auto).
set -euo pipefail
cd "$(dirname "$0")/.."
VOXFLOW=${VOXFLOW:-build/release/apps/voxflow/voxflow}
VIEWS=${VIEWS:-36}
BRICKS=${BRICKS:-8,16,32,64}
GL=${GL:-auto}
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(256 512)
for size in "${sizes[@]}"; do
  for gen in strands blob; do
    out=out/bench/octree/${gen}_${size}
    echo "== ${gen} ${size}^3, bricks ${BRICKS}, ${VIEWS} views -> ${out}"
    "$VOXFLOW" bench bench/workspaces/octree_vs_brute_force.vfw --gl "$GL" \
      --set source.generator=$gen --set "source.dimensions=[$size,$size,$size]" \
      --sweep ess.brickSize=$BRICKS --orbit "$VIEWS" --frames 1 --warm-up-once \
      --baseline brute --no-reference -o "$out"
  done
done
