#!/usr/bin/env bash
# voxflow-mpi on 1 to 4 ranks against voxflow on one process (docs/distributed.md): the brute
# force, octree and BVH workspaces (shaded and not, perspective), the light-field caster's
# Looking Glass quilt and panel (also view-parallel), a raw NRRD read in parts, a sequence of raw
# NRRD frames read in parts, a frame-parallel sequence, early termination off, each
# picture within 1/255 of the one-process picture; then a rank that cannot read its volume must
# end every rank with one message naming it, a non-zero exit and no output. "Within 1/255" is
# checked as under 1.5/255: regrouped float sums may round a channel to the next 8-bit level.
# usage: mpi_run.sh VOXFLOW VOXFLOW_MPI OUT_DIR   (from the source tree)
set -euo pipefail
voxflow=$1
voxflow_mpi=$2
out=$3
# One llvmpipe thread a rank on a small machine; Open MPI refuses root and more ranks than cores
# unless told.
export LP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
mpirun=${MPIRUN:-mpirun}
rm -rf "$out"
mkdir -p "$out"
fail() { echo "mpi_run: FAIL: $*" >&2; exit 1; }

small=(--set 'eep.imageSize=[160,128]' --set raycaster.ertThreshold=1)
for ws in default strands_octree strands_bvh nrrd; do
  "$voxflow" run "workspaces/$ws.vfw" -q -o "$out/${ws}_single.png" "${small[@]}"
  for n in 1 2 3 4; do
    "$mpirun" -n "$n" "$voxflow_mpi" run "workspaces/$ws.vfw" -o "$out/${ws}_$n.png" \
      "${small[@]}" > "$out/${ws}_$n.log" 2>&1 || { cat "$out/${ws}_$n.log" >&2; fail "$ws on $n ranks"; }
    grep -q "^ranks: $n (parallel: data, " "$out/${ws}_$n.log" || fail "$ws on $n ranks: no table of the ranks"
    "$voxflow" compare "$out/${ws}_single.png" "$out/${ws}_$n.png" --threshold 1.5/255 \
      > "$out/${ws}_$n.compare" || { cat "$out/${ws}_$n.compare" >&2; fail "$ws on $n ranks differs"; }
    echo "mpi_run: $ws on $n ranks: $(grep max_abs "$out/${ws}_$n.compare")"
  done
done

# Every compositing method on 4 ranks (auto above took binary swap there, tree swap on 3).
grep -q "binary swap" "$out/default_4.log" || fail "4 ranks did not composite by binary swap"
grep -q "tree swap" "$out/default_3.log" || fail "3 ranks did not composite by tree swap"
"$mpirun" -n 4 "$voxflow_mpi" run workspaces/strands_octree.vfw -o "$out/direct_4.png" \
  "${small[@]}" --compositing direct > "$out/direct_4.log" 2>&1 ||
  { cat "$out/direct_4.log" >&2; fail "direct send on 4 ranks"; }
"$voxflow" compare "$out/strands_octree_single.png" "$out/direct_4.png" --threshold 1.5/255 \
  > "$out/direct_4.compare" || { cat "$out/direct_4.compare" >&2; fail "direct send on 4 ranks differs"; }
echo "mpi_run: strands_octree, direct send on 4 ranks: $(grep max_abs "$out/direct_4.compare")"
"$mpirun" -n 4 "$voxflow_mpi" run workspaces/strands_octree.vfw -o "$out/tree_4.png" \
  "${small[@]}" --compositing tree-swap > "$out/tree_4.log" 2>&1 ||
  { cat "$out/tree_4.log" >&2; fail "tree swap on 4 ranks"; }
"$voxflow" compare "$out/strands_octree_single.png" "$out/tree_4.png" --threshold 1.5/255 \
  > "$out/tree_4.compare" || { cat "$out/tree_4.compare" >&2; fail "tree swap on 4 ranks differs"; }
echo "mpi_run: strands_octree, tree swap forced on 4 ranks: $(grep max_abs "$out/tree_4.compare")"

# Through the brick pool each rank holds only the bricks near its piece: the same picture.
pool=(--set raycaster.volumeSampling=pool --set raycaster.poolBrickSize=8)
"$voxflow" run workspaces/strands_octree.vfw -q -o "$out/pool_single.png" "${small[@]}" "${pool[@]}"
"$mpirun" -n 3 "$voxflow_mpi" run workspaces/strands_octree.vfw -o "$out/pool_3.png" "${small[@]}" \
  "${pool[@]}" > "$out/pool_3.log" 2>&1 || { cat "$out/pool_3.log" >&2; fail "the pool on 3 ranks"; }
"$voxflow" compare "$out/pool_single.png" "$out/pool_3.png" --threshold 1.5/255 > "$out/pool_3.compare" ||
  { cat "$out/pool_3.compare" >&2; fail "the pool on 3 ranks differs"; }
