#!/usr/bin/env python3
"""voxflow against VTK, side by side (bench/peers/README.md).

The same volume, transfer function, camera, image size and sampling distance (one sample per
voxel) rendered by VTK's vtkOpenGLGPUVolumeRayCastMapper (on the same Mesa, EGL),
vtkFixedPointVolumeRayCastMapper (CPU, with its min/max space leaping) and voxflow's
VolumeRaycaster, OctreeRaycaster and BvhRaycaster, in rounds that alternate the renderers.
Writes peers.csv, peers.json, peers.png (time per frame) and peers_images.png (the images side
by side) to --out, and prints the table.

Needs the PyPI `vtk` wheel (bench/peers/requirements.txt; `make bench-peers` sets it up).
"""
import argparse
import hashlib
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
import numpy as np  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402

VOXFLOW_CASTERS = [("VolumeRaycaster", "brute"), ("OctreeRaycaster", "octree"),
                   ("BvhRaycaster", "bvh")]
# What a user gets without choosing: this caster, every property at its default, the ESS brick
# size included (issue 21 measures it against VTK; docs/performance.md).
DEFAULT_CASTER = "octree"
VTK_MAPPERS = [("vtkOpenGLGPUVolumeRayCastMapper", "vtk_gpu"),
               ("vtkFixedPointVolumeRayCastMapper", "vtk_fixed_point")]


def log(msg):
    print(f"peers: {msg}", file=sys.stderr, flush=True)


# ---- volumes ------------------------------------------------------------------------------

def write_vti(image, path):
    """Inline binary, zlib: what voxflow's own .vti reader reads."""
    w = vtk.vtkXMLImageDataWriter()
    w.SetInputData(image)
    w.SetFileName(str(path))
    w.SetDataModeToBinary()
    w.SetCompressorTypeToZLib()
    w.SetHeaderTypeToUInt32()
    if not w.Write():
        raise SystemExit(f"peers: cannot write {path}")


def image_from_array(array, spacing):
    """A z, y, x numpy array as vtkImageData with origin 0."""
    image = vtk.vtkImageData()
    nz, ny, nx = array.shape
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(*spacing)
    scalars = numpy_support.numpy_to_vtk(np.ascontiguousarray(array).ravel(), deep=True)
    scalars.SetName("scalars")
    image.GetPointData().SetScalars(scalars)
    return image


def generated_volume(n, seed=7):
    """A deterministic 256^3 u8 field: a turbulent shell of smooth blobs, ~80% empty."""
    rng = np.random.default_rng(seed)
    ax = (np.arange(n, dtype=np.float32) + 0.5) / n * 2 - 1
    z, y, x = np.meshgrid(ax, ax, ax, indexing="ij", sparse=True)
    r = np.sqrt(x * x + y * y + z * z)
    field = np.exp(-((r - 0.6) / 0.12) ** 2)
    for _ in range(24):
        c = rng.uniform(-0.7, 0.7, 3)
        s = rng.uniform(0.05, 0.15)
        field = field + 0.6 * np.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2) /
                                     (2 * s * s))
    field = np.clip(field / field.max(), 0, 1)
    return (field * 255).astype(np.uint8)


