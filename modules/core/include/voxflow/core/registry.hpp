#pragma once
// The processor registry: class identifier -> factory plus self-description.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/processor.hpp"

namespace voxflow {

class ProcessorRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Processor>()>;

  static ProcessorRegistry& instance();

  template <class P>
  void add() {
    add(P::processorInfo(), [] { return std::make_unique<P>(); });
  }
  void add(const ProcessorInfo& info, Factory factory);
  bool contains(const std::string& classIdentifier) const;
  // Throws voxflow::Error listing the known types when `classIdentifier` is unknown.
  std::unique_ptr<Processor> create(const std::string& classIdentifier) const;
  std::vector<ProcessorInfo> list() const;  // sorted by class identifier

 private:
  std::map<std::string, std::pair<ProcessorInfo, Factory>> entries_;
};

}  // namespace voxflow
