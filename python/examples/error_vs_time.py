"""Error against run time from Python (docs/python.md): the Colin27 MRI head read with nibabel,
rendered by the octree and brute-force ray casters over a sweep of sampling rates, each image
compared with the converged reference render of the same view.

    python python/examples/error_vs_time.py [--size 256] [--out out/python-tutorial]

Writes error_vs_time.csv and, where matplotlib is installed, error_vs_time.png.
"""

import argparse
import csv
import os
import time
from pathlib import Path

import nibabel as nib
import numpy as np

import voxflow

TRANSFER_FUNCTION = [  # workspaces/mri_head.vfw's: skin faint, grey and white matter stronger
    {"value": 0.0, "color": [0, 0, 0, 0]},
    {"value": 0.16, "color": [0.9, 0.7, 0.6, 0]},
    {"value": 0.3, "color": [0.95, 0.75, 0.65, 0.004]},
    {"value": 0.5, "color": [0.85, 0.55, 0.5, 0.008]},
    {"value": 0.62, "color": [0.8, 0.72, 0.7, 0.12]},
    {"value": 0.8, "color": [1.0, 0.98, 0.92, 0.6]},
    {"value": 1.0, "color": [1.0, 1.0, 1.0, 0.9]},
]
CAMERA = {"lookFrom": [300, 330, 170], "lookTo": [0, -17, 18], "up": [0, 0, 1], "fovY": 32,
          "near": 10, "far": 2000}
RATES = [0.25, 0.5, 1, 2, 4, 8]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    data = Path(os.environ.get("VOXFLOW_DATA", Path.home() / ".cache" / "voxflow" / "data"))
    parser.add_argument("--volume", default=str(data / "ch2.nii.gz"), help="a NIfTI file")
    parser.add_argument("--size", type=int, default=256, help="image width and height")
    parser.add_argument("--rates", default=",".join(str(r) for r in RATES))
    parser.add_argument("--out", default="out/python-tutorial")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    head = nib.load(args.volume)  # placed in RAS millimetres by its affine, as voxflow reads it
    view = dict(transfer_function=TRANSFER_FUNCTION, camera=CAMERA, size=(args.size, args.size))
    print(f"{args.volume}: {head.shape}, {voxflow.gl_description()}")

    start = time.perf_counter()
    reference = voxflow.render(head, raycaster="reference", dtype=np.float32, **view)
    print(f"reference: {time.perf_counter() - start:.1f} s")

    rows = []
    for caster in ("octree", "brute-force"):
        ws = voxflow.volume_workspace(head, raycaster=caster, **view)
        ws.image("raycaster.image")  # once first: shaders, upload, ESS info
        for rate in (float(r) for r in args.rates.split(",")):
            ws["raycaster"]["samplingRate"] = rate
            start = time.perf_counter()
            image = ws.image("raycaster.image", dtype=np.float32)
            seconds = time.perf_counter() - start
            rmse = float(np.sqrt(np.mean((image - reference) ** 2)))
            rows.append({"caster": caster, "samplingRate": rate, "seconds": seconds,
                         "rmse": rmse, "maxError": float(np.abs(image - reference).max())})
            print(f"{caster:12s} rate {rate:5.2f}: {seconds * 1000:8.1f} ms, RMSE {rmse:.5f}")

    with open(out / "error_vs_time.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
    except ImportError:
        print(f"wrote {out / 'error_vs_time.csv'} (no matplotlib: no plot)")
        return
    fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
    for caster in ("octree", "brute-force"):
        mine = [r for r in rows if r["caster"] == caster]
        ax.loglog([r["seconds"] * 1000 for r in mine], [r["rmse"] for r in mine], "o-",
                  label=caster)
        for r in mine:
            ax.annotate(f"{r['samplingRate']:g}", (r["seconds"] * 1000, r["rmse"]),
                        textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # no crowded minor labels
    ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.set_xlabel("render time (ms)")
    ax.set_ylabel("RMSE against the reference")
    ax.set_title(f"MRI head, {args.size}x{args.size}: error against time (labels: samplingRate)",
                 fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "error_vs_time.png")
    print(f"wrote {out / 'error_vs_time.csv'} and {out / 'error_vs_time.png'}")


if __name__ == "__main__":
    main()
