#!/usr/bin/env bash
# Multi-view ray casting against the view count and brick size (issue 5, thesis Figures
# 5.6-5.9): brute force, octree and brick light-field ray casters side by side in one run per
# quilt size, shading and view count, ESS brick sizes swept, early termination off (LFDVR
# terminates per sub-buffer only), images compared with brute force's.
#   bench/lightfield_bench.sh [QUILT ...]     # default 1024; results in out/bench/lightfield/
# Environment: VIEWS (default "1x1 2x2 4x4 8x6 16x16 32x32"), BRICKS (default 16,32,64,128),
# SHADING (default "false true"), GL, LIGHTFIELD_OUT (default out/bench/lightfield), WORKSPACE
# (default bench/workspaces/lightfield_casters.vfw, the strands 256^3; the frog:
# bench/workspaces/lightfield_casters_frog.vfw), CAMERA (the centre camera's keys set with the
# views; default the strands' camera, empty: the workspace's). Writes summary.json and lightfield.png (all runs so far),
# with LFDVR's counters (sub-buffers, atlas bytes, passes, pool upload) read from each run's log.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
VOXFLOW=${VOXFLOW:-build/release/apps/voxflow/voxflow}
QUILTS=${*:-1024}
VIEWS=${VIEWS:-"1x1 2x2 4x4 8x6 16x16 32x32"}
BRICKS=${BRICKS:-16,32,64,128}
SHADING=${SHADING:-"false true"}
GL=${GL:-auto}
OUT_DIR=${LIGHTFIELD_OUT:-out/bench/lightfield}
PYTHON=${PYTHON:-build/bench-venv/bin/python}
WORKSPACE=${WORKSPACE:-bench/workspaces/lightfield_casters.vfw}
CAMERA=${CAMERA-"camera: {lookFrom: [0.9, 0.5, 4.4], fovY: 20, near: 0.05, far: 20}, "}
[ -x "$PYTHON" ] || PYTHON=python3
for quilt in $QUILTS; do
  for shade in $SHADING; do
    for v in $VIEWS; do
      cols=${v%x*}
      rows=${v#*x}
      tw=$((quilt / cols))
      th=$((quilt / rows))
      out=$OUT_DIR/q${quilt}_shading-${shade}_${v}
      echo "== quilt ${quilt}^2, shading ${shade}, ${v} views, tiles ${tw}x${th}, bricks ${BRICKS} -> ${out}"
      mkdir -p "$out"
      "$VOXFLOW" bench "$WORKSPACE" --gl "$GL" \
        --set "eep.lightFieldCamera={${CAMERA}views: [$cols, $rows], parallax: full, viewCone: 30}" \
        --set "eep.tileSize=[$tw, $th]" --set "brute.shading=$shade" \
        --sweep ess.brickSize=$BRICKS --frames 1 --baseline brute --no-reference -o "$out" \
        2> "$out/log.txt"  # the processors' log: LFDVR's counters per configuration
    done
  done
done
if "$PYTHON" -c "import matplotlib" 2> /dev/null; then
  "$PYTHON" bench/plot_lightfield.py "$OUT_DIR"
else
  echo "no matplotlib for $PYTHON: no plot (make bench makes build/bench-venv)" >&2
fi
