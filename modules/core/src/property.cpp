#include "voxflow/core/property.hpp"

#include "voxflow/core/transfer_function_authoring.hpp"

#include <cstdlib>

#include <charconv>
#include <cmath>
#include <sstream>

#include "voxflow/core/processor.hpp"

namespace voxflow {

std::string toString(InvalidationLevel level) {
  switch (level) {
    case InvalidationLevel::Valid:
      return "valid";
    case InvalidationLevel::Output:
      return "output";
    case InvalidationLevel::Resources:
      return "resources";
  }
  return "?";
}

int yamlLine(const YAML::Node& n) {
  if (!n.IsDefined()) return 0;
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

std::string describeYaml(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return quoteExcerpt(n.Scalar());
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  return "a map";
}

Property::Property(std::string identifier, std::string displayName, std::string help,
                   InvalidationLevel level)
    : identifier_(std::move(identifier)),
      displayName_(std::move(displayName)),
      help_(std::move(help)),
      level_(level) {}

void Property::copyFrom(const Property& other) {
  if (other.typeName() != typeName()) {
    throw Error("cannot copy a " + other.typeName() + " property into a " + typeName() +
                " property");
  }
  fromYaml(other.toYaml());
}

ErrorContext Property::errorContext() const {
  ErrorContext c = origin_;
  c.processor = owner_ ? owner_->identifier() : std::string();
  c.property = identifier_;
  return c;
}

void Property::recordOrigin(const YAML::Node& node, const SerializationContext& ctx) {
  origin_ = {};
  if (ctx.file.empty()) return;
  origin_.file = ctx.file;
  origin_.line = ctx.file == "--set" ? 0 : yamlLine(node);
}

void Property::notifyChanged() {
  if (owner_) owner_->invalidate(level_);
  if (changeHook_) changeHook_(*this);
}

void Property::fail(const std::string& message, const YAML::Node& node,
                    const SerializationContext& ctx) const {
  ErrorContext c;
  c.file = ctx.file;
  c.line = yamlLine(node);
  c.property = identifier_;
  throw Error(message, c);
}

// ---- ordinal --------------------------------------------------------------------------------

namespace {
template <class T>
std::string valueText(const T& v) {
  YAML::Emitter e;
  e << YAML::Flow << ValueCodec<T>::encode(v);
  return e.c_str();
}
template <class T>
bool withinRange(const T& v, const T& lo, const T& hi) {
  if constexpr (std::is_arithmetic_v<T>) {
    return v >= lo && v <= hi;  // false for NaN
  } else {
    for (glm::length_t i = 0; i < T::length(); ++i) {
      if (!(v[i] >= lo[i] && v[i] <= hi[i])) return false;
    }
    return true;
  }
}
}  // namespace

template <class T>
std::string OrdinalProperty<T>::constraints() const {
  return "[" + valueText(min_) + ", " + valueText(max_) + "]";
}

template <class T>
void OrdinalProperty<T>::validate(const T& v) const {
  if (!withinRange(v, min_, max_)) {
    throw Error("value " + valueText(v) + " is out of range " + constraints());
  }
}

template class OrdinalProperty<int>;
template class OrdinalProperty<double>;
template class OrdinalProperty<glm::ivec2>;
template class OrdinalProperty<glm::ivec3>;
template class OrdinalProperty<glm::dvec2>;
template class OrdinalProperty<glm::dvec3>;
template class OrdinalProperty<glm::dvec4>;

// ---- option ---------------------------------------------------------------------------------

OptionProperty::OptionProperty(std::string identifier, std::string displayName,
                               std::vector<Option> options, std::string defaultValue,
                               std::string help, InvalidationLevel level)
    : TypedProperty(std::move(identifier), std::move(displayName), std::move(defaultValue),
                    std::move(help), level),
      options_(std::move(options)) {}

std::string OptionProperty::constraints() const {
  std::string s = "one of: ";
  for (std::size_t i = 0; i < options_.size(); ++i) s += (i ? ", " : "") + options_[i].value;
  return s;
}

void OptionProperty::validate(const std::string& v) const {
  for (const Option& o : options_) {
    if (o.value == v) return;
  }
  throw Error(quoteExcerpt(v) + " is not an option (" + constraints() + ")");
}

// ---- file path ------------------------------------------------------------------------------

FilePathProperty::FilePathProperty(std::string identifier, std::string displayName, Mode mode,
                                   std::vector<std::string> extensions, std::string help,
                                   InvalidationLevel level)
    : TypedProperty(std::move(identifier), std::move(displayName), std::string(), std::move(help),
                    level),
      mode_(mode),
      extensions_(std::move(extensions)) {}

std::string FilePathProperty::constraints() const {
  std::string s = mode_ == Mode::Input ? "input file" : "output file";
  if (!extensions_.empty()) {
    s += "; extensions:";
    for (const auto& e : extensions_) s += " " + e;
  }
  return s;
}

void FilePathProperty::validate(const std::string& v) const {
  if (v.empty() || extensions_.empty()) return;
  std::string lower = v;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& e : extensions_) {
    if (lower.size() >= e.size() && lower.compare(lower.size() - e.size(), e.size(), e) == 0) {
      return;
    }
  }
  throw Error(quoteExcerpt(v) + " does not have a supported extension (" + constraints() + ")");
}

YAML::Node FilePathProperty::toYaml(const SerializationContext& ctx) const {
  if (get().empty() || ctx.baseDir.empty()) return YAML::Node(get());
  return YAML::Node(std::filesystem::path(get()).lexically_relative(ctx.baseDir).generic_string());
}

std::filesystem::path dataDirectory() {
  if (const char* env = std::getenv("VOXFLOW_DATA"); env && *env) return env;
  const char* home = std::getenv("HOME");
  return std::filesystem::path(home && *home ? home : ".") / ".cache" / "voxflow" / "data";
}

void FilePathProperty::fromYaml(const YAML::Node& node, const SerializationContext& ctx) {
  std::string v;
  try {
    v = ValueCodec<std::string>::decode(node);
  } catch (const std::exception& e) {
    fail(std::string("expected a file path: ") + e.what(), node, ctx);
  }
  if (v.rfind("data:", 0) == 0) {
    // The data cache of `make data` (data/README.md), wherever it lies on this machine.
    v = (dataDirectory() / v.substr(5)).lexically_normal().string();
  } else if (!v.empty()) {
    std::filesystem::path p(v);
    if (p.is_relative()) {
      p = (ctx.baseDir.empty() ? std::filesystem::current_path() : ctx.baseDir) / p;
    }
    v = p.lexically_normal().string();
  }
  try {
    set(v);
  } catch (const Error& e) {
    fail(e.message(), node, ctx);
  }
  recordOrigin(node, ctx);
}

// ---- codecs ---------------------------------------------------------------------------------

namespace {
void requireScalar(const YAML::Node& n) {
  if (!n.IsScalar()) throw std::runtime_error("got " + describeYaml(n));
}
}  // namespace

bool ValueCodec<bool>::decode(const YAML::Node& n) {
  requireScalar(n);
  bool v;
  if (!YAML::convert<bool>::decode(n, v)) throw std::runtime_error("got " + describeYaml(n));
  return v;
}

int ValueCodec<int>::decode(const YAML::Node& n) {
  requireScalar(n);
  int v;
  if (!YAML::convert<int>::decode(n, v)) throw std::runtime_error("got " + describeYaml(n));
  return v;
}

YAML::Node ValueCodec<double>::encode(double v) {
  // Shortest text that reads back as the same double (0.1, not 0.10000000000000001).
  if (std::isnan(v)) return YAML::Node(".nan");
  if (std::isinf(v)) return YAML::Node(v > 0 ? ".inf" : "-.inf");
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return YAML::Node(std::string(buf, res.ptr));
}

double ValueCodec<double>::decode(const YAML::Node& n) {
  requireScalar(n);
  double v;
  if (!YAML::convert<double>::decode(n, v)) throw std::runtime_error("got " + describeYaml(n));
  return v;
}

std::string ValueCodec<std::string>::decode(const YAML::Node& n) {
  if (n.IsNull()) return {};
  requireScalar(n);
  return n.Scalar();
}

void TransferFunctionProperty::fromYaml(const YAML::Node& node, const SerializationContext& ctx) {
  if (!node.IsMap()) {
    TypedProperty::fromYaml(node, ctx);
    return;
  }
  TransferFunction tf;
  try {
    tf = authoredTransferFunction(node, ctx.baseDir);
  } catch (const Error& e) {
    fail(e.message(), node, ctx);
  } catch (const std::exception& e) {
    fail(std::string("expected ") + ValueCodec<TransferFunction>::typeDescription() + ": " +
             e.what(),
         node, ctx);
  }
  set(tf);
  recordOrigin(node, ctx);
}

TransferFunction TransferFunctionProperty::resolvedFor(double lo, double hi) const {
  return withErrorContext(errorContext(), [&] { return get().normalisedFor(lo, hi); });
}

YAML::Node ValueCodec<TransferFunction>::encode(const TransferFunction& tf) {
  YAML::Node list(YAML::NodeType::Sequence);
  const char* key = tf.units() == TFUnits::Data ? "data" : "value";
  for (const TFPoint& p : tf.points()) {
    YAML::Node point(YAML::NodeType::Map);
    point[key] = ValueCodec<double>::encode(p.value);
    point["color"] = ValueCodec<glm::dvec4>::encode(p.color);
    point.SetStyle(YAML::EmitterStyle::Flow);
    list.push_back(point);
  }
  return list;
}

TransferFunction ValueCodec<TransferFunction>::decode(const YAML::Node& n) {
  if (!n.IsSequence()) throw std::runtime_error("got " + describeYaml(n));
  // Points at normalised values ('value') or at data values ('data'), one kind per function.
  std::vector<TFPoint> points;
  int dataPoints = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node p = n[i];
    const bool data = p.IsMap() && p["data"];
    if (!p.IsMap() || !(p["value"] || data) || !p["color"] || (p["value"] && data)) {
      throw std::runtime_error("point " + std::to_string(i) + " (line " +
                               std::to_string(yamlLine(p)) +
                               ") needs 'color' and one of 'value' (normalised) or 'data'");
    }
    dataPoints += data ? 1 : 0;
    for (const auto& kv : p) {
      const std::string key = kv.first.Scalar();
      if (key != "value" && key != "data" && key != "color") {
        throw std::runtime_error("point " + std::to_string(i) + " has unknown key " +
                                 quoteExcerpt(key));
      }
    }
    try {
      points.push_back({ValueCodec<double>::decode(data ? p["data"] : p["value"]),
                        ValueCodec<glm::dvec4>::decode(p["color"])});
    } catch (const std::exception& e) {
      throw std::runtime_error("point " + std::to_string(i) + ": " + e.what());
    }
  }
  if (dataPoints != 0 && dataPoints != static_cast<int>(points.size())) {
    throw std::runtime_error("points mix 'value' (normalised) and 'data' units; use one");
  }
  // Validates ranges (throws voxflow::Error).
  return TransferFunction(std::move(points), dataPoints ? TFUnits::Data : TFUnits::Normalised);
}

