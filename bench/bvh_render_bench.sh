#!/usr/bin/env bash
# BVH against octree and brute force over an orbit (issue 6): thin strands 256^3, 512x512,
# shaded, rate 2, side by side in one run per transfer function, sweeping the volume storage
# (dense texture, brick pool: all three ray casters use the same one), the BVH's clustering
# (run merging, one box per brick) and the brick size. Two transfer functions activate the same
# bricks (same value range with opacity > 0) but give much and little early ray termination.
# Images are compared with brute force's (max |caster - brute|).
#   bench/bvh_render_bench.sh            # results in out/bench/bvh_render/{opaque,faint}/
# Environment: VIEWS (default 6), BRICKS (default 8,16), SAMPLING (default dense,pool),
# TRAVERSAL (the BVH's, default grid,frontier,restart), GL, BVH_OUT (default out/bench/bvh_render).
set -euo pipefail
cd "$(dirname "$0")/.."
VOXFLOW=${VOXFLOW:-build/release/apps/voxflow/voxflow}
VIEWS=${VIEWS:-6}
BRICKS=${BRICKS:-8,16}
SAMPLING=${SAMPLING:-dense,pool}
TRAVERSAL=${TRAVERSAL:-grid,frontier,restart}
GL=${GL:-auto}
OUT_DIR=${BVH_OUT:-out/bench/bvh_render}
# Opacity from 0.2 up in both; "opaque" saturates within a few samples, "faint" never does.
OPAQUE='[{value: 0.0, color: [0, 0, 0, 0]}, {value: 0.2, color: [0.2, 0.7, 0.3, 0]}, {value: 0.3, color: [0.3, 0.85, 0.35, 1.0]}, {value: 1.0, color: [1.0, 0.95, 0.6, 1.0]}]'
FAINT='[{value: 0.0, color: [0, 0, 0, 0]}, {value: 0.2, color: [0.2, 0.7, 0.3, 0]}, {value: 0.3, color: [0.3, 0.85, 0.35, 0.02]}, {value: 1.0, color: [1.0, 0.95, 0.6, 0.05]}]'
for tf in opaque faint; do
  out=$OUT_DIR/$tf
  value=$OPAQUE
  [ "$tf" = faint ] && value=$FAINT
  echo "== transfer function: $tf -> $out"
  "$VOXFLOW" bench bench/workspaces/bvh_vs_octree.vfw --gl "$GL" \
    --set "brute.transferFunction=$value" \
    --sweep brute.volumeSampling=$SAMPLING --sweep bvh.clustering=runs,off --sweep bvh.traversal=$TRAVERSAL \
    --sweep ess.brickSize=$BRICKS --orbit "$VIEWS" --frames 1 --warm-up-once \
    --baseline brute --no-reference -o "$out"
done
