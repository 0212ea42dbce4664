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
    if all(r["rmse"] is None for r in results):
        return plot_times(data, dst)
    results = [r for r in results if r["rmse"] is not None]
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
                 f"reference converged to {255 * cfg.get('reference_tolerance', 0):.2g}/255 "
                 f"(from {cfg.get('reference_start_rate', cfg.get('reference_rate'))} "
                 f"samples/voxel, cap {cfg.get('reference_max_rate', '-')})", fontsize=9)
    # Rows whose reference did not converge: their error is known only to within its estimate.
    loose = [r for r in results if r.get("reference_converged") is False]
    if loose:
        ax.errorbar([r["wall_ms"]["median"] for r in loose], [max(r["rmse"], 1e-12) for r in loose],
                    yerr=[r["reference_error_estimate"] or 0 for r in loose], fmt="x", color="red",
                    label="reference not converged (bar: its error estimate)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.text(0.01, 0.01, cfg.get("gl", ""), fontsize=6, alpha=0.7)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


def plot_times(data, dst):
    """Without reference errors (--no-reference): median wall time per configuration, one line
    per ray caster, with the speed-up over the baseline written at each point."""
    results = data["results"]
    configs = list(dict.fromkeys(r["config"] or "as shipped" for r in results))
    fig, ax = plt.subplots(figsize=(max(7.5, 0.9 * len(configs) + 2), 5))
    for caster in dict.fromkeys(r["raycaster"] for r in results):
        rows = [r for r in results if r["raycaster"] == caster]
        xs = [configs.index(r["config"] or "as shipped") for r in rows]
        ys = [r["wall_ms"]["median"] for r in rows]
        ax.plot(xs, ys, "o-", label=caster)
        for x, y, r in zip(xs, ys, rows):
            if r.get("speedup_vs_baseline") is not None and caster != data["config"].get("baseline"):
                ax.annotate(f"{r['speedup_vs_baseline']:.2f}x", (x, y), fontsize=7,
                            textcoords="offset points", xytext=(4, 4))
    ax.set_xticks(range(len(configs)))
    ax.set_xticklabels(configs, rotation=30, ha="right", fontsize=7)
    ax.set_ylabel("render time, ms (median wall)")
    ax.set_yscale("log")
    cfg = data["config"]
    ax.set_title(f"{data['workspace']}: {cfg['views']} view(s) x {cfg['frames']} frames; "
                 f"labels: speed-up over {cfg.get('baseline') or '-'}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.text(0.01, 0.01, cfg.get("gl", ""), fontsize=6, alpha=0.7)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