YAML::Node ValueCodec<LightFieldCamera>::encode(const LightFieldCamera& c) {
  YAML::Node n(YAML::NodeType::Map);
  n["camera"] = ValueCodec<Camera>::encode(c.centre);
  n["views"] = ValueCodec<glm::ivec2>::encode({c.cols, c.rows});
  n["parallax"] = c.parallax == Parallax::Horizontal ? "horizontal" : "full";
  n["spread"] = c.spread == ViewSpread::Baseline ? "baseline" : "viewCone";
  n["baseline"] = ValueCodec<double>::encode(c.baseline);
  n["viewCone"] = ValueCodec<double>::encode(c.viewCone);
  n["focalDistance"] = ValueCodec<double>::encode(c.focalDistance);
  n["eyeSpacing"] = c.eyeSpacing == EyeSpacing::Angle ? "angle" : "baseline";
  return n;
}

LightFieldCamera ValueCodec<LightFieldCamera>::decode(const YAML::Node& n) {
  if (!n.IsMap()) throw std::runtime_error("got " + describeYaml(n));
  LightFieldCamera c;
  for (const auto& kv : n) {
    const std::string key = kv.first.Scalar();
    const YAML::Node& v = kv.second;
    try {
      if (key == "camera") {
        c.centre = ValueCodec<Camera>::decode(v);
      } else if (key == "views") {
        const glm::ivec2 views = ValueCodec<glm::ivec2>::decode(v);
        c.cols = views.x;
        c.rows = views.y;
      } else if (key == "parallax") {
        c.parallax = parallaxFromString(ValueCodec<std::string>::decode(v));
      } else if (key == "spread") {
        c.spread = viewSpreadFromString(ValueCodec<std::string>::decode(v));
      } else if (key == "baseline") {
        c.baseline = ValueCodec<double>::decode(v);
      } else if (key == "viewCone") {
        c.viewCone = ValueCodec<double>::decode(v);
      } else if (key == "focalDistance") {
        c.focalDistance = ValueCodec<double>::decode(v);
      } else if (key == "eyeSpacing") {
        c.eyeSpacing = eyeSpacingFromString(ValueCodec<std::string>::decode(v));
      } else {
        throw std::runtime_error("unknown key");
      }
    } catch (const std::exception& e) {
      throw std::runtime_error("light-field camera '" + key + "' (line " +
                               std::to_string(yamlLine(v)) + "): " + e.what());
    }
  }
  return c;
}

