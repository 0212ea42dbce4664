#!/usr/bin/env bash
# voxflow-mpi on 1 to 4 ranks against voxflow on one process (docs/distributed.md): the brute
# force, octree and BVH workspaces (shaded and not, perspective), early termination off, each
# picture within 1/255 of the one-process picture; then a rank that cannot read its volume must
# end every rank with one message naming it, a non-zero exit and no output.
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
    grep -q "^ranks: $n$" "$out/${ws}_$n.log" || fail "$ws on $n ranks: no table of the ranks"
    "$voxflow" compare "$out/${ws}_single.png" "$out/${ws}_$n.png" --threshold 1/255 \
      > "$out/${ws}_$n.compare" || { cat "$out/${ws}_$n.compare" >&2; fail "$ws on $n ranks differs"; }
    echo "mpi_run: $ws on $n ranks: $(grep max_abs "$out/${ws}_$n.compare")"
  done
done

# Rank 1 (then rank 0) cannot read its volume: every rank ends, one message, no picture.
for bad in 1 0; do
  args=(run workspaces/nrrd.vfw -q -o "$out/failed_$bad.png")
  missing=(--set 'source.file="missing-piece.nrrd"')
  if [[ $bad == 1 ]]; then
    set +e
    "$mpirun" -n 1 "$voxflow_mpi" "${args[@]}" : -n 1 "$voxflow_mpi" "${args[@]}" "${missing[@]}" \
      > "$out/failed_$bad.log" 2>&1
    rc=$?
    set -e
  else
    set +e
    "$mpirun" -n 1 "$voxflow_mpi" "${args[@]}" "${missing[@]}" : -n 2 "$voxflow_mpi" "${args[@]}" \
      > "$out/failed_$bad.log" 2>&1
    rc=$?
    set -e
  fi
  [[ $rc -ne 0 ]] || fail "a failed rank $bad: exit status 0"
  [[ ! -e "$out/failed_$bad.png" ]] || fail "a failed rank $bad: the picture was written"
  messages=$(grep -c "voxflow: error:" "$out/failed_$bad.log" || true)
  [[ $messages == 1 ]] || { cat "$out/failed_$bad.log" >&2; fail "a failed rank $bad: $messages messages"; }
  grep -q "missing-piece.nrrd" "$out/failed_$bad.log" || fail "a failed rank $bad: the message does not name the file"
  if [[ $bad == 1 ]]; then
    grep -q "rank 1 of 2 failed" "$out/failed_$bad.log" || fail "the message does not name rank 1"
  fi
  echo "mpi_run: a failed rank $bad: exit $rc, $(grep 'voxflow: error:' "$out/failed_$bad.log")"
done
echo "mpi_run: ok"
