#pragma once
// Typed properties (docs/conventions.md §3): each has an identifier, a display name, a default, a
// valid range or set of options, a help text and an invalidation level. Values are read and written
// as YAML so workspaces, `--set` on the command line and property links share one code path.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <glm/glm.hpp>

#include "voxflow/core/camera.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/light_field_camera.hpp"
#include "voxflow/core/transfer_function.hpp"

namespace voxflow {

// What a change of a property forces its processor to redo.
enum class InvalidationLevel {
  Valid = 0,      // nothing (used for the processor state only)
  Output = 1,     // run process() again
  Resources = 2,  // rebuild resources (shaders, GPU buffers), then run process() again
};
std::string toString(InvalidationLevel level);

// What a property needs of whoever holds it (a processor): to be told what a change forces and
// to be named in messages. Properties know nothing else of processors.
class PropertyOwner {
 public:
  virtual void invalidate(InvalidationLevel level) = 0;
  virtual const std::string& identifier() const = 0;

 protected:
  ~PropertyOwner() = default;
};

// Where serialised values come from or go to: relative file paths are resolved against baseDir.
struct SerializationContext {
  std::filesystem::path baseDir;  // empty: the current directory
  std::string file;               // for error messages
};

class Property {
 public:
  Property(std::string identifier, std::string displayName, std::string help,
           InvalidationLevel level);
  virtual ~Property() = default;
  Property(const Property&) = delete;
  Property& operator=(const Property&) = delete;

  const std::string& identifier() const { return identifier_; }
  const std::string& displayName() const { return displayName_; }
  const std::string& help() const { return help_; }
  InvalidationLevel invalidationLevel() const { return level_; }

  virtual std::string typeName() const = 0;
  // Range or options in words, e.g. "[1, 4096]" or "one of: a, b"; empty when unconstrained.
  virtual std::string constraints() const { return {}; }

  virtual YAML::Node toYaml(const SerializationContext& ctx = {}) const = 0;
  virtual YAML::Node defaultYaml(const SerializationContext& ctx = {}) const = 0;
  // Parses and validates `node`; throws voxflow::Error (with the node's line) on a wrong type or
  // a value out of range, leaving the property unchanged.
  virtual void fromYaml(const YAML::Node& node, const SerializationContext& ctx = {}) = 0;
  virtual bool isDefault() const = 0;
  virtual void resetToDefault() = 0;

  // Copies the value of a property of the same type (used by property links).
  void copyFrom(const Property& other);

  // Where the current value was read from (workspace file and line, or "--set"); empty if it
  // was set in code. Used to point errors found later (a missing data file, say) at the line.
  const ErrorContext& origin() const { return origin_; }
  void setOrigin(ErrorContext origin) { origin_ = std::move(origin); }
  // Context naming this property, its processor and the origin of its value.
  ErrorContext errorContext() const;

  PropertyOwner* owner() const { return owner_; }
  void setOwner(PropertyOwner* owner) { owner_ = owner; }
  // Called after every change of value (the network uses it for property links).
  void setChangeHook(std::function<void(Property&)> hook) { changeHook_ = std::move(hook); }

 protected:
  void notifyChanged();
  void recordOrigin(const YAML::Node& node, const SerializationContext& ctx);
  [[noreturn]] void fail(const std::string& message, const YAML::Node& node,
                         const SerializationContext& ctx) const;

 private:
  std::string identifier_;
  std::string displayName_;
  std::string help_;
  InvalidationLevel level_;
  PropertyOwner* owner_ = nullptr;
  std::function<void(Property&)> changeHook_;
  ErrorContext origin_;
};

// YAML codec per value type; decode throws std::runtime_error with a short reason.
template <class T>
struct ValueCodec;

template <class T>
class TypedProperty : public Property {
 public:
  using value_type = T;
  TypedProperty(std::string identifier, std::string displayName, T defaultValue, std::string help,
                InvalidationLevel level = InvalidationLevel::Output)
      : Property(std::move(identifier), std::move(displayName), std::move(help), level),
        default_(defaultValue),
        value_(std::move(defaultValue)) {}

