#!/usr/bin/env python3
"""Summarises and plots bench/lightfield_bench.sh runs (thesis Figures 5.6-5.9).

  python bench/plot_lightfield.py out/bench/lightfield

Reads every q{QUILT}_shading-{S}_{VIEWS}/bench.csv below the folder, writes summary.json
(one row per quilt, shading, views, ray caster and brick size) and, when matplotlib is there,
lightfield.png: per quilt size and shading, render time against the view count (brute force,
and octree and LFDVR at each brick size) and, at the largest view count, against brick size.
"""
import csv
import glob
import json
import os
import re
import sys

VIEW_ORDER = ["1x1", "2x2", "4x4", "8x6", "16x16", "32x32"]

# LFDVR's log line (BrickLightFieldRaycaster::logStatistics), the last one of each configuration.
LFDVR_LINE = re.compile(
    r"LFDVR: (?P<views>\d+) views, (?P<active>\d+) active bricks, (?P<on_screen>[\d.]+) on screen "
    r"and (?P<sub_buffers>[\d.]+) sub-buffers per view; atlas (?P<atlas>[\d.]+) MB \(one buffer "
    r"per brick: (?P<per_brick>[\d.]+) MB\); (?:(?P<uploaded>\d+) bricks \w+ \((?P<upload_mb>[\d.]+) "
    r"MB[^)]*\), )?schedule [\d.]+ ms(?: \(made ahead\))?, bricks (?P<bricks_ms>[\d.]+) ms in "
    r"(?P<passes>\d+) passes, composite (?P<composite_ms>[\d.]+) ms")
CONFIG = re.compile(r"\d+/\d+ (ess\.brickSize=\d+)")


def lfdvr_counters(log_path):
    """Per configuration: LFDVR's counters from its last log line in that configuration."""
    if not os.path.exists(log_path):
        return {}
    text = open(log_path, errors="replace").read()
    marks = [(m.start(), m.group(1)) for m in CONFIG.finditer(text)]
    out = {}
    for i, (start, config) in enumerate(marks):
        end = marks[i + 1][0] if i + 1 < len(marks) else len(text)
        lines = list(LFDVR_LINE.finditer(text, start, end))
        if lines:
            g = lines[-1].groupdict()
            out[config] = {
                "active_bricks": int(g["active"]),
                "bricks_on_screen_per_view": float(g["on_screen"]),
                "sub_buffers_per_view": float(g["sub_buffers"]),
                "atlas_mb": float(g["atlas"]),
                "one_buffer_per_brick_mb": float(g["per_brick"]),
                "passes": int(g["passes"]),
                # The first frame uploads the pool; later ones find it current.
                "pool_upload_mb": max(float(m.group("upload_mb") or 0.0) for m in lines),
                "brick_passes_ms": float(g["bricks_ms"]),
                "composite_ms": float(g["composite_ms"]),
            }
    return out


