#include "voxflow/core/transfer_function_authoring.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "colormap_tables.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow {

namespace fs = std::filesystem;

// ---- colour spaces (Moreland 2009: sRGB -> linear -> XYZ (D65) -> CIELAB -> Msh) -----------

namespace {

double toLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double toSrgb(double c) {
  const double v = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return std::clamp(v, 0.0, 1.0);
}
const glm::dvec3 kWhite(0.95047, 1.0, 1.08883);  // D65

glm::dvec3 rgbToLab(const glm::dvec3& srgb) {
  const glm::dvec3 l(toLinear(srgb.r), toLinear(srgb.g), toLinear(srgb.b));
  const glm::dvec3 xyz(0.4124564 * l.r + 0.3575761 * l.g + 0.1804375 * l.b,
                       0.2126729 * l.r + 0.7151522 * l.g + 0.0721750 * l.b,
                       0.0193339 * l.r + 0.1191920 * l.g + 0.9503041 * l.b);
  auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; };
  const glm::dvec3 n = xyz / kWhite;
  return {116.0 * f(n.y) - 16.0, 500.0 * (f(n.x) - f(n.y)), 200.0 * (f(n.y) - f(n.z))};
}

glm::dvec3 labToRgb(const glm::dvec3& lab) {
  const double fy = (lab.x + 16.0) / 116.0, fx = fy + lab.y / 500.0, fz = fy - lab.z / 200.0;
  auto inv = [](double t) { return t * t * t > 0.008856 ? t * t * t : (t - 16.0 / 116.0) / 7.787; };
  const glm::dvec3 xyz = glm::dvec3(inv(fx), inv(fy), inv(fz)) * kWhite;
  const glm::dvec3 l(3.2404542 * xyz.x - 1.5371385 * xyz.y - 0.4985314 * xyz.z,
                     -0.9692660 * xyz.x + 1.8760108 * xyz.y + 0.0415560 * xyz.z,
                     0.0556434 * xyz.x - 0.2040259 * xyz.y + 1.0572252 * xyz.z);
  return {toSrgb(l.r), toSrgb(l.g), toSrgb(l.b)};
}

glm::dvec3 labToMsh(const glm::dvec3& lab) {
  const double m = glm::length(lab);
  const double s = m > 1e-12 ? std::acos(std::clamp(lab.x / m, -1.0, 1.0)) : 0.0;
  const double h = std::atan2(lab.z, lab.y);
  return {m, s, h};
}

glm::dvec3 mshToLab(const glm::dvec3& msh) {
  return {msh.x * std::cos(msh.y), msh.x * std::sin(msh.y) * std::cos(msh.z),
          msh.x * std::sin(msh.y) * std::sin(msh.z)};
}

// Moreland's hue adjustment when interpolating from a saturated to an unsaturated colour.
double adjustHue(const glm::dvec3& saturated, double unsaturatedM) {
  if (saturated.x >= unsaturatedM) return saturated.z;
  const double spin = saturated.y *
                      std::sqrt(unsaturatedM * unsaturatedM - saturated.x * saturated.x) /
                      (saturated.x * std::sin(saturated.y));
  return saturated.z > -M_PI / 3.0 ? saturated.z + spin : saturated.z - spin;
}

}  // namespace

glm::dvec3 divergingColor(const glm::dvec3& from, const glm::dvec3& to, double t) {
  glm::dvec3 a = labToMsh(rgbToLab(from)), b = labToMsh(rgbToLab(to));
  // Two distinct saturated colours pass through an unsaturated white in the middle.
  double hueDiff = std::abs(a.z - b.z);
  if (hueDiff > M_PI) hueDiff = 2.0 * M_PI - hueDiff;
  if (a.y > 0.05 && b.y > 0.05 && hueDiff > M_PI / 3.0) {
    const double mid = std::max({a.x, b.x, 88.0});
    if (t < 0.5) {
      b = {mid, 0.0, 0.0};
      t *= 2.0;
    } else {
      a = {mid, 0.0, 0.0};
      t = 2.0 * t - 1.0;
    }
  }
  if (a.y < 0.05 && b.y > 0.05) {
    a.z = adjustHue(b, a.x);
  } else if (b.y < 0.05 && a.y > 0.05) {
    b.z = adjustHue(a, b.x);
  }
  return labToRgb(mshToLab(glm::mix(a, b, t)));
}

