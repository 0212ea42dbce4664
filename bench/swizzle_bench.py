#!/usr/bin/env python3
"""Looking Glass swizzle time (issue 7): a 3360 x 3360 Portrait quilt (8 x 6 views) to the
1536 x 2048 panel image, on each GL backend, runs alternating between backends.

  python3 bench/swizzle_bench.py [--repeats 5] [--out out/bench/swizzle]

The quilt is a generated test pattern (oiiotool). The time is the swizzler's own: the dispatch
over the panel, after the quilt is on the GPU (a quilt rendered by a ray caster already is).
Writes swizzle.csv, swizzle.json and, with matplotlib, swizzle.png.
"""
import argparse
import csv
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile

LINE = re.compile(r"Looking Glass: (\d+)x(\d+) quilt of (\d+)x(\d+) views -> (\d+)x(\d+) panel "
                  r"\((\S+)\) in ([\d.]+) ms")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--backends", default="egl,osmesa")
    ap.add_argument("--out", default="out/bench/swizzle")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    backends = args.backends.split(",")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        quilt = os.path.join(tmp, "pattern_qs8x6a0.75.png")
        subprocess.run(["oiiotool", "--pattern", "checker:width=35:height=35", "3360x3360", "3",
                        "-d", "uint8", "-o", quilt], check=True)
        config = {"quilt": "3360x3360, 8x6 views (420x560)", "panel": "1536x2048 (portrait)",
                  "repeats": args.repeats, "backends": backends,
                  "machine": platform.platform(), "cpus": os.cpu_count()}
        print("configuration:", json.dumps(config))
        for r in range(args.repeats):
            for gl in backends:
                cmd = [args.voxflow, "run", "bench/workspaces/swizzle_portrait.vfw", "--gl", gl,
                       "--set", f"quilt.file={quilt}", "-o", os.path.join(tmp, "panel.png")]
                p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                m = LINE.search(p.stdout)
                if p.returncode != 0 or not m:
                    sys.exit(f"failed: {' '.join(cmd)}\n{p.stdout}")
                rows.append({"run": r, "backend": gl, "swizzle_ms": float(m.group(8))})
                print(f"  run {r + 1}/{args.repeats} {gl}: {float(m.group(8)):.1f} ms", flush=True)
    summary = {}
    for gl in backends:
        t = [x["swizzle_ms"] for x in rows if x["backend"] == gl]
        summary[gl] = {"median_ms": statistics.median(t), "min_ms": min(t), "max_ms": max(t)}
    if len(backends) == 2:
        a, b = backends
        summary["ratio"] = {f"{a}/{b}": summary[a]["median_ms"] / summary[b]["median_ms"]}
    for gl in backends:
        s = summary[gl]
        print(f"{gl}: median {s['median_ms']:.1f} ms (min {s['min_ms']:.1f}, max {s['max_ms']:.1f})")
    with open(os.path.join(args.out, "swizzle.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["run", "backend", "swizzle_ms"])
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(args.out, "swizzle.json"), "w") as f:
        json.dump({"configuration": config, "summary": summary, "runs": rows}, f, indent=1)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 3.2))
        ax.bar(backends, [summary[g]["median_ms"] for g in backends],
               yerr=[[summary[g]["median_ms"] - summary[g]["min_ms"] for g in backends],
                     [summary[g]["max_ms"] - summary[g]["median_ms"] for g in backends]])
        ax.set_ylabel("ms (median, min-max)")
        ax.set_title("Swizzle 3360^2 quilt -> 1536x2048 panel")
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "swizzle.png"), dpi=110)
    except ImportError:
        print("matplotlib missing: no plot")
    print(f"wrote {args.out}/swizzle.csv, swizzle.json")


if __name__ == "__main__":
    main()
