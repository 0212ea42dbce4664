#include "dicom_structure.hpp"

#include <zlib.h>

#include <array>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::dicom {
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;
constexpr int kMaxDepth = 24;

struct Syntax {
  bool explicitVr = true;
  bool bigEndian = false;
};

class Walker {
 public:
  Walker(const std::string& bytes, const fs::path& file) : b_(bytes), file_(file) {}

  // Elements from `at` to `end` (an item or the whole data set), or to an item delimiter when
  // `untilDelimiter`; returns where the walk stopped.
  std::size_t dataSet(std::size_t at, std::size_t end, Syntax s, bool untilDelimiter, int depth) {
    if (depth > kMaxDepth) damaged(at, "sequences nested deeper than " + std::to_string(kMaxDepth));
    while (at < end) {
      if (end - at < 8) damaged(at, "the file ends inside an element header");
      const std::uint16_t group = u16(at, s.bigEndian), element = u16(at + 2, s.bigEndian);
      if (group == 0xFFFE) {
        if (element == 0xE00D && untilDelimiter) return at + 8;
        damaged(at, "an item tag " + tagText(group, element) + " outside a sequence");
      }
      std::string vr;
      std::uint32_t length = 0;
      std::size_t value = 0;
      if (s.explicitVr) {
        vr = b_.substr(at + 4, 2);
        if (!kVrs.count(vr)) {
          damaged(at, "the element " + tagText(group, element) + " has no value representation (" +
                          quoteExcerpt(vr) + ")");
        }
        if (kLongVrs.count(vr)) {
          if (end - at < 12) damaged(at, "the file ends inside an element header");
          length = u32(at + 8, s.bigEndian);
          value = at + 12;
        } else {
          length = u16(at + 6, s.bigEndian);
          value = at + 8;
        }
      } else {
        length = u32(at + 4, s.bigEndian);
        value = at + 8;
      }
      const bool pixelData = group == 0x7FE0 && element == 0x0010;
      if (length == kUndefined) {
        if (pixelData && (vr.empty() || vr == "OB" || vr == "OW")) {
          at = fragments(value, end, s, group, element);
        } else if (vr.empty() || vr == "SQ" || vr == "UN") {
          // UN of undefined length is an implicit little endian sequence (PS3.5 6.2.2).
          const Syntax inner = vr == "UN" ? Syntax{false, false} : s;
          at = sequence(value, end, inner, true, depth + 1);
        } else {
          damaged(at, "the element " + tagText(group, element) + " (" + vr +
                          ") has an undefined length, which only sequences and encapsulated "
                          "pixel data may have");
        }
        continue;
      }
      if (length > end - value) {
        damaged(at, "the element " + tagText(group, element) + " declares " +
                        std::to_string(length) + " bytes where " + std::to_string(end - value) +
                        " are left in its " + (depth == 0 ? "file" : "item"));
      }
      const bool looksLikeItems =
          length >= 8 && u16(value, s.bigEndian) == 0xFFFE && u16(value + 2, s.bigEndian) == 0xE000;
      if (vr == "SQ" || (vr.empty() && looksLikeItems)) {
        sequence(value, value + length, s, false, depth + 1);
      }
      at = value + length;
    }
    if (untilDelimiter) damaged(at, "an item of undefined length has no item delimiter");
    return at;
  }

 private:
  std::size_t sequence(std::size_t at, std::size_t end, Syntax s, bool untilDelimiter, int depth) {
    if (depth > kMaxDepth) damaged(at, "sequences nested deeper than " + std::to_string(kMaxDepth));
    while (at < end) {
      if (end - at < 8) damaged(at, "the file ends inside an item header");
      const std::uint16_t group = u16(at, s.bigEndian), element = u16(at + 2, s.bigEndian);
      const std::uint32_t length = u32(at + 4, s.bigEndian);
      if (group == 0xFFFE && element == 0xE0DD && untilDelimiter) return at + 8;
      if (group != 0xFFFE || element != 0xE000) {
        damaged(at, "a sequence holds " + tagText(group, element) + " where an item belongs");
      }
      if (length == kUndefined) {
        at = dataSet(at + 8, end, s, true, depth);
      } else {
        if (length > end - at - 8) {
          damaged(at, "an item declares " + std::to_string(length) + " bytes where " +
                          std::to_string(end - at - 8) + " are left");
        }
        dataSet(at + 8, at + 8 + length, s, false, depth);
        at += 8 + length;
      }
    }
    if (untilDelimiter) damaged(at, "a sequence of undefined length has no sequence delimiter");
    return at;
  }

  std::size_t fragments(std::size_t at, std::size_t end, Syntax s, std::uint16_t group,
                        std::uint16_t element) {
    while (true) {
      if (end - at < 8) {
        damaged(at, "the encapsulated pixel data " + tagText(group, element) +
                        " has no sequence delimiter");
      }
      const std::uint16_t g = u16(at, s.bigEndian), e = u16(at + 2, s.bigEndian);
      const std::uint32_t length = u32(at + 4, s.bigEndian);
      if (g == 0xFFFE && e == 0xE0DD) return at + 8;
      if (g != 0xFFFE || e != 0xE000 || length == kUndefined || length > end - at - 8) {
        damaged(at, "a fragment of the encapsulated pixel data " + tagText(group, element) +
                        " is damaged (" + tagText(g, e) + ", " + std::to_string(length) +
                        " bytes)");
      }
      at += 8 + length;
    }
  }