  const T& get() const { return value_; }
  const T& defaultValue() const { return default_; }
  // Throws voxflow::Error when `v` is not valid for this property.
  void set(const T& v) {
    validate(v);
    if (v == value_) return;
    value_ = v;
    notifyChanged();
  }

  std::string typeName() const override { return ValueCodec<T>::typeName(); }
  YAML::Node toYaml(const SerializationContext& = {}) const override {
    return ValueCodec<T>::encode(value_);
  }
  YAML::Node defaultYaml(const SerializationContext& = {}) const override {
    return ValueCodec<T>::encode(default_);
  }
  void fromYaml(const YAML::Node& node, const SerializationContext& ctx = {}) override {
    T v;
    try {
      v = ValueCodec<T>::decode(node);
    } catch (const Error& e) {
      fail(e.message(), node, ctx);
    } catch (const std::exception& e) {
      fail(std::string("expected ") + ValueCodec<T>::typeDescription() + ": " + e.what(), node,
           ctx);
    }
    try {
      set(v);
    } catch (const Error& e) {
      fail(e.message(), node, ctx);
    }
    recordOrigin(node, ctx);
  }
  // For a processor that shares a property with others but wants another default.
  void setDefault(T v) {
    default_ = v;
    set(std::move(v));
  }
  bool isDefault() const override { return value_ == default_; }
  void resetToDefault() override { set(default_); }

 protected:
  virtual void validate(const T&) const {}

 private:
  T default_;
  T value_;
};

// Scalars and vectors with an inclusive, component-wise [min, max].
template <class T>
class OrdinalProperty : public TypedProperty<T> {
 public:
  OrdinalProperty(std::string identifier, std::string displayName, T defaultValue, T minValue,
                  T maxValue, std::string help, InvalidationLevel level = InvalidationLevel::Output)
      : TypedProperty<T>(std::move(identifier), std::move(displayName), defaultValue,
                         std::move(help), level),
        min_(minValue),
        max_(maxValue) {}
  const T& minValue() const { return min_; }
  const T& maxValue() const { return max_; }
  std::string constraints() const override;

 protected:
  void validate(const T& v) const override;

 private:
  T min_;
  T max_;
};

using BoolProperty = TypedProperty<bool>;
using IntProperty = OrdinalProperty<int>;
using FloatProperty = OrdinalProperty<double>;
using IntVec2Property = OrdinalProperty<glm::ivec2>;
using IntVec3Property = OrdinalProperty<glm::ivec3>;
using FloatVec2Property = OrdinalProperty<glm::dvec2>;
using FloatVec3Property = OrdinalProperty<glm::dvec3>;
using FloatVec4Property = OrdinalProperty<glm::dvec4>;
using StringProperty = TypedProperty<std::string>;

// RGBA colour, each component in [0, 1].
class ColorProperty : public OrdinalProperty<glm::dvec4> {
 public:
  ColorProperty(std::string identifier, std::string displayName, glm::dvec4 defaultValue,
                std::string help, InvalidationLevel level = InvalidationLevel::Output)
      : OrdinalProperty(std::move(identifier), std::move(displayName), defaultValue,
                        glm::dvec4(0.0), glm::dvec4(1.0), std::move(help), level) {}
  std::string typeName() const override { return "colour"; }
};

// One string out of a fixed list.
class OptionProperty : public TypedProperty<std::string> {
 public:
  struct Option {
    std::string value;
    std::string help;
  };
  OptionProperty(std::string identifier, std::string displayName, std::vector<Option> options,
                 std::string defaultValue, std::string help,
                 InvalidationLevel level = InvalidationLevel::Output);
  const std::vector<Option>& options() const { return options_; }
  std::string typeName() const override { return "option"; }
  std::string constraints() const override;

 protected:
  void validate(const std::string& v) const override;