echo "mpi_run: strands_octree through the pool on 3 ranks: $(grep max_abs "$out/pool_3.compare")"

# Each rank reads only what its piece needs from a raw NRRD (the shipped torus, decompressed):
# its share of the block layers for the ranges, then its piece's voxels with their apron; its
# GPU holds only those (dense) or the bricks near its piece (pool). The same picture; on 4 ranks
# each rank reads less than the whole file and its GPU holds less than one rank's.
raw_file="$(cd "$out" && pwd)/torus_raw.nrrd"
python3 - "$raw_file" <<'EOF'
import gzip, sys
data = open("data/torus.nrrd", "rb").read()
end = data.index(b"\n\n") + 2
header = data[:end].replace(b"encoding: gzip", b"encoding: raw")
open(sys.argv[1], "wb").write(header + gzip.decompress(data[end:]))
EOF
raw=(--set "source.file=\"$raw_file\"")
whole_mib=$(python3 -c "print(64 * 64 * 40 / 2**20)")  # the torus's u8 voxels
"$voxflow" run workspaces/nrrd.vfw -q -o "$out/raw_single.png" "${small[@]}" "${raw[@]}"
for case in dense_1 dense_2 dense_4 pool_3; do
  n=${case#*_}
  extra=()
  [[ $case == pool_* ]] && extra=(--set raycaster.volumeSampling=pool --set raycaster.poolBrickSize=8)
  "$mpirun" -n "$n" "$voxflow_mpi" run workspaces/nrrd.vfw -o "$out/raw_$case.png" "${small[@]}" \
    "${raw[@]}" "${extra[@]}" > "$out/raw_$case.log" 2>&1 ||
    { cat "$out/raw_$case.log" >&2; fail "reading in parts, $case"; }
  "$voxflow" compare "$out/raw_single.png" "$out/raw_$case.png" --threshold 1.5/255 \
    > "$out/raw_$case.compare" || { cat "$out/raw_$case.compare" >&2; fail "reading in parts, $case differs"; }
  # The rank rows: rank, bricks, active, read MiB, volume MiB, ...
  awk '/^ *[0-9]+ +[0-9]+ +[0-9]+ +/ {print $4, $5}' "$out/raw_$case.log" > "$out/raw_$case.read"
  [[ $(wc -l < "$out/raw_$case.read") -eq $n ]] || { cat "$out/raw_$case.log" >&2; fail "$case: no row per rank"; }
  while read -r read_mib volume_mib; do
    [[ $read_mib != whole ]] || fail "$case: a rank read the raw NRRD whole"
    if [[ $n -eq 4 ]]; then
      python3 -c "import sys; sys.exit(not ($read_mib < 0.9 * $whole_mib))" ||
        fail "$case: a rank read $read_mib MiB of a $whole_mib MiB volume"
    fi
  done < "$out/raw_$case.read"
  echo "mpi_run: reading in parts, $case: $(grep max_abs "$out/raw_$case.compare"); read and GPU MiB per rank: $(tr '\n' ' ' < "$out/raw_$case.read")"
done
one_rank_gpu=$(awk '{print $2}' "$out/raw_dense_1.read")
while read -r read_mib volume_mib; do
  python3 -c "import sys; sys.exit(not ($volume_mib < 0.75 * $one_rank_gpu))" ||
    fail "dense on 4 ranks: a rank's GPU holds $volume_mib MiB against $one_rank_gpu on one rank"
done < "$out/raw_dense_4.read"
grep -q "cannot be read in parts" "$out/nrrd_2.log" || fail "the gzip NRRD's ranks did not say they read it whole"

# Data parallel over a sequence of raw NRRD frames (the torus, then shifted by 5 voxels): each
# rank reads only its piece of each frame, and each frame equals one process's.
mkdir -p "$out/seq_frames" "$out/seqd_single" "$out/seqd_3"
python3 - "$raw_file" "$out/seq_frames" <<'EOF'
import sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"\n\n") + 2
header, voxels = data[:end], data[end:]
rows = [voxels[i:i + 64] for i in range(0, len(voxels), 64)]
open(f"{sys.argv[2]}/torus_0.nrrd", "wb").write(header + voxels)
open(f"{sys.argv[2]}/torus_1.nrrd", "wb").write(header + b"".join(r[-5:] + r[:-5] for r in rows))
EOF
seqd=(--frames 0:1 --set 'eep.imageSize=[96,96]' --set raycaster.ertThreshold=1
  --set "source.files=\"$(cd "$out" && pwd)/seq_frames/torus_%d.nrrd\"")
