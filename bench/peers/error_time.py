#!/usr/bin/env python3
"""Error against run time for voxflow and VTK (bench/peers/README.md, issue 14).

Every renderer of peer_bench.py (VTK's GPU and fixed-point mappers, voxflow's brute-force,
octree and BVH casters) at several sampling rates (samples per voxel), timed in alternating
rounds, and each image's error against voxflow's converged CPU reference (ReferenceRaycaster,
pre-integrated, refined until two successive rates differ by at most --tolerance). Writes
error_time.csv, error_time.json and error_time.png (one chart per volume: error against time,
every renderer a curve over the rates) to --out.

    build/peers-venv/bin/python bench/peers/error_time.py --voxflow build/release/apps/voxflow/voxflow
"""
import argparse
import json
import statistics
import subprocess
from pathlib import Path

import peer_bench as pb  # noqa: E402  (same folder; sets up VTK for EGL)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    pb.add_scene_arguments(p)
    p.add_argument("--rates", default="0.5,1,2,4")
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--brick-size", type=int, default=8, help="ESS brick size of octree and BVH")
    pb.add_reference_arguments(p)
    p.add_argument("--out", default="out/bench/peers_error")
    args = p.parse_args()
    rates = [float(r) for r in args.rates.split(",")]
    out = Path(args.out)
    work = out / "work"
    work.mkdir(parents=True, exist_ok=True)
    background = (0.0, 0.0, 0.0)
    pb.log(f"VTK {pb.vtk.vtkVersion.GetVTKVersion()}, image {args.size}^2, rates {rates}, "
           f"{args.rounds} rounds x {args.frames} frames, no shading; reference refined to "
           f"{args.tolerance * 255:.2f}/255")
    rows = []
    references = {}
    for name, vti, tf in pb.prepare_volumes(args, work):
        image = pb.read_vti(vti)
        min_spacing = min(image.GetSpacing())
        data_range = image.GetScalarRange()
        cam = pb.camera_for(image)
        # The converged reference, once per volume.
        ref, references[name] = pb.converged_reference(
            args.voxflow, name, vti.resolve(), tf, data_range, cam, args.size, background, work,
            (args.reference_rate, args.reference_max_rate, args.tolerance), args.fresh_reference)
        for rate in rates:
            ws = work / f"{name}_rate{rate}.vfw"
            pb.voxflow_workspace(vti.resolve(), tf, data_range, cam, args.size, background, ws,
                                 rate=rate)
            vtk_renderers = {ident: pb.VtkRenderer(cls, image, tf, cam, args.size, background,
                                                   min_spacing, rate)
                             for cls, ident in pb.VTK_MAPPERS}
            for r in vtk_renderers.values():
                r.frames(1)
            times = {}
            for _ in range(args.rounds):
                times.setdefault("vtk_gpu", []).extend(vtk_renderers["vtk_gpu"].frames(args.frames))
                for (ident, _b), ms in pb.voxflow_frames(args.voxflow, ws, args.frames,
                                                         work / f"{name}_bench",
                                                         [args.brick_size]).items():
                    times.setdefault(ident, []).append(ms)
                times.setdefault("vtk_fixed_point", []).extend(
                    vtk_renderers["vtk_fixed_point"].frames(args.frames))
            imgdir = work / f"{name}_rate{rate}_images"
            imgdir.mkdir(exist_ok=True)
            subprocess.run([args.voxflow, "run", str(ws), "-q", "-o", str(imgdir)], check=True)
            for ident, r in vtk_renderers.items():
                w = pb.vtk.vtkPNGWriter()
                w.SetFileName(str(imgdir / f"{ident}.png"))
                r.grab.Modified()
                w.SetInputConnection(r.grab.GetOutputPort())
                w.Write()
            del vtk_renderers
            for ident, t in times.items():
                err = pb.compare(args.voxflow, imgdir / f"{ident}.png", ref)
                rows.append(dict(volume=name, renderer=ident, rate=rate,
                                 median_ms=statistics.median(t), **err))
                pb.log(f"{name} rate {rate}: {ident} {statistics.median(t):.0f} ms, mean "
                       f"{err['mean_abs_255']:.2f}/255, max {err['max_abs_255']:.1f}/255")
    (out / "error_time.json").write_text(json.dumps(dict(
        config=dict(size=args.size, rates=rates, frames=args.frames, rounds=args.rounds,
                    brick_size=args.brick_size, tolerance=args.tolerance,
                    vtk=pb.vtk.vtkVersion.GetVTKVersion(), shading=False),
        references=references, results=rows), indent=1))
    with open(out / "error_time.csv", "w") as f:
        f.write("volume,renderer,rate,median_ms,rmse,mean_abs_255,max_abs_255\n")
        for r in rows:
            f.write(f"{r['volume']},{r['renderer']},{r['rate']},{r['median_ms']:.2f},"
                    f"{r['rmse']:.6f},{r['mean_abs_255']:.3f},{r['max_abs_255']:.2f}\n")
    plot(rows, references, out)
    pb.log(f"wrote {out}/error_time.csv, error_time.json, error_time.png")


def plot(rows, references, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    volumes = list(dict.fromkeys(r["volume"] for r in rows))
    fig, axes = plt.subplots(1, len(volumes), figsize=(5.2 * len(volumes), 4.2), squeeze=False)
    for ax, v in zip(axes[0], volumes):
        for rend in dict.fromkeys(r["renderer"] for r in rows):
            pts = sorted((r["median_ms"], r["mean_abs_255"], r["rate"]) for r in rows
                         if r["volume"] == v and r["renderer"] == rend)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=rend)
            for x, y, rate in pts:
                ax.annotate(f"{rate:g}", (x, y), fontsize=6, textcoords="offset points",
                            xytext=(3, 3))
        ref = references[v]
        ax.set_title(f"{v} (reference: {ref['rate']:g} samples/voxel, "
                     f"est. {ref['error_estimate_255']:.2f}/255)", fontsize=8)
        ax.set_xlabel("ms per frame (median)")
        ax.set_ylabel("mean |error| against the reference, /255")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Error against run time: labels are samples per voxel (CPU Mesa llvmpipe)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "error_time.png", dpi=110)


if __name__ == "__main__":
    main()
