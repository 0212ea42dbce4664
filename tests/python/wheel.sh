#!/usr/bin/env bash
# The Python package as a user installs it (docs/python.md): `pip wheel .` from the source tree
# (an isolated build environment with scikit-build-core and nanobind from PyPI), the wheel
# installed into a fresh virtual environment, and the Python tests run against that install
# from outside the source tree, with the CLI of the tree's build for the comparisons.
#   tests/python/wheel.sh WORK_DIR VOXFLOW_CLI
set -euo pipefail
work=$(realpath -m "$1")
cli=$(realpath "$2")
source_dir=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$work/dist" "$work/venv" "$work/run"
mkdir -p "$work/run"
cd "$source_dir"
echo "python package: pip wheel . (the build is kept in build/pip/)"
"$source_dir/build/python-venv/bin/pip" wheel . --no-deps --disable-pip-version-check -q \
  -w "$work/dist"
wheel=$(ls "$work"/dist/voxflow-*.whl)
echo "python package: installing $(basename "$wheel") into a fresh virtual environment"
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
"$work/venv/bin/pip" install -q --no-deps --disable-pip-version-check "$wheel"
"$work/venv/bin/pip" install -q --disable-pip-version-check \
  "$(grep -E '^nibabel==' python/requirements-dev.txt)"
cd "$work/run"
unset PYTHONPATH
"$work/venv/bin/python" - <<'PY'
import pathlib, voxflow
where = pathlib.Path(voxflow.__file__).parent
assert "venv" in where.parts, f"imported {where}, not the installed package"
for f in ("_voxflow.pyi", "_processors.pyi", "py.typed"):
    assert (where / f).exists(), f"the wheel lacks {f}"
print(f"python package: voxflow {voxflow.__version__} from {where}")
PY
VOXFLOW_CLI="$cli" VOXFLOW_GL= "$work/venv/bin/python" -m pytest -q -rs -p no:cacheprovider \
  --rootdir "$source_dir/tests/python" "$source_dir/tests/python"
echo "python package: the installed wheel passes the Python tests"