 private:
  std::vector<Option> options_;
};

// An option whose values name the members of an enum: code reads value() and compares enums
// (a misspelt option is a compile error, not a silently false comparison); workspaces, YAML and
// `describe` keep the names. Every member the code can meet must have a choice.
template <class E>
class EnumProperty : public OptionProperty {
 public:
  struct Choice {
    E value;
    std::string name;
    std::string help;
  };
  EnumProperty(std::string identifier, std::string displayName, std::vector<Choice> choices,
               E defaultValue, std::string help,
               InvalidationLevel level = InvalidationLevel::Output)
      : OptionProperty(std::move(identifier), std::move(displayName), optionsOf(choices),
                       nameOf(choices, defaultValue), std::move(help), level),
        choices_(std::move(choices)) {}

  E value() const {
    for (const Choice& c : choices_) {
      if (c.name == get()) return c.value;
    }
    return choices_.front().value;  // unreachable: validate() admits only the names
  }
  void setValue(E v) { set(nameOf(choices_, v)); }

 private:
  static std::vector<Option> optionsOf(const std::vector<Choice>& choices) {
    std::vector<Option> out;
    for (const Choice& c : choices) out.push_back({c.name, c.help});
    return out;
  }
  static std::string nameOf(const std::vector<Choice>& choices, E v) {
    for (const Choice& c : choices) {
      if (c.value == v) return c.name;
    }
    throw Error("an enum value without a name in its EnumProperty");
  }
  std::vector<Choice> choices_;
};

// A file path; relative paths in a workspace are relative to the workspace file. The value is
// held absolute (or empty) and written relative to the file it is saved in.
// Where `make data` puts the real data sets: $VOXFLOW_DATA, else ~/.cache/voxflow/data. A file
// path written "data:NAME" in a workspace (or --set) means dataDirectory() / NAME.
std::filesystem::path dataDirectory();

class FilePathProperty : public TypedProperty<std::string> {
 public:
  enum class Mode { Input, Output };
  FilePathProperty(std::string identifier, std::string displayName, Mode mode,
                   std::vector<std::string> extensions, std::string help,
                   InvalidationLevel level = InvalidationLevel::Output);
  Mode mode() const { return mode_; }
  const std::vector<std::string>& extensions() const { return extensions_; }
  std::filesystem::path path() const { return get(); }
  std::string typeName() const override { return "file path"; }
  std::string constraints() const override;
  YAML::Node toYaml(const SerializationContext& ctx = {}) const override;
  void fromYaml(const YAML::Node& node, const SerializationContext& ctx = {}) override;

 protected:
  void validate(const std::string& v) const override;

 private:
  Mode mode_;
  std::vector<std::string> extensions_;
};

class TransferFunctionProperty : public TypedProperty<TransferFunction> {
 public:
  using TypedProperty::TypedProperty;
  // A list of points, or the map form users author (a named colour map, a ParaView preset, a
  // label table: voxflow/core/transfer_function_authoring.hpp) with files relative to the
  // workspace.
  void fromYaml(const YAML::Node& node, const SerializationContext& ctx = {}) override;
  // The function on the normalised value of a volume with `range` (points in data units
  // resolved; TransferFunction::normalisedFor), errors naming this property.
  TransferFunction resolvedFor(double lo, double hi) const;
};

class CameraProperty : public TypedProperty<Camera> {
 public:
  using TypedProperty::TypedProperty;

 protected:
  void validate(const Camera& c) const override { c.validate(); }
};

class LightFieldCameraProperty : public TypedProperty<LightFieldCamera> {
 public:
  using TypedProperty::TypedProperty;

