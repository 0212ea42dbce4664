#!/usr/bin/env bash
# Installs the Debian 12 packages voxflow needs to build, run and test.
# Idempotent: when everything is present it checks with dpkg-query and exits quietly.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git python3 python3-pip python3-venv
  libgtest-dev libgmock-dev
  libglm-dev libyaml-cpp-dev libopenimageio-dev openimageio-tools libtbb-dev zlib1g-dev
  libegl-dev libegl-mesa0 libgl1-mesa-dri libgbm1 libosmesa6-dev
  python3-glad
  clang-format
  # The Python package and its tests (python/, docs/python.md); nanobind comes from PyPI into
  # build/python-venv (the Makefile), which sees these system packages.
  python3-dev python3-numpy python3-pytest python3-pil python3-vtk9
  # The optional vtk module and apps/vtk-embed (docs/vtk.md).
  libvtk9-dev
  # DICOM: GDCM (the optional dicom module).
  libgdcm-dev
  # Sparse formats: NanoVDB (header-only) and OpenVDB (the optional vdb module).
  libnanovdb-dev libopenvdb-dev libboost-iostreams-dev
  # MPI: the optional voxflow-mpi (docs/distributed.md).
  libopenmpi-dev openmpi-bin
)

# `install-deps.sh --fuzz`: also clang and its libFuzzer/sanitizer runtimes (make fuzz).
if [[ "${1:-}" == "--fuzz" ]]; then
  PACKAGES+=(clang-14 libclang-rt-14-dev llvm-14)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "voxflow: installing Debian packages: ${missing[*]}" >&2
SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "voxflow: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
# Update the package lists only when an install is needed (keeps the all-present path fast).
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "voxflow: packages installed" >&2
