#pragma once
// Workspace files (.vfw, docs/conventions.md §4): YAML with a format version, the processors with their
// non-default property values, the connections and the property links. See
// docs/workspace-format.md.
#include <filesystem>
#include <memory>
#include <string>

#include "voxflow/core/network.hpp"
#include "voxflow/core/output_file.hpp"  // writeFileAtomically, checkWritable

namespace voxflow {

inline constexpr int kWorkspaceFormatVersion = 1;

// Parses `text` (read from `file`, whose directory anchors relative paths). Every error names the
// file, line, processor and property concerned.
std::unique_ptr<Network> parseWorkspace(const std::string& text, const std::filesystem::path& file);
std::unique_ptr<Network> loadWorkspace(const std::filesystem::path& file);

// YAML text of `network`; file paths are written relative to `baseDir`.
std::string serializeWorkspace(const Network& network, const std::filesystem::path& baseDir);
// Writes atomically (temporary file, then rename).
void saveWorkspace(const Network& network, const std::filesystem::path& file);

// Applies "processor.property=value" (value in YAML syntax; file paths relative to the current
// directory). Throws voxflow::Error naming the processor and property.
void applyPropertyAssignment(Network& network, const std::string& assignment);

}  // namespace voxflow
