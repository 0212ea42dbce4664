#pragma once
// Looking Glass displays (docs/lookingglass.md): a panel's
// calibration (its visual.json), the uniforms the lenticular interleaving derives from it,
// built-in presets for the common panels with their standard quilt settings and cameras, and
// the `_qs{cols}x{rows}a{aspect}` quilt file-name convention.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/light_field_camera.hpp"

namespace voxflow::lookingglass {

// Gen3 panels: per-channel sub-pixel positions within a cell, in pixels.
struct SubpixelCell {
  glm::dvec2 red{0.0}, green{0.0}, blue{0.0};
  bool operator==(const SubpixelCell&) const = default;
};

struct Calibration {
  std::string serial;
  std::string configVersion;
  double pitch = 0.0;   // lenticules per inch
  double slope = 0.0;   // lens slant (usually negative)
  double center = 0.0;  // phase offset, in lens cycles
  double viewCone = 40.0;
  double verticalAngle = 0.0;
  double dpi = 0.0;
  double fringe = 0.0;
  int screenW = 0;
  int screenH = 0;
  bool invView = true;
  bool flipImageX = false;
  bool flipImageY = false;
  bool flipSubp = false;
  int cellPatternMode = 0;  // 0-4 (gen3)
  std::vector<SubpixelCell> subpixelCells;
  bool operator==(const Calibration&) const = default;

  // Throws voxflow::Error naming the first field out of range.
  void validate() const;
  bool usesSubpixelCells() const { return !subpixelCells.empty(); }
};

// Parses a visual.json (numbers may be wrapped as {"value": x}; missing optional fields keep
// their defaults; pitch, slope, center, DPI, screenW and screenH are required). Throws
// voxflow::Error with `where` (a file name) on malformed JSON or out-of-range values.
Calibration parseCalibration(const std::string& json, const std::string& where = "visual.json");
Calibration readCalibration(const std::filesystem::path& file);
// The calibration as a visual.json document (values wrapped), which parseCalibration reads back.
std::string calibrationJson(const Calibration& c);

// What the interleaving shader needs (docs/lookingglass.md, "The pieces").
struct DerivedUniforms {
  double pitchU = 0.0;  // pitch * screenW / DPI * cos(atan(1 / slope))
  double tiltU = 0.0;   // screenH / (screenW * slope), negated when flipImageX
  double subp = 0.0;    // 1 / (3 * screenW)
  double centerU = 0.0;
  int ri = 0, bi = 2;  // swapped when flipSubp
  double displayAspect = 1.0;
};
DerivedUniforms deriveUniforms(const Calibration& c);

// A quilt: cols x rows tiles of floor(width / cols) x floor(height / rows) pixels; leftover
// pixels pad the right and top. `aspect` is each view's rendering aspect.
struct QuiltSettings {
  int width = 0, height = 0, cols = 1, rows = 1;
  double aspect = 1.0;
  int views() const { return cols * rows; }
  glm::ivec2 tileSize() const { return {width / cols, height / rows}; }
  // The used portion (cols * tile width / width, rows * tile height / height).
  glm::dvec2 usedPortion() const;
};

struct DevicePreset {
  std::string id;           // as in workspaces: "portrait", "go", "16-gen2", ...
  std::string name;         // what the panel is sold as
  Calibration calibration;  // nominal values: a real panel's visual.json differs slightly
  QuiltSettings quilt;
  double fovY = 14.0;  // degrees, the vertical field of view of each view
};
const std::vector<DevicePreset>& devicePresets();
// Throws voxflow::Error listing the known presets.
const DevicePreset& devicePreset(const std::string& id);

// The light-field camera for `preset` around `centre`: its view count as a horizontal array,
// its view cone, its vertical field of view, off-axis (sheared) frusta through centre.lookTo.
LightFieldCamera deviceCamera(const DevicePreset& preset, const Camera& centre);

// "_qs8x6a0.75": the suffix quilt files carry before their extension.
std::string quiltSuffix(int cols, int rows, double aspect);
// The quilt settings in a file name like "name_qs8x6a0.75.png" (the last such field); none
// when the name has no valid one.
struct QuiltName {
  int cols = 1, rows = 1;
  double aspect = 1.0;
};
std::optional<QuiltName> parseQuiltName(const std::string& fileName);

}  // namespace voxflow::lookingglass
