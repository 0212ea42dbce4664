#include "voxflow/core/sizes.hpp"

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>

#include "voxflow/core/error.hpp"

namespace voxflow {

namespace {

std::string factorsText(std::initializer_list<std::int64_t> factors) {
  std::string s;
  for (const std::int64_t f : factors) s += (s.empty() ? "" : " x ") + std::to_string(f);
  return s;
}

std::uint64_t defaultBudget() {
  if (const char* env = std::getenv("VOXFLOW_MAX_MEMORY"); env != nullptr && *env != '\0') {
    try {
      return parseByteSize(env);
    } catch (const Error& e) {
      throw Error("VOXFLOW_MAX_MEMORY: " + e.message(), {}, ErrorKind::Usage);
    }
  }
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long pageSize = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || pageSize <= 0) return std::uint64_t{16} << 30;
  return static_cast<std::uint64_t>(pages) / 4 * 3 * static_cast<std::uint64_t>(pageSize);
}

std::atomic<std::uint64_t>& budget() {
  static std::atomic<std::uint64_t> value{0};  // 0: not yet decided
  return value;
}

}  // namespace

std::uint64_t checkedProduct(std::initializer_list<std::int64_t> factors, const std::string& what) {
  std::uint64_t product = 1;
  bool overflow = false;
  for (const std::int64_t f : factors) {
    if (f < 0) throw Error(what + ": " + factorsText(factors) + " has a negative factor");
    if (__builtin_mul_overflow(product, static_cast<std::uint64_t>(f), &product)) overflow = true;
  }
  // A zero factor makes the product 0 even where the others overflowed: that is not an error.
  for (const std::int64_t f : factors) {
    if (f == 0) return 0;
  }
  if (overflow) throw Error(what + ": " + factorsText(factors) + " overflows 64 bits");
  return product;
}

std::uint64_t checkedSum(std::uint64_t a, std::uint64_t b, const std::string& what) {
  std::uint64_t s = 0;
  if (__builtin_add_overflow(a, b, &s)) {
    throw Error(what + ": " + std::to_string(a) + " + " + std::to_string(b) + " overflows 64 bits");
  }
  return s;
}

std::uint64_t memoryBudget() {
  std::uint64_t v = budget().load();
  if (v == 0) {
    v = defaultBudget();
    std::uint64_t expected = 0;
    if (!budget().compare_exchange_strong(expected, v)) v = expected;
  }
  return v;
}

void setMemoryBudget(std::uint64_t bytes) {
  if (bytes == 0) throw Error("the memory budget must be positive", {}, ErrorKind::Usage);
  budget().store(bytes);
}

std::uint64_t parseByteSize(const std::string& text) {
  std::size_t used = 0;
  double number = 0.0;
  try {
    number = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit;
  for (std::size_t i = used; i < text.size(); ++i) {
    if (!std::isspace(static_cast<unsigned char>(text[i])))
      unit += static_cast<char>(std::tolower(static_cast<unsigned char>(text[i])));
  }
  if (unit.size() > 1 && unit.back() == 'b') unit.pop_back();  // "GB", "GiB" -> "g", "gi"
  if (unit.size() > 1 && unit.back() == 'i') unit.pop_back();
  int shift = -1;
  if (unit.empty() || unit == "b") shift = 0;
  if (unit == "k") shift = 10;
  if (unit == "m") shift = 20;
  if (unit == "g") shift = 30;
  if (unit == "t") shift = 40;
  if (used == 0 || shift < 0 || !std::isfinite(number) || number <= 0.0 ||
      std::ldexp(number, shift) >= 1.8e19) {
    throw Error("'" + text + "' is not a size (examples: 512M, 8G, 1.5GiB, 1048576)", {},
                ErrorKind::Usage);
  }
  return static_cast<std::uint64_t>(std::ldexp(number, shift));
}

std::string formatBytes(std::uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(bytes);
  int u = 0;
  while (v >= 1024.0 && u < 6) {
    v /= 1024.0;
    ++u;
  }
  char buf[48];
  if (u == 0) {
    std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(bytes));
  } else {
    std::snprintf(buf, sizeof buf, "%.2f %s", v, units[u]);
  }
  return buf;
}

void requireMemory(std::uint64_t bytes, const std::string& what) {
  const std::uint64_t limit = memoryBudget();
  if (bytes > limit) {
    throw Error(what + " needs " + formatBytes(bytes) + " (" + std::to_string(bytes) +
                    " bytes), more than the memory budget of " + formatBytes(limit) +
                    " (raise it with --max-memory or VOXFLOW_MAX_MEMORY)",
                {}, ErrorKind::Resource);
  }
}

bool getlineBounded(std::istream& in, std::string& line, std::size_t& readSoFar,
                    std::size_t maxBytes) {
  line.clear();
  bool any = false;
  for (std::istream::int_type c; (c = in.get()) != std::istream::traits_type::eof();) {
    any = true;
    if (++readSoFar > maxBytes) {
      throw Error("the header is longer than " + formatBytes(maxBytes) + "; is it a text header?");
    }
    if (c == '\n') return true;
    line.push_back(static_cast<char>(c));
  }
  return any;
}

std::string readTextFile(const std::filesystem::path& file, std::uint64_t maxBytes,
                         const std::string& what) {
  ErrorContext c;
  c.file = file.string();
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) throw Error(what + " not found", c);
  if (std::filesystem::is_directory(status)) throw Error(what + " is a folder, not a file", c);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error("cannot read the " + what, c);
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > maxBytes) {
      throw Error("the " + what + " is larger than " + formatBytes(maxBytes) + "; is it the right file?",
                  c);
    }
  }
  if (in.bad()) throw Error("reading the " + what + " failed", c);
  return text;
}

}  // namespace voxflow
