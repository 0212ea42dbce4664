// The entry point voxflow::loadModule("vtk") calls (voxflow/core/modules.hpp).
#include "voxflow/vtk/readers.hpp"

extern "C" __attribute__((visibility("default"))) void voxflow_module_register() {
  voxflow::vtk::registerReaders();
}
