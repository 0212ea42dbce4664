#!/usr/bin/env bash
# Multi-view ray casting against the view count at a fixed quilt size (issue 5, thesis Figures
# 5.6-5.9): brute force, octree and brick light-field ray casters side by side in one run per
# view count, ESS brick sizes swept, early termination off (LFDVR terminates per sub-buffer
# only), images compared with brute force's.
#   bench/lightfield_bench.sh [QUILT]     # default 1024; results in out/bench/lightfield/
# Environment: VIEWS (default "1x1 2x2 4x4 8x6 16x16"), BRICKS (default 16,32,64), GL.
set -euo pipefail
cd "$(dirname "$0")/.."
VOXFLOW=${VOXFLOW:-build/release/apps/voxflow/voxflow}
QUILT=${1:-1024}
VIEWS=${VIEWS:-"1x1 2x2 4x4 8x6 16x16"}
BRICKS=${BRICKS:-16,32,64}
GL=${GL:-auto}
for v in $VIEWS; do
  cols=${v%x*}
  rows=${v#*x}
  tw=$((QUILT / cols))
  th=$((QUILT / rows))
  out=out/bench/lightfield/q${QUILT}_${v}
  echo "== ${v} views, tiles ${tw}x${th} -> ${out}"
  "$VOXFLOW" bench bench/workspaces/lightfield_casters.vfw --gl "$GL" \
    --set "eep.lightFieldCamera={camera: {lookFrom: [0.9, 0.5, 4.4], fovY: 20, near: 0.05, far: 20}, views: [$cols, $rows], parallax: full, viewCone: 30}" \
    --set "eep.tileSize=[$tw, $th]" --sweep ess.brickSize=$BRICKS --frames 1 \
    --baseline brute --no-reference -o "$out" -q
done
python3 - "$QUILT" <<'PY'
import csv, glob, json, os, sys
quilt = sys.argv[1]
rows = []
for d in sorted(glob.glob(f"out/bench/lightfield/q{quilt}_*/bench.csv")):
    views = d.split("_")[-1].split("/")[0]
    for r in csv.DictReader(open(d)):
        rows.append({"views": views, "raycaster": r["raycaster"], "config": r["config"],
                     "wall_ms": float(r["wall_median_ms"]),
                     "speedup": r["speedup_vs_baseline"], "max_abs": r["max_abs_vs_baseline"]})
with open(f"out/bench/lightfield/summary_q{quilt}.json", "w") as f:
    json.dump(rows, f, indent=1)
for r in rows:
    print(f"{r['views']:>6} {r['raycaster']:>7} {r['config']:>18} {r['wall_ms']:10.1f} ms "
          f"x{float(r['speedup']):.2f}  max diff {float(r['max_abs'])*255:.3f}/255")
PY
