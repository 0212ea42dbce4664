"""One Python class per voxflow processor type, made from the processor registry at import.

``help(voxflow.OctreeRaycaster)`` shows a processor's description, its ports and its
properties with their types, defaults and ranges. A Workspace hands out instances:
``ws["raycaster"]`` is an ``OctreeRaycaster`` when that processor is one.
"""

from __future__ import annotations

import json
import math
import textwrap
from typing import Any, Dict, Iterator, List

from . import _voxflow


def _plain(value: Any) -> Any:
    """`value` as plain Python (numpy scalars and arrays, tuples) for the YAML of a property."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"a property value must be finite, not {value}")
    return value


def property_yaml(value: Any) -> str:
    """A Python value in the YAML that `voxflow run --set` takes (JSON is YAML's flow form)."""
    try:
        return json.dumps(_plain(value))
    except TypeError as e:
        raise TypeError(f"a property value must be a number, string, bool, list or dict: {e}") \
            from None


class Processor:
    """A processor of a Workspace. Its properties are items: ``p["samplingRate"] = 4``."""

    type: str = ""
    _info: Dict[str, Any] = {}

    def __init__(self, workspace: Any, identifier: str):
        self._workspace = workspace
        self.identifier = identifier

    @property
    def _net(self) -> Any:
        return self._workspace._network

    def __getitem__(self, name: str) -> Any:
        return self._net.get(f"{self.identifier}.{name}")

    def __setitem__(self, name: str, value: Any) -> None:
        self._net.set(f"{self.identifier}.{name}={property_yaml(value)}")

    def __contains__(self, name: str) -> bool:
        return name in self.property_names()

    def __iter__(self) -> Iterator[str]:
        return iter(self.property_names())

    def property_names(self) -> List[str]:
        return [p["name"] for p in self._net.properties(self.identifier)]

    @property
    def properties(self) -> Dict[str, Any]:
        """Every property's current value, by name."""
        return {p["name"]: p["value"] for p in self._net.properties(self.identifier)}

    def update(self, values: Dict[str, Any] | None = None, **kwargs: Any) -> None:
        """Sets several properties: ``p.update(samplingRate=4, shading=True)``."""
        for name, value in {**(values or {}), **kwargs}.items():
            self[name] = value

    def __repr__(self) -> str:
        return f"<voxflow.{type(self).__name__} {self.identifier!r}>"


class VolumeSourceMethods:
    """What a VolumeSource adds in Python: a volume given as an array instead of a file."""

    def set_volume(self, volume: Any, spacing: Any = None, origin: Any = None,
                   affine: Any = None, component: Any = None) -> None:
        """Makes this source render `volume` (mode: memory) instead of its file or generator.

        `volume` is a numpy array indexed [x, y, z] (uint8, uint16, int16 or float32, x fastest
        in memory as nibabel and VTK keep voxels: no copy is made), a nibabel image, a
        ``pyvista.ImageData`` or a ``vtkImageData``. `affine` maps voxel indices to world
        positions of voxel centres (nibabel's ``img.affine``); `spacing` and `origin` (the centre
        of voxel [0, 0, 0]) are the simpler form. Without either, the volume has spacing 1 and
        is centred on the origin.

        An array indexed [x, y, z, c] (or VTK scalars of c components) holds several values a
        voxel; `component` chooses, as the source's property does for a file: an index,
        ``"magnitude"``, or ``"colour"`` for RGB or RGBA kept as each sample's colour (the alpha,
        or the luminance of RGB, gives opacity through the transfer function). x must be the
        fastest of the voxel axes: an RGB stack read as [z, y, x, c] is
        ``stack.transpose(2, 1, 0, 3)``. Such a volume is converted (a copy).
        """
        from ._volumes import as_volume, component_text

        array, spacing3, affine16 = as_volume(volume, spacing=spacing, origin=origin,
                                              affine=affine)
        self._net.set_volume(self.identifier, array, spacing3, affine16,
                             component_text(component))
        self._workspace._given[self.identifier] = array  # keeps the voxels alive

    volume = property(fset=lambda self, v: self.set_volume(v),
                      doc="Write-only: ``source.volume = array`` is ``set_volume(array)``.")


class QuiltSourceMethods:
    """What a QuiltSource adds in Python: a quilt given as an image array."""

    def set_quilt(self, quilt: Any, tiles: Any) -> None:
        """Makes this source output `quilt` (H x W x 4, uint8 or float32) with `tiles`
        (columns, rows) instead of reading its file."""
        self["tiles"] = list(tiles)
        self._net.set_quilt(self.identifier, quilt)


_EXTRA = {"VolumeSource": VolumeSourceMethods, "QuiltSource": QuiltSourceMethods}


def _doc(info: Dict[str, Any]) -> str:
    wrap = lambda text, indent: textwrap.fill(text, 92, initial_indent=indent,  # noqa: E731
                                              subsequent_indent=indent)
    lines = [f"{info['name']} ({info['category']}).", "", wrap(info["description"], ""), ""]
    for title, key in (("Inports", "inports"), ("Outports", "outports")):
        if info[key]:
            lines.append(f"{title}:")
            for port in info[key]:
                lines.append(f"  {port['name']} ({port['type']}): {port['description']}")
            lines.append("")
    lines.append("Properties (p[name] = value):")
    for prop in info["properties"]:
        extra = f", {prop['constraints']}" if prop["constraints"] else ""
        default = json.dumps(prop["default"]) if not isinstance(prop["default"], (dict, list)) \
            or len(json.dumps(prop["default"])) < 60 else "..."
        lines.append(f"  {prop['name']} ({prop['type']}{extra}; default {default})")
        lines.append(wrap(prop["description"], "      "))
    return "\n".join(lines)


def _make_classes() -> Dict[str, type]:
    classes: Dict[str, type] = {}
    for info in _voxflow.registry():
        bases = (_EXTRA[info["type"]], Processor) if info["type"] in _EXTRA else (Processor,)
        classes[info["type"]] = type(info["type"], bases, {
            "__doc__": _doc(info), "__module__": "voxflow", "type": info["type"], "_info": info})
    return classes


PROCESSOR_CLASSES: Dict[str, type] = _make_classes()
globals().update(PROCESSOR_CLASSES)
__all__ = ["Processor", "PROCESSOR_CLASSES", *PROCESSOR_CLASSES]
