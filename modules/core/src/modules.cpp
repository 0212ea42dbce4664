#include "voxflow/core/modules.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <set>

#include "voxflow/core/error.hpp"

namespace voxflow {
namespace fs = std::filesystem;

namespace {
std::mutex& moduleMutex() {
  static std::mutex m;
  return m;
}
std::set<std::string>& loadedModules() {
  static std::set<std::string> s;
  return s;
}
}  // namespace

std::vector<fs::path> moduleSearchPath() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("VOXFLOW_MODULE_PATH")) {
    std::string s = env;
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t colon = s.find(':', start);
      const std::string part = s.substr(start, colon == std::string::npos ? colon : colon - start);
      if (!part.empty()) dirs.emplace_back(part);
      if (colon == std::string::npos) break;
      start = colon + 1;
    }
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    dirs.push_back(exe.parent_path());
    dirs.push_back(exe.parent_path().parent_path() / "lib" / "voxflow");
  }
#ifdef VOXFLOW_MODULE_DIR
  dirs.emplace_back(VOXFLOW_MODULE_DIR);
#endif
  return dirs;
}

bool isModuleLoaded(const std::string& name) {
  std::lock_guard lock(moduleMutex());
  return loadedModules().count(name) > 0;
}

void loadModule(const std::string& name, const std::string& neededFor) {
  std::lock_guard lock(moduleMutex());
  if (loadedModules().count(name)) return;
  const std::string file = "libvoxflow_" + name + "_module.so";
  std::string searched;
  for (const fs::path& dir : moduleSearchPath()) {
    const fs::path candidate = dir / file;
    std::error_code ec;
    if (!fs::exists(candidate, ec)) {
      searched += (searched.empty() ? "" : ", ") + dir.string();
      continue;
    }
    // RTLD_LOCAL: the module's own dependencies (VTK's libraries) stay out of the global
    // namespace; voxflow's symbols come from the executable, which exports them.
    void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      throw Error("voxflow's " + name + " module (" + candidate.string() +
                  ") does not load: " + dlerror());
    }
    auto reg = reinterpret_cast<VoxflowModuleRegisterFn>(dlsym(handle, "voxflow_module_register"));
    if (!reg) {
      throw Error(candidate.string() + " is not a voxflow module (no voxflow_module_register)");
    }
    reg();
    loadedModules().insert(name);
    return;  // the handle stays open for the program's life: its code is now in the registries
  }
  throw Error(neededFor + " needs voxflow's optional '" + name + "' module (" + file +
              "), which is not installed; searched: " + searched +
              ". Build voxflow with its dependencies present (docs/dependencies.md) or set "
              "VOXFLOW_MODULE_PATH.");
}

}  // namespace voxflow