YAML::Node ValueCodec<Camera>::encode(const Camera& c) {
  YAML::Node n(YAML::NodeType::Map);
  n["projection"] = c.projection == Projection::Perspective ? "perspective" : "orthographic";
  if (c.fit == CameraFit::Volume) {
    n["fit"] = "volume";
    n["viewDirection"] = ValueCodec<glm::dvec3>::encode(c.viewDirection);
    n["azimuth"] = ValueCodec<double>::encode(c.azimuth);
    n["elevation"] = ValueCodec<double>::encode(c.elevation);
    n["distance"] = ValueCodec<double>::encode(c.distance);
  } else {
    n["lookFrom"] = ValueCodec<glm::dvec3>::encode(c.lookFrom);
    n["lookTo"] = ValueCodec<glm::dvec3>::encode(c.lookTo);
  }
  n["up"] = ValueCodec<glm::dvec3>::encode(c.up);
  n["fovY"] = ValueCodec<double>::encode(c.fovY);
  n["orthoHeight"] = ValueCodec<double>::encode(c.orthoHeight);
  if (c.fit == CameraFit::None) {
    n["near"] = ValueCodec<double>::encode(c.nearPlane);
    n["far"] = ValueCodec<double>::encode(c.farPlane);
  }
  if (c.shift != glm::dvec2(0.0)) n["shift"] = ValueCodec<glm::dvec2>::encode(c.shift);
  return n;
}

