#pragma once
// Typed ports (docs/conventions.md §3). An outport publishes immutable data (shared_ptr<const T>) with a
// version; an inport remembers the versions it last consumed, so the evaluator knows what
// changed. Inports may be optional, and multi-inports take several connections.
#include <cstdint>
#include <memory>
#include <string>
#include <typeindex>
#include <vector>

#include "voxflow/core/error.hpp"

namespace voxflow {

class Processor;
class Volume;
class Image;

// Human-readable name of a port data type, for `describe` and error messages.
template <class T>
struct DataTypeName;
template <>
struct DataTypeName<Volume> {
  static constexpr const char* value = "Volume";
};
template <>
struct DataTypeName<Image> {
  static constexpr const char* value = "Image";
};

class Port {
 public:
  Port(std::string identifier, std::string help)
      : identifier_(std::move(identifier)), help_(std::move(help)) {}
  virtual ~Port() = default;
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  const std::string& identifier() const { return identifier_; }
  const std::string& help() const { return help_; }
  Processor* owner() const { return owner_; }
  void setOwner(Processor* p) { owner_ = p; }
  virtual std::type_index dataType() const = 0;
  virtual std::string dataTypeName() const = 0;
  // "processor.port"
  std::string path() const;

 private:
  std::string identifier_;
  std::string help_;
  Processor* owner_ = nullptr;
};

class Outport : public Port {
 public:
  using Port::Port;
  std::uint64_t version() const { return version_; }
  bool hasData() const { return data_ != nullptr; }
  std::shared_ptr<const void> rawData() const { return data_; }
  void clear() {
    data_.reset();
    ++version_;
  }

 protected:
  void publish(std::shared_ptr<const void> data) {
    data_ = std::move(data);
    ++version_;
  }

 private:
  std::shared_ptr<const void> data_;
  std::uint64_t version_ = 0;
};

template <class T>
class DataOutport : public Outport {
 public:
  using Outport::Outport;
  std::type_index dataType() const override { return typeid(T); }
  std::string dataTypeName() const override { return DataTypeName<T>::value; }
  void setData(std::shared_ptr<const T> data) { publish(std::move(data)); }
  std::shared_ptr<const T> data() const { return std::static_pointer_cast<const T>(rawData()); }
};

class Inport : public Port {
 public:
  Inport(std::string identifier, std::string help, bool optional, bool multi)
      : Port(std::move(identifier), std::move(help)), optional_(optional), multi_(multi) {}

  bool isOptional() const { return optional_; }
  bool isMulti() const { return multi_; }
  bool isConnected() const { return !connections_.empty(); }
  const std::vector<Outport*>& connections() const { return connections_; }

  // Network use: connect/disconnect (type and arity checks happen in the network).
  void addConnection(Outport* out) {
    connections_.push_back(out);
    seen_.push_back(~std::uint64_t{0});
  }
  void removeConnection(Outport* out);

  // True when a connected outport published since the last markSeen().
  bool hasChanged() const;
  void markSeen();

 protected:
  std::shared_ptr<const void> rawData(std::size_t i) const {
    return i < connections_.size() ? connections_[i]->rawData() : nullptr;
  }

 private:
  bool optional_;
  bool multi_;
  std::vector<Outport*> connections_;
  std::vector<std::uint64_t> seen_;
};

template <class T>
class DataInport : public Inport {
 public:
  DataInport(std::string identifier, std::string help, bool optional = false)
      : Inport(std::move(identifier), std::move(help), optional, false) {}
  std::type_index dataType() const override { return typeid(T); }
  std::string dataTypeName() const override { return DataTypeName<T>::value; }
  // Null if not connected or nothing was published.
  std::shared_ptr<const T> data() const { return std::static_pointer_cast<const T>(rawData(0)); }
  // Throws voxflow::Error naming the port when there is no data.
  std::shared_ptr<const T> require() const {
    auto d = data();
    if (!d) {
      throw Error(
          std::string("inport '") + identifier() + "' has no " + DataTypeName<T>::value +
          (isConnected() ? " (the connected processor produced none)" : " (not connected)"));
    }
    return d;
  }
};

template <class T>
class MultiDataInport : public Inport {
 public:
  MultiDataInport(std::string identifier, std::string help, bool optional = false)
      : Inport(std::move(identifier), std::move(help), optional, true) {}
  std::type_index dataType() const override { return typeid(T); }
  std::string dataTypeName() const override { return DataTypeName<T>::value; }
  std::vector<std::shared_ptr<const T>> data() const {
    std::vector<std::shared_ptr<const T>> out;
    for (std::size_t i = 0; i < connections().size(); ++i) {
      if (auto d = rawData(i)) out.push_back(std::static_pointer_cast<const T>(d));
    }
    return out;
  }
};

}  // namespace voxflow