  std::uint16_t u16(std::size_t at, bool big) const {
    const auto x = static_cast<unsigned char>(b_[at]), y = static_cast<unsigned char>(b_[at + 1]);
    return static_cast<std::uint16_t>(big ? (x << 8) | y : (y << 8) | x);
  }
  std::uint32_t u32(std::size_t at, bool big) const {
    return big ? (std::uint32_t{u16(at, true)} << 16) | u16(at + 2, true)
               : (std::uint32_t{u16(at + 2, false)} << 16) | u16(at, false);
  }
  static std::string tagText(std::uint16_t group, std::uint16_t element) {
    char t[16];
    std::snprintf(t, sizeof t, "(%04X,%04X)", group, element);
    return t;
  }
  [[noreturn]] void damaged(std::size_t at, const std::string& what) const {
    throw Error(what + " at byte " + std::to_string(at) + ": this DICOM file is damaged",
                fileContext(file_.string()));
  }

  static inline const std::set<std::string> kVrs = {
      "AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT",
      "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST",
      "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
  static inline const std::set<std::string> kLongVrs = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                                        "SV", "UC", "UN", "UR", "UT", "UV"};
  const std::string& b_;
  const fs::path& file_;
};

// The raw deflate stream after the meta group (transfer syntax 1.2.840.10008.1.2.1.99),
// inflated within the memory budget.
std::string inflated(const std::string& b, std::size_t at, const fs::path& file) {
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK)
    throw Error("zlib failed to start", fileContext(file.string()));
  std::string out;
  std::array<char, 1 << 16> chunk{};
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(b.data() + at));
  z.avail_in = static_cast<uInt>(b.size() - at);
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(chunk.data());
    z.avail_out = static_cast<uInt>(chunk.size());
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(chunk.data(), chunk.size() - z.avail_out);
    if (rc == Z_OK && z.avail_out != 0 && z.avail_in == 0) break;  // the stream ends early
    requireMemory(out.size(), "the deflated DICOM file '" + file.string() + "'");
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END) {
    throw Error("its deflated data set does not inflate (zlib: " +
                    std::string(z.msg ? z.msg : "truncated") + "): this DICOM file is damaged",
                fileContext(file.string()));
  }
  return out;
}

}  // namespace

void checkDicomStructure(const fs::path& file) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in)
    throw Error(fs::exists(file) ? "cannot be read" : "DICOM file not found",
                fileContext(file.string()));
  const std::streamoff size = in.tellg();
  requireMemory(static_cast<std::uint64_t>(size), "the DICOM file '" + file.string() + "'");
  std::string b(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  in.read(b.data(), size);
  const bool preamble = b.size() >= 132 && b.compare(128, 4, "DICM") == 0;
  std::size_t at = preamble ? 132 : 0;
  Walker walker(b, file);
  // The meta group: explicit VR little endian, group 0002 (its elements are walked as one
  // data set that ends where group 0002 does).
  std::size_t metaEnd = at;
  std::string syntax;
  auto byte = [&](std::size_t k) { return std::uint32_t{static_cast<unsigned char>(b[k])}; };
  while (metaEnd + 8 <= b.size() && b[metaEnd] == '\x02' && b[metaEnd + 1] == '\0') {
    const std::string vr = b.substr(metaEnd + 4, 2);
    const bool isLong = vr == "OB" || vr == "UN" || vr == "UT" || vr == "SQ" || vr == "OW";
    if (isLong && metaEnd + 12 > b.size()) break;
    const std::uint32_t length = isLong ? byte(metaEnd + 8) | byte(metaEnd + 9) << 8 |
                                              byte(metaEnd + 10) << 16 | byte(metaEnd + 11) << 24
                                        : byte(metaEnd + 6) | byte(metaEnd + 7) << 8;
    const std::size_t value = metaEnd + (isLong ? 12 : 8);
    if (length > b.size() - std::min(value, b.size())) break;  // the walk below names it
    if (b[metaEnd + 2] == '\x10' && b[metaEnd + 3] == '\0') {
      std::string uid = b.substr(value, length);
      while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
      syntax = uid;
    }
    metaEnd = value + length;
  }
  if (metaEnd > at) walker.dataSet(at, metaEnd, {true, false}, false, 0);
  Syntax s;
  if (syntax == "1.2.840.10008.1.2") {
    s = {false, false};
  } else if (syntax == "1.2.840.10008.1.2.2") {
    s = {true, true};
  } else if (syntax.empty()) {
    // No transfer syntax (a bare data set): explicit when a value representation follows
    // the first tag, as GDCM guesses.
    const bool letters = b.size() >= metaEnd + 6 &&
                         std::isupper(static_cast<unsigned char>(b[metaEnd + 4])) &&
                         std::isupper(static_cast<unsigned char>(b[metaEnd + 5]));
    s = {letters, false};
  }
  if (syntax == "1.2.840.10008.1.2.1.99") {
    const std::string set = inflated(b, metaEnd, file);
    Walker(set, file).dataSet(0, set.size(), s, false, 0);
    return;
  }
  walker.dataSet(metaEnd, b.size(), s, false, 0);
}

}  // namespace voxflow::dicom
