#!/usr/bin/env bash
# The installed package, used as an application outside the tree would (issue 18,
# docs/cpp-api.md): installs BUILD into a temporary prefix, builds tests/consumer against it
# with find_package(voxflow), and checks its images against the tree's:
#   1. a workspace through the C++ API (voxflow::Session) against `voxflow run` (<= 1/255);
#   2. the VTK program against the same source built in the tree (identical);
#   3. the installed `voxflow` program (shaders embedded) against the tree's (identical);
#   4. a program built with `pkg-config voxflow-core` alone.
# The prefix is moved after the install: everything must find its parts relative to itself.
# usage: tests/consumer/run.sh BUILD_DIR WORK_DIR [REFERENCE_BUILD_DIR]
#   BUILD_DIR is installed; the tree's images come from REFERENCE_BUILD_DIR (default BUILD_DIR:
#   the shared build, which has no tests, is checked against the static one).
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "$1" && pwd)
work=$2
reference=$(cd "${3:-$1}" && pwd)
rm -rf "$work"
mkdir -p "$work"
work=$(cd "$work" && pwd)
voxflow="$reference/apps/voxflow/voxflow"

cmake --install "$build" --prefix "$work/installed" >"$work/install.log"
mv "$work/installed" "$work/prefix"
cmake -S "$src/tests/consumer" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >"$work/configure.log" ||
  { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" -j2 >"$work/build.log" || { tail -40 "$work/build.log"; exit 1; }

# The core through pkg-config alone (the .pc file locates the prefix relative to itself).
PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig" c++ -std=c++20 "$src/tests/consumer/pkgconfig_core.cpp" \
  $(PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig" pkg-config --cflags --libs voxflow-core) \
  -Wl,-rpath,"$work/prefix/lib" -o "$work/pkgconfig_core"
"$work/pkgconfig_core"

cp "$src/tests/consumer/small.vfw" "$work/small.vfw"
"$voxflow" run "$work/small.vfw" -o "$work/tree.png" -q
"$work/build/run_workspace" "$work/small.vfw" raycaster.image "$work/api.png"
"$voxflow" compare "$work/api.png" "$work/tree.png" --threshold 1/255

"$work/build/vtk_mapper" "$work/vtk-installed.png"
"$reference/tests/voxflow_consumer_vtk_mapper" "$work/vtk-tree.png"
"$voxflow" compare "$work/vtk-installed.png" "$work/vtk-tree.png" --threshold 0

# From the prefix, in another folder, without the source tree's shaders.
(cd / && env -u VOXFLOW_GLSL_DIR "$work/prefix/bin/voxflow" run "$work/small.vfw" \
  -o "$work/installed.png" -q)
"$voxflow" compare "$work/installed.png" "$work/tree.png" --threshold 0
"$work/prefix/bin/voxflow" --version
echo "consumer: the installed package builds and renders as the tree does"
