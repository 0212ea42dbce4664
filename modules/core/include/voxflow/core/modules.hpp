#pragma once
// Optional modules loaded at run time (docs/design-decisions.md, "Optional modules are loaded
// when a workspace needs them"). A module is a shared library libvoxflow_<name>_module.so with
// an `extern "C" void voxflow_module_register()` that adds readers (and, later, processors) to
// the host's registries. The host executable exports its symbols, so the module binds to the
// host's copies of voxflow's code and registries. Programs that link a module's library
// directly (apps/vtk-embed) never load it this way.
#include <filesystem>
#include <string>
#include <vector>

namespace voxflow {

// The folders searched for modules, in order: each entry of $VOXFLOW_MODULE_PATH (':'-separated),
// the running executable's folder, its ../lib/voxflow, and the build's module folder.
std::vector<std::filesystem::path> moduleSearchPath();

// Loads module `name` once (later calls return at once). Throws voxflow::Error when it is not
// found (naming the folders searched and what the module is for) or fails to load.
void loadModule(const std::string& name, const std::string& neededFor);
bool isModuleLoaded(const std::string& name);

}  // namespace voxflow

// The symbol every module defines.
extern "C" {
using VoxflowModuleRegisterFn = void (*)();
}
