#!/usr/bin/env python3
"""Per-processor render times of voxflow workspaces on each GL backend, measured side by side.

For each workspace, runs `voxflow run` REPEATS times per backend, alternating backends run by run
(so drift of a noisy machine hits both alike), parses the times table `run` prints, and writes
out/bench/backend_times.csv and .json with median, min and max wall and GPU milliseconds per
processor, plus the EGL/OSMesa ratio of each median, and a bar chart (backend_times.png) when
matplotlib is importable (`make bench` runs it from a virtual environment that has it).

    python3 bench/backend_times.py --voxflow build/release/apps/voxflow/voxflow --repeats 5
"""
import argparse
import csv
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile

BACKENDS = ["egl", "osmesa"]


def run_once(voxflow, workspace, backend, sets):
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [voxflow, "run", workspace, "--gl", backend, "-o", os.path.join(tmp, "out.png")]
        for s in sets:
            cmd += ["--set", s]
        res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"voxflow failed on {workspace} ({backend}):\n{res.stderr}")
    gl_line, rows = "", {}
    for line in res.stdout.splitlines():
        if line.startswith("GL: "):
            gl_line = line[4:]
            continue
        parts = line.split()
        if len(parts) >= 5 and parts[2] in ("yes", "no") and parts[0] != "processor":
            gpu = None if parts[4] == "-" else float(parts[4])
            rows[parts[0]] = (parts[1], float(parts[3]), gpu)
        elif parts and parts[0] == "total":
            rows["total"] = ("", float(parts[1]), None)
    return gl_line, rows


def plot(results, config, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not found: no plot (make bench sets up a venv with it)", file=sys.stderr)
        return
    workspaces = sorted({r["workspace"] for r in results})
    fig, axes = plt.subplots(1, len(workspaces), figsize=(5.5 * len(workspaces), 4), squeeze=False)
    for ax, ws in zip(axes[0], workspaces):
        procs = [r["processor"] for r in results if r["workspace"] == ws and r["backend"] == BACKENDS[0]
                 and r["processor"] != "total"]
        width = 0.8 / len(BACKENDS)
        for i, backend in enumerate(BACKENDS):
            rows = {r["processor"]: r for r in results if r["workspace"] == ws and r["backend"] == backend}
            med = [rows[p]["wall_median_ms"] for p in procs]
            lo = [rows[p]["wall_median_ms"] - rows[p]["wall_min_ms"] for p in procs]
            hi = [rows[p]["wall_max_ms"] - rows[p]["wall_median_ms"] for p in procs]
            ax.bar([x + i * width for x in range(len(procs))], med, width, yerr=[lo, hi], capsize=3,
                   label=backend)
        ax.set_xticks([x + width * (len(BACKENDS) - 1) / 2 for x in range(len(procs))], procs)
        ax.set_ylabel("wall time, ms (median, min-max)")
        ax.set_title(os.path.basename(ws))
        ax.legend()
    fig.suptitle(f"voxflow per-processor time by GL backend ({config['repeats']} runs, "
                 f"{config['cpus']} CPUs)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    ap.add_argument("--workspaces", nargs="*", default=["workspaces/default.vfw", "workspaces/nrrd.vfw"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", action="append", default=[], help="proc.prop=value for every run")
    ap.add_argument("--out", default="out/bench")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    config = {"machine": platform.node(), "cpus": os.cpu_count(), "repeats": args.repeats,
              "sets": args.set, "backends": {}}
    samples = {}  # (workspace, backend, processor) -> list of (wall, gpu)
    total = len(args.workspaces) * args.repeats * len(BACKENDS)
    done = 0
    for ws in args.workspaces:
        for r in range(args.repeats):
            for backend in BACKENDS:
                gl_line, rows = run_once(args.voxflow, ws, backend, args.set)
                config["backends"][backend] = gl_line
                for proc, (cls, wall, gpu) in rows.items():
                    samples.setdefault((ws, backend, proc, cls), []).append((wall, gpu))
                done += 1
                print(f"\r[{done}/{total}] {os.path.basename(ws)} {backend}   ", end="", file=sys.stderr)
    print(file=sys.stderr)

    results = []
    for (ws, backend, proc, cls), vals in samples.items():
        walls = [v[0] for v in vals]
        gpus = [v[1] for v in vals if v[1] is not None]
        results.append({"workspace": ws, "backend": backend, "processor": proc, "type": cls,
                        "wall_median_ms": statistics.median(walls), "wall_min_ms": min(walls),
                        "wall_max_ms": max(walls),
                        "gpu_median_ms": statistics.median(gpus) if gpus else None})
    by_key = {(r["workspace"], r["backend"], r["processor"]): r for r in results}
    for r in results:
        if r["backend"] == "egl":
            other = by_key.get((r["workspace"], "osmesa", r["processor"]))
            if other and other["wall_median_ms"] > 0:
                r["egl_over_osmesa"] = r["wall_median_ms"] / other["wall_median_ms"]

    with open(os.path.join(args.out, "backend_times.json"), "w") as f:
        json.dump({"config": config, "results": results}, f, indent=2)
    with open(os.path.join(args.out, "backend_times.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["workspace", "backend", "processor", "type", "wall_median_ms",
                                          "wall_min_ms", "wall_max_ms", "gpu_median_ms", "egl_over_osmesa"])
        w.writeheader()
        for r in results:
            w.writerow(r)

    plot(results, config, os.path.join(args.out, "backend_times.png"))
    print(json.dumps(config, indent=2))
    print(f"{'workspace':24} {'processor':12} {'egl ms':>10} {'osmesa ms':>10} {'ratio':>7}")
    for r in results:
        if r["backend"] != "egl":
            continue
        o = by_key.get((r["workspace"], "osmesa", r["processor"]))
        print(f"{os.path.basename(r['workspace']):24} {r['processor']:12} {r['wall_median_ms']:10.2f} "
              f"{o['wall_median_ms'] if o else float('nan'):10.2f} {r.get('egl_over_osmesa', float('nan')):7.3f}")


if __name__ == "__main__":
    main()