Camera ValueCodec<Camera>::decode(const YAML::Node& n) {
  if (!n.IsMap()) throw std::runtime_error("got " + describeYaml(n));
  Camera c;
  // Placed by lookFrom/lookTo (and near/far), or relative to the volume (fit: volume): a camera
  // says one of the two.
  bool fitKeys = false, explicitKeys = false;
  for (const auto& kv : n) {
    const std::string key = kv.first.Scalar();
    if (key == "fit" || key == "viewDirection" || key == "azimuth" || key == "elevation" ||
        key == "distance") {
      fitKeys = true;
    }
    if (key == "lookFrom" || key == "lookTo" || key == "near" || key == "far") explicitKeys = true;
  }
  if (fitKeys && explicitKeys) {
    throw std::runtime_error(
        "a camera is placed either by lookFrom/lookTo/near/far or relative to the volume (fit, "
        "viewDirection, azimuth, elevation, distance), not both");
  }
  if (fitKeys) c.fit = CameraFit::Volume;
  for (const auto& kv : n) {
    const std::string key = kv.first.Scalar();
    const YAML::Node& v = kv.second;
    try {
      if (key == "projection") {
        const std::string p = ValueCodec<std::string>::decode(v);
        if (p == "perspective") {
          c.projection = Projection::Perspective;
        } else if (p == "orthographic") {
          c.projection = Projection::Orthographic;
        } else {
          throw std::runtime_error("'" + p + "' is not perspective or orthographic");
        }
      } else if (key == "lookFrom") {
        c.lookFrom = ValueCodec<glm::dvec3>::decode(v);
      } else if (key == "lookTo") {
        c.lookTo = ValueCodec<glm::dvec3>::decode(v);
      } else if (key == "up") {
        c.up = ValueCodec<glm::dvec3>::decode(v);
      } else if (key == "fovY") {
        c.fovY = ValueCodec<double>::decode(v);
      } else if (key == "orthoHeight") {
        c.orthoHeight = ValueCodec<double>::decode(v);
      } else if (key == "near") {
        c.nearPlane = ValueCodec<double>::decode(v);
      } else if (key == "far") {
        c.farPlane = ValueCodec<double>::decode(v);
      } else if (key == "shift") {
        c.shift = ValueCodec<glm::dvec2>::decode(v);
      } else if (key == "fit") {
        const std::string f = ValueCodec<std::string>::decode(v);
        if (f != "volume") throw std::runtime_error("'" + f + "' is not volume");
      } else if (key == "viewDirection") {
        c.viewDirection = ValueCodec<glm::dvec3>::decode(v);
      } else if (key == "azimuth") {
        c.azimuth = ValueCodec<double>::decode(v);
      } else if (key == "elevation") {
        c.elevation = ValueCodec<double>::decode(v);
      } else if (key == "distance") {
        c.distance = ValueCodec<double>::decode(v);
      } else {
        throw std::runtime_error("unknown key");
      }
    } catch (const std::exception& e) {
      throw std::runtime_error("camera '" + key + "' (line " + std::to_string(yamlLine(v)) +
                               "): " + e.what());
    }
  }
  return c;
}

}  // namespace voxflow
