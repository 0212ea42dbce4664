"""voxflow: direct volume rendering with empty-space skipping, light fields and Looking Glass
output, from Python (docs/python.md).

    import voxflow
    ws = voxflow.Workspace.load("workspaces/default.vfw")
    ws["raycaster"]["samplingRate"] = 4
    images = ws.run()                      # {"export": voxflow.Image (H x W x 4 uint8)}
    image = voxflow.render(volume)         # a numpy array, nibabel image or vtkImageData

Images are numpy arrays (``voxflow.Image``) that display themselves in Jupyter. Errors are
``voxflow.Error`` (and its kinds: InputError, UsageError, GLError, OutputError,
MemoryBudgetError) carrying voxflow's message. Rendering releases the GIL. The GL backend is
chosen as the CLI's ``--gl``: ``voxflow.set_gl_backend("osmesa")`` before the first render, or
the ``VOXFLOW_GL`` environment variable; the default, ``auto``, tries EGL, then OSMesa.
"""

from __future__ import annotations

import os
import time
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from . import _voxflow
from ._image import Image
from ._voxflow import (Error, GLError, InputError, MemoryBudgetError, OutputError, UsageError,
                       __version__, gl_backend, gl_description, set_gl_backend)
from ._processors import *  # noqa: F401,F403  (one class per processor type)
from ._processors import PROCESSOR_CLASSES, Processor, property_yaml

if os.environ.get("VOXFLOW_GL"):
    set_gl_backend(os.environ["VOXFLOW_GL"])

__all__ = [
    "Workspace", "Image", "Processor", "render", "volume_workspace", "render_quilt", "swizzle",
    "processors", "device_presets", "set_gl_backend", "gl_backend", "gl_description", "Error", "InputError",
    "UsageError", "GLError", "OutputError", "MemoryBudgetError", "__version__",
    *PROCESSOR_CLASSES,
]


def processors() -> List[str]:
    """The processor types, as a workspace's ``type:`` names them."""
    return list(PROCESSOR_CLASSES)


class Workspace:
    """A processor network: a workspace file loaded, or one built by ``render``'s helpers.

    ``ws["raycaster"]`` is the processor of that identifier (an instance of its type's class,
    e.g. ``voxflow.OctreeRaycaster``); its properties are items. ``run()`` renders what the
    ImageExports need, ``image("raycaster.image")`` one outport.
    """

    def __init__(self, network: Any, path: Optional[str] = None):
        self._network = network
        self.path = path
        self._given: Dict[str, Any] = {}  # arrays given to sources, kept alive with the network
        #: Wall time of the last ``run`` or ``image`` in seconds, and per processor.
        self.last_time: float = 0.0
        self.last_timings: List[Tuple[str, str, bool, float]] = []

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Workspace":
        """Loads a workspace file (.vfw); its relative paths resolve against its folder."""
        path = os.fspath(path)
        return cls(_voxflow.Network.load(path), path)

    @classmethod
    def from_text(cls, text: str, base_dir: str | os.PathLike | None = None,
                  name: str = "<text>") -> "Workspace":
        """A workspace from its YAML text; relative file paths resolve against `base_dir`
        (default: the current directory). Errors name the text `name`."""
        file = name if base_dir is None else os.path.join(os.path.abspath(os.fspath(base_dir)),
                                                          name)
        return cls(_voxflow.Network.parse(text, file))

    def __getitem__(self, identifier: str) -> Processor:
        for pid, ptype in self._network.processors():
            if pid == identifier:
                return PROCESSOR_CLASSES.get(ptype, Processor)(self, pid)
        raise KeyError(f"no processor {identifier!r} in the workspace "
                       f"(it has: {', '.join(self.keys())})")

    def __contains__(self, identifier: str) -> bool:
        return identifier in self.keys()

    def __iter__(self) -> Iterator[str]:
        return iter(self.keys())

    def keys(self) -> List[str]:
        """The processors' identifiers."""
        return [pid for pid, _ in self._network.processors()]

    @property
    def connections(self) -> List[Tuple[str, str]]:
        """(outport, inport) pairs, as "processor.port"."""
        return self._network.connections()

    def set(self, assignment: str) -> None:
        """``ws.set("raycaster.samplingRate=4")``, as ``voxflow run --set`` takes it."""
        self._network.set(assignment)

    def run(self, write: bool = False, dtype: Any = np.uint8) -> Dict[str, Image]:
        """Renders and returns the images the workspace's ImageExports would write, by export
        (without exports: every image outport that nothing reads, by "processor.port").
        `write` also writes the exports' files, as ``voxflow run``. `dtype`: numpy.uint8 (straight
        alpha, as a PNG) or numpy.float32 (linear premultiplied, as an EXR)."""
        images, timings, wall_ms = self._network.run(write, _as_float(dtype))
        self.last_timings = [tuple(t) for t in timings]
        self.last_time = wall_ms / 1000.0
        return {name: Image(array) for name, array in images.items()}

    def image(self, outport: str, dtype: Any = np.uint8) -> Image:
        """Renders only what `outport` ("raycaster.image") needs and returns its image."""
        start = time.perf_counter()
        array = self._network.image(outport, _as_float(dtype))
        self.last_time = time.perf_counter() - start
        return Image(array)

    def to_text(self, base_dir: str | os.PathLike = ".") -> str:
        """The workspace's YAML, file paths relative to `base_dir`."""
        self._refuse_given_data("written out")
        return self._network.serialize(os.fspath(base_dir))

    def save(self, path: str | os.PathLike) -> None:
        """Writes the workspace file (atomically; paths relative to its folder)."""
        self._refuse_given_data("saved")
        self._network.save(os.fspath(path))

    def _refuse_given_data(self, what: str) -> None:
        given = self._network.holds_given_data()
        if given:
            raise InputError(
                f"the workspace cannot be {what}: {', '.join(repr(g) for g in given)} renders a "
                "volume given from Python, which a workspace file cannot hold. Save the volume to "
                "a file (nibabel, for example) and set the source's 'file' instead")

    def __repr__(self) -> str:
        procs = ", ".join(f"{pid}: {ptype}" for pid, ptype in self._network.processors())
        where = f" {self.path!r}" if self.path else ""
        return f"<voxflow.Workspace{where} ({procs})>"


