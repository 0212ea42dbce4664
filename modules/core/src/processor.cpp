#include "voxflow/core/processor.hpp"

#include <algorithm>

namespace voxflow {

std::string Port::path() const {
  return (owner_ ? owner_->identifier() : std::string("?")) + "." + identifier_;
}

void Inport::removeConnection(Outport* out) {
  for (std::size_t i = 0; i < connections_.size(); ++i) {
    if (connections_[i] == out) {
      connections_.erase(connections_.begin() + static_cast<std::ptrdiff_t>(i));
      seen_.erase(seen_.begin() + static_cast<std::ptrdiff_t>(i));
      return;
    }
  }
}

bool Inport::hasChanged() const {
  for (std::size_t i = 0; i < connections_.size(); ++i) {
    if (connections_[i]->version() != seen_[i]) return true;
  }
  return false;
}

void Inport::markSeen() {
  for (std::size_t i = 0; i < connections_.size(); ++i) seen_[i] = connections_[i]->version();
}

Inport* Processor::inport(const std::string& id) const {
  for (Inport* p : inports_) {
    if (p->identifier() == id) return p;
  }
  return nullptr;
}

Outport* Processor::outport(const std::string& id) const {
  for (Outport* p : outports_) {
    if (p->identifier() == id) return p;
  }
  return nullptr;
}

Property* Processor::property(const std::string& id) const {
  for (Property* p : properties_) {
    if (p->identifier() == id) return p;
  }
  return nullptr;
}

void Processor::invalidate(InvalidationLevel level) {
  invalidation_ = std::max(invalidation_, level);
  if (level == InvalidationLevel::Resources) resourcesInvalid_ = true;
}

void Processor::setValid() {
  invalidation_ = InvalidationLevel::Valid;
}

void Processor::addPort(Inport& port) {
  port.setOwner(this);
  inports_.push_back(&port);
}

void Processor::addPort(Outport& port) {
  port.setOwner(this);
  outports_.push_back(&port);
}

void Processor::addProperty(Property& property) {
  property.setOwner(this);
  properties_.push_back(&property);
}

void Processor::removeProperty(Property& property) {
  properties_.erase(std::remove(properties_.begin(), properties_.end(), &property),
                    properties_.end());
}

bool Processor::takeResourcesInvalid() {
  const bool r = resourcesInvalid_;
  resourcesInvalid_ = false;
  return r;
}

}  // namespace voxflow