def load(folder):
    rows = []
    for path in sorted(glob.glob(os.path.join(folder, "q*_shading-*_*/bench.csv"))):
        m = re.search(r"q(\d+)_shading-(\w+)_(\d+x\d+)", path)
        quilt, shading, views = int(m.group(1)), m.group(2) == "true", m.group(3)
        counters = lfdvr_counters(os.path.join(os.path.dirname(path), "log.txt"))
        for r in csv.DictReader(open(path)):
            brick = int(r["config"].split("=")[1])
            row = {"quilt": quilt, "shading": shading, "views": views,
                   "raycaster": r["raycaster"], "brick": brick,
                   "wall_ms": float(r["wall_median_ms"]),
                   "speedup_vs_brute": float(r["speedup_vs_baseline"]),
                   "max_abs_vs_brute": float(r["max_abs_vs_baseline"] or 0.0)}
            if r["raycaster"] == "lfdvr":
                row.update(counters.get(r["config"], {}))
            rows.append(row)
    return rows


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "out/bench/lightfield"
    rows = load(folder)
    if not rows:
        sys.exit(f"no runs under {folder}")
    with open(os.path.join(folder, "summary.json"), "w") as f:
        json.dump(rows, f, indent=1)
    panels = sorted({(r["quilt"], r["shading"]) for r in rows})
    for quilt, shading in panels:
        print(f"quilt {quilt}^2, shading {'on' if shading else 'off'}:")
        for v in VIEW_ORDER:
            sel = [r for r in rows if (r["quilt"], r["shading"], r["views"]) == (quilt, shading, v)]
            if not sel:
                continue
            brute = [r["wall_ms"] for r in sel if r["raycaster"] == "brute"]
            line = f"  {v:>6}: brute {min(brute):8.0f}-{max(brute):.0f} ms"
            best = {}
            for rc in ("octree", "lfdvr"):
                best[rc] = min((r for r in sel if r["raycaster"] == rc), key=lambda r: r["wall_ms"])
                line += (f" | {rc} best {best[rc]['wall_ms']:7.0f} ms (bricks {best[rc]['brick']}, "
                         f"x{best[rc]['speedup_vs_brute']:.2f})")
            line += f" | lfdvr/octree x{best['octree']['wall_ms'] / best['lfdvr']['wall_ms']:.2f}"
            if "passes" in best["lfdvr"]:
                c = best["lfdvr"]
                line += (f" | lfdvr: {c['active_bricks']} bricks, {c['passes']} passes, "
                         f"{c['sub_buffers_per_view']:.1f} sub-buffers/view, atlas "
                         f"{c['atlas_mb']:.1f} MB (one per brick {c['one_buffer_per_brick_mb']:.1f})")
            worst = max(r["max_abs_vs_brute"] for r in sel) * 255
            print(line + f" | max diff {worst:.3f}/255")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot (use build/bench-venv/bin/python)")
        return
    fig, axes = plt.subplots(2, len(panels), figsize=(5.2 * len(panels), 8.5), squeeze=False)
    for col, (quilt, shading) in enumerate(panels):
        sel = [r for r in rows if (r["quilt"], r["shading"]) == (quilt, shading)]
        views = [v for v in VIEW_ORDER if any(r["views"] == v for r in sel)]
        bricks = sorted({r["brick"] for r in sel})
        ax = axes[0][col]
        x = list(range(len(views)))
        brute = [min(r["wall_ms"] for r in sel if r["views"] == v and r["raycaster"] == "brute")
                 for v in views]
        ax.plot(x, brute, "k-o", label="brute force")
        for rc, style in (("octree", "--"), ("lfdvr", "-")):
            for b in bricks:
                ys = [next((r["wall_ms"] for r in sel if r["views"] == v and r["raycaster"] == rc
                            and r["brick"] == b), float("nan")) for v in views]
                ax.plot(x, ys, style, marker=".", label=f"{rc} {b}^3")
        ax.set_xticks(x, views)
        ax.set_xlabel("views")
        ax.set_ylabel("ms per frame")
        ax.set_title(f"quilt {quilt}^2, shading {'on' if shading else 'off'}")
        ax.legend(fontsize=6, ncol=2)
        ax = axes[1][col]
        v = views[-1]
        for rc, style in (("octree", "--o"), ("lfdvr", "-o")):
            pts = sorted((r["brick"], r["wall_ms"]) for r in sel
                         if r["views"] == v and r["raycaster"] == rc)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=rc)
        ax.axhline(min(r["wall_ms"] for r in sel if r["views"] == v and r["raycaster"] == "brute"),
                   color="k", label="brute force")
        ax.set_xscale("log", base=2)
        ax.set_xlabel(f"brick size ({v} views)")
        ax.set_ylabel("ms per frame")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "lightfield.png"), dpi=100)
    print(f"wrote {folder}/summary.json and lightfield.png")


if __name__ == "__main__":
    main()
