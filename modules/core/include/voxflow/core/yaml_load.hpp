#pragma once
// YAML (and JSON) loading for workspaces and calibration files (issue 15): yaml-cpp keeps both
// entries of a repeated map key and a lookup sees only one, so a second `processors:` block or
// a property given twice would be dropped without a word. Here every repeated key is an error
// naming both lines.
#include <string>

#include <yaml-cpp/yaml.h>

namespace voxflow {

// Parses `text` (from `file`, for messages); throws voxflow::Error with the file and line for
// invalid syntax ("not valid FORMAT: ...") and for a key repeated in one map ("'KEY' is given
// twice in one map: lines A and B"). Alias bombs cost no more than 2^20 node visits.
YAML::Node loadYamlStrict(const std::string& text, const std::string& file,
                          const std::string& format = "YAML");

}  // namespace voxflow
