#include "voxflow/core/network.hpp"

#include <algorithm>
#include <cctype>
#include <functional>
#include <set>

namespace voxflow {

namespace {
bool validIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

std::pair<std::string, std::string> splitPath(const std::string& path, const char* what) {
  const auto dot = path.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == path.size()) {
    throw Error(std::string("'") + path + "' is not a " + what + " path (expected processor." +
                what + ")");
  }
  return {path.substr(0, dot), path.substr(dot + 1)};
}

template <class Items, class Name>
std::string nameList(const Items& items, Name name) {
  // At most 20 names: an error in a network of 64,000 processors stays one line.
  std::string s;
  std::size_t n = 0;
  for (const auto& i : items) {
    if (++n > 20) continue;
    s += (s.empty() ? "" : ", ") + name(i);
  }
  if (n > 20) s += " and " + std::to_string(n - 20) + " more";
  return s.empty() ? "none" : s;
}
}  // namespace

Network::~Network() {
  for (const PropertyLink& l : links_) {
    l.a->setChangeHook({});
    l.b->setChangeHook({});
  }
}

Processor& Network::add(const std::string& id, std::unique_ptr<Processor> processor) {
  if (!validIdentifier(id)) {
    throw Error("processor identifier " + quoteExcerpt(id) +
                " is not valid (letters, digits and '_', not starting with a digit)");
  }
  if (find(id)) throw Error("a processor named " + quoteExcerpt(id) + " already exists");
  processor->setIdentifier(id);
  byIdentifier_.emplace(id, processor.get());
  processors_.push_back(std::move(processor));
  return *processors_.back();
}

void Network::remove(const std::string& id) {
  Processor& p = get(id);
  std::erase_if(connections_, [&](const Connection& c) {
    const bool touches = c.from->owner() == &p || c.to->owner() == &p;
    if (touches) c.to->removeConnection(c.from);
    return touches;
  });
  std::erase_if(links_,
                [&](const PropertyLink& l) { return l.a->owner() == &p || l.b->owner() == &p; });
  byIdentifier_.erase(id);
  std::erase_if(processors_, [&](const auto& q) { return q.get() == &p; });
}

Processor* Network::find(const std::string& id) const {
  const auto it = byIdentifier_.find(id);
  return it == byIdentifier_.end() ? nullptr : it->second;
}

Processor& Network::get(const std::string& id) const {
  if (Processor* p = find(id)) return *p;
  throw Error("no processor named " + quoteExcerpt(id) + " (processors: " +
              nameList(processors_, [](const auto& p) { return p->identifier(); }) + ")");
}

Outport& Network::outport(const std::string& path) const {
  auto [proc, port] = splitPath(path, "port");
  Processor& p = get(proc);
  if (Outport* o = p.outport(port)) return *o;
  ErrorContext c;
  c.processor = proc;
  throw Error("no outport " + quoteExcerpt(port) + " (outports: " +
                  nameList(p.outports(), [](Outport* const& o) { return o->identifier(); }) + ")",
              c);
}

Inport& Network::inport(const std::string& path) const {
  auto [proc, port] = splitPath(path, "port");
  Processor& p = get(proc);
  if (Inport* i = p.inport(port)) return *i;
  ErrorContext c;
  c.processor = proc;
  throw Error("no inport " + quoteExcerpt(port) + " (inports: " +
                  nameList(p.inports(), [](Inport* const& i) { return i->identifier(); }) + ")",
              c);
}

Property& Network::property(const std::string& path) const {
  auto [proc, prop] = splitPath(path, "property");
  Processor& p = get(proc);
  if (Property* q = p.property(prop)) return *q;
  ErrorContext c;
  c.processor = proc;
  c.property = prop;
  throw Error("unknown property (properties of " + p.info().classIdentifier + ": " +
                  nameList(p.properties(), [](Property* const& q) { return q->identifier(); }) +
                  ")",
              c);
}

