#include "voxflow/lookingglass/calibration.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <regex>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/yaml_load.hpp"

namespace voxflow::lookingglass {

namespace {

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

// A field's number, unwrapped from {"value": x} when wrapped.
std::optional<double> numberField(const YAML::Node& root, const char* key,
                                  const std::string& where) {
  YAML::Node n = root[key];
  if (!n) return std::nullopt;
  if (n.IsMap()) n = n["value"];
  if (!n || !n.IsScalar()) {
    throw Error(where + ": '" + key + "' is not a number (nor {\"value\": number})");
  }
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) throw YAML::Exception(YAML::Mark(), "not finite");
    return v;
  } catch (const YAML::Exception&) {
    throw Error(where + ": '" + key + "' is not a finite number: " + quoteExcerpt(n.Scalar()));
  }
}

double required(const YAML::Node& root, const char* key, const std::string& where) {
  const auto v = numberField(root, key, where);
  if (!v) throw Error(where + ": the required field '" + key + "' is missing");
  return *v;
}

bool flag(const YAML::Node& root, const char* key, bool fallback, const std::string& where) {
  const auto v = numberField(root, key, where);
  if (!v) return fallback;
  if (*v != 0.0 && *v != 1.0) {
    throw Error(where + ": '" + key + "' must be 0 or 1, got " + number(*v));
  }
  return *v != 0.0;
}

int integer(double v, const char* key, const std::string& where) {
  if (v != std::floor(v) || std::abs(v) > 1e9) {
    throw Error(where + ": '" + key + "' must be a whole number, got " + number(v));
  }
  return static_cast<int>(v);
}

std::string text(const YAML::Node& root, const char* key) {
  const YAML::Node n = root[key];
  if (!n) return {};
  if (n.IsMap() && n["value"]) return n["value"].as<std::string>("");
  return n.IsScalar() ? n.Scalar() : std::string{};
}

}  // namespace

void Calibration::validate() const {
  auto bad = [](const std::string& what) { throw Error("calibration: " + what); };
  if (!(pitch > 0.0) || !std::isfinite(pitch)) bad("pitch must be positive, got " + number(pitch));
  if (!(std::abs(slope) > 1e-6) || !std::isfinite(slope))
    bad("slope must not be 0, got " + number(slope));
  if (!std::isfinite(center)) bad("center must be finite");
  if (!(dpi > 0.0) || !std::isfinite(dpi)) bad("DPI must be positive, got " + number(dpi));
  if (screenW < 1 || screenW > 32768 || screenH < 1 || screenH > 32768) {
    bad("screenW and screenH must lie in [1, 32768], got " + std::to_string(screenW) + " x " +
        std::to_string(screenH));
  }
  if (!(viewCone > 0.0 && viewCone < 180.0))
    bad("viewCone must lie in (0, 180) degrees, got " + number(viewCone));
  if (!std::isfinite(verticalAngle) || !std::isfinite(fringe))
    bad("verticalAngle and fringe must be finite");
  if (cellPatternMode < 0 || cellPatternMode > 4) {
    bad("CellPatternMode must lie in [0, 4], got " + std::to_string(cellPatternMode));
  }
  if (cellPatternMode != 0 && subpixelCells.empty()) {
    bad("CellPatternMode " + std::to_string(cellPatternMode) + " needs subpixelCells");
  }
  for (const SubpixelCell& c : subpixelCells) {
    for (const glm::dvec2& o : {c.red, c.green, c.blue}) {
      if (!std::isfinite(o.x) || !std::isfinite(o.y) || std::abs(o.x) > 1.0 ||
          std::abs(o.y) > 1.0) {
        bad("a subpixelCells offset is not a number within one pixel");
      }
    }
  }
}

