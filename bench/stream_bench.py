#!/usr/bin/env python3
"""Streamed light-field rendering of a time-varying volume (issue 5, thesis §5.4, Figure 5.8).

Renders bench/workspaces/lightfield_stream.vfw (a 256^3 expanding blob, 4x4 views in a
1024^2 quilt, bricks of 32, LFDVR through the brick pool) frame after frame with
`voxflow run --frames`, in several configurations one after the other, and records per frame
the processors' wall times and LFDVR's own breakdown (upload, schedule, bricks, composite),
the bricks streamed and the sub-buffer atlas against one buffer per brick projection.

  build/bench-venv/bin/python bench/stream_bench.py [--frames 16] [--out out/bench/stream]

Writes stream.csv (one row per configuration and frame), stream.json (the same plus the
configuration and a per-configuration summary) and stream.png (median stage times per
configuration, and atlas memory against active bricks).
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

CONFIGS = [  # (name, --set options); the first is the baseline of the ratios
    ("streamed", []),
    ("no prefetch", ["source.prefetch=false"]),
    ("pool rebuilt", ["raycaster.poolStreaming=false"]),
    ("dense volume", ["raycaster.volumeSampling=dense"]),
    ("streamed, shaded", ["raycaster.shading=true"]),
    ("growth 1", ["raycaster.subBufferGrowth=1"]),
    ("growth unlimited", ["raycaster.subBufferGrowth=1e9"]),
]

LFDVR = re.compile(
    r"LFDVR: (\d+) views, (\d+) active bricks, ([\d.]+) on screen and ([\d.]+) sub-buffers per "
    r"view; atlas ([\d.]+) MB \(one buffer per brick: ([\d.]+) MB\); (?:(\d+) bricks "
    r"(streamed|uploaded) \(([\d.]+) MB, ([\d.]+) ms\), )?schedule ([\d.]+) ms, bricks ([\d.]+) "
    r"ms, composite ([\d.]+) ms")


def run_config(voxflow, workspace, frames, sets, gl):
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [voxflow, "run", workspace, "--gl", gl, "--frames", f"0:{frames - 1}",
               "-o", os.path.join(tmp, "frame.png")]
        for s in sets:
            cmd += ["--set", s]
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        sys.exit(f"voxflow failed ({' '.join(cmd)}):\n{proc.stdout}")
    tables, logs, current = [], [], None
    for line in proc.stdout.splitlines():
        m = LFDVR.search(line)
        if m:
            logs.append(m)
            continue
        parts = line.split()
        if line.startswith("frame ") and "(" in line and " of " in line:
            current = {}
            tables.append(current)
        elif current is not None and parts and parts[0] == "total":
            current["total"] = float(parts[1])
        elif current is not None and len(parts) >= 4 and parts[2] in ("yes", "no"):
            current[parts[0]] = float(parts[3])
    if len(tables) != frames or len(logs) != frames:
        sys.exit(f"expected {frames} frames, parsed {len(tables)} tables and {len(logs)} "
                 f"LFDVR lines:\n{proc.stdout[-3000:]}")
    rows = []
    for f, (t, m) in enumerate(zip(tables, logs)):
        g = m.groups()
        rows.append({
            "frame": f, "total_ms": t["total"], "source_ms": t.get("source", 0.0),
            "eep_ms": t.get("eep", 0.0), "ess_ms": t.get("ess", 0.0),
            "raycaster_ms": t.get("raycaster", 0.0), "export_ms": t.get("export", 0.0),
            "views": int(g[0]), "active_bricks": int(g[1]),
            "subbuffers_per_view": float(g[3]), "atlas_mb": float(g[4]),
            "one_buffer_per_brick_mb": float(g[5]),
            "uploaded_bricks": int(g[6]) if g[6] else 0, "streamed": g[7] == "streamed",
            "upload_mb": float(g[8]) if g[8] else 0.0, "upload_ms": float(g[9]) if g[9] else 0.0,
            "schedule_ms": float(g[10]), "bricks_ms": float(g[11]), "composite_ms": float(g[12]),
        })
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    ap.add_argument("--workspace", default="bench/workspaces/lightfield_stream.vfw")
    ap.add_argument("--frames", type=int, default=16)
    ap.add_argument("--gl", default="auto")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", default="out/bench/stream")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    config = {"workspace": args.workspace, "frames": args.frames, "gl": args.gl,
              "rounds": args.rounds,
              "machine": platform.platform(), "cpus": os.cpu_count(),
              "summary_frames": f"2..{args.frames - 1} (frame 0 builds everything, frame 1 "
                                "starts the prefetch)"}
    print("configuration:", json.dumps(config))
    results, summary = [], []
    # Rounds alternate the configurations (A B C ... A B C ...) so slow phases of a noisy
    # machine hit all of them alike; medians pool the rounds.
    for rnd in range(args.rounds):
        for i, (name, sets) in enumerate(CONFIGS):
            print(f"[round {rnd + 1}/{args.rounds}, {i + 1}/{len(CONFIGS)}] {name}: "
                  f"{args.frames} frames ...", flush=True)
            rows = run_config(args.voxflow, args.workspace, args.frames, sets, args.gl)
            for r in rows:
                r["config"] = name
                r["round"] = rnd
            results += rows
    for name, sets in CONFIGS:
        steady = [r for r in results if r["config"] == name and (r["frame"] >= 2 or args.frames <= 2)]
        med = lambda key: statistics.median(r[key] for r in steady)
        s = {"config": name, "sets": sets, "fps": 1000.0 / statistics.mean(r["total_ms"] for r in steady)}
        for key in ("total_ms", "source_ms", "eep_ms", "ess_ms", "raycaster_ms", "export_ms",
                    "upload_ms", "schedule_ms", "bricks_ms", "composite_ms", "uploaded_bricks",
                    "active_bricks", "subbuffers_per_view", "atlas_mb", "one_buffer_per_brick_mb"):
            s[key] = med(key)
        summary.append(s)
        print(f"    {s['fps']:.2f} frames/s; median frame {s['total_ms']:.0f} ms: source "
              f"{s['source_ms']:.1f}, ESS {s['ess_ms']:.1f}, upload {s['upload_ms']:.1f} "
              f"({s['uploaded_bricks']:.0f} bricks), schedule {s['schedule_ms']:.1f}, bricks "
              f"{s['bricks_ms']:.0f}, composite {s['composite_ms']:.0f}, export "
              f"{s['export_ms']:.0f}; {s['subbuffers_per_view']:.1f} sub-buffers/view, atlas "
              f"{s['atlas_mb']:.1f} MB (one per brick {s['one_buffer_per_brick_mb']:.1f} MB)")
    base = summary[0]["fps"]
    for s in summary:
        s["fps_vs_streamed"] = s["fps"] / base
    with open(os.path.join(args.out, "stream.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["config"] + [k for k in results[0] if k != "config"])
        w.writeheader()
        w.writerows(results)
    with open(os.path.join(args.out, "stream.json"), "w") as f:
        json.dump({"configuration": config, "summary": summary, "frames": results}, f, indent=1)
    plot(summary, results, os.path.join(args.out, "stream.png"))
    print(f"wrote {args.out}/stream.csv, stream.json, stream.png")


def plot(summary, results, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot (use build/bench-venv/bin/python)")
        return
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 4.8))
    stages = [("source_ms", "source (wait)"), ("eep_ms", "entry/exit"), ("ess_ms", "ESS info"),
              ("upload_ms", "brick upload"), ("schedule_ms", "schedule"),
              ("bricks_ms", "brick passes"), ("composite_ms", "composite"),
              ("export_ms", "export")]
    names = [s["config"] for s in summary]
    bottom = [0.0] * len(summary)
    for key, label in stages:
        vals = [s[key] for s in summary]
        a.barh(names, vals, left=bottom, label=label)
        bottom = [x + y for x, y in zip(bottom, vals)]
    for y, s in enumerate(summary):
        a.text(bottom[y] + 5, y, f"{s['fps']:.2f} fps", va="center", fontsize=8)
    a.invert_yaxis()
    a.set_xlabel("median ms per frame (frames 2+)")
    a.set_title("Streamed LFDVR: where a frame's time goes")
    a.legend(fontsize=7, loc="lower right")
    for name in ("streamed", "growth 1", "growth unlimited"):
        rows = [r for r in results if r["config"] == name and r["round"] == 0]
        b.plot([r["active_bricks"] for r in rows], [r["atlas_mb"] for r in rows], "o-",
               label=f"atlas, {name}")
    rows = [r for r in results if r["config"] == "streamed" and r["round"] == 0]
    b.plot([r["active_bricks"] for r in rows], [r["one_buffer_per_brick_mb"] for r in rows], "k--",
           label="one buffer per brick projection")
    b.set_xlabel("active bricks (frames of the growing blob)")
    b.set_ylabel("MB")
    b.set_title("Sub-buffer atlas memory")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
