#include "voxflow/core/yaml_load.hpp"

#include <map>
#include <vector>

#include "voxflow/core/error.hpp"

namespace voxflow {

YAML::Node loadYamlStrict(const std::string& text, const std::string& file,
                          const std::string& format) {
  auto context = [&](int line) {
    ErrorContext c;
    c.file = file;
    c.line = line;
    return c;
  };
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error("not valid " + format + ": " + e.msg, context(e.mark.line >= 0 ? e.mark.line + 1 : 0));
  }
  // Iterative walk (deep nesting cannot overflow the stack), bounded (aliases can make a small
  // file a huge tree).
  std::vector<YAML::Node> pending{root};
  std::size_t visits = 0;
  constexpr std::size_t kMaxVisits = std::size_t{1} << 20;
  while (!pending.empty()) {
    const YAML::Node node = pending.back();
    pending.pop_back();
    if (++visits > kMaxVisits) {
      throw Error("holds more than " + std::to_string(kMaxVisits) +
                      " nodes (aliases expanding without end?)",
                  context(0));
    }
    if (node.IsMap()) {
      std::map<std::string, int> lines;
      for (const auto& kv : node) {
        if (kv.first.IsScalar()) {
          const int line = kv.first.Mark().line + 1;
          const auto [it, fresh] = lines.emplace(kv.first.Scalar(), line);
          if (!fresh) {
            throw Error(quoteExcerpt(kv.first.Scalar()) + " is given twice in one map: lines " +
                            std::to_string(it->second) + " and " + std::to_string(line),
                        context(line));
          }
        }
        pending.push_back(kv.second);
      }
    } else if (node.IsSequence()) {
      for (const auto& item : node) pending.push_back(item);
    }
  }
  return root;
}

}  // namespace voxflow