def prepare_volumes(args, work):
    """(name, .vti path, transfer function in data values, extra) for each available volume."""
    data = Path(args.data)
    out = []
    if "frog" in args.volumes:
        frog = data / "frog_tissues.vti"
        if frog.exists():
            # Per-label windows (linear interpolation, so windows of +-0.4 around each label):
            # blood 1, nerve 12, skeleton 13 as in workspaces/frog_tissues.vfw.
            tf = []
            for label, rgb, a in [(1, (0.8, 0.1, 0.1), 0.6), (12, (1.0, 0.85, 0.2), 0.8),
                                  (13, (0.95, 0.93, 0.85), 0.35)]:
                tf += [(label - 0.49, rgb, 0.0), (label - 0.4, rgb, a), (label + 0.4, rgb, a),
                       (label + 0.49, rgb, 0.0)]
            out.append(("frog", frog, tf))
        else:
            log(f"{frog} missing (make data): frog skipped")
    if "mri" in args.volumes:
        nii = data / "ch2.nii.gz"
        if nii.exists():
            vti = work / "ch2.vti"
            if not vti.exists():
                r = vtk.vtkNIFTIImageReader()
                r.SetFileName(str(nii))
                r.Update()
                image = vtk.vtkImageData()
                image.DeepCopy(r.GetOutput())
                image.SetOrigin(0, 0, 0)
                write_vti(image, vti)
            tf = [(0, (0, 0, 0), 0.0), (40, (0.9, 0.7, 0.6), 0.0), (76, (0.95, 0.75, 0.65), 0.004),
                  (128, (0.85, 0.55, 0.5), 0.008), (158, (0.8, 0.72, 0.7), 0.12),
                  (204, (1.0, 0.98, 0.92), 0.6), (255, (1, 1, 1), 0.9)]
            out.append(("mri_head", vti, tf))
        else:
            log(f"{nii} missing (make data): MRI head skipped")
    if "generated" in args.volumes:
        n = args.generated_size
        vti = work / f"generated_{n}.vti"
        if not vti.exists():
            log(f"generating a {n}^3 volume")
            write_vti(image_from_array(generated_volume(n), (1.0, 1.0, 1.0)), vti)
        tf = [(0, (0.2, 0.3, 0.9), 0.0), (60, (0.2, 0.3, 0.9), 0.0), (120, (0.3, 0.6, 1.0), 0.05),
              (200, (1.0, 0.7, 0.3), 0.3), (255, (1.0, 0.95, 0.8), 0.6)]
        out.append((f"generated_{n}", vti, tf))
    return out


def read_vti(path):
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(str(path))
    r.Update()
    image = vtk.vtkImageData()
    image.ShallowCopy(r.GetOutput())
    return image