// ---- named colour maps ------------------------------------------------------------------

namespace {

const float (*tableOf(const std::string& name))[3] {
  static const std::map<std::string, const float(*)[3]> tables = {{"viridis", detail::kViridis},
                                                                  {"magma", detail::kMagma},
                                                                  {"inferno", detail::kInferno},
                                                                  {"plasma", detail::kPlasma},
                                                                  {"cividis", detail::kCividis}};
  const auto it = tables.find(name);
  return it == tables.end() ? nullptr : it->second;
}

// ParaView's "Cool to Warm" end colours (Moreland's, as ParaView's preset lists them).
const glm::dvec3 kCool(0.23137254902, 0.298039215686, 0.752941176471);
const glm::dvec3 kWarm(0.705882352941, 0.0156862745098, 0.149019607843);

std::string namesText() {
  std::string s;
  for (const std::string& n : colormapNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

const std::vector<std::string>& colormapNames() {
  static const std::vector<std::string> names = {"viridis", "magma",      "inferno",  "plasma",
                                                 "cividis", "coolToWarm", "grayscale"};
  return names;
}

glm::dvec3 colormapColor(const std::string& name, double t) {
  t = std::clamp(t, 0.0, 1.0);
  if (const auto* table = tableOf(name)) {
    const double x = t * 255.0;
    const int i = std::min(static_cast<int>(x), 254);
    const double w = x - i;
    const glm::dvec3 a(table[i][0], table[i][1], table[i][2]);
    const glm::dvec3 b(table[i + 1][0], table[i + 1][1], table[i + 1][2]);
    return glm::mix(a, b, w);
  }
  if (name == "coolToWarm") return divergingColor(kCool, kWarm, t);
  if (name == "grayscale") return glm::dvec3(t);
  throw Error("unknown colour map " + quoteExcerpt(name) + " (colour maps: " + namesText() + ")");
}

// ---- ParaView presets ---------------------------------------------------------------------

ColorPoints readParaViewPreset(const fs::path& file, const std::string& name) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw Error("ParaView preset file not found", fileContext(file.string()));
  }
  const std::string text = readTextFile(file, std::uint64_t{16} << 20, "ParaView preset");
  YAML::Node root;
  try {
    root = YAML::Load(text);  // JSON is YAML
  } catch (const YAML::Exception& e) {
    throw Error("not a ParaView preset (JSON): " + e.msg, fileContext(file.string()));
  }
  std::vector<YAML::Node> presets;
  if (root.IsSequence()) {
    for (const auto& p : root) presets.push_back(p);
  } else if (root.IsMap()) {
    presets.push_back(root);
  }
  const YAML::Node* chosen = nullptr;
  std::string names;
  for (const YAML::Node& p : presets) {
    const std::string n = p["Name"] ? p["Name"].as<std::string>("") : "";
    names += (names.empty() ? "" : ", ") + quoteExcerpt(n);
    if (!chosen && p["RGBPoints"] && (name.empty() || n == name)) chosen = &p;
  }
  if (!chosen) {
    throw Error(name.empty()
                    ? "the file holds no preset with RGBPoints"
                    : "no preset named " + quoteExcerpt(name) + " (presets: " + names + ")",
                fileContext(file.string()));
  }
  const YAML::Node& p = *chosen;
  auto numbers = [&](const char* key) {
    std::vector<double> v;
    for (const auto& x : p[key]) {
      try {
        v.push_back(x.as<double>());
      } catch (const YAML::Exception&) {
        throw Error(std::string("'") + key + "' holds a value that is not a number",
                    fileContext(file.string()));
      }
      if (!std::isfinite(v.back())) {
        throw Error(std::string("'") + key + "' holds a non-finite number",
                    fileContext(file.string()));
      }
    }
    return v;
  };
  const std::vector<double> rgb = numbers("RGBPoints");
  if (rgb.size() < 8 || rgb.size() % 4 != 0) {
    throw Error("'RGBPoints' needs groups of x, r, g, b (at least two), got " +
                    std::to_string(rgb.size()) + " numbers",
                fileContext(file.string()));
  }
  const std::string space = p["ColorSpace"] ? p["ColorSpace"].as<std::string>("RGB") : "RGB";
  if (space != "RGB" && space != "Diverging" && space != "Lab" && space != "CIELAB") {
    throw Error("ColorSpace " + quoteExcerpt(space) + " is not read (RGB, Diverging, Lab)",
                fileContext(file.string()));
  }
  std::vector<std::pair<double, glm::dvec3>> nodes;
  for (std::size_t i = 0; i < rgb.size(); i += 4) {
    const glm::dvec3 c(rgb[i + 1], rgb[i + 2], rgb[i + 3]);
    if (glm::any(glm::lessThan(c, glm::dvec3(0.0))) ||
        glm::any(glm::greaterThan(c, glm::dvec3(1.0)))) {
      throw Error("an RGBPoints colour is outside [0, 1]", fileContext(file.string()));
    }
    nodes.emplace_back(rgb[i], c);
  }
  std::stable_sort(nodes.begin(), nodes.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const double lo = nodes.front().first, hi = nodes.back().first;
  const double span = hi > lo ? hi - lo : 1.0;
  ColorPoints out;
  // RGB interpolation is what the points say; Diverging and Lab are sampled finely between
  // neighbouring points (32 steps), where linear RGB would wash the colours out.
  const int steps = space == "RGB" ? 1 : 32;
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
    for (int s = 0; s < steps; ++s) {
      const double t = static_cast<double>(s) / steps;
      const glm::dvec3 a = nodes[k].second, b = nodes[k + 1].second;
      const glm::dvec3 c = space == "RGB"         ? a
                           : space == "Diverging" ? divergingColor(a, b, t)
                                                  : labToRgb(glm::mix(rgbToLab(a), rgbToLab(b), t));
      out.x.push_back((glm::mix(nodes[k].first, nodes[k + 1].first, t) - lo) / span);
      out.rgb.push_back(c);
    }
  }
  out.x.push_back(1.0);
  out.rgb.push_back(nodes.back().second);
  if (p["Points"]) {
    const std::vector<double> o = numbers("Points");
    if (o.size() % 4 != 0) {
      throw Error("'Points' needs groups of x, opacity, midpoint, sharpness",
                  fileContext(file.string()));
    }
    for (std::size_t i = 0; i < o.size(); i += 4) {
      out.opacityX.push_back((o[i] - lo) / span);
      out.opacity.push_back(std::clamp(o[i + 1], 0.0, 1.0));
    }
  }
  return out;
}

// ---- label tables ---------------------------------------------------------------------

TransferFunction readLabelTable(const fs::path& file, double opacityScale) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw Error("label table not found", fileContext(file.string()));
  std::ifstream in(file);
  std::string line;
  std::size_t read = 0;
  int number = 0;
  std::map<double, glm::dvec4> labels;
  while (withErrorContext(fileContext(file.string()),
                          [&] { return getlineBounded(in, line, read); })) {
    ++number;
    const auto hash = line.find('#');
    const std::string body = line.substr(0, hash);
    std::istringstream fields(body);
    std::vector<std::string> tokens;
    for (std::string t; fields >> t;) tokens.push_back(t);
    if (tokens.empty()) continue;
    auto num = [&](const std::string& t) {
      try {
        std::size_t used = 0;
        const double v = std::stod(t, &used);
        if (used == t.size() && std::isfinite(v)) return v;
      } catch (const std::exception&) {
      }
      throw Error("expected a number, got " + quoteExcerpt(t), fileContext(file.string(), number));
    };
    double label = num(tokens[0]);
    glm::dvec4 c;
    const bool itkSnap =
        tokens.size() >= 8 && tokens[1].find_first_not_of("0123456789.") == std::string::npos;
    if (itkSnap) {  // IDX R G B A VIS MSH "LABEL"
      c = {num(tokens[1]) / 255.0, num(tokens[2]) / 255.0, num(tokens[3]) / 255.0, num(tokens[4])};
      if (num(tokens[5]) == 0.0) c.a = 0.0;  // not visible
    } else if (tokens.size() >= 6) {         // FreeSurfer: index name R G B A (A: 255 - opacity)
      c = {num(tokens[2]) / 255.0, num(tokens[3]) / 255.0, num(tokens[4]) / 255.0,
           1.0 - num(tokens[5]) / 255.0};
      if (label == 0.0) c.a = 0.0;  // "Unknown": the background
    } else {
      throw Error(
          "expected 'index name R G B A' (FreeSurfer) or 'index R G B A visible mesh "
          "\"name\"' (ITK-SNAP), got " +
              quoteExcerpt(line),
          fileContext(file.string(), number));
    }
    c.a *= opacityScale;
    if (glm::any(glm::lessThan(c, glm::dvec4(0.0))) ||
        glm::any(glm::greaterThan(c, glm::dvec4(1.0)))) {
      throw Error("a colour or opacity is outside its range", fileContext(file.string(), number));
    }
    if (label != std::floor(label)) {
      throw Error("label " + std::to_string(label) + " is not a whole number",
                  fileContext(file.string(), number));
    }
    if (!labels.emplace(label, c).second) {
      throw Error("label " + std::to_string(static_cast<long long>(label)) + " is listed twice",
                  fileContext(file.string(), number));
    }
  }
  if (labels.empty()) throw Error("the label table lists no labels", fileContext(file.string()));
  // A step function: each label's colour on [label - 0.5 + e, label + 0.5 - e], transparent
  // (or the neighbour's colour) beyond; a label volume is sampled at whole values.
  constexpr double kEdge = 1e-3;
  std::vector<TFPoint> points;
  double previous = -INFINITY;
  for (const auto& [label, colour] : labels) {
    if (label - 1.0 > previous)
      points.push_back({label - 0.5, glm::dvec4(colour.r, colour.g, colour.b, 0.0)});
    points.push_back({label - 0.5 + kEdge, colour});
    points.push_back({label + 0.5 - kEdge, colour});
    const auto next = labels.upper_bound(label);
    if (next == labels.end() || next->first > label + 1.0) {
      points.push_back({label + 0.5, glm::dvec4(colour.r, colour.g, colour.b, 0.0)});
    }
    previous = label;
  }
  return TransferFunction(std::move(points), TFUnits::Data);
}

