#!/usr/bin/env python3
"""voxflow-mpi on 1 to N ranks of this machine (docs/distributed.md): per rank count and image
size, the one-process `voxflow run` time of the ray caster next to each rank's render time,
compositing time and bytes sent, from the table rank 0 prints. Writes CSV and JSON (and a plot
where matplotlib is installed) under out/bench/mpi/.

  bench/mpi_scaling.py [--ranks 1,2,3,4] [--sizes 256,512,1024] [--workspaces default,strands_octree]

One llvmpipe thread a rank (LP_NUM_THREADS=1) and one for the one-process run, so the ranks
compare with a single thread's work; more ranks than cores are oversubscribed and say so.
"""
import argparse
import os
import re
import subprocess
import sys
import time

from mpi_common import MPI_ENV, write_rows

# rank, bricks, active, read MiB (or "whole"), volume MiB, renders, render ms, composite ms, sent MiB
ROW = re.compile(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+|whole)\s+([\d.]+)\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*$")
TIME = re.compile(r"^raycaster\s+\S+\s+yes\s+([\d.]+)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    ap.add_argument("--voxflow-mpi", default="build/release/apps/voxflow-mpi/voxflow-mpi")
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--ranks", default="1,2,3,4")
    ap.add_argument("--sizes", default="256,512,1024")
    ap.add_argument("--workspaces", default="default,strands_octree")
    ap.add_argument("--out", default="out/bench/mpi")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    env = dict(os.environ, **MPI_ENV)
    cores = os.cpu_count()
    print(f"mpi_scaling: {cores} cores, LP_NUM_THREADS=1, ranks {a.ranks}, sizes {a.sizes}, "
          f"workspaces {a.workspaces}, early termination off", flush=True)
    rows = []
    for ws in a.workspaces.split(","):
        for size in [int(s) for s in a.sizes.split(",")]:
            sets = ["--set", f"eep.imageSize=[{size},{size}]", "--set", "raycaster.ertThreshold=1"]
            png = os.path.join(a.out, f"{ws}_{size}_single.png")
            single = subprocess.run([a.voxflow, "run", f"workspaces/{ws}.vfw", "-o", png] + sets,
                                    env=env, capture_output=True, text=True, check=True)
            one = next((float(m.group(1)) for line in single.stdout.splitlines()
                        if (m := TIME.match(line))), float("nan"))
            for n in [int(r) for r in a.ranks.split(",")]:
                png = os.path.join(a.out, f"{ws}_{size}_{n}.png")
                t0 = time.time()
                run = subprocess.run([a.mpirun, "-n", str(n), a.voxflow_mpi, "run",
                                      f"workspaces/{ws}.vfw", "-o", png] + sets,
                                     env=env, capture_output=True, text=True)
                if run.returncode != 0:
                    sys.exit(f"mpi_scaling: {ws} {size} on {n} ranks failed:\n{run.stderr}")
                ranks = [ROW.match(l) for l in run.stdout.splitlines()]
                ranks = [m for m in ranks if m]
                for m in ranks:
                    rows.append(dict(workspace=ws, size=size, ranks=n, rank=int(m.group(1)),
                                     bricks=int(m.group(2)), active=int(m.group(3)),
                                     read_mib=m.group(4), volume_mib=float(m.group(5)),
                                     render_ms=float(m.group(7)), composite_ms=float(m.group(8)),
                                     sent_mib=float(m.group(9)), one_process_ms=one,
                                     oversubscribed=n > cores, launch_s=time.time() - t0))
                if not ranks:
                    sys.exit(f"mpi_scaling: {ws} {size} on {n} ranks printed no table:\n{run.stdout}")
                slowest = max(float(m.group(7)) for m in ranks)
                comp = max(float(m.group(8)) for m in ranks)
                sent = sum(float(m.group(9)) for m in ranks)
                held = max(float(m.group(5)) for m in ranks)
                print(f"{ws:15s} {size:5d}^2 {n} ranks: one process {one:8.1f} ms, slowest rank "
                      f"render {slowest:8.1f} ms, composite {comp:6.1f} ms, sent {sent:6.2f} MiB, "
                      f"largest volume on a GPU {held:7.2f} MiB"
                      + (" (oversubscribed)" if n > cores else ""), flush=True)
    plt = write_rows(a.out, "mpi_scaling", rows, cores=cores, lp_num_threads=1)
    if plt is None:
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ws in sorted({r["workspace"] for r in rows}):
        for size in sorted({r["size"] for r in rows}):
            sel = [r for r in rows if r["workspace"] == ws and r["size"] == size]
            ns = sorted({r["ranks"] for r in sel})
            axes[0].plot(ns, [max(r["render_ms"] for r in sel if r["ranks"] == n) for n in ns],
                         "o-", label=f"{ws} {size}²")
            axes[1].plot(ns, [max(r["composite_ms"] for r in sel if r["ranks"] == n) for n in ns],
                         "o-", label=f"{ws} {size}²")
    axes[0].set(xlabel="ranks", ylabel="slowest rank's render (ms)", title="render")
    axes[1].set(xlabel="ranks", ylabel="slowest rank's compositing (ms)", title="compositing")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"voxflow-mpi on {cores} cores, llvmpipe one thread a rank")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "mpi_scaling.png"), dpi=100)


if __name__ == "__main__":
    main()
