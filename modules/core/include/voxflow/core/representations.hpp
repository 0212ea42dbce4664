#pragma once
// Lazily created, cached representations of heavy data (a GL texture of a volume, say), so a
// volume is uploaded once however many processors read it. Keyed by representation type.
#include <functional>
#include <memory>
#include <typeindex>
#include <unordered_map>

namespace voxflow {

class RepresentationCache {
 public:
  template <class R>
  std::shared_ptr<R> get() const {
    auto it = reps_.find(std::type_index(typeid(R)));
    return it == reps_.end() ? nullptr : std::static_pointer_cast<R>(it->second);
  }
  template <class R>
  std::shared_ptr<R> getOrCreate(const std::function<std::shared_ptr<R>()>& create) const {
    if (auto r = get<R>()) return r;
    auto r = create();
    reps_[std::type_index(typeid(R))] = r;
    return r;
  }
  template <class R>
  void set(std::shared_ptr<R> r) const {
    reps_[std::type_index(typeid(R))] = std::move(r);
  }
  void clear() const { reps_.clear(); }

 private:
  mutable std::unordered_map<std::type_index, std::shared_ptr<void>> reps_;
};

}  // namespace voxflow