"$voxflow" run workspaces/sequence.vfw -q -o "$out/seqd_single/seq.png" "${seqd[@]}"
"$mpirun" -n 3 "$voxflow_mpi" run workspaces/sequence.vfw --parallel data -o "$out/seqd_3/seq.png" \
  "${seqd[@]}" > "$out/seqd_3.log" 2>&1 || { cat "$out/seqd_3.log" >&2; fail "a sequence's frames in pieces on 3 ranks"; }
grep -q "reading the frames in parts" "$out/seqd_3.log" || { cat "$out/seqd_3.log" >&2; fail "the frames were not read in parts"; }
awk '/^ *[0-9]+ +[0-9]+ +[0-9]+ +/ {print $4}' "$out/seqd_3.log" > "$out/seqd_3.read"
[[ $(wc -l < "$out/seqd_3.read") -ge 3 ]] || { cat "$out/seqd_3.log" >&2; fail "a sequence in pieces: no row per rank"; }
! grep -q whole "$out/seqd_3.read" || fail "a sequence in pieces: a rank read a frame whole"
for f in 0000 0001; do
  "$voxflow" compare "$out/seqd_single/seq_$f.png" "$out/seqd_3/seq_$f.png" --threshold 1.5/255 \
    > "$out/seqd_$f.compare" || { cat "$out/seqd_$f.compare" >&2; fail "frame $f in pieces on 3 ranks differs"; }
done
echo "mpi_run: a sequence's frames 0 and 1 in pieces on 3 ranks, each read in parts: $(grep max_abs "$out/seqd_0001.compare"); read MiB per rank: $(tr '\n' ' ' < "$out/seqd_3.read")"

# The light-field caster over a Looking Glass quilt, then swizzled: both exports on 3 ranks.
lg=(--set eep.quiltScale=0.25 --set raycaster.ertThreshold=1)
mkdir -p "$out/lg_single" "$out/lg_3"
"$voxflow" run workspaces/lookingglass_portrait.vfw -q -o "$out/lg_single" "${lg[@]}"
"$mpirun" -n 3 "$voxflow_mpi" run workspaces/lookingglass_portrait.vfw -o "$out/lg_3" "${lg[@]}" \
  > "$out/lg_3.log" 2>&1 || { cat "$out/lg_3.log" >&2; fail "the light field on 3 ranks"; }