def _as_float(dtype: Any) -> bool:
    d = np.dtype(dtype)
    if d == np.uint8:
        return False
    if d == np.float32:
        return True
    raise TypeError(f"images come as numpy.uint8 or numpy.float32, not {d}")


RAYCASTERS = {
    "octree": "OctreeRaycaster",        # empty-space skipping over an octree of bricks
    "bvh": "BvhRaycaster",              # empty-space skipping over a clustered BVH
    "brute-force": "VolumeRaycaster",   # every sample along every ray
    "reference": "ReferenceRaycaster",  # the CPU reference (slow, converged)
}
_ESS_CASTERS = {"OctreeRaycaster", "BvhRaycaster", "BrickLightFieldRaycaster"}
# The light-field caster's ESS brick size when the caller gives none: the thesis found 32-64 best
# for light fields, where ESSInfoGenerator's own default (8) suits the per-view casters.
LIGHT_FIELD_BRICK_SIZE = 32


def _network_text(raycaster_type: str, entry_exit: str, entry_props: Dict[str, Any],
                  brick_size: Optional[int]) -> str:
    ess = raycaster_type in _ESS_CASTERS
    lines = ["voxflow: 1", "processors:",
             "  source: {type: VolumeSource, properties: {mode: memory}}",
             f"  eep: {{type: {entry_exit}, properties: {property_yaml(entry_props)}}}",
             f"  raycaster: {{type: {raycaster_type}}}"]
    if ess:
        props = {} if brick_size is None else {"brickSize": int(brick_size)}
        lines.append(f"  ess: {{type: ESSInfoGenerator, properties: {property_yaml(props)}}}")
    lines += ["connections:", "  - source.volume -> eep.volume",
              "  - source.volume -> raycaster.volume", "  - eep.entry -> raycaster.entry",
              "  - eep.exit -> raycaster.exit"]
    if ess:
        lines += ["  - source.volume -> ess.volume", "  - ess.brickInfo -> raycaster.brickInfo"]
    lines += ["links:"]
    if entry_exit == "EntryExitPoints":
        lines.append("  - eep.camera <-> raycaster.camera")
    if ess:
        lines += ["  - raycaster.transferFunction <-> ess.transferFunction",
                  "  - raycaster.transferFunctionResolution <-> ess.transferFunctionResolution"]
    return "\n".join(lines) + "\n"


