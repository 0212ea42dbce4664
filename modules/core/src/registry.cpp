#include "voxflow/core/registry.hpp"

namespace voxflow {

ProcessorRegistry& ProcessorRegistry::instance() {
  static ProcessorRegistry registry;
  return registry;
}

void ProcessorRegistry::add(const ProcessorInfo& info, Factory factory) {
  entries_[info.classIdentifier] = {info, std::move(factory)};
}

bool ProcessorRegistry::contains(const std::string& id) const {
  return entries_.count(id) > 0;
}

std::unique_ptr<Processor> ProcessorRegistry::create(const std::string& id) const {
  auto it = entries_.find(id);
  if (it == entries_.end()) {
    std::string known;
    for (const auto& [k, v] : entries_) known += (known.empty() ? "" : ", ") + k;
    throw Error("unknown processor type " + quoteExcerpt(id) + " (known types: " + known + ")");
  }
  return it->second.second();
}

std::vector<ProcessorInfo> ProcessorRegistry::list() const {
  std::vector<ProcessorInfo> out;
  for (const auto& [k, v] : entries_) out.push_back(v.first);
  return out;
}

}  // namespace voxflow