 protected:
  void validate(const LightFieldCamera& c) const override { c.validate(); }
};

// ---- codecs ---------------------------------------------------------------------------------

template <>
struct ValueCodec<bool> {
  static std::string typeName() { return "bool"; }
  static const char* typeDescription() { return "a boolean (true or false)"; }
  static YAML::Node encode(bool v) { return YAML::Node(v); }
  static bool decode(const YAML::Node& n);
};
template <>
struct ValueCodec<int> {
  static std::string typeName() { return "int"; }
  static const char* typeDescription() { return "an integer"; }
  static YAML::Node encode(int v) { return YAML::Node(v); }
  static int decode(const YAML::Node& n);
};
template <>
struct ValueCodec<double> {
  static std::string typeName() { return "float"; }
  static const char* typeDescription() { return "a number"; }
  static YAML::Node encode(double v);
  static double decode(const YAML::Node& n);
};
template <>
struct ValueCodec<std::string> {
  static std::string typeName() { return "string"; }
  static const char* typeDescription() { return "a string"; }
  static YAML::Node encode(const std::string& v) { return YAML::Node(v); }
  static std::string decode(const YAML::Node& n);
};
template <glm::length_t N, class S>
struct ValueCodec<glm::vec<N, S>> {
  static std::string typeName() {
    return std::string(std::is_integral_v<S> ? "ivec" : "vec") + std::to_string(N);
  }
  static const char* typeDescription() {
    static const std::string d =
        "a list of " + std::to_string(N) + (std::is_integral_v<S> ? " integers" : " numbers");
    return d.c_str();
  }
  static YAML::Node encode(const glm::vec<N, S>& v) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (glm::length_t i = 0; i < N; ++i) {
      if constexpr (std::is_integral_v<S>) {
        n.push_back(v[i]);
      } else {
        n.push_back(ValueCodec<double>::encode(v[i]));
      }
    }
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  }
  static glm::vec<N, S> decode(const YAML::Node& n) {
    if (!n.IsSequence() || n.size() != static_cast<std::size_t>(N)) {
      throw std::runtime_error("got " + describe(n));
    }
    glm::vec<N, S> v;
    for (glm::length_t i = 0; i < N; ++i)
      v[i] = ValueCodec<std::conditional_t<std::is_integral_v<S>, int, double>>::decode(
          n[static_cast<std::size_t>(i)]);
    return v;
  }
  static std::string describe(const YAML::Node& n);
};
template <>
struct ValueCodec<TransferFunction> {
  static std::string typeName() { return "transfer function"; }
  static const char* typeDescription() {
    return "a transfer function (a list of {value: v, color: [r, g, b, a]} or {data: v, color: "
           "...}, or a map {colormap | preset | labels, range, opacity, units})";
  }
  static YAML::Node encode(const TransferFunction& tf);
  static TransferFunction decode(const YAML::Node& n);
};
template <>
struct ValueCodec<Camera> {
  static std::string typeName() { return "camera"; }
  static const char* typeDescription() {
    return "a camera (a map of projection, lookFrom, lookTo, up, fovY, orthoHeight, near, far; "
           "or, placed relative to the volume, fit: volume with viewDirection, azimuth, "
           "elevation and distance in bounding-sphere radii)";
  }
  static YAML::Node encode(const Camera& c);
  static Camera decode(const YAML::Node& n);
};
template <>
struct ValueCodec<LightFieldCamera> {
  static std::string typeName() { return "light-field camera"; }
  static const char* typeDescription() {
    return "a light-field camera (a map of camera, views [cols, rows], parallax horizontal|full, "
           "spread baseline|viewCone, baseline, viewCone, focalDistance, eyeSpacing "
           "angle|baseline)";
  }
  static YAML::Node encode(const LightFieldCamera& c);
  static LightFieldCamera decode(const YAML::Node& n);
};

// Short description of a YAML node for messages ("'abc'", "a list of 2", "a map").
std::string describeYaml(const YAML::Node& n);
template <glm::length_t N, class S>
std::string ValueCodec<glm::vec<N, S>>::describe(const YAML::Node& n) {
  return describeYaml(n);
}

// Line (1-based) of a YAML node, 0 if unknown.
int yamlLine(const YAML::Node& n);

}  // namespace voxflow
