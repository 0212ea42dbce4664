#pragma once
// The processor base class (docs/conventions.md §3): ports and properties are declared in the
// constructor, work is done in process(). Constructing a processor never needs OpenGL, so
// `describe` and `validate` work without a context.
#include <string>
#include <vector>

#include "voxflow/core/port.hpp"
#include "voxflow/core/property.hpp"

namespace voxflow {

class EvaluationContext;

struct ProcessorInfo {
  std::string classIdentifier;  // the `type` in a workspace, e.g. "VolumeRaycaster"
  std::string displayName;
  std::string category;  // "sources", "raycasting", "output", ...
  std::string description;
  bool isSink = false;   // sinks (exports, canvases) are what evaluation runs towards
  bool usesGpu = false;  // needs an OpenGL context in process()
};

class Processor : public PropertyOwner {
 public:
  Processor() = default;
  virtual ~Processor() = default;
  Processor(const Processor&) = delete;
  Processor& operator=(const Processor&) = delete;

  virtual const ProcessorInfo& info() const = 0;
  virtual void process(EvaluationContext& ctx) = 0;
  // What can be checked without evaluating (`voxflow validate` calls it for every processor a
  // run would execute): throws voxflow::Error for a setup that would render wrongly.
  virtual void checkStatically() const {}

  const std::string& identifier() const override { return identifier_; }
  void setIdentifier(std::string id) { identifier_ = std::move(id); }

  const std::vector<Inport*>& inports() const { return inports_; }
  const std::vector<Outport*>& outports() const { return outports_; }
  const std::vector<Property*>& properties() const { return properties_; }
  Inport* inport(const std::string& id) const;
  Outport* outport(const std::string& id) const;
  Property* property(const std::string& id) const;

  InvalidationLevel invalidationLevel() const { return invalidation_; }
  void invalidate(InvalidationLevel level) override;
  // Called by the evaluator after a successful process().
  void setValid();

 protected:
  void addPort(Inport& port);
  void addPort(Outport& port);
  void addProperty(Property& property);
  // Takes a property a base class added off this processor's list: one it does not use, so
  // that a workspace setting it is an error ("unknown property") rather than ignored.
  void removeProperty(Property& property);
  // True once after construction and after each Resources-level change: rebuild then.
  bool takeResourcesInvalid();

 private:
  std::string identifier_;
  std::vector<Inport*> inports_;
  std::vector<Outport*> outports_;
  std::vector<Property*> properties_;
  InvalidationLevel invalidation_ = InvalidationLevel::Resources;
  bool resourcesInvalid_ = true;
};

}  // namespace voxflow
