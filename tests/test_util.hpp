#pragma once
// Shared helpers for the test suite: temporary folders, files and in-process CLI runs.
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "voxflow/core/error.hpp"

namespace voxflow::test {

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("voxflow-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

inline std::string readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct CliResult {
  int code;
  std::string out;
  std::string err;
};

inline CliResult runCli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = cli::run(args, out, err);
  return {code, out.str(), err.str()};
}

// The message of the voxflow::Error `f` throws, or "" when it throws none.
template <class Fn>
std::string errorMessage(Fn&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

inline std::filesystem::path sourceDir() {
  return VOXFLOW_SOURCE_DIR;
}

// Files in `dir` whose name contains `part` (to look for left-over temporaries).
inline std::vector<std::string> filesContaining(const std::filesystem::path& dir,
                                                const std::string& part) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(part) != std::string::npos) out.push_back(n);
  }
  return out;
}

// A small complete workspace: generator -> entry/exit -> brute-force ray caster -> export.
inline std::string smallWorkspace(const std::string& exportFile, int size = 48,
                                  const std::string& extraSource = "") {
  return "voxflow: 1\n"
         "processors:\n"
         "  source:\n"
         "    type: VolumeSource\n"
         "    properties:\n"
         "      generator: blob\n"
         "      dimensions: [24, 24, 24]\n" +
         extraSource +
         "  eep:\n"
         "    type: EntryExitPoints\n"
         "    properties:\n"
         "      imageSize: [" +
         std::to_string(size) + ", " + std::to_string(size) +
         "]\n"
         "  raycaster:\n"
         "    type: VolumeRaycaster\n"
         "  export:\n"
         "    type: ImageExport\n"
         "    properties:\n"
         "      file: " +
         exportFile +
         "\n"
         "connections:\n"
         "  - source.volume -> eep.volume\n"
         "  - source.volume -> raycaster.volume\n"
         "  - eep.entry -> raycaster.entry\n"
         "  - eep.exit -> raycaster.exit\n"
         "  - raycaster.image -> export.image\n"
         "links:\n"
         "  - eep.camera <-> raycaster.camera\n";
}

}  // namespace voxflow::test
