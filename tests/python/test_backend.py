"""The GL backend is chosen as the CLI's --gl; a missing or unknown one is a clear error."""

import os
import subprocess
import sys

import pytest

import voxflow


def python(code: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **env})


def test_an_unknown_backend_is_a_usage_error():
    with pytest.raises(voxflow.UsageError, match="nonsense"):
        voxflow.set_gl_backend("nonsense")


def test_osmesa_is_chosen_by_name_or_environment():
    code = ("import voxflow, numpy as np\n"
            "img = voxflow.render(np.ones((8, 8, 8), np.float32, order='F'), size=(8, 8))\n"
            "print(voxflow.gl_description())\n")
    by_env = python(code, VOXFLOW_GL="osmesa")
    assert by_env.returncode == 0, by_env.stderr
    assert "OSMesa" in by_env.stdout
    by_call = python("import voxflow\nvoxflow.set_gl_backend('osmesa')\n" + code)
    assert "OSMesa" in by_call.stdout, by_call.stderr


def test_the_backend_cannot_change_once_the_context_exists():
    result = python("import voxflow\nvoxflow.gl_description()\n"
                    "try:\n    voxflow.set_gl_backend('osmesa' if voxflow.gl_backend() != "
                    "'osmesa' else 'egl')\nexcept voxflow.UsageError as e:\n    print('refused:', e)\n")
    assert "refused: the GL context is already made" in result.stdout, result.stderr


def test_a_missing_backend_raises_instead_of_crashing(tmp_path):
    # No EGL or OSMesa library to be found: an empty library path and a stub loader config.
    code = ("import voxflow, numpy as np\n"
            "try:\n    voxflow.render(np.ones((8, 8, 8), np.float32, order='F'), size=(8, 8))\n"
            "except voxflow.GLError as e:\n    print('GLError:', e)\n")
    result = python(code, VOXFLOW_GL="osmesa", VOXFLOW_OSMESA_LIBRARY=str(tmp_path / "none.so"))
    assert result.returncode == 0, result.stderr
    assert "GLError:" in result.stdout, result.stdout + result.stderr
