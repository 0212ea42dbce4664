#include "siemens_csa.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "voxflow/core/error.hpp"

namespace voxflow::dicom::detail {

namespace {

class Cursor {
 public:
  Cursor(std::string_view b, const std::string& what) : b_(b), what_(what) {}
  std::uint32_t u32() {
    need(4);
    std::uint32_t v = 0;
    std::memcpy(&v, b_.data() + at_, 4);  // little endian, as every CSA header is
    at_ += 4;
    return v;
  }
  std::string_view take(std::size_t n) {
    need(n);
    const std::string_view s = b_.substr(at_, n);
    at_ += n;
    return s;
  }

 private:
  void need(std::size_t n) const {
    if (n > b_.size() - at_) {
      throw Error("its Siemens CSA header ends inside a field (at byte " + std::to_string(at_) +
                      " of " + std::to_string(b_.size()) + "): the header is damaged",
                  fileContext(what_));
    }
  }
  std::string_view b_;
  const std::string& what_;
  std::size_t at_ = 0;
};

std::string cString(std::string_view s) {
  return std::string(s.substr(0, std::min(s.find('\0'), s.size())));
}

}  // namespace

std::map<std::string, std::vector<std::string>> parseCsaHeader(std::string_view bytes,
                                                               const std::string& what) {
  std::map<std::string, std::vector<std::string>> fields;
  if (bytes.size() < 8 || bytes.substr(0, 8) != std::string_view("SV10\4\3\2\1", 8)) return fields;
  Cursor c(bytes.substr(8), what);
  const std::uint32_t tags = c.u32();
  c.u32();  // 77
  // Each tag takes at least 84 bytes: a count beyond the header's size is damage, not a loop.
  if (tags > bytes.size() / 84) {
    throw Error("its Siemens CSA header declares " + std::to_string(tags) + " fields in " +
                    std::to_string(bytes.size()) + " bytes: the header is damaged",
                fileContext(what));
  }
  for (std::uint32_t t = 0; t < tags; ++t) {
    const std::string name = cString(c.take(64));
    c.u32();    // VM
    c.take(4);  // VR
    c.u32();    // SyngoDT
    const std::uint32_t items = c.u32();
    c.u32();  // 77 or 205
    if (items > bytes.size() / 16) {
      throw Error("its Siemens CSA header field '" + name + "' declares " + std::to_string(items) +
                      " items: the header is damaged",
                  fileContext(what));
    }
    std::vector<std::string>& values = fields[name];
    for (std::uint32_t i = 0; i < items; ++i) {
      c.u32();
      const std::uint32_t length = c.u32();
      c.u32();
      c.u32();
      const std::string value = cString(c.take(length));
      c.take((4 - length % 4) % 4);
      values.push_back(value);
    }
    while (!values.empty() && values.back().empty()) values.pop_back();
  }
  return fields;
}

std::optional<double> csaNumber(const std::map<std::string, std::vector<std::string>>& csa,
                                const std::string& name, std::size_t item) {
  const auto it = csa.find(name);
  if (it == csa.end() || it->second.size() <= item) return std::nullopt;
  const std::string& text = it->second[item];
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str()) return std::nullopt;
  return v;
}

}  // namespace voxflow::dicom::detail