def _caster_settings(transfer_function: Any, sampling_rate: Optional[float],
                     shading: Optional[bool], background: Any,
                     properties: Dict[str, Any]) -> Dict[str, Any]:
    settings = dict(properties)
    for name, value in (("transferFunction", transfer_function), ("samplingRate", sampling_rate),
                        ("shading", shading), ("background", background)):
        if value is not None:
            settings[name] = value
    return settings


def volume_workspace(volume: Any, *, spacing: Any = None, origin: Any = None, affine: Any = None,
                     component: Any = None, value_range: Optional[Sequence[float]] = None,
                     transfer_function: Any = None, camera: Optional[Dict[str, Any]] = None,
                     raycaster: str = "octree", size: Sequence[int] = (512, 512),
                     sampling_rate: Optional[float] = None, shading: Optional[bool] = None,
                     background: Any = None, brick_size: Optional[int] = None,
                     **properties: Any) -> Workspace:
    """The workspace ``render`` runs: source -> entry/exit points -> ray caster (with ESS info
    for the octree and BVH casters). Keep it to render again after changing properties: the
    volume, shaders and ESS info stay on the GPU between runs."""
    if raycaster not in RAYCASTERS:
        raise ValueError(f"raycaster must be one of {', '.join(RAYCASTERS)}, not {raycaster!r}")
    eep = {"imageSize": [int(s) for s in size]}
    if camera is not None:
        eep["camera"] = camera
    ws = Workspace.from_text(_network_text(RAYCASTERS[raycaster], "EntryExitPoints", eep,
                                           brick_size), name="voxflow.render")
    _give_volume(ws, volume, spacing, origin, affine, component, value_range)
    ws["raycaster"].update(_caster_settings(transfer_function, sampling_rate, shading, background,
                                            properties))
    return ws


def _give_volume(ws: Workspace, volume: Any, spacing: Any, origin: Any, affine: Any,
                 component: Any, value_range: Optional[Sequence[float]]) -> None:
    ws["source"].set_volume(volume, spacing=spacing, origin=origin, affine=affine,
                            component=component)
    if value_range is not None:
        ws["source"].update(overrideValueRange=True, valueRange=list(value_range))


def render(volume: Any, *, dtype: Any = np.uint8, **options: Any) -> Image:
    """Renders `volume` and returns the image (H x W x 4; uint8 straight alpha, or float32
    premultiplied with ``dtype=numpy.float32``).

    `volume`: a numpy array indexed [x, y, z] (uint8, uint16, int16 or float32; x fastest in
    memory, as nibabel and VTK keep voxels, so no copy is made), a nibabel image, a
    ``pyvista.ImageData`` or a ``vtkImageData``; an array indexed [x, y, z, c] holds c values a
    voxel, and `component` chooses (an index, "magnitude", or "colour" for RGB(A) kept as each
    sample's colour; as VolumeSource's property). Options (all keywords): `spacing`, `origin`
    (the centre of voxel [0, 0, 0]) or `affine` (voxel index -> world, as nibabel's), `value_range`
    (the data values mapped to the transfer function's 0 and 1; default: the data's range),
    `transfer_function` (a list of ``{"value": v, "color": [r, g, b, a]}``), `camera` (a workspace
    camera dict; default: framing the volume), `raycaster` ("octree", "bvh", "brute-force",
    "reference"), `size` (width, height), `sampling_rate`, `shading`, `background`,
    `brick_size`, and any other ray-caster property by its name.
    """
    return volume_workspace(volume, **options).image("raycaster.image", dtype)


