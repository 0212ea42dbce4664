#!/usr/bin/env python3
"""Traversal statistics of an ESS ray caster as heat maps and figures per pixel.

Renders WORKSPACE with `traversalStatistics: true` on the caster named by --caster (an
OctreeRaycaster or BvhRaycaster), exports its statistics image (RGBA32F, TIFF) and writes, to
--out: one heat-map PNG per counter, statistics.json (mean over all pixels, mean over the pixels
whose ray did any traversal, maximum) and the table on stdout.

  build/bench-venv/bin/python bench/plot_traversal_statistics.py \
      --workspace workspaces/strands_bvh.vfw --caster raycaster --out out/bench/bvh_heat
  (make bench sets up build/bench-venv; --set passes settings on to `voxflow run`.)
"""
import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

# The statistics image's channels per caster type (docs/processors/*.md).
CHANNELS = {
    "BvhRaycaster": ["boxes entered", "traversal steps", "samples taken"],
    "OctreeRaycaster": ["nodes visited", "samples taken", "active leaves"],
}


def caster_type(text, caster):
    m = re.search(rf"^  {re.escape(caster)}:\n    type: (\w+)", text, re.M)
    if not m:
        sys.exit(f"traversal statistics: no processor '{caster}' in the workspace")
    if m.group(1) not in CHANNELS:
        sys.exit(f"traversal statistics: '{caster}' is a {m.group(1)}, which has no statistics")
    return m.group(1)


def with_statistics_export(text, caster):
    """The workspace with the caster counting and its statistics exported to statistics.tif."""
    if "\nconnections:\n" not in text:
        sys.exit("traversal statistics: the workspace has no connections: section")
    text = re.sub(rf"^(  {re.escape(caster)}:\n    type: \w+\n    properties:\n)",
                  r"\1      traversalStatistics: true\n", text, count=1, flags=re.M)
    return text.replace("\nconnections:\n", f"""
  traversal_statistics_export:
    type: ImageExport
    properties:
      file: statistics.tif
connections:
  - {caster}.statistics -> traversal_statistics_export.image
""", 1)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    p.add_argument("--workspace", required=True)
    p.add_argument("--caster", required=True, help="the caster's processor name")
    p.add_argument("--set", action="append", default=[], help="KEY=VALUE for voxflow run")
    p.add_argument("--out", default="out/bench/traversal_statistics")
    args = p.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import tifffile

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    workspace = Path(args.workspace)
    text = workspace.read_text()
    kind = caster_type(text, args.caster)
    counted = out / f"{workspace.stem}_statistics.vfw"
    counted.write_text(with_statistics_export(text, args.caster))
    cmd = [args.voxflow, "run", str(counted), "-q", "-o", str(out)]
    for s in args.set:
        cmd += ["--set", s]
    # Relative file names in the workspace resolve against its own folder.
    subprocess.run(cmd, check=True, cwd=str(Path.cwd()))
    stats = tifffile.imread(out / "statistics.tif").astype(np.float64)
    summary = {"workspace": str(workspace), "caster": args.caster, "type": kind,
               "settings": args.set, "size": [int(stats.shape[1]), int(stats.shape[0])]}
    traversed = stats[..., 1 if kind == "BvhRaycaster" else 0] > 0
    print(f"{'counter':<16}{'mean/pixel':>12}{'mean/ray':>12}{'max':>8}")
    for c, name in enumerate(CHANNELS[kind]):
        v = stats[..., c]
        entry = {"mean_per_pixel": float(v.mean()),
                 "mean_per_traversing_ray": float(v[traversed].mean()) if traversed.any() else 0.0,
                 "max": float(v.max())}
        summary[name] = entry
        print(f"{name:<16}{entry['mean_per_pixel']:>12.2f}{entry['mean_per_traversing_ray']:>12.2f}"
              f"{entry['max']:>8.0f}")
        fig, ax = plt.subplots(figsize=(3.2, 3.2))
        im = ax.imshow(v, cmap="magma", vmin=0, vmax=max(v.max(), 1), interpolation="nearest")
        ax.set_title(f"{name} (0 to {v.max():.0f})", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        fig.tight_layout()
        fig.savefig(out / f"{name.replace(' ', '_')}.png", dpi=100)
        plt.close(fig)
    (out / "statistics.json").write_text(json.dumps(summary, indent=1))
    print(f"traversal statistics: wrote {out}/statistics.json and one heat map per counter",
          file=sys.stderr)


if __name__ == "__main__":
    main()