// ---- the map form -----------------------------------------------------------------------

TransferFunction authoredTransferFunction(const YAML::Node& spec, const fs::path& baseDir) {
  static const std::set<std::string> keys = {"colormap", "preset",  "presetName", "labels",
                                             "range",    "opacity", "units"};
  for (const auto& kv : spec) {
    const std::string key = kv.first.Scalar();
    if (!keys.count(key)) {
      throw Error("unknown transfer function key " + quoteExcerpt(key) +
                  " (colormap, preset, presetName, labels, range, opacity, units)");
    }
  }
  const int sources =
      (spec["colormap"] ? 1 : 0) + (spec["preset"] ? 1 : 0) + (spec["labels"] ? 1 : 0);
  if (sources != 1) {
    throw Error("a transfer function map needs exactly one of 'colormap', 'preset' or 'labels'");
  }
  auto path = [&](const char* key) {
    const fs::path p = spec[key].as<std::string>();
    return p.is_absolute() || baseDir.empty() ? p : baseDir / p;
  };
  if (spec["labels"]) {
    const double scale = spec["opacity"] ? spec["opacity"].as<double>() : 1.0;
    if (!(scale >= 0.0 && scale <= 1.0))
      throw Error("'opacity' scales the labels' opacity: 0 to 1");
    if (spec["range"] || spec["units"]) {
      throw Error("a label table is in data units (its labels); 'range' and 'units' do not apply");
    }
    return readLabelTable(path("labels"), scale);
  }
  const std::string unitsText = spec["units"] ? spec["units"].as<std::string>() : "normalised";
  if (unitsText != "normalised" && unitsText != "data") {
    throw Error("'units' is normalised or data, got " + quoteExcerpt(unitsText));
  }
  const TFUnits units = unitsText == "data" ? TFUnits::Data : TFUnits::Normalised;
  glm::dvec2 range(0.0, 1.0);
  if (spec["range"]) {
    const auto r = spec["range"].as<std::vector<double>>();
    if (r.size() != 2 || !(r[1] > r[0]) || !std::isfinite(r[0]) || !std::isfinite(r[1])) {
      throw Error("'range' needs [low, high] with low < high");
    }
    range = {r[0], r[1]};
  } else if (units == TFUnits::Data) {
    throw Error("a colour map in data units needs 'range' (the data values it spans)");
  }
  // The colours: a named map sampled at 64 steps, or a preset's points; on `range`.
  std::vector<double> cx;
  std::vector<glm::dvec3> colours;
  std::vector<double> ox, oa;
  if (spec["colormap"]) {
    const std::string name = spec["colormap"].as<std::string>();
    colormapColor(name, 0.0);  // an unknown name fails here, with the names
    for (int i = 0; i <= 64; ++i) {
      cx.push_back(i / 64.0);
      colours.push_back(colormapColor(name, i / 64.0));
    }
  } else {
    ColorPoints p = readParaViewPreset(
        path("preset"), spec["presetName"] ? spec["presetName"].as<std::string>() : "");
    cx = p.x;
    colours = p.rgb;
    ox = p.opacityX;
    oa = p.opacity;
    for (double& x : ox) x = range.x + x * (range.y - range.x);
  }
  for (double& x : cx) x = range.x + x * (range.y - range.x);
  // The opacity: the 'opacity' points, else the preset's, else a ramp from 0 to 1 over range.
  if (spec["opacity"]) {
    ox.clear();
    oa.clear();
    const YAML::Node o = spec["opacity"];
    if (!o.IsSequence()) throw Error("'opacity' is a list of [x, alpha] pairs");
    for (const auto& pair : o) {
      const auto v = pair.as<std::vector<double>>();
      if (v.size() != 2) throw Error("'opacity' is a list of [x, alpha] pairs");
      ox.push_back(v[0]);
      oa.push_back(v[1]);
    }
  } else if (ox.empty()) {
    ox = {range.x, range.y};
    oa = {0.0, 1.0};
  }
  std::vector<std::size_t> order(ox.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return ox[a] < ox[b]; });
  auto alphaAt = [&](double x) {
    if (x <= ox[order.front()]) return oa[order.front()];
    if (x >= ox[order.back()]) return oa[order.back()];
    for (std::size_t k = 1; k < order.size(); ++k) {
      const double x0 = ox[order[k - 1]], x1 = ox[order[k]];
      if (x <= x1)
        return x1 > x0 ? glm::mix(oa[order[k - 1]], oa[order[k]], (x - x0) / (x1 - x0))
                       : oa[order[k]];
    }
    return oa[order.back()];
  };
  auto colourAt = [&](double x) {
    if (x <= cx.front()) return colours.front();
    if (x >= cx.back()) return colours.back();
    const auto hi = std::upper_bound(cx.begin(), cx.end(), x);
    const std::size_t k = static_cast<std::size_t>(hi - cx.begin());
    const double w = cx[k] - cx[k - 1];
    return w > 0.0 ? glm::mix(colours[k - 1], colours[k], (x - cx[k - 1]) / w) : colours[k];
  };
  std::set<double> xs(cx.begin(), cx.end());
  xs.insert(ox.begin(), ox.end());
  std::vector<TFPoint> points;
  for (const double x : xs) points.push_back({x, glm::dvec4(colourAt(x), alphaAt(x))});
  return TransferFunction(std::move(points), units);
}

}  // namespace voxflow