for f in "$out"/lg_single/*.png; do
  "$voxflow" compare "$f" "$out/lg_3/$(basename "$f")" --threshold 1.5/255 > "$out/lg_3.compare" ||
    { cat "$out/lg_3.compare" >&2; fail "$(basename "$f") on 3 ranks differs"; }
  echo "mpi_run: $(basename "$f") on 3 ranks: $(grep max_abs "$out/lg_3.compare")"
done

# View parallel: 3 ranks share the Looking Glass quilt's views (the whole volume each), rank 0
# gathers them and swizzles the panel: both exports equal to one process's, 0/255 (each view is
# one process's render). A one-view workspace is rank 0's alone: the same picture.
mkdir -p "$out/lg_views_3"
"$mpirun" -n 3 "$voxflow_mpi" run workspaces/lookingglass_portrait.vfw -o "$out/lg_views_3" \
  --parallel views "${lg[@]}" > "$out/lg_views_3.log" 2>&1 ||
  { cat "$out/lg_views_3.log" >&2; fail "views on 3 ranks"; }
grep -q "^ranks: 3 (parallel: views)$" "$out/lg_views_3.log" || fail "views on 3 ranks: no table"
views=$(awk '/^ *[0-9]+ +[0-9]+ +[0-9]+ +[0-9.]+ +[0-9.]+ +[0-9.]+$/ {s += $2} END {print s}' "$out/lg_views_3.log")
[[ $views -eq 48 ]] || { cat "$out/lg_views_3.log" >&2; fail "views on 3 ranks rendered $views views, not the quilt's 48"; }
for f in "$out"/lg_single/*.png; do
  [[ $f == *.diff.png ]] && continue  # compare's difference images from above
  "$voxflow" compare "$f" "$out/lg_views_3/$(basename "$f")" --threshold 0 > "$out/lg_views_3.compare" ||
    { cat "$out/lg_views_3.compare" >&2; fail "$(basename "$f"), views on 3 ranks, differs"; }
done
"$mpirun" -n 2 "$voxflow_mpi" run workspaces/default.vfw -o "$out/views_default_2.png" \
  --parallel views "${small[@]}" > "$out/views_default_2.log" 2>&1 ||
  { cat "$out/views_default_2.log" >&2; fail "one view, views on 2 ranks"; }
"$voxflow" compare "$out/default_single.png" "$out/views_default_2.png" --threshold 0 > /dev/null ||
  fail "one view, views on 2 ranks, differs"
echo "mpi_run: views over 3 ranks (the quilt, the panel) and one view over 2: equal to one process"

# bench over ranks: every render in pieces, rank 0 writes bench.csv/json and ranks.csv/json
# (one row per rank), the samples per frame summed over the ranks (early termination off: equal
# to one process's count).
bench=(--no-reference --frames 1 --rounds 1 --set 'eep.imageSize=[64,64]' --set raycaster.ertThreshold=1 -q)
"$voxflow" bench workspaces/strands_octree.vfw -o "$out/bench_single" "${bench[@]}" > /dev/null
"$mpirun" -n 2 "$voxflow_mpi" bench workspaces/strands_octree.vfw -o "$out/bench_2" "${bench[@]}" \
  > "$out/bench_2.log" 2>&1 || { cat "$out/bench_2.log" >&2; fail "bench on 2 ranks"; }
[[ -f $out/bench_2/bench.csv && -f $out/bench_2/ranks.json ]] || fail "bench on 2 ranks wrote no results"
[[ $(wc -l < "$out/bench_2/ranks.csv") -eq 3 ]] || { cat "$out/bench_2/ranks.csv" >&2; fail "bench on 2 ranks: not one row per rank"; }
samples() { grep -o '"samples_per_frame": [0-9.e+]*' "$1" | head -1 | awk '{print $2}'; }
[[ $(samples "$out/bench_2/bench.json") == $(samples "$out/bench_single/bench.json") ]] ||
  fail "bench on 2 ranks: $(samples "$out/bench_2/bench.json") samples a frame against one process's $(samples "$out/bench_single/bench.json")"
echo "mpi_run: bench on 2 ranks: results and a row per rank written, $(samples "$out/bench_2/bench.json") samples a frame as in one process"

# Frame parallel: 3 ranks share frames 0 to 4 of a sequence, each writing its own.
seq=(--frames 0:4 --set 'eep.imageSize=[96,96]')
mkdir -p "$out/seq_single" "$out/seq_3"
"$voxflow" run workspaces/sequence.vfw -q -o "$out/seq_single/seq.png" "${seq[@]}"
"$mpirun" -n 3 "$voxflow_mpi" run workspaces/sequence.vfw -o "$out/seq_3/seq.png" "${seq[@]}" \
  > "$out/seq_3.log" 2>&1 || { cat "$out/seq_3.log" >&2; fail "frames on 3 ranks"; }
grep -q "^ranks: 3 (parallel: frames)$" "$out/seq_3.log" || fail "frames on 3 ranks: no table"
for f in 0000 0001 0002 0003 0004; do
  "$voxflow" compare "$out/seq_single/seq_$f.png" "$out/seq_3/seq_$f.png" --threshold 0 \
    > /dev/null || fail "frame $f on 3 ranks differs or is missing"
done
echo "mpi_run: frames 0 to 4 on 3 ranks: all written, equal to one process"

# Rank 1 (then rank 0) cannot read its volume: every rank ends, one message, no picture. Then
# rank 1 again while rank 0 reads the raw NRRD in parts, so rank 0 waits to merge the ranges.
for case in 1 0 raw; do
  bad=${case/raw/1}
  args=(run workspaces/nrrd.vfw -q -o "$out/failed_$case.png")
  [[ $case == raw ]] && args+=("${raw[@]}")
  missing=(--set 'source.file="missing-piece.nrrd"')
  if [[ $bad == 1 ]]; then
    set +e
    "$mpirun" -n 1 "$voxflow_mpi" "${args[@]}" : -n 1 "$voxflow_mpi" "${args[@]}" "${missing[@]}" \
      > "$out/failed_$case.log" 2>&1
    rc=$?
    set -e
  else
    set +e
    "$mpirun" -n 1 "$voxflow_mpi" "${args[@]}" "${missing[@]}" : -n 2 "$voxflow_mpi" "${args[@]}" \
      > "$out/failed_$case.log" 2>&1
    rc=$?
    set -e
  fi
  [[ $rc -ne 0 ]] || fail "a failed rank $bad ($case): exit status 0"
  [[ ! -e "$out/failed_$case.png" ]] || fail "a failed rank $bad ($case): the picture was written"
  messages=$(grep -c "voxflow: error:" "$out/failed_$case.log" || true)
  [[ $messages == 1 ]] || { cat "$out/failed_$case.log" >&2; fail "a failed rank $bad ($case): $messages messages"; }
  grep -q "missing-piece.nrrd" "$out/failed_$case.log" || fail "a failed rank $bad ($case): the message does not name the file"
  if [[ $bad == 1 ]]; then
    # The other rank's failure in its own words: no local processor or property before it.
    grep -q "^voxflow: error: rank 1 of 2 failed: " "$out/failed_$case.log" ||
      fail "the message does not start by naming rank 1"
  fi
  echo "mpi_run: a failed rank $bad ($case): exit $rc, $(grep 'voxflow: error:' "$out/failed_$case.log")"
done
echo "mpi_run: ok"
