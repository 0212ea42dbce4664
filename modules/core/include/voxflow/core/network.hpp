#pragma once
// The processor network: processors in insertion order, connections between typed ports, and
// property links that keep two properties equal (docs/conventions.md §4).
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "voxflow/core/processor.hpp"

namespace voxflow {

struct Connection {
  Outport* from;
  Inport* to;
};

struct PropertyLink {
  Property* a;
  Property* b;
};

class Network {
 public:
  Network() = default;
  ~Network();
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  // Identifiers are [A-Za-z_][A-Za-z0-9_]* and unique.
  Processor& add(const std::string& identifier, std::unique_ptr<Processor> processor);
  void remove(const std::string& identifier);
  Processor* find(const std::string& identifier) const;
  Processor& get(const std::string& identifier) const;  // throws when missing
  const std::vector<std::unique_ptr<Processor>>& processors() const { return processors_; }

  // "processor.port" lookups that throw with the available names listed.
  Outport& outport(const std::string& path) const;
  Inport& inport(const std::string& path) const;
  Property& property(const std::string& path) const;  // "processor.property"

  // Throws on mismatched types, a second connection to a single inport, duplicates or a cycle.
  void connect(Outport& from, Inport& to);
  void connect(const std::string& from, const std::string& to) {
    connect(outport(from), inport(to));
  }
  void disconnect(Outport& from, Inport& to);
  const std::vector<Connection>& connections() const { return connections_; }

  // Links two properties of the same type; `b` takes `a`'s value now, and from then on a change
  // of either is copied to the other.
  void link(Property& a, Property& b);
  void link(const std::string& a, const std::string& b) { link(property(a), property(b)); }
  const std::vector<PropertyLink>& links() const { return links_; }

  // Processors whose outports feed `p`'s inports.
  std::vector<Processor*> predecessors(const Processor& p) const;

 private:
  bool reaches(const Processor& from, const Processor& to) const;
  void installLinkHook(Property& p);
  void propagate(Property& changed);

  std::vector<std::unique_ptr<Processor>> processors_;
  // Identifier -> processor, so add() and find() stay O(1) in large networks.
  std::unordered_map<std::string, Processor*> byIdentifier_;
  std::vector<Connection> connections_;
  std::vector<PropertyLink> links_;
  bool propagating_ = false;
};

}  // namespace voxflow
