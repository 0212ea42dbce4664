#!/usr/bin/env bash
# make fuzz: builds the fuzz preset, writes the seed corpus, runs every fuzz target for
# FUZZ_SECONDS (default 60) and fails on any crash, leak, timeout or out-of-memory.
#   FUZZ_SECONDS=10 FUZZ_TARGETS="nifti nrrd" FUZZ_JOBS=2 tests/fuzz/run.sh
# FUZZ_RUNS=N instead runs N inputs per target with a fixed seed from the seeds and stored
# regressions only (a fresh corpus): the same inputs on every machine, as CI needs.
# Writes build/fuzz/report/summary.csv (executions, coverage of the reader sources) and keeps
# each target's growing corpus in build/fuzz/corpus/TARGET; findings go to
# build/fuzz/artifacts/TARGET/ (copy them to tests/fuzz/regressions/TARGET/ once fixed).
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS_EACH=${FUZZ_SECONDS:-60}
JOBS=${FUZZ_JOBS:-2}
scripts/install-deps.sh --fuzz
[[ -f build/fuzz/build.ninja ]] || cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j2
BIN=build/fuzz/tests/fuzz
OUT=build/fuzz
TARGETS=${FUZZ_TARGETS:-$(cat "$OUT/fuzz-targets.txt" | tr ';' ' ')}
rm -rf "$OUT/seeds" "$OUT/report"
mkdir -p "$OUT/report"
"$BIN/voxflow_fuzz_seeds" "$OUT/seeds" . >/dev/null

LIMIT=(-max_total_time="$SECONDS_EACH")
CORPUS_ROOT="$OUT/corpus"
if [[ -n "${FUZZ_RUNS:-}" ]]; then
  LIMIT=(-runs="$FUZZ_RUNS" -seed=1)
  CORPUS_ROOT="$OUT/corpus-fixed"
  rm -rf "$CORPUS_ROOT"
fi

run_one() {
  local t=$1
  local corpus="$CORPUS_ROOT/$t" artifacts="$OUT/artifacts/$t/" log="$OUT/report/$t.log"
  mkdir -p "$corpus" "$artifacts"
  [[ -d "$OUT/seeds/$t" ]] && cp -n "$OUT/seeds/$t"/* "$corpus"/ 2>/dev/null || true
  [[ -d "tests/fuzz/regressions/$t" ]] && find "tests/fuzz/regressions/$t" -type f ! -name '*.md' \
    -exec cp -n {} "$corpus"/ \; || true
  local dict=()
  [[ -f "tests/fuzz/dict/$t.dict" ]] && dict=(-dict="tests/fuzz/dict/$t.dict")
  # -rss_limit_mb above the 256 MiB budget the targets set; -timeout per input, and the CPU
  # bound of the isolated parsers (OpenVDB, GDCM) below it, so a parser's loop is their error.
  local rc=0
  VOXFLOW_ISOLATED_CPU_SECONDS=5 \
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 \
  LSAN_OPTIONS=suppressions=tests/lsan.supp:print_suppressions=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$BIN/voxflow_fuzz_$t" "$corpus" "${dict[@]}" "${LIMIT[@]}" \
    -rss_limit_mb=2048 -timeout=10 -artifact_prefix="$artifacts" -print_final_stats=1 \
    -print_coverage=1 -close_fd_mask=3 >"$log" 2>&1 || rc=$?
  echo "$rc" >"$OUT/report/$t.rc"
}

if [[ -n "${FUZZ_RUNS:-}" ]]; then EACH="$FUZZ_RUNS inputs (seed 1)"; else EACH="$SECONDS_EACH s"; fi
echo "voxflow fuzz: $EACH per target, $JOBS at a time: $TARGETS"
running=0
for t in $TARGETS; do
  run_one "$t" &
  running=$((running + 1))
  if (( running >= JOBS )); then wait -n; running=$((running - 1)); fi
done
wait

python3 tests/fuzz/summarise.py "$OUT/report" $TARGETS
