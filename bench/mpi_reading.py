#!/usr/bin/env python3
"""Reading in parts on 1 to N ranks of this machine (docs/distributed.md, "Each rank reads its
piece"): writes a raw NRRD of N^3 16-bit voxels (a smooth field of random Gaussian blobs), renders
it with voxflow-mpi through a workspace whose source is set to that file, and records per rank
the voxel bytes read from the file, the GPU volume storage, and the render time, next to the
whole volume's size and the one-process picture's difference. CSV, JSON and a plot (where
matplotlib is installed) under out/bench/mpi_reading/.

  bench/mpi_reading.py [--size 256] [--ranks 1,2,4] [--workspaces default,strands_octree] [--sampling dense,pool]
"""
import argparse
import os
import re
import subprocess
import sys

import numpy as np

from mpi_common import MPI_ENV, write_rows

# rank, bricks, active, read MiB, volume MiB, renders, render ms, composite ms, sent MiB
ROW = re.compile(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+|whole)\s+([\d.]+)\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*$")
MAX_ABS = re.compile(r"^max_abs \S+ \(([\d.]+)/255\)")


def write_volume(path, n, seed=5):
    rng = np.random.default_rng(seed)
    axis = (np.arange(n, dtype=np.float32) + 0.5) / n
    z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")
    field = np.zeros((n, n, n), dtype=np.float32)
    for _ in range(24):
        c = rng.uniform(0.15, 0.85, 3)
        r = rng.uniform(0.04, 0.12)
        field += np.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) / (2 * r * r))
    voxels = (np.clip(field / field.max(), 0, 1) * 65535).astype("<u2")
    with open(path, "wb") as f:
        f.write((f"NRRD0004\n# bench/mpi_reading.py: {n}^3 Gaussian blobs\ntype: ushort\n"
                 f"dimension: 3\nsizes: {n} {n} {n}\nspacings: {1 / n} {1 / n} {1 / n}\n"
                 "endian: little\nencoding: raw\n\n").encode())
        f.write(voxels.tobytes())
    return voxels.nbytes


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    ap.add_argument("--voxflow-mpi", default="build/release/apps/voxflow-mpi/voxflow-mpi")
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--ranks", default="1,2,4")
    ap.add_argument("--workspaces", default="default,strands_octree")
    ap.add_argument("--sampling", default="dense,pool")
    ap.add_argument("--image", type=int, default=256)
    ap.add_argument("--out", default="out/bench/mpi_reading")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    env = dict(os.environ, **MPI_ENV)
    volume = os.path.abspath(os.path.join(a.out, f"blobs_{a.size}.nrrd"))
    whole = write_volume(volume, a.size)
    whole_mib = whole / 2**20
    print(f"mpi_reading: {os.cpu_count()} cores, LP_NUM_THREADS=1, {a.size}^3 u16 raw NRRD "
          f"({whole_mib:.1f} MiB), image {a.image}^2, ranks {a.ranks}")
    rows = []
    for ws in a.workspaces.split(","):
        for sampling in a.sampling.split(","):
            sets = ["--set", "source.mode=file", "--set", f'source.file="{volume}"',
                    "--set", f"eep.imageSize=[{a.image},{a.image}]",
                    "--set", "raycaster.ertThreshold=1",
                    "--set", f"raycaster.volumeSampling={sampling}"]
            single = os.path.join(a.out, f"{ws}_{sampling}_single.png")
            subprocess.run([a.voxflow, "run", f"workspaces/{ws}.vfw", "-q", "-o", single] + sets,
                           env=env, check=True, capture_output=True)
            for n in [int(r) for r in a.ranks.split(",")]:
                png = os.path.join(a.out, f"{ws}_{sampling}_{n}.png")
                run = subprocess.run([a.mpirun, "-n", str(n), a.voxflow_mpi, "run",
                                      f"workspaces/{ws}.vfw", "-o", png] + sets,
                                     env=env, capture_output=True, text=True)
                if run.returncode != 0:
                    sys.exit(f"mpi_reading: {ws} {sampling} on {n} ranks failed:\n{run.stderr}")
                cmp = subprocess.run([a.voxflow, "compare", single, png], capture_output=True,
                                     text=True)
                diff = next((float(m.group(1)) for m in map(MAX_ABS.match, cmp.stdout.splitlines())
                             if m), float("nan"))
                ranks = [m for m in map(ROW.match, run.stdout.splitlines()) if m]
                if len(ranks) != n:
                    sys.exit(f"mpi_reading: {ws} on {n} ranks printed no table:\n{run.stdout}")
                for m in ranks:
                    rows.append(dict(workspace=ws, sampling=sampling, ranks=n,
                                     rank=int(m.group(1)), read_mib=float(m.group(4)),
                                     gpu_mib=float(m.group(5)), render_ms=float(m.group(7)),
                                     composite_ms=float(m.group(8)), whole_mib=whole_mib,
                                     max_abs_255=diff))
                mine = rows[-n:]
                print(f"{ws:15s} {sampling:5s} {n} ranks: read MiB per rank "
                      f"{max(r['read_mib'] for r in mine):7.2f} (whole {whole_mib:.2f}), GPU MiB "
                      f"{max(r['gpu_mib'] for r in mine):7.2f}, slowest render "
                      f"{max(r['render_ms'] for r in mine):8.1f} ms, vs one process {diff:g}/255")
    plt = write_rows(a.out, "mpi_reading", rows, size=a.size, whole_mib=whole_mib, image=a.image)
    if plt is None:
        return
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for (ws, sampling) in sorted({(r["workspace"], r["sampling"]) for r in rows}):
        mine = [r for r in rows if r["workspace"] == ws and r["sampling"] == sampling]
        ns = sorted({r["ranks"] for r in mine})
        for i, key in enumerate(["read_mib", "gpu_mib"]):
            ax[i].plot(ns, [max(r[key] for r in mine if r["ranks"] == n) for n in ns], "o-",
                       label=f"{ws}, {sampling}")
    for i, title in enumerate(["read from the file per rank (most)", "GPU volume per rank (most)"]):
        ax[i].axhline(whole_mib, color="grey", ls="--", label="the whole volume's voxels")
        ax[i].set_xlabel("ranks")
        ax[i].set_xticks(sorted({r["ranks"] for r in rows}))
        ax[i].set_ylabel("MiB")
        ax[i].set_title(title)
        ax[i].legend(fontsize=7)
    fig.suptitle(f"{a.size}^3 u16 raw NRRD read in parts (bench/mpi_reading.py)")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "mpi_reading.png"), dpi=110)
    print(f"mpi_reading: wrote {a.out}/mpi_reading.{{csv,json,png}}")


if __name__ == "__main__":
    main()