Calibration parseCalibration(const std::string& json, const std::string& where) {
  const YAML::Node root = loadYamlStrict(json, where, "JSON");
  if (!root.IsMap()) throw Error(where + ": not a JSON object");
  Calibration c;
  c.serial = text(root, "serial");
  c.configVersion = text(root, "configVersion");
  c.pitch = required(root, "pitch", where);
  c.slope = required(root, "slope", where);
  c.center = required(root, "center", where);
  c.dpi = required(root, "DPI", where);
  c.screenW = integer(required(root, "screenW", where), "screenW", where);
  c.screenH = integer(required(root, "screenH", where), "screenH", where);
  c.viewCone = numberField(root, "viewCone", where).value_or(c.viewCone);
  c.verticalAngle = numberField(root, "verticalAngle", where).value_or(0.0);
  c.fringe = numberField(root, "fringe", where).value_or(0.0);
  c.invView = flag(root, "invView", true, where);
  c.flipImageX = flag(root, "flipImageX", false, where);
  c.flipImageY = flag(root, "flipImageY", false, where);
  c.flipSubp = flag(root, "flipSubp", false, where);
  if (const auto m = numberField(root, "CellPatternMode", where)) {
    c.cellPatternMode = integer(*m, "CellPatternMode", where);
  }
  if (const YAML::Node cells = root["subpixelCells"]) {
    if (!cells.IsSequence()) throw Error(where + ": 'subpixelCells' is not a list");
    for (const YAML::Node& cell : cells) {
      if (!cell.IsMap()) throw Error(where + ": a subpixelCells entry is not an object");
      SubpixelCell s;
      s.red = {required(cell, "ROffsetX", where), required(cell, "ROffsetY", where)};
      s.green = {required(cell, "GOffsetX", where), required(cell, "GOffsetY", where)};
      s.blue = {required(cell, "BOffsetX", where), required(cell, "BOffsetY", where)};
      c.subpixelCells.push_back(s);
    }
  }
  try {
    c.validate();
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  return c;
}

Calibration readCalibration(const std::filesystem::path& file) {
  return parseCalibration(readTextFile(file, std::uint64_t{1} << 20, "calibration file"),
                          file.string());
}

std::string calibrationJson(const Calibration& c) {
  std::ostringstream o;
  auto wrap = [&](const char* key, double v, bool comma = true) {
    o << "  \"" << key << "\": {\"value\": " << number(v) << "}" << (comma ? ",\n" : "\n");
  };
  o << "{\n  \"configVersion\": \"" << c.configVersion << "\",\n  \"serial\": \"" << c.serial
    << "\",\n";
  wrap("pitch", c.pitch);
  wrap("slope", c.slope);
  wrap("center", c.center);
  wrap("viewCone", c.viewCone);
  wrap("invView", c.invView);
  wrap("verticalAngle", c.verticalAngle);
  wrap("DPI", c.dpi);
  wrap("screenW", c.screenW);
  wrap("screenH", c.screenH);
  wrap("flipImageX", c.flipImageX);
  wrap("flipImageY", c.flipImageY);
  wrap("flipSubp", c.flipSubp);
  wrap("fringe", c.fringe);
  wrap("CellPatternMode", c.cellPatternMode);
  o << "  \"subpixelCells\": [";
  for (std::size_t i = 0; i < c.subpixelCells.size(); ++i) {
    const SubpixelCell& s = c.subpixelCells[i];
    o << (i ? ", " : "") << "{\"ROffsetX\": " << number(s.red.x)
      << ", \"ROffsetY\": " << number(s.red.y) << ", \"GOffsetX\": " << number(s.green.x)
      << ", \"GOffsetY\": " << number(s.green.y) << ", \"BOffsetX\": " << number(s.blue.x)
      << ", \"BOffsetY\": " << number(s.blue.y) << "}";
  }
  o << "]\n}\n";
  return o.str();
}

DerivedUniforms deriveUniforms(const Calibration& c) {
  c.validate();
  DerivedUniforms u;
  const double w = c.screenW, h = c.screenH;
  u.pitchU = c.pitch * w / c.dpi * std::cos(std::atan(1.0 / c.slope));
  u.tiltU = h / (w * c.slope) * (c.flipImageX ? -1.0 : 1.0);
  u.subp = 1.0 / (3.0 * w);
  u.centerU = c.center;
  u.ri = c.flipSubp ? 2 : 0;
  u.bi = c.flipSubp ? 0 : 2;
  u.displayAspect = w / h;
  return u;
}

glm::dvec2 QuiltSettings::usedPortion() const {
  const glm::ivec2 t = tileSize();
  return {static_cast<double>(cols * t.x) / width, static_cast<double>(rows * t.y) / height};
}

namespace {
Calibration nominal(double pitch, double slope, double center, double viewCone, double dpi, int w,
                    int h, std::string serial) {
  Calibration c;
  c.configVersion = "3.0";
  c.serial = std::move(serial);
  c.pitch = pitch;
  c.slope = slope;
  c.center = center;
  c.viewCone = viewCone;
  c.dpi = dpi;
  c.screenW = w;
  c.screenH = h;
  return c;
}
}  // namespace

const std::vector<DevicePreset>& devicePresets() {
  // Nominal calibrations of each panel type (docs/lookingglass.md names the sources); a real
  // panel's own visual.json differs in pitch, slope and center and should be used for it.
  static const std::vector<DevicePreset> presets = [] {
    std::vector<DevicePreset> p;
    // The Portrait's values are those of the worked example in docs/lookingglass.md, "How it is tested".
    p.push_back({"portrait",
                 "Looking Glass Portrait",
                 nominal(52.58013153076172, -7.145165920257568, 0.15018756687641144, 40, 324, 1536,
                         2048, "LKG-PORT"),
                 {3360, 3360, 8, 6, 0.75}});
    p.push_back({"go",
                 "Looking Glass Go",
                 nominal(80.7, -6.3, -0.3, 54, 491, 1440, 2560, "LKG-E"),
                 {4092, 4092, 11, 6, 0.5625}});
    p.push_back({"16-gen2",
                 "Looking Glass 16\" (gen2)",
                 nominal(50, -7, 0.5, 40, 283, 3840, 2160, "LKG-A"),
                 {4096, 4096, 5, 9, 1.77778}});
    p.push_back({"32-gen2",
                 "Looking Glass 32\" (gen2)",
                 nominal(42, -6, 0.3, 40, 280, 7680, 4320, "LKG-B"),
                 {8192, 8192, 5, 9, 1.77778}});
    DevicePreset g3{"16-gen3",
                    "Looking Glass 16\" Spatial Display (gen3, landscape)",
                    nominal(44.72, -6.9, 0.5, 50, 283, 3840, 2160, "LKG-J"),
                    {5999, 5999, 7, 7, 1.77778}};
    g3.calibration.cellPatternMode = 2;
    g3.calibration.subpixelCells = {{{-0.31, 0.25}, {0.28, 0.25}, {0.0, -0.25}},
                                    {{-0.31, -0.25}, {0.28, -0.25}, {0.0, 0.25}}};
    p.push_back(g3);
    p.push_back({"32-gen3",
                 "Looking Glass 32\" Spatial Display (gen3, landscape)",
                 nominal(75, -7.2, -0.2, 50, 280, 7680, 4320, "LKG-L"),
                 {8190, 8190, 7, 7, 1.77778}});
    p.push_back({"65",
                 "Looking Glass 65\"",
                 nominal(42, -6, 0.3, 40, 136, 7680, 4320, "LKG-D"),
                 {8192, 8192, 8, 9, 1.77778}});
    return p;
  }();
  return presets;
}

const DevicePreset& devicePreset(const std::string& id) {
  std::string known;
  for (const DevicePreset& p : devicePresets()) {
    if (p.id == id) return p;
    known += (known.empty() ? "" : ", ") + p.id;
  }
  throw Error("unknown Looking Glass device " + quoteExcerpt(id) + " (known: " + known + ")");
}

LightFieldCamera deviceCamera(const DevicePreset& preset, const Camera& centre) {
  LightFieldCamera lf;
  lf.centre = centre;
  lf.centre.projection = Projection::Perspective;
  lf.centre.fovY = preset.fovY;
  lf.cols = preset.quilt.cols;
  lf.rows = preset.quilt.rows;
  lf.parallax = Parallax::Horizontal;
  lf.spread = ViewSpread::ViewCone;
  lf.viewCone = preset.calibration.viewCone;
  lf.focalDistance = 0.0;
  return lf;
}

std::string quiltSuffix(int cols, int rows, double aspect) {
  std::ostringstream s;
  s << "_qs" << cols << "x" << rows << "a" << std::setprecision(6) << aspect;
  return s.str();
}

std::optional<QuiltName> parseQuiltName(const std::string& fileName) {
  static const std::regex re(R"(_qs(\d+)x(\d+)a(\d+(?:\.\d+)?))");
  std::optional<QuiltName> found;
  for (auto it = std::sregex_iterator(fileName.begin(), fileName.end(), re);
       it != std::sregex_iterator(); ++it) {
    QuiltName q;
    try {
      q.cols = std::stoi((*it)[1]);
      q.rows = std::stoi((*it)[2]);
      q.aspect = std::stod((*it)[3]);
    } catch (const std::exception&) {
      continue;
    }
    if (q.cols >= 1 && q.rows >= 1 && q.cols <= 256 && q.rows <= 256 && q.aspect > 0.0) found = q;
  }
  return found;
}

}  // namespace voxflow::lookingglass
