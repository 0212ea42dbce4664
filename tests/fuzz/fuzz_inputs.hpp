#pragma once
// The parsers voxflow exposes to files from elsewhere, as fuzz targets (issue 15,
// tests/fuzz/README.md). One entry point serves libFuzzer (fuzz_entry.cpp, `make fuzz`) and the
// normal test suite, which replays the seed corpus and every stored regression input through
// it (test_fuzz_corpus.cpp), so a crash found once cannot come back unnoticed.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace voxflow::fuzz {

struct Target {
  std::string name;       // "nifti", "workspace", ...
  std::string extension;  // the file name the input is read under ("" for string parsers)
  std::string module;     // "" (always built), "vtk" or "vdb" (optional modules)
};
const std::vector<Target>& targets();
const Target& target(const std::string& name);

enum class Outcome {
  Accepted,  // read without error
  Rejected,  // one voxflow::Error (the only other way a parser may end)
};
// Feeds `data` to the target's parser (written to a private scratch file when the parser
// reads files). Any other exception or signal escapes: that is a finding.
Outcome runOne(const std::string& target, const std::uint8_t* data, std::size_t size);

// Valid inputs for every target, written with voxflow's own writers and shipped files
// (workspaces, calibration presets): `root/<target>/seed-N`. Returns how many.
int writeSeedCorpus(const std::filesystem::path& root, const std::filesystem::path& sourceDir);

}  // namespace voxflow::fuzz
