"""Shared pieces of the Python package's tests (tests/python, run by ctest: tests/CMakeLists.txt).

The package comes from the build tree (PYTHONPATH), the CLI from $VOXFLOW_CLI: each test that
compares with the CLI renders the same thing both ways in the same run."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

SOURCE_DIR = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> str:
    path = os.environ.get("VOXFLOW_CLI")
    if not path:
        pytest.fail("VOXFLOW_CLI is not set (ctest sets it to the built voxflow program)")
    return path


def run_cli(cli: str, *args: str) -> subprocess.CompletedProcess:
    result = subprocess.run([cli, *args], capture_output=True, text=True)
    if result.returncode != 0:
        raise AssertionError(f"voxflow {' '.join(args)} failed ({result.returncode}):\n"
                             f"{result.stderr}")
    return result


def read_png(path) -> np.ndarray:
    """An 8-bit RGBA PNG as H x W x 4 uint8, top row first (Pillow: independent of voxflow)."""
    with PILImage.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def max_difference(a: np.ndarray, b: np.ndarray) -> int:
    """The largest channel difference in 1/255 steps where either pixel is not fully
    transparent (a transparent pixel's colour is undefined in straight alpha)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    a = np.asarray(a, dtype=np.int32)
    b = np.asarray(b, dtype=np.int32)
    visible = (a[..., 3] > 0) | (b[..., 3] > 0)
    alpha = np.abs(a[..., 3] - b[..., 3]).max()
    colour = np.abs(a[..., :3] - b[..., :3])[visible]
    return int(max(alpha, colour.max() if colour.size else 0))


def blob(n: int = 48, dtype=np.float32) -> np.ndarray:
    """A smooth anisotropic blob, indexed [x, y, z], x fastest in memory."""
    x, y, z = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n - 8),
                          np.linspace(-1, 1, n + 8), indexing="ij")
    v = np.exp(-3.0 * ((x - 0.2) ** 2 + 2 * y ** 2 + 0.7 * z ** 2)) + 0.3 * np.sin(4 * x) * y
    v = np.clip(v, 0, None)
    if np.issubdtype(dtype, np.integer):
        v = v / v.max() * np.iinfo(dtype).max * 0.9
    return np.asfortranarray(v.astype(dtype))


TRANSFER_FUNCTION = [
    {"value": 0.0, "color": [0, 0, 0, 0]},
    {"value": 0.3, "color": [0.2, 0.4, 0.9, 0.05]},
    {"value": 0.6, "color": [1.0, 0.6, 0.2, 0.4]},
    {"value": 1.0, "color": [1.0, 1.0, 0.9, 0.9]},
]