def camera_for(image):
    """Look at the box from a fixed oblique direction, the box filling most of the view."""
    b = image.GetBounds()
    centre = np.array([(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2])
    radius = 0.5 * np.linalg.norm([b[1] - b[0], b[3] - b[2], b[5] - b[4]])
    direction = np.array([0.55, -0.65, 0.52])
    direction /= np.linalg.norm(direction)
    fov = 30.0
    distance = radius / np.sin(np.radians(fov / 2)) * 1.02
    eye = centre + direction * distance
    return dict(eye=eye.tolist(), centre=centre.tolist(), up=[0.0, 0.0, 1.0], fov=fov,
                near=max(distance - 1.5 * radius, 1e-3 * distance), far=distance + 1.5 * radius)


# ---- VTK ----------------------------------------------------------------------------------

class VtkRenderer:
    def __init__(self, mapper_class, image, tf, cam, size, background, min_spacing, rate=1.0):
        self.window = vtk.vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetSize(size, size)
        self.window.SetMultiSamples(0)
        self.renderer = vtk.vtkRenderer()
        self.renderer.SetBackground(*background)
        self.window.AddRenderer(self.renderer)
        mapper = getattr(vtk, mapper_class)()
        mapper.SetInputData(image)
        mapper.SetAutoAdjustSampleDistances(0)
        mapper.SetSampleDistance(min_spacing / rate)  # `rate` samples per voxel
        if mapper_class == "vtkFixedPointVolumeRayCastMapper":
            mapper.SetImageSampleDistance(1.0)
            mapper.SetInteractiveSampleDistance(min_spacing / rate)
        self.mapper = mapper
        prop = vtk.vtkVolumeProperty()
        opacity = vtk.vtkPiecewiseFunction()
        color = vtk.vtkColorTransferFunction()
        for value, rgb, a in tf:
            opacity.AddPoint(value, a)
            color.AddRGBPoint(value, *rgb)
        prop.SetScalarOpacity(opacity)
        prop.SetColor(color)
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOff()
        # VTK's opacity is per unit of world distance: per voxel here, as voxflow's is.
        prop.SetScalarOpacityUnitDistance(min_spacing)
        volume = vtk.vtkVolume()
        volume.SetMapper(mapper)
        volume.SetProperty(prop)
        self.renderer.AddVolume(volume)
        c = self.renderer.GetActiveCamera()
        c.SetPosition(*cam["eye"])
        c.SetFocalPoint(*cam["centre"])
        c.SetViewUp(*cam["up"])
        c.SetViewAngle(cam["fov"])
        c.SetClippingRange(cam["near"], cam["far"])
        self.renderer.ResetCameraClippingRange = lambda *a: None
        self.grab = vtk.vtkWindowToImageFilter()
        self.grab.SetInput(self.window)
        self.grab.SetInputBufferTypeToRGB()
        self.grab.ReadFrontBufferOff()

    def frames(self, n):
        """Wall time per frame in ms (each frame finished: its pixels read back)."""
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            self.window.Render()
            self.grab.Modified()
            self.grab.Update()
            times.append((time.perf_counter() - t0) * 1000.0)
        return times

    def pixels(self):
        self.grab.Modified()
        self.grab.Update()
        return rgb_of(self.grab.GetOutput())

    def write_png(self, path):
        self.grab.Modified()
        w = vtk.vtkPNGWriter()
        w.SetFileName(str(path))
        w.SetInputConnection(self.grab.GetOutputPort())
        w.Write()


# ---- voxflow ------------------------------------------------------------------------------

def voxflow_workspace(vti, tf, data_range, cam, size, background, path, rate=1.0,
                      reference=None):
    """The voxflow casters at `rate` samples per voxel; with reference=(start rate, cap,
    tolerance) a ReferenceRaycaster instead, refined to the tolerance."""
    lo, hi = data_range
    def norm(v):
        return min(max((v - lo) / (hi - lo), 0.0), 1.0)
    points = "\n".join(
        f"        - {{value: {norm(v):.6f}, color: [{rgb[0]}, {rgb[1]}, {rgb[2]}, {a}]}}"
        for v, rgb, a in tf)
    casters = []
    kinds = [("ReferenceRaycaster", "reference")] if reference else VOXFLOW_CASTERS
    extra = (f"\n      tolerance: {reference[2]}\n      maxSamplingRate: {reference[1]}"
             if reference else "")
    for cls, ident in kinds:
        casters.append(f"""  {ident}:
    type: {cls}
    properties:
      transferFunction:
{points}
      samplingRate: {reference[0] if reference else rate}{extra}
      shading: false
      background: [{background[0]}, {background[1]}, {background[2]}, 1]
  export_{ident}:
    type: ImageExport
    properties:
      file: {ident}.png""")
    conns = ["  - source.volume -> eep.volume", "  - source.volume -> ess.volume"]
    links = []
    for cls, ident in kinds:
        conns += [f"  - source.volume -> {ident}.volume", f"  - eep.entry -> {ident}.entry",
                  f"  - eep.exit -> {ident}.exit", f"  - {ident}.image -> export_{ident}.image"]
        if cls not in ("VolumeRaycaster", "ReferenceRaycaster"):
            conns.append(f"  - ess.brickInfo -> {ident}.brickInfo")
        links.append(f"  - eep.camera <-> {ident}.camera")
    if not reference:
        links.append("  - octree.transferFunction <-> ess.transferFunction")
    text = f"""# Generated by bench/peers/peer_bench.py.
voxflow: 1
processors:
  source:
    type: VolumeSource
    properties:
      mode: file
      file: {vti}
  eep:
    type: EntryExitPoints
    properties:
      camera:
        lookFrom: {cam['eye']}
        lookTo: {cam['centre']}
        up: {cam['up']}
        fovY: {cam['fov']}
        near: {cam['near']}
        far: {cam['far']}
      imageSize: [{size}, {size}]
  ess:
    type: ESSInfoGenerator
    properties:
      brickSize: 16
{chr(10).join(casters)}
connections:
{chr(10).join(conns)}
links:
{chr(10).join(links)}
"""
    path.write_text(text)


def ess_default_brick_size(voxflow):
    """ESSInfoGenerator's default brick size, as `voxflow describe` prints it."""
    text = subprocess.run([voxflow, "describe", "ESSInfoGenerator"], check=True,
                          capture_output=True, text=True).stdout
    m = re.search(r"brickSize : int = (\d+)", text)
    if not m:
        raise SystemExit("peers: no brickSize default in `voxflow describe ESSInfoGenerator`")
    return int(m.group(1))


def voxflow_frames(voxflow, workspace, frames, out_dir, brick_sizes):
    """Median ms per (caster, ESS brick size); brute force does not depend on the brick size."""
    subprocess.run([voxflow, "bench", str(workspace), "--frames", str(frames), "--no-reference",
                    "--sweep", "ess.brickSize=" + ",".join(str(b) for b in brick_sizes),
                    "-q", "-o", str(out_dir)], check=True, stdout=subprocess.DEVNULL)
    results = json.loads((out_dir / "bench.json").read_text())["results"]
    out = {}
    for r in results:
        brick = int(r["config"].split("=")[1]) if "=" in r["config"] else brick_sizes[0]
        out[(r["raycaster"], brick)] = r["wall_ms"]["median"]
    return out


def voxflow_peak(voxflow, workspace, out_dir, brick_sizes):
    """Per (caster, ESS brick size): samples per second, the sampling loop alone (GL, by stage)
    and the same loop in C++ with SIMD, from one `voxflow bench --peak` run (docs/performance.md).
    Run apart from the timed rounds: the loops keep both threads busy."""
    subprocess.run([voxflow, "bench", str(workspace), "--frames", "3", "--no-reference", "--peak",
                    "--sweep", "ess.brickSize=" + ",".join(str(b) for b in brick_sizes),
                    "-q", "-o", str(out_dir)], check=True, stdout=subprocess.DEVNULL)
    out = {}
    for r in json.loads((out_dir / "bench.json").read_text())["results"]:
        brick = int(r["config"].split("=")[1]) if "=" in r["config"] else brick_sizes[0]
        out[(r["raycaster"], brick)] = {k: r.get(k) for k in (
            "samples_per_second", "loop_fetch_samples_per_second",
            "loop_classify_samples_per_second", "loop_peak_samples_per_second",
            "cpu_loop_samples_per_second", "share_of_peak")}
    return out


def rgb_of(image):
    """An 8-bit vtkImageData's RGB as floats in [0,1], top row first."""
    w, h, _ = image.GetDimensions()
    comps = image.GetNumberOfScalarComponents()
    arr = numpy_support.vtk_to_numpy(image.GetPointData().GetScalars()).reshape(h, w, comps)
    return arr[::-1, :, :3].astype(np.float64) / 255.0


def png_pixels(path):
    r = vtk.vtkPNGReader()
    r.SetFileName(str(path))
    r.Update()
    return rgb_of(r.GetOutput())


def differences(a, b):
    d = np.abs(a - b)
    mse = float(np.mean(d * d))
    return dict(mean_abs_255=float(d.mean() * 255), max_abs_255=float(d.max() * 255),
                psnr_db=float(10 * np.log10(1.0 / mse)) if mse > 0 else float("inf"))


def compare(voxflow, image, reference):
    """RGB error of `image` (a PNG) against the reference (EXR), through `voxflow compare`.
    Both are opaque (alpha 1), so the RGBA metrics it prints convert exactly to RGB ones."""
    out = subprocess.run([voxflow, "compare", str(image), str(reference), "--max-fail-fraction",
                          "1", "--diff", str(image.with_suffix(".diff.png"))],
                         check=True, capture_output=True, text=True).stdout
    value = {k: float(re.search(rf"^{k} ([0-9.e+-]+|inf)", out, re.M).group(1))
             for k in ("rmse", "max_abs", "mean_abs")}
    return dict(rmse=value["rmse"] * (4 / 3) ** 0.5, max_abs_255=value["max_abs"] * 255,
                mean_abs_255=value["mean_abs"] * 4 / 3 * 255)


def converged_reference(voxflow, name, vti, tf, data_range, cam, size, background, work,
                        settings, fresh=False):
    """voxflow's converged CPU reference of the scene (ReferenceRaycaster, pre-integrated,
    refined from settings[0] samples per voxel until two successive rates differ by at most
    settings[2], capped at settings[1]) as an EXR, with its rate and error estimate. Rendered
    once: kept beside its workspace and reused while the workspace is the same (fresh: again)."""
    ws = work / f"{name}_reference.vfw"
    voxflow_workspace(vti, tf, data_range, cam, size, background, ws, reference=settings)
    exr = work / f"{name}_reference.exr"
    meta = work / f"{name}_reference.json"
    key = hashlib.sha256(ws.read_bytes()).hexdigest()
    if not fresh and exr.exists() and meta.exists():
        info = json.loads(meta.read_text())
        if info.get("workspace_sha256") == key:
            log(f"{name}: reference from {exr} ({info['rate']:g} samples per voxel)")
            return exr, info
    log(f"{name}: rendering the converged reference at {size}^2 (once; minutes on 2 cores)")
    run = subprocess.run([voxflow, "run", str(ws), "-o", str(exr)], check=True,
                         capture_output=True, text=True)
    m = re.search(r"reference: ([0-9.]+) samples per voxel, error estimate ([0-9.e+-]+)/255 "
                  r"\((within|NOT within)", run.stdout + run.stderr)
    info = dict(rate=float(m.group(1)), error_estimate_255=float(m.group(2)),
                converged=m.group(3) == "within", workspace_sha256=key)
    meta.write_text(json.dumps(info))
    log(f"{name}: reference at {info['rate']:g} samples per voxel, estimate "
        f"{info['error_estimate_255']:.3g}/255" + ("" if info["converged"] else " (NOT converged)"))
    return exr, info


def add_reference_arguments(p):
    """The converged reference's settings: shared with error_time.py."""
    p.add_argument("--tolerance", type=float, default=0.5 / 255)
    p.add_argument("--reference-rate", type=float, default=4)
    p.add_argument("--reference-max-rate", type=float, default=32)
    p.add_argument("--fresh-reference", action="store_true",
                   help="render the reference again even if its workspace has not changed")


# ---- main ---------------------------------------------------------------------------------

def add_scene_arguments(p):
    """The program, the volumes and the image size: shared with error_time.py."""
    p.add_argument("--voxflow", default="build/release/apps/voxflow/voxflow")
    p.add_argument("--data", default=os.environ.get("VOXFLOW_DATA",
                                                    str(Path.home() / ".cache/voxflow/data")))
    p.add_argument("--volumes", default="frog,mri,generated")
    p.add_argument("--generated-size", type=int, default=256)
    p.add_argument("--size", type=int, default=512)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_scene_arguments(p)
    p.add_argument("--frames", type=int, default=5, help="timed frames per renderer and round")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--brick-sizes", default="8,16",
                   help="ESS brick sizes tried for the octree and BVH casters; each is reported "
                        "at its best")
    p.add_argument("--out", default="out/bench/peers")
    p.add_argument("--no-reference", action="store_true",
                   help="leave out each renderer's error against the converged reference")
    add_reference_arguments(p)
    args = p.parse_args()
    args.volumes = args.volumes.split(",")
    args.brick_sizes = [int(b) for b in args.brick_sizes.split(",")]
    default_brick = ess_default_brick_size(args.voxflow)
    if default_brick not in args.brick_sizes:
        args.brick_sizes.append(default_brick)
    out = Path(args.out)
    work = out / "work"
    work.mkdir(parents=True, exist_ok=True)
    background = (0.0, 0.0, 0.0)
    window = vtk.vtkRenderWindow()
    log(f"VTK {vtk.vtkVersion.GetVTKVersion()} ({window.GetClassName()}), image {args.size}^2, "
        f"{args.rounds} rounds x {args.frames} frames, one sample per voxel, no shading")
    del window

    rows = []
    images = {}
    references = {}
    for name, vti, tf in prepare_volumes(args, work):
        image = read_vti(vti)
        spacing = image.GetSpacing()
        min_spacing = min(spacing)
        data_range = image.GetScalarRange()
        cam = camera_for(image)
        dims = image.GetDimensions()
        log(f"{name}: {dims[0]}x{dims[1]}x{dims[2]}, spacing {spacing}, range {data_range}")
        ws = work / f"{name}.vfw"
        voxflow_workspace(vti.resolve(), tf, data_range, cam, args.size, background, ws)
        vtk_renderers = {ident: VtkRenderer(cls, image, tf, cam, args.size, background, min_spacing)
                         for cls, ident in VTK_MAPPERS}
        for r in vtk_renderers.values():
            r.frames(1)  # warm-up: texture upload, shader compilation
        times = {ident: [] for _, ident in VTK_MAPPERS}
        per_brick = {}  # (caster, brick size) -> medians of the rounds
        for rnd in range(args.rounds):
            # A/B alternation: VTK GPU, voxflow, VTK fixed point, in every round.
            times["vtk_gpu"] += vtk_renderers["vtk_gpu"].frames(args.frames)
            for key, ms in voxflow_frames(args.voxflow, ws, args.frames, work / f"{name}_bench",
                                          args.brick_sizes).items():
                per_brick.setdefault(key, []).append(ms)
            times["vtk_fixed_point"] += vtk_renderers["vtk_fixed_point"].frames(args.frames)
            log(f"{name}: round {rnd + 1}/{args.rounds}: " + ", ".join(
                f"{k} {statistics.median(v):.0f} ms" for k, v in times.items() if v) + ", " +
                ", ".join(f"{c}@{b} {statistics.median(v):.0f} ms"
                          for (c, b), v in sorted(per_brick.items())))
        # Each voxflow caster at its best ESS brick size on this volume.
        best_brick = {}
        for _, ident in VOXFLOW_CASTERS:
            candidates = {b: v for (c, b), v in per_brick.items() if c == ident}
            if ident == "brute":  # no ESS: one configuration, not the best of several
                candidates = {args.brick_sizes[0]: candidates[args.brick_sizes[0]]}
            b = min(candidates, key=lambda k: statistics.median(candidates[k]))
            best_brick[ident] = None if ident == "brute" else b
            times[ident] = candidates[b]
        # The default: DEFAULT_CASTER at the ESS default brick size, chosen by nothing but the
        # defaults (its image is the caster's own: the brick size changes no sample).
        times["voxflow_default"] = per_brick[(DEFAULT_CASTER, default_brick)]
        best_brick["voxflow_default"] = default_brick
        peak = voxflow_peak(args.voxflow, ws, work / f"{name}_peak", args.brick_sizes)
        # Images: voxflow's exports, VTK's read back.
        (work / f"{name}_images").mkdir(exist_ok=True)
        subprocess.run([args.voxflow, "run", str(ws), "-q", "-o", str(work / f"{name}_images")],
                       check=True)
        imgs = {ident: vtk_renderers[ident].pixels() for _, ident in VTK_MAPPERS}
        for _, ident in VOXFLOW_CASTERS:
            imgs[ident] = png_pixels(work / f"{name}_images" / f"{ident}.png")
        imgs["voxflow_default"] = imgs[DEFAULT_CASTER]
        images[name] = imgs
        # Every renderer's 8-bit image against the converged float reference.
        vs_reference = {}
        if not args.no_reference:
            ref, references[name] = converged_reference(
                args.voxflow, name, vti.resolve(), tf, data_range, cam, args.size, background,
                work, (args.reference_rate, args.reference_max_rate, args.tolerance),
                args.fresh_reference)
            for _, ident in VTK_MAPPERS:
                vtk_renderers[ident].write_png(work / f"{name}_images" / f"{ident}.png")
            for ident in imgs:
                png = DEFAULT_CASTER if ident == "voxflow_default" else ident
                vs_reference[ident] = compare(args.voxflow, work / f"{name}_images" / f"{png}.png",
                                              ref)
        fastest_vtk = min(statistics.median(times[i]) for _, i in VTK_MAPPERS)
        for ident, t in times.items():
            median = statistics.median(t)
            rows.append(dict(volume=name, renderer=ident, median_ms=median,
                             ess_brick_size=best_brick.get(ident),
                             min_ms=min(t), max_ms=max(t),
                             speedup_vs_fastest_vtk=fastest_vtk / median,
                             vs_voxflow_brute=differences(imgs[ident], imgs["brute"]),
                             vs_vtk_gpu=differences(imgs[ident], imgs["vtk_gpu"]),
                             vs_reference=vs_reference.get(ident),
                             **peak.get((DEFAULT_CASTER if ident == "voxflow_default" else ident,
                                         best_brick.get(ident) or args.brick_sizes[0]), {})))
        del vtk_renderers

    (out / "peers.json").write_text(json.dumps(dict(
        config=dict(size=args.size, frames=args.frames, rounds=args.rounds,
                    ess_brick_sizes=args.brick_sizes, default_caster=DEFAULT_CASTER,
                    ess_default_brick_size=default_brick, references=references,
                    vtk=vtk.vtkVersion.GetVTKVersion(), sampling="one sample per voxel",
                    shading=False), results=rows), indent=1))
    with open(out / "peers.csv", "w") as f:
        f.write("volume,renderer,ess_brick_size,median_ms,min_ms,max_ms,speedup_vs_fastest_vtk,"
                "mean_abs_vs_brute_255,max_abs_vs_brute_255,mean_abs_vs_vtk_gpu_255,"
                "max_abs_vs_vtk_gpu_255,samples_per_second,loop_peak_samples_per_second,"
                "cpu_loop_samples_per_second,share_of_peak,mean_abs_vs_reference_255,"
                "max_abs_vs_reference_255\n")
        for r in rows:
            f.write(f"{r['volume']},{r['renderer']},{r['ess_brick_size'] or ''},"
                    f"{r['median_ms']:.2f},{r['min_ms']:.2f},"
                    f"{r['max_ms']:.2f},{r['speedup_vs_fastest_vtk']:.3f},"
                    f"{r['vs_voxflow_brute']['mean_abs_255']:.3f},"
                    f"{r['vs_voxflow_brute']['max_abs_255']:.1f},"
                    f"{r['vs_vtk_gpu']['mean_abs_255']:.3f},{r['vs_vtk_gpu']['max_abs_255']:.1f},"
                    + ",".join("" if r.get(k) is None else f"{r[k]:.6g}" for k in (
                        "samples_per_second", "loop_peak_samples_per_second",
                        "cpu_loop_samples_per_second", "share_of_peak")) + "," +
                    ("," if not r["vs_reference"] else
                     f"{r['vs_reference']['mean_abs_255']:.3f},"
                     f"{r['vs_reference']['max_abs_255']:.1f}") + "\n")
    print(f"{'volume':<14}{'renderer':<18}{'median ms':>10}{'vs fastest VTK':>16}"
          f"{'mean|d| brute':>15}{'mean|d| vtk_gpu':>17}{'ref mean/max':>14}{'Msample/s':>11}"
          f"{'% peak':>8}")
    for r in rows:
        rate = r.get("samples_per_second")
        share = r.get("share_of_peak")
        ref = r["vs_reference"]
        ref_text = f"{ref['mean_abs_255']:.2f}/{ref['max_abs_255']:.0f}" if ref else "-"
        print(f"{r['volume']:<14}{r['renderer']:<18}{r['median_ms']:>10.1f}"
              f"{r['speedup_vs_fastest_vtk']:>15.2f}x{r['vs_voxflow_brute']['mean_abs_255']:>15.2f}"
              f"{r['vs_vtk_gpu']['mean_abs_255']:>17.2f}{ref_text:>14}"
              f"{rate / 1e6 if rate else float('nan'):>11.1f}"
              f"{100 * share if share else float('nan'):>8.0f}")
    for name, info in references.items():
        print(f"reference of {name}: {info['rate']:g} samples per voxel, estimate "
              f"{info['error_estimate_255']:.3g}/255" +
              ("" if info["converged"] else " (NOT converged: its maxima mean little)"))
    print(f"\n{'volume':<14}{'renderer':<18} sampling loop alone, Msample/s: fetch, +classify, "
          "sample, C++ SIMD")
    for r in rows:
        if r.get("loop_peak_samples_per_second") is None:
            continue
        vals = [r.get(k) for k in ("loop_fetch_samples_per_second",
                                   "loop_classify_samples_per_second",
                                   "loop_peak_samples_per_second", "cpu_loop_samples_per_second")]
        print(f"{r['volume']:<14}{r['renderer']:<18} " +
              ", ".join(f"{v / 1e6:.1f}" if v else "-" for v in vals))
    print(f"\nvoxflow's default ({DEFAULT_CASTER}, ESS bricks of {default_brick}, every property at "
          "its default) against the fastest VTK mapper; issue 21's target is at least 2x, at "
          "equal or lower mean error against the reference than VTK's fixed-point mapper:")
    for r in rows:
        if r["renderer"] == "voxflow_default":
            fixed = next(x for x in rows
                         if x["volume"] == r["volume"] and x["renderer"] == "vtk_fixed_point")
            error_text, lower = "", True
            if r["vs_reference"] and fixed["vs_reference"]:
                ours, theirs = (r["vs_reference"]["mean_abs_255"],
                                fixed["vs_reference"]["mean_abs_255"])
                lower = ours <= theirs
                error_text = f", mean error {ours:.2f} against {theirs:.2f}/255"
            verdict = "met" if r["speedup_vs_fastest_vtk"] >= 2.0 and lower else "not met"
            print(f"  {r['volume']:<14}{r['speedup_vs_fastest_vtk']:.2f}x{error_text}  ({verdict})")
    plot(rows, images, out)
    log(f"wrote {out}/peers.csv, peers.json, peers.png, peers_images.png")


