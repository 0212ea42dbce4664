#!/usr/bin/env python3
"""Error-against-run-time plot of `voxflow bench` results: one curve per ray caster, points
labelled with their configuration, the Pareto front (no other point is both faster and more
accurate) marked.

    plot_bench.py out/bench/default/bench.json out/bench/default/bench.png
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, dst):
    with open(src) as f:
        data = json.load(f)
    results = data["results"]
    fig, ax = plt.subplots(figsize=(7.5, 5))
    # One curve per ray caster and per setting of the second and later sweeps; points along a
    # curve are the first sweep's values.
    def group(r):
        return " ".join([r["raycaster"]] + r.get("assignments", [])[1:])

    def label(r):
        a = r.get("assignments", [])
        return a[0].split("=", 1)[1] if a else "as shipped"

    for g in sorted({group(r) for r in results}):
        pts = sorted((r["wall_ms"]["median"], max(r["rmse"], 1e-12), label(r)) for r in results
                     if group(r) == g)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=g)
        for x, y, text in pts:
            ax.annotate(text, (x, y), fontsize=7, textcoords="offset points", xytext=(4, 4))
    # Pareto front over all points.
    allpts = sorted((r["wall_ms"]["median"], max(r["rmse"], 1e-12)) for r in results)
    front, best = [], float("inf")
    for x, y in allpts:
        if y < best:
            front.append((x, y))
            best = y
    ax.plot([p[0] for p in front], [p[1] for p in front], "s--", color="black", mfc="none",
            ms=10, label="Pareto front")
    ax.set_xlabel("render time, ms (median wall)")
    ax.set_ylabel("RMSE against the reference renderer")
    ax.set_yscale("log")
    cfg = data["config"]
    ax.set_title(f"{data['workspace']}: {cfg['views']} view(s) x {cfg['frames']} frames, "
                 f"reference at {cfg['reference_rate']} samples/voxel", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.text(0.01, 0.01, cfg.get("gl", ""), fontsize=6, alpha=0.7)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
