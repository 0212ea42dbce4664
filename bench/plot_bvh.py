#!/usr/bin/env python3
"""Plots voxflow_bvh_bench's results (issue 6, the thesis's Table 6.1).

  build/bench-venv/bin/python bench/plot_bvh.py [out/bench/bvh]

Reads bvh_bench.json and writes bvh_bench.png: boxes as a share of the active leaves, and
clustering time, against leaf size, for greedy cubes and run merging, with the thesis's two
clustering times for comparison.
"""
import json
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "out/bench/bvh"
    data = json.load(open(os.path.join(folder, "bvh_bench.json")))
    rows = data["rows"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for volume, colour in (("strands", "tab:green"), ("blob", "tab:red")):
        sel = sorted((r for r in rows if r["volume"] == volume), key=lambda r: r["leaf"])
        if not sel:
            continue
        leaves = [r["leaf"] for r in sel]
        size = sel[0]["size"]
        for key, style, label in (("greedy", "--o", "greedy cubes"), ("runs", "-o", "run merging")):
            a.plot(leaves, [100.0 * r[f"{key}_boxes"] / max(r["active"], 1) for r in sel], style,
                   color=colour, label=f"{volume} {size}^3, {label}")
            b.plot(leaves, [max(r[f"{key}_ms"], 1e-3) for r in sel], style, color=colour,
                   label=f"{volume} {size}^3, {label}")
    b.plot([8], [1090], "k*", markersize=10, label="thesis: 16.7 M leaves (1090 ms)")
    b.plot([8], [112], "kx", markersize=9, label="thesis: 2.1 M leaves (112 ms)")
    for ax in (a, b):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("leaf size (voxels)")
    a.set_ylabel("boxes, % of active leaves")
    a.set_title("Boxes after clustering")
    b.set_yscale("log")
    b.set_ylabel("clustering time, ms")
    b.set_title(f"Clustering time (BVH 100 k boxes: {data['bvh_100k']['median_ms']:.1f} ms)")
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    fig.tight_layout()
    out = os.path.join(folder, "bvh_bench.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