bool Network::reaches(const Processor& from, const Processor& to) const {
  // Depth-first search downstream from `from`.
  std::set<const Processor*> seen;
  std::function<bool(const Processor&)> visit = [&](const Processor& p) {
    if (&p == &to) return true;
    if (!seen.insert(&p).second) return false;
    for (const Connection& c : connections_) {
      if (c.from->owner() == &p && visit(*c.to->owner())) return true;
    }
    return false;
  };
  return visit(from);
}

void Network::connect(Outport& from, Inport& to) {
  if (from.dataType() != to.dataType()) {
    throw Error("cannot connect '" + from.path() + "' (" + from.dataTypeName() + ") to '" +
                to.path() + "' (" + to.dataTypeName() + "): the port types differ");
  }
  for (const Connection& c : connections_) {
    if (c.from == &from && c.to == &to) {
      throw Error("'" + from.path() + "' is already connected to '" + to.path() + "'");
    }
  }
  if (!to.isMulti() && to.isConnected()) {
    throw Error("inport '" + to.path() + "' takes one connection and already has one");
  }
  if (reaches(*to.owner(), *from.owner())) {
    throw Error("connecting '" + from.path() + "' to '" + to.path() + "' would create a cycle");
  }
  connections_.push_back({&from, &to});
  to.addConnection(&from);
  to.owner()->invalidate(InvalidationLevel::Output);
}

void Network::disconnect(Outport& from, Inport& to) {
  auto it = std::find_if(connections_.begin(), connections_.end(),
                         [&](const Connection& c) { return c.from == &from && c.to == &to; });
  if (it == connections_.end()) {
    throw Error("'" + from.path() + "' is not connected to '" + to.path() + "'");
  }
  connections_.erase(it);
  to.removeConnection(&from);
  to.owner()->invalidate(InvalidationLevel::Output);
}

void Network::link(Property& a, Property& b) {
  auto name = [](const Property& p) {
    return (p.owner() ? p.owner()->identifier() : std::string("?")) + "." + p.identifier();
  };
  if (&a == &b) throw Error("cannot link property '" + name(a) + "' to itself");
  if (a.typeName() != b.typeName()) {
    throw Error("cannot link '" + name(a) + "' (" + a.typeName() + ") to '" + name(b) + "' (" +
                b.typeName() + "): the property types differ");
  }
  for (const PropertyLink& l : links_) {
    if ((l.a == &a && l.b == &b) || (l.a == &b && l.b == &a)) {
      throw Error("'" + name(a) + "' and '" + name(b) + "' are already linked");
    }
  }
  links_.push_back({&a, &b});
  installLinkHook(a);
  installLinkHook(b);
  propagate(a);
}

void Network::installLinkHook(Property& p) {
  p.setChangeHook([this](Property& changed) { propagate(changed); });
}

void Network::propagate(Property& changed) {
  if (propagating_) return;
  propagating_ = true;
  try {
    // Copy along links transitively (a <-> b <-> c keeps all three equal).
    std::vector<Property*> frontier{&changed};
    std::set<Property*> done{&changed};
    while (!frontier.empty()) {
      Property* p = frontier.back();
      frontier.pop_back();
      for (const PropertyLink& l : links_) {
        Property* other = l.a == p ? l.b : (l.b == p ? l.a : nullptr);
        if (other && done.insert(other).second) {
          other->copyFrom(*p);
          frontier.push_back(other);
        }
      }
    }
  } catch (...) {
    propagating_ = false;
    throw;
  }
  propagating_ = false;
}

std::vector<Processor*> Network::predecessors(const Processor& p) const {
  std::vector<Processor*> out;
  for (const Connection& c : connections_) {
    if (c.to->owner() == &p && std::find(out.begin(), out.end(), c.from->owner()) == out.end()) {
      out.push_back(c.from->owner());
    }
  }
  return out;
}

}  // namespace voxflow
