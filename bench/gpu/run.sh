#!/usr/bin/env bash
# The GPU run (issue 19, bench/README.md "The GPU run"): one script for a machine with an NVIDIA
# GPU. It checks that EGL renders on the GPU (and fails loudly if it fell back to llvmpipe), runs
# the stiff suite and `voxflow regress` there, then the light-field, BVH and peer benchmarks at
# sizes that fit the time budget, and writes one report under out/bench/gpu/: report.json and
# report.csv (each stage: status, seconds, what it measured), the benchmarks' own CSV/JSON and
# plots beside them, and gpu.txt (the renderer string and nvidia-smi's line).
#
#   bench/gpu/run.sh            # on the GPU machine: EGL must be the NVIDIA driver
#   bench/gpu/run.sh --cpu      # anywhere: llvmpipe, small sizes (shows the script works)
#
# Environment: BUDGET_S (default 480: the stages after the budget is spent are skipped and say
# so), VOXFLOW (the program; default build/release/apps/voxflow/voxflow, built if missing),
# OUT (default out/bench/gpu).
set -euo pipefail
cd "$(dirname "$0")/../.."
MODE=gpu
[[ "${1:-}" == "--cpu" ]] && MODE=cpu
[[ $# -gt 0 && "$1" != "--cpu" ]] && { echo "usage: bench/gpu/run.sh [--cpu]" >&2; exit 2; }
BUDGET_S=${BUDGET_S:-480}
OUT=${OUT:-out/bench/gpu}
VOXFLOW=${VOXFLOW:-build/release/apps/voxflow/voxflow}
START=$(date +%s)
mkdir -p "$OUT"
: > "$OUT/stages.tsv"

elapsed() { echo $(( $(date +%s) - START )); }
note() { echo "gpu run [$(elapsed) s]: $*" >&2; }

# stage NAME COMMAND...: runs it with its output in $OUT/NAME.log, records status and seconds;
# skipped once the budget is spent. A failing stage is recorded and the run goes on.
FAILED=0
stage() {
  local name=$1
  shift
  if (( $(elapsed) >= BUDGET_S )); then
    note "$name: skipped (the ${BUDGET_S} s budget is spent)"
    printf '%s\tskipped\t0\tbudget spent\n' "$name" >> "$OUT/stages.tsv"
    return 0
  fi
  note "$name: $*"
  local t0=$(date +%s) status=ok
  if ! "$@" > "$OUT/$name.log" 2>&1; then
    status=failed
    FAILED=1
    note "$name FAILED; the end of $OUT/$name.log:"
    tail -n 15 "$OUT/$name.log" >&2
  fi
  printf '%s\t%s\t%s\t%s\n' "$name" "$status" $(( $(date +%s) - t0 )) "$OUT/$name.log" \
    >> "$OUT/stages.tsv"
}

# 1. The program, built here if this machine has no build (the GPU machine starts bare).
if [[ ! -x "$VOXFLOW" ]]; then
  note "no $VOXFLOW: building (cmake --preset release)"
  { cmake --preset release > /dev/null && cmake --build build/release -j"$(nproc)"; } \
    > "$OUT/build.log" 2>&1 || { tail -n 30 "$OUT/build.log" >&2; echo "gpu run: build failed" >&2; exit 1; }
fi

# 2. Which GL renders: EGL must reach the GPU, not Mesa's llvmpipe.
GL=egl
probe_dir=$(mktemp -d)
if ! "$VOXFLOW" run workspaces/default.vfw --gl "$GL" --set eep.imageSize=[64,64] \
     -o "$probe_dir/probe.png" > "$OUT/gl.log" 2>&1; then
  cat "$OUT/gl.log" >&2
  echo "gpu run: EGL does not render here" >&2
  exit 3
fi
RENDERER=$(grep -m1 -i "EGL" "$OUT/gl.log" | sed 's/^GL: //' || true)
{ echo "renderer: $RENDERER"; command -v nvidia-smi > /dev/null &&
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true; } \
  > "$OUT/gpu.txt"
note "GL: $RENDERER"
if [[ "$MODE" == gpu ]] && grep -qiE "llvmpipe|softpipe|swrast" <<< "$RENDERER"; then
  echo "gpu run: EGL fell back to a software rasteriser ($RENDERER): no GPU measured." >&2
  echo "gpu run: check the NVIDIA driver's EGL vendor file, or run with --cpu on purpose." >&2
  exit 3
fi

# 3. Sizes: the GPU's, or small ones that show the script works on llvmpipe.
if [[ "$MODE" == gpu ]]; then
  LF_QUILTS="1024 2048"; LF_VIEWS="8x6 16x16 32x32"; LF_BRICKS=8,16,32,64
  FROG_QUILTS="1024"; FROG_VIEWS="16x16 32x32"; FROG_BRICKS=8,16,32
  BVH_VIEWS=6; BVH_BRICKS=8,16; BVH_SAMPLING=dense,pool; BVH_TRAVERSAL=grid,frontier,restart
  PEER_SIZE=512; PEER_FRAMES=5
  PEER_ROUNDS=3
else
  LF_QUILTS="256"; LF_VIEWS="4x4"; LF_BRICKS=32
  FROG_QUILTS="256"; FROG_VIEWS="4x4"; FROG_BRICKS=16
  BVH_VIEWS=1; BVH_BRICKS=16; BVH_SAMPLING=dense; BVH_TRAVERSAL=grid,frontier
  PEER_SIZE=128; PEER_FRAMES=1; PEER_ROUNDS=1
fi

# 4. Correctness on this GL first: the stiff suite and the regression renders.
STIFF_TESTS=build/release/tests/voxflow_stiff_tests
# The stiff suite's GL is the auto backend's, EGL first (the GPU's driver here).
stiff() {
  "$STIFF_TESTS" --gtest_filter="$1" --gtest_brief=1 | tee /dev/stderr |
    grep -qE '^\[  PASSED  \] [1-9]'  # some test ran, and all of them passed
}
if [[ -x "$STIFF_TESTS" ]]; then
  filter='Cases/StiffSuite.*'
  [[ "$MODE" == cpu ]] && filter='Cases/StiffSuite.*opaque*:Cases/StiffSuite.*nan*'
  stage stiff stiff "$filter"
else
  printf 'stiff\tskipped\t0\tno test build (%s)\n' "$STIFF_TESTS" >> "$OUT/stages.tsv"
fi
stage regress "$VOXFLOW" regress --gl "$GL" -o "$OUT/regress"

# 5. The benchmarks (each writes its CSV/JSON and plots under $OUT).
stage lightfield env GL="$GL" VIEWS="$LF_VIEWS" BRICKS="$LF_BRICKS" SHADING="false true" \
  LIGHTFIELD_OUT="$OUT/lightfield" bench/lightfield_bench.sh $LF_QUILTS
FROG_FILE="${VOXFLOW_DATA:-$HOME/.cache/voxflow/data}/frog_tissues.vti"
if [[ -f "$FROG_FILE" ]]; then
  stage lightfield_frog env GL="$GL" VIEWS="$FROG_VIEWS" BRICKS="$FROG_BRICKS" \
    SHADING="false true" WORKSPACE=bench/workspaces/lightfield_casters_frog.vfw CAMERA= \
    LIGHTFIELD_OUT="$OUT/lightfield_frog" bench/lightfield_bench.sh $FROG_QUILTS
else
  note "lightfield_frog: skipped (no $FROG_FILE: make data)"
  printf 'lightfield_frog\tskipped\t0\tno frog_tissues.vti (make data)\n' >> "$OUT/stages.tsv"
fi
stage bvh_render env GL="$GL" VIEWS="$BVH_VIEWS" BRICKS="$BVH_BRICKS" SAMPLING="$BVH_SAMPLING" \
  TRAVERSAL="$BVH_TRAVERSAL" \
  BVH_OUT="$OUT/bvh_render" bench/bvh_render_bench.sh
if [[ -x build/peers-venv/bin/python ]]; then
  stage peers build/peers-venv/bin/python bench/peers/peer_bench.py --voxflow "$VOXFLOW" \
    --size "$PEER_SIZE" --frames "$PEER_FRAMES" --rounds "$PEER_ROUNDS" --out "$OUT/peers"
else
  note "peers: skipped (no build/peers-venv: make bench-peers makes it, from PyPI)"
  printf 'peers\tskipped\t0\tno build/peers-venv (make bench-peers)\n' >> "$OUT/stages.tsv"
fi

# 6. The report.
python3 - "$OUT" "$MODE" "$RENDERER" "$(elapsed)" <<'PY'
import csv, json, pathlib, sys
out, mode, renderer, seconds = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3], int(sys.argv[4])
stages = [dict(zip(("stage", "status", "seconds", "detail"), line.rstrip("\n").split("\t")))
          for line in (out / "stages.tsv").read_text().splitlines() if line]
for s in stages:
    s["seconds"] = int(s["seconds"])
    s["results"] = sorted(str(p.relative_to(out)) for p in (out / s["stage"]).rglob("*")
                          if p.suffix in (".csv", ".json", ".png")) if (out / s["stage"]).is_dir() else []
report = {"mode": mode, "renderer": renderer, "seconds": seconds, "stages": stages,
          "gpu": (out / "gpu.txt").read_text()}
(out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
with open(out / "report.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["stage", "status", "seconds", "detail"])
    for s in stages:
        w.writerow([s["stage"], s["status"], s["seconds"], s["detail"]])
print(f"gpu run ({mode}, {renderer}): {seconds} s")
for s in stages:
    print(f"  {s['stage']:10s} {s['status']:8s} {s['seconds']:5d} s  {s['detail']}")
print(f"report: {out / 'report.json'}")
PY
rm -rf "$probe_dir"
exit $FAILED
