// The entry point voxflow::loadModule("vdb") calls (voxflow/core/modules.hpp).
#include "voxflow/vdb/openvdb_reader.hpp"

extern "C" __attribute__((visibility("default"))) void voxflow_module_register() {
  voxflow::vdb::registerReaders();
}