def render_quilt(volume: Any, *, device: str = "portrait", views: Optional[Sequence[int]] = None,
                 tile_size: Optional[Sequence[int]] = None, quilt_scale: Optional[float] = None,
                 camera: Optional[Dict[str, Any]] = None, spacing: Any = None, origin: Any = None,
                 affine: Any = None, component: Any = None,
                 value_range: Optional[Sequence[float]] = None,
                 transfer_function: Any = None, sampling_rate: Optional[float] = None,
                 shading: Optional[bool] = None, background: Any = None,
                 brick_size: Optional[int] = None, dtype: Any = np.uint8,
                 **properties: Any) -> Image:
    """Renders a light field of `volume` as a quilt (view 0 at the bottom left) with the brick
    light-field ray caster. `device` ("portrait", "go", "16-gen2", "32-gen2", "16-gen3",
    "32-gen3", "65", or "custom" with `views` (columns, rows) and `tile_size`) sets the views, the
    view cone and the quilt as that Looking Glass wants them; `quilt_scale` scales the tiles.
    `camera` is the light field's centre camera (a workspace camera dict; default: framing the
    volume). `brick_size` defaults to LIGHT_FIELD_BRICK_SIZE (32). Other options as ``render``.
    ``swizzle`` turns the quilt into the panel's image."""
    eep: Dict[str, Any] = {"device": device}
    lf: Dict[str, Any] = {"camera": camera if camera is not None else {"fit": "volume"}}
    if views is not None:
        lf["views"] = [int(v) for v in views]
    eep["lightFieldCamera"] = lf
    if tile_size is not None:
        eep["tileSize"] = [int(t) for t in tile_size]
    if quilt_scale is not None:
        eep["quiltScale"] = float(quilt_scale)
    if brick_size is None:
        brick_size = LIGHT_FIELD_BRICK_SIZE
    ws = Workspace.from_text(_network_text("BrickLightFieldRaycaster", "MultiViewEntryExitPoints",
                                           eep, brick_size), name="voxflow.render_quilt")
    _give_volume(ws, volume, spacing, origin, affine, component, value_range)
    ws["raycaster"].update(_caster_settings(transfer_function, sampling_rate, shading, background,
                                            properties))
    return ws.image("raycaster.image", dtype)


def swizzle(quilt: Any, calibration: str = "portrait", tiles: Optional[Sequence[int]] = None,
            *, quilt_aspect: Optional[float] = None, dtype: Any = np.uint8,
            **properties: Any) -> Image:
    """Interleaves a quilt (H x W x 4 uint8 or float32, view 0 at the bottom left) into the
    native panel image of a Looking Glass: `calibration` is a device preset ("portrait", "go",
    "16-gen2", ...) or the path of a device's visual.json. `tiles` (columns, rows) and
    `quilt_aspect` (the views' width / height, as a quilt file name's ``a{aspect}``) default to
    the preset's quilt, as ``render_quilt`` makes it; with a calibration file, `tiles` must be
    given and the aspect defaults to the tiles'. Other LookingGlassSwizzler properties by name
    (``views="blend"``)."""
    is_file = os.path.exists(os.fspath(calibration)) or str(calibration).endswith(".json")
    text = ("voxflow: 1\nprocessors:\n  quilt: {type: QuiltSource}\n"
            "  swizzler: {type: LookingGlassSwizzler}\n"
            "connections:\n  - quilt.quilt -> swizzler.quilt\n")
    ws = Workspace.from_text(text, name="voxflow.swizzle")
    swizzler = ws["swizzler"]
    if is_file:
        swizzler.update(device="file", calibrationFile=os.path.abspath(os.fspath(calibration)))
    else:
        swizzler["device"] = calibration
    preset = None if is_file else _voxflow.device_presets().get(str(calibration))
    if tiles is None:
        if preset is None:
            raise ValueError("give the quilt's tiles (columns, rows)")
        tiles = preset["tiles"]
    if quilt_aspect is None and preset is not None:
        quilt_aspect = preset["aspect"]
    if quilt_aspect is not None:
        swizzler["quiltAspect"] = float(quilt_aspect)
    swizzler.update(properties)
    ws["quilt"].set_quilt(quilt, tiles)
    return ws.image("swizzler.panel", dtype)


def device_presets() -> Dict[str, Dict[str, Any]]:
    """The Looking Glass presets: {id: {"name", "tiles": (columns, rows), "size": (w, h),
    "aspect": the views' width / height}}."""
    return _voxflow.device_presets()
