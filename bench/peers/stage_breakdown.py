#!/usr/bin/env python3
"""Where a frame's time goes, per peer-bench volume and voxflow ray caster (issue 21,
docs/performance.md).

Reads what `peer_bench.py` left in OUT: each caster's median frame time over the timed rounds at
its best ESS brick size (peers.json), and in OUT/work the workspaces (NAME.vfw) and the `voxflow
bench --peak` run of each (NAME_peak/bench.json: samples per frame and the sampling loop's rates
by stage, per brick size). Runs each workspace once more with `voxflow run` for the
cold frame's processors: reading the volume, entry/exit points, ESS info (classification and
upload), each caster's first frame (shader compile, texture upload), each export (readback and
PNG encode).

The warm frame of each caster is split into its samples at the loop's rates (fetch, classify,
the rest of the sample: opacity, compositing) and what remains: ray set-up, empty-space
traversal and SIMD lanes waiting for each other. Writes OUT/stages.json, OUT/stages.md and
OUT/stages.png.

    build/peers-venv/bin/python bench/peers/stage_breakdown.py --out out/bench/peers
"""
import argparse
import json
import pathlib
import subprocess
import tempfile


def cold_frame(voxflow, workspace):
    """Processor -> (type, wall ms) of one `voxflow run` of the workspace."""
    with tempfile.TemporaryDirectory() as tmp:
        text = subprocess.run([voxflow, "run", str(workspace), "-o", tmp], check=True,
                              capture_output=True, text=True).stdout
    rows = {}
    started = False
    for line in text.splitlines():
        if line.startswith("processor"):
            started = True
            continue
        parts = line.split()
        if not started or len(parts) < 4 or parts[0] == "total":
            continue
        if parts[2] == "yes":
            rows[parts[0]] = (parts[1], float(parts[3]))
    return rows


def split_warm_frame(result, wall):
    """A caster's warm frame (`wall` ms, the median of the timed rounds) split into its samples'
    stages (samples and loop rates from the --peak run's `result`) and the remainder."""
    samples = result.get("samples_per_frame")
    rates = [result.get(k) for k in ("loop_fetch_samples_per_second",
                                     "loop_classify_samples_per_second",
                                     "loop_peak_samples_per_second")]
    if not samples or not all(rates):
        return dict(wall_ms=wall)
    fetch, classify, peak = (1000.0 * samples / r for r in rates)
    return dict(wall_ms=wall, samples_per_frame=samples, fetch_ms=fetch,
                classify_ms=max(classify - fetch, 0.0), rest_of_sample_ms=max(peak - classify, 0.0),
                beyond_samples_ms=wall - peak, share_of_peak=1000.0 * samples / wall / rates[2],
                cpu_loop_samples_per_second=result.get("cpu_loop_samples_per_second"),
                loop_peak_samples_per_second=result.get("loop_peak_samples_per_second"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    p.add_argument("--out", default="out/bench/peers")
    p.add_argument("--volumes", default="frog,mri_head,generated_256")
    args = p.parse_args()
    out = pathlib.Path(args.out)
    work = out / "work"
    report = []
    for name in args.volumes.split(","):
        ws = work / f"{name}.vfw"
        peak = work / f"{name}_peak" / "bench.json"
        if not ws.exists() or not peak.exists() or not (out / "peers.json").exists():
            raise SystemExit(f"stage_breakdown: {ws} or {peak} is missing: run peer_bench.py first")
        cold = cold_frame(args.voxflow, ws)
        timed = {r["renderer"]: r for r in json.loads((out / "peers.json").read_text())["results"]
                 if r["volume"] == name}
        warm = {}
        for r in json.loads(peak.read_text())["results"]:
            t = timed.get(r["raycaster"])
            brick = r["config"].split("=")[1] if "=" in r["config"] else None
            # Each caster at the brick size the rounds found best (brute force: any; it has none).
            if not t or (t["ess_brick_size"] is not None and brick != str(t["ess_brick_size"])):
                continue
            if r["raycaster"] in warm:
                continue
            warm[r["raycaster"]] = split_warm_frame(r, t["median_ms"])
            warm[r["raycaster"]]["ess_brick_size"] = t["ess_brick_size"]
        report.append(dict(volume=name, cold_frame=cold, warm_frames=warm))
    (out / "stages.json").write_text(json.dumps(report, indent=1))

    lines = ["| volume | stage (cold first frame) | ms |", "|---|---|---:|"]
    for v in report:
        for proc, (ptype, ms) in v["cold_frame"].items():
            lines.append(f"| {v['volume']} | {proc} ({ptype}) | {ms:.1f} |")
    lines += ["", "| volume | caster (ESS bricks) | warm frame ms | fetch | classify | rest of sample | "
              "beyond the samples | share of peak | Msample/s loop / C++ |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for v in report:
        for caster, w in v["warm_frames"].items():
            if "fetch_ms" not in w:
                lines.append(f"| {v['volume']} | {caster} | {w['wall_ms']:.1f} | | | | | | |")
                continue
            cpu = w.get("cpu_loop_samples_per_second")
            lines.append(
                f"| {v['volume']} | {caster} ({w['ess_brick_size'] or '-'}) | {w['wall_ms']:.1f} | "
                f"{w['fetch_ms']:.1f} | "
                f"{w['classify_ms']:.1f} | {w['rest_of_sample_ms']:.1f} | "
                f"{w['beyond_samples_ms']:.1f} | {100 * w['share_of_peak']:.0f}% | "
                f"{w['loop_peak_samples_per_second'] / 1e6:.1f} / "
                f"{cpu / 1e6 if cpu else float('nan'):.1f} |")
    (out / "stages.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    bars = [(f"{v['volume']}\n{c}", w) for v in report for c, w in v["warm_frames"].items()
            if "fetch_ms" in w]
    parts = [("fetch_ms", "fetch"), ("classify_ms", "classify"),
             ("rest_of_sample_ms", "rest of sample"),
             ("beyond_samples_ms", "set-up, traversal, divergence")]
    fig, ax = plt.subplots(figsize=(9, 4))
    bottom = [0.0] * len(bars)
    for key, label in parts:
        vals = [max(w[key], 0.0) for _, w in bars]
        ax.bar(range(len(bars)), vals, bottom=bottom, label=label)
        bottom = [b + x for b, x in zip(bottom, vals)]
    ax.set_xticks(range(len(bars)))
    ax.set_xticklabels([b for b, _ in bars], fontsize=7)
    ax.set_ylabel("ms per warm frame")
    ax.set_title("Where a ray caster's frame goes (llvmpipe; samples at the loop's rates)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "stages.png", dpi=120)
    print(f"wrote {out}/stages.json, stages.md, stages.png")


if __name__ == "__main__":
    main()
