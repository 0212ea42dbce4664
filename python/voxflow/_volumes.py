"""Volumes from Python objects: numpy arrays, nibabel images, vtkImageData and pyvista.ImageData."""

from __future__ import annotations

from typing import Any, List, Optional, Tuple

import numpy as np


def _affine(spacing: Any, origin: Any, direction: Any = None) -> np.ndarray:
    a = np.eye(4)
    d = np.eye(3) if direction is None else np.asarray(direction, dtype=float).reshape(3, 3)
    a[:3, :3] = d @ np.diag(np.asarray(spacing, dtype=float))
    a[:3, 3] = np.asarray(origin, dtype=float)
    return a


def _from_vtk(image: Any) -> Tuple[np.ndarray, np.ndarray]:
    from vtkmodules.util.numpy_support import vtk_to_numpy  # only when VTK data is given

    scalars = image.GetPointData().GetScalars()
    if scalars is None:
        raise ValueError("the vtkImageData has no point scalars to render")
    dims = image.GetDimensions()
    components = scalars.GetNumberOfComponents()
    flat = vtk_to_numpy(scalars)  # a view: x fastest, as VTK keeps it (components interleaved)
    if components == 1:
        array = flat.reshape(dims, order="F")
    else:  # [x, y, z, c], components interleaved: the `component` argument chooses
        array = flat.reshape(dims[2], dims[1], dims[0], components).transpose(2, 1, 0, 3)
    extent = image.GetExtent()
    spacing = np.asarray(image.GetSpacing(), dtype=float)
    direction = np.array([image.GetDirectionMatrix().GetElement(r, c)
                          for r in range(3) for c in range(3)]).reshape(3, 3)
    origin = np.asarray(image.GetOrigin(), dtype=float) + \
        direction @ (np.asarray(extent[0::2], dtype=float) * spacing)
    return array, _affine(spacing, origin, direction)


def component_text(component: Any) -> str:
    """VolumeSource's `component` as the extension takes it: "" (one component), an index,
    "magnitude" or "colour"."""
    if component is None:
        return ""
    if isinstance(component, (int, np.integer)) and not isinstance(component, bool):
        if component < 0:
            raise ValueError(f"component must be 0 or more, not {component}")
        return str(int(component))
    if isinstance(component, str):
        return component
    raise TypeError("component must be an index, 'magnitude', 'colour' or None, "
                    f"not {type(component).__name__}")


def as_volume(volume: Any, spacing: Any = None, origin: Any = None, affine: Any = None
              ) -> Tuple[Any, List[float], List[float]]:
    """(array indexed [x, y, z] or [x, y, z, c], spacing, affine as 16 row-major numbers or [])
    for the extension, which checks the array's type, dimensions and memory order."""
    given_affine: Optional[np.ndarray] = None
    if hasattr(volume, "GetPointData") and hasattr(volume, "GetDimensions"):
        volume, given_affine = _from_vtk(volume)  # vtkImageData, pyvista.ImageData
    elif hasattr(volume, "dataobj") and hasattr(volume, "affine"):
        given_affine = np.asarray(volume.affine, dtype=float)  # a nibabel image
        volume = np.asanyarray(volume.dataobj)
    if affine is not None and (spacing is not None or origin is not None):
        raise ValueError("give either affine or spacing/origin, not both")
    if affine is not None:
        given_affine = np.asarray(affine, dtype=float)
        if given_affine.shape != (4, 4):
            raise ValueError(f"affine must be a 4 x 4 matrix, not {given_affine.shape}")
    elif origin is not None or (spacing is not None and given_affine is not None):
        s = np.ones(3) if spacing is None else np.broadcast_to(np.asarray(spacing, float), 3)
        o = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
        if given_affine is not None:  # keep the directions, change spacing/origin
            d = given_affine[:3, :3] / np.linalg.norm(given_affine[:3, :3], axis=0)
            given_affine = _affine(s, given_affine[:3, 3] if origin is None else o, d)
        else:
            given_affine = _affine(s, o)
    spacing3 = [1.0, 1.0, 1.0] if spacing is None else \
        [float(x) for x in np.broadcast_to(np.asarray(spacing, dtype=float), 3)]
    flat = [] if given_affine is None else [float(x) for x in given_affine.reshape(16)]
    return volume, spacing3, flat
