# voxflow regress: every case's workspace is rendered headless, all in one process, and its
# export is compared with regression/<name>.png (small checked-in references). A case passes
# when at most maxFailFraction of the pixels have a channel differing by more than threshold.
# `voxflow regress --update` rewrites the references from a run, on purpose.
#
# The sizes are reduced with `set` so the suite stays fast on two CPU cores; the tolerance
# leaves room for GPU drivers whose filtering and arithmetic differ slightly from llvmpipe's.
cases:
  - name: default
    workspace: ../workspaces/default.vfw
    set: ["eep.imageSize=[192, 192]"]
    threshold: 3/255
    maxFailFraction: 0.002
  - name: reference
    workspace: ../workspaces/reference.vfw
    set: ["eep.imageSize=[64, 64]"]
    threshold: 2/255
    maxFailFraction: 0
  - name: nrrd
    workspace: ../workspaces/nrrd.vfw
    set: ["eep.imageSize=[160, 160]"]
    threshold: 3/255
    maxFailFraction: 0.002
  # `--set` on a map merges keys since issue 17; this case names the whole camera, the head-on
  # orthographic view its reference was made with.
  - name: strands_orthographic
    workspace: ../workspaces/strands.vfw
    set: ["eep.imageSize=[160, 160]", "eep.camera={projection: orthographic, orthoHeight: 1.3, lookFrom: [0, 0, 3], lookTo: [0, 0, 0], up: [0, 1, 0], near: 0.01, far: 100}"]
    threshold: 3/255
    maxFailFraction: 0.002
  # The octree ray caster on the same view: its reference is a copy of strands_orthographic.png,
  # the brute-force image, since empty-space skipping must not change the picture.
  - name: strands_octree_orthographic
    workspace: ../workspaces/strands_octree.vfw
    set: ["eep.imageSize=[160, 160]", "eep.camera={projection: orthographic, orthoHeight: 1.3, lookFrom: [0, 0, 3], lookTo: [0, 0, 0], up: [0, 1, 0], near: 0.01, far: 100}"]
    threshold: 3/255
    maxFailFraction: 0.002
  # The clustered-BVH ray caster on the same view, sampling through the brick pool: its
  # reference is the brute-force image too.
  - name: strands_bvh_orthographic
    workspace: ../workspaces/strands_bvh.vfw
    set: ["eep.imageSize=[160, 160]", "eep.camera={projection: orthographic, orthoHeight: 1.3, lookFrom: [0, 0, 3], lookTo: [0, 0, 0], up: [0, 1, 0], near: 0.01, far: 100}"]
    threshold: 3/255
    maxFailFraction: 0.002
  # A light-field quilt (8 x 6 views in one dispatch, octree ray caster), small tiles.
  - name: lightfield_quilt
    workspace: ../workspaces/lightfield_quilt.vfw
    set: ["eep.tileSize=[40, 52]"]
    threshold: 3/255
    maxFailFraction: 0.002
  # The Looking Glass Portrait workspace: LFDVR into a small 8 x 6 quilt, swizzled for a
  # Portrait's lens on a 192 x 256 panel (regression/lookingglass_small_panel.json), so the
  # reference stays small; the panel image is compared.
  - name: lookingglass_portrait
    workspace: ../workspaces/lookingglass_portrait.vfw
    export: panelExport
    set: ["eep.quiltScale=0.1", "swizzler.device=file",
          "swizzler.calibrationFile=regression/lookingglass_small_panel.json"]
    threshold: 3/255
    maxFailFraction: 0.002
  # Real data (`make data`); skipped when the data sets have not been fetched.
  - name: mri_head
    workspace: ../workspaces/mri_head.vfw
    needs: [data:ch2.nii.gz]
    set: ["eep.imageSize=[160, 160]"]
    threshold: 3/255
    maxFailFraction: 0.002
  - name: density_1jzv
    workspace: ../workspaces/density_1jzv.vfw
    needs: [data:1jzv.ccp4]
    set: ["eep.imageSize=[160, 160]"]
    threshold: 3/255
    maxFailFraction: 0.002
  - name: fmri_sequence
    workspace: ../workspaces/fmri_sequence.vfw
    needs: [data:example4d.nii.gz]
    set: ["eep.imageSize=[160, 160]", "source.frame=1"]
    threshold: 3/255
    maxFailFraction: 0.002
  - name: frog_tissues
    workspace: ../workspaces/frog_tissues.vfw
    needs: [data:frog_tissues.vti]
    set: ["eep.imageSize=[160, 160]"]
    threshold: 3/255
    maxFailFraction: 0.002
  - name: rocks_nanovdb
    workspace: ../workspaces/rocks_nanovdb.vfw
    needs: [data:rocks.nvdb]
    set: ["eep.imageSize=[160, 120]"]
    threshold: 3/255
    maxFailFraction: 0.002
