#include "voxflow/core/workspace.hpp"

#include <algorithm>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "voxflow/core/registry.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/yaml_load.hpp"

namespace voxflow {

namespace fs = std::filesystem;

namespace {

ErrorContext at(const std::string& file, const YAML::Node& n, const std::string& proc = {},
                const std::string& prop = {}) {
  ErrorContext c;
  c.file = file;
  c.line = yamlLine(n);
  c.processor = proc;
  c.property = prop;
  return c;
}

// Splits "a.b -> c.d" (or "<->" for links) into its two sides.
std::pair<std::string, std::string> splitArrow(const std::string& s, const std::string& arrow) {
  const auto pos = s.find(arrow);
  if (pos == std::string::npos) return {};
  auto trim = [](std::string t) {
    const auto b = t.find_first_not_of(" \t");
    const auto e = t.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
  };
  return {trim(s.substr(0, pos)), trim(s.substr(pos + arrow.size()))};
}

void checkKeys(const YAML::Node& map, std::initializer_list<const char*> allowed,
               const std::string& file, const std::string& where, const std::string& proc = {}) {
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    bool ok = false;
    std::string list;
    for (const char* a : allowed) {
      ok = ok || key == a;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    if (!ok) {
      throw Error("unknown key " + quoteExcerpt(key) + " in " + where + " (allowed: " + list + ")",
                  at(file, kv.first, proc));
    }
  }
}

}  // namespace

std::unique_ptr<Network> parseWorkspace(const std::string& text, const fs::path& path) {
  const std::string file = path.string();
  const YAML::Node root = loadYamlStrict(text, file);
  if (!root.IsMap()) throw Error("a workspace must be a YAML map", at(file, root));
  checkKeys(root, {"voxflow", "description", "processors", "connections", "links"}, file,
            "the workspace");
  if (!root["voxflow"]) {
    throw Error("missing 'voxflow: " + std::to_string(kWorkspaceFormatVersion) +
                    "' (the workspace format version)",
                at(file, root));
  }
  int version = 0;
  try {
    version = ValueCodec<int>::decode(root["voxflow"]);
  } catch (const std::exception&) {
    throw Error("'voxflow' must be the integer format version", at(file, root["voxflow"]));
  }
  if (version < 1 || version > kWorkspaceFormatVersion) {
    throw Error("workspace format version " + std::to_string(version) +
                    " is not supported (this voxflow reads version " +
                    std::to_string(kWorkspaceFormatVersion) + ")",
                at(file, root["voxflow"]));
  }

  auto network = std::make_unique<Network>();
  SerializationContext sctx{
      path.has_parent_path() ? fs::absolute(path).parent_path() : fs::current_path(), file};

  std::set<const Property*> setInFile;  // a link's second side must not be among these
  const YAML::Node procs = root["processors"];
  if (procs && !procs.IsNull()) {
    if (!procs.IsMap()) {
      throw Error("'processors' must be a map of identifier to processor", at(file, procs));
    }
    for (const auto& kv : procs) {
      const std::string id = kv.first.Scalar();
      const YAML::Node def = kv.second;
      withErrorContext(at(file, kv.first, id), [&] {
        if (!def.IsMap() || !def["type"]) {
          throw Error("a processor needs a map with a 'type'", at(file, def, id));
        }
        checkKeys(def, {"type", "properties"}, file, "a processor", id);
        std::unique_ptr<Processor> p;
        withErrorContext(at(file, def["type"], id),
                         [&] { p = ProcessorRegistry::instance().create(def["type"].Scalar()); });
        Processor& proc = network->add(id, std::move(p));
        const YAML::Node props = def["properties"];
        if (props && !props.IsNull()) {
          if (!props.IsMap()) throw Error("'properties' must be a map", at(file, props, id));
          for (const auto& pv : props) {
            const std::string pid = pv.first.Scalar();
            Property* prop = proc.property(pid);
            if (!prop) {
              std::string known;
              for (const Property* q : proc.properties()) {
                known += (known.empty() ? "" : ", ") + q->identifier();
              }
              throw Error("unknown property of " + proc.info().classIdentifier +
                              " (properties: " + known + ")",
                          at(file, pv.first, id, pid));
            }
            withErrorContext(at(file, pv.second, id, pid),
                             [&] { prop->fromYaml(pv.second, sctx); });
            setInFile.insert(prop);
          }
        }
      });
    }
  }

  const YAML::Node conns = root["connections"];
  if (conns && !conns.IsNull()) {
    if (!conns.IsSequence()) {
      throw Error("'connections' must be a list of 'a.port -> b.port'", at(file, conns));
    }
    for (const YAML::Node& c : conns) {
      // Not a structured binding: clang 14 (the fuzz preset) cannot capture one in a lambda.
      const std::pair<std::string, std::string> ends =
          c.IsScalar() ? splitArrow(c.Scalar(), "->") : std::pair<std::string, std::string>{};
      const std::string& from = ends.first;
      const std::string& to = ends.second;
      if (from.empty() || to.empty()) {
        throw Error("a connection must read 'processor.outport -> processor.inport', got " +
                        describeYaml(c),
                    at(file, c));
      }
      withErrorContext(at(file, c), [&] { network->connect(from, to); });
    }
  }

  const YAML::Node links = root["links"];
  if (links && !links.IsNull()) {
    if (!links.IsSequence()) {
      throw Error("'links' must be a list of 'a.property <-> b.property'", at(file, links));
    }
    for (const YAML::Node& l : links) {
      const std::pair<std::string, std::string> sides =
          l.IsScalar() ? splitArrow(l.Scalar(), "<->") : std::pair<std::string, std::string>{};
      const std::string& a = sides.first;
      const std::string& b = sides.second;
      if (a.empty() || b.empty()) {
        throw Error(
            "a link must read 'processor.property <-> processor.property', got " + describeYaml(l),
            at(file, l));
      }
      withErrorContext(at(file, l), [&] {
        // The second side takes the first side's value: a value written for it would be lost
        // without a word, so it is an error.
        if (setInFile.count(&network->property(b)) != 0) {
          throw Error("'" + b +
                      "' is set in the workspace, but as the second side of this link "
                      "it takes its value from '" +
                      a + "'; set '" + a + "' instead, or swap the sides");
        }
        network->link(a, b);
      });
    }
  }
  return network;
}

std::unique_ptr<Network> loadWorkspace(const fs::path& file) {
  // Workspaces are small text files; 16 MiB bounds a FIFO or a wrong file given by mistake.
  return parseWorkspace(readTextFile(file, std::uint64_t{16} << 20, "workspace file"), file);
}

std::string serializeWorkspace(const Network& network, const fs::path& baseDir) {
  SerializationContext sctx{baseDir, {}};
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "voxflow" << YAML::Value << kWorkspaceFormatVersion;
  // A property on the second side of a link takes its value from the first side when the
  // workspace is loaded, so writing it would say nothing.
  std::set<const Property*> followers;
  for (const PropertyLink& l : network.links()) followers.insert(l.b);
  out << YAML::Key << "processors" << YAML::Value << YAML::BeginMap;
  for (const auto& p : network.processors()) {
    out << YAML::Key << p->identifier() << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "type" << YAML::Value << p->info().classIdentifier;
    bool any = false;
    for (const Property* prop : p->properties()) {
      if (prop->isDefault() || followers.count(prop)) continue;
      if (!any) out << YAML::Key << "properties" << YAML::Value << YAML::BeginMap;
      any = true;
      out << YAML::Key << prop->identifier() << YAML::Value << prop->toYaml(sctx);
    }
    if (any) out << YAML::EndMap;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (!network.connections().empty()) {
    out << YAML::Key << "connections" << YAML::Value << YAML::BeginSeq;
    for (const Connection& c : network.connections()) {
      out << c.from->path() + " -> " + c.to->path();
    }
    out << YAML::EndSeq;
  }
  if (!network.links().empty()) {
    out << YAML::Key << "links" << YAML::Value << YAML::BeginSeq;
    for (const PropertyLink& l : network.links()) {
      out << l.a->owner()->identifier() + "." + l.a->identifier() + " <-> " +
                 l.b->owner()->identifier() + "." + l.b->identifier();
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void saveWorkspace(const Network& network, const fs::path& file) {
  const fs::path abs = fs::absolute(file);
  writeFileAtomically(abs, serializeWorkspace(network, abs.parent_path()));
}

namespace {

// `overlay` laid over `base`, key by key and into nested maps: `--set 'eep.camera={fovY: 18}'`
// changes the field of view and keeps the rest. A camera's two placements exclude each other,
// so keys of one placement in the overlay drop the other's from the base.
YAML::Node mergedMaps(const YAML::Node& base, const YAML::Node& overlay) {
  static const std::vector<std::string> fitKeys = {"fit", "viewDirection", "azimuth", "elevation",
                                                   "distance"};
  static const std::vector<std::string> explicitKeys = {"lookFrom", "lookTo", "near", "far"};
  auto hasAny = [&](const std::vector<std::string>& keys) {
    for (const std::string& k : keys) {
      if (overlay[k]) return true;
    }
    return false;
  };
  const bool dropFit = hasAny(explicitKeys) && !hasAny(fitKeys);
  const bool dropExplicit = hasAny(fitKeys) && !hasAny(explicitKeys);
  YAML::Node out(YAML::NodeType::Map);
  for (const auto& kv : base) {
    const std::string key = kv.first.Scalar();
    const auto in = [&](const std::vector<std::string>& keys) {
      return std::find(keys.begin(), keys.end(), key) != keys.end();
    };
    if ((dropFit && in(fitKeys)) || (dropExplicit && in(explicitKeys))) continue;
    out[key] = kv.second;
  }
  for (const auto& kv : overlay) {
    const std::string key = kv.first.Scalar();
    const YAML::Node current = out[key];
    out[key] = current && current.IsMap() && kv.second.IsMap() ? mergedMaps(current, kv.second)
                                                               : kv.second;
  }
  return out;
}

}  // namespace

void applyPropertyAssignment(Network& network, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) {
    throw Error(quoteExcerpt(assignment) + " is not of the form processor.property=value",
                ErrorContext{}, ErrorKind::Usage);
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  Property& prop = network.property(path);
  ErrorContext c;
  c.processor = prop.owner()->identifier();
  c.property = prop.identifier();
  c.file = "--set";
  YAML::Node node;
  try {
    node = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw Error("value " + quoteExcerpt(value) + " is not valid YAML: " + e.msg, c);
  }
  withErrorContext(c, [&] {
    const SerializationContext where{fs::current_path(), "--set"};
    if (node.IsMap()) {
      const YAML::Node current = prop.toYaml(where);
      if (current.IsMap()) node = mergedMaps(current, node);
    }
    prop.fromYaml(node, where);
  });
}

}  // namespace voxflow