def plot(rows, images, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    volumes = list(dict.fromkeys(r["volume"] for r in rows))
    renderers = list(dict.fromkeys(r["renderer"] for r in rows))
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / len(renderers)
    for i, rend in enumerate(renderers):
        ys = [next(r["median_ms"] for r in rows if r["volume"] == v and r["renderer"] == rend)
              for v in volumes]
        ax.bar([j + i * width for j in range(len(volumes))], ys, width, label=rend)
    ax.set_xticks([j + 0.4 - width / 2 for j in range(len(volumes))])
    ax.set_xticklabels(volumes)
    ax.set_ylabel("ms per frame (median)")
    ax.set_yscale("log")
    ax.set_title("voxflow and VTK, same volume, TF, camera and sampling (CPU Mesa)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "peers.png", dpi=120)
    fig, axes = plt.subplots(len(volumes), len(renderers), figsize=(2.2 * len(renderers),
                                                                     2.3 * len(volumes)),
                             squeeze=False)
    for i, v in enumerate(volumes):
        for j, rend in enumerate(renderers):
            axes[i][j].imshow(np.clip(images[v][rend], 0, 1))
            axes[i][j].set_xticks([])
            axes[i][j].set_yticks([])
            if i == 0:
                axes[i][j].set_title(rend, fontsize=8)
        axes[i][0].set_ylabel(v, fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "peers_images.png", dpi=110)


if __name__ == "__main__":
    main()
