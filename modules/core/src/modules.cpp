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

// The file holding voxflow's code: the executable, or a shared library that links voxflow
// (libvoxflow_core.so, the Python extension).
fs::path voxflowCodeFile() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&moduleSearchPath), &info) == 0 || !info.dli_fname) return {};
  std::error_code ec;
  fs::path file = fs::canonical(info.dli_fname, ec);
  return ec ? fs::path(info.dli_fname) : file;
}

// Modules bind to voxflow's symbols in the global namespace. An executable's are there (it
// exports them); a library's are not when it was opened RTLD_LOCAL, as Python opens extension
// modules: reopen it RTLD_GLOBAL (RTLD_NOLOAD: the loaded copy, not a second one).
void exportVoxflowSymbols() {
  std::error_code ec;
  const fs::path code = voxflowCodeFile();
  if (code.empty() || code == fs::canonical("/proc/self/exe", ec)) return;
  dlopen(code.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);  // the handle stays open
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
  // Next to the library that holds voxflow's code (the Python package keeps its modules there).
  const fs::path code = voxflowCodeFile();
  if (!code.empty() && code.parent_path() != exe.parent_path()) {
    dirs.push_back(code.parent_path());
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
    // namespace; voxflow's symbols come from the executable, which exports them, or from the
    // library that holds them.
    exportVoxflowSymbols();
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
