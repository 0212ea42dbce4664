// The entry point voxflow::loadModule("dicom") calls (voxflow/core/modules.hpp).
#include "voxflow/dicom/dicom_reader.hpp"

extern "C" __attribute__((visibility("default"))) void voxflow_module_register() {
  voxflow::dicom::registerReaders();
}
