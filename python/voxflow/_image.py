"""voxflow.Image: a numpy array of an image that shows itself in Jupyter and can save itself."""

from __future__ import annotations

import os

import numpy as np

from . import _voxflow


class Image(np.ndarray):
    """An H x W x 4 RGBA image, top row first: a numpy array (every numpy operation works).

    uint8 images hold straight alpha, as a PNG does; float32 images hold linear premultiplied
    RGBA, as voxflow renders and an EXR stores. In Jupyter an image displays itself
    (``_repr_png_``); ``save`` writes a PNG.
    """

    def __new__(cls, array):
        return np.asarray(array).view(cls)

    def __array_finalize__(self, obj):  # numpy's subclass hook: nothing to carry over
        pass

    def png(self) -> bytes:
        """The image encoded as a PNG (8-bit, straight alpha), by voxflow's image writer."""
        return _voxflow.encode_image(np.ascontiguousarray(self), ".png")

    def _repr_png_(self) -> bytes | None:
        # A slice of an image (one channel, one row) is no picture: Jupyter shows its numbers.
        if self.ndim != 3 or self.shape[2] != 4 or self.dtype not in (np.uint8, np.float32):
            return None
        return self.png()

    def save(self, path: str | os.PathLike) -> None:
        """Writes the image to a PNG (8-bit), EXR or TIFF (32-bit float) file, chosen by the
        extension, as ImageExport writes it."""
        _voxflow.write_image(np.ascontiguousarray(self), os.fspath(path))
