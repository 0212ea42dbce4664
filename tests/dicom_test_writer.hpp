#pragma once
// A minimal DICOM writer for tests and fuzz seeds (explicit VR little endian): series whose
// geometry is known, and the data sets of multi-frame and mosaic files (tests/dicom).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace voxflow::test {

class DicomWriter {
 public:
  // Elements are kept in tag order, as DICOM requires, whatever order they are added in.
  void element(std::uint16_t group, std::uint16_t elem, const char vr[2], std::string value) {
    const std::string v(vr, 2);
    const bool longForm =
        v == "OB" || v == "OW" || v == "OF" || v == "SQ" || v == "UN" || v == "UT" || v == "UC";
    if (value.size() % 2) value += (v == "UI" ? '\0' : v == "OB" || v == "UN" ? '\0' : ' ');
    std::string e;
    put16(e, group);
    put16(e, elem);
    e.append(vr, 2);
    if (longForm) {
      put16(e, 0);
      put32(e, static_cast<std::uint32_t>(value.size()));
    } else {
      put16(e, static_cast<std::uint16_t>(value.size()));
    }
    elements_[(std::uint32_t{group} << 16) | elem] = e + value;
  }
  void us(std::uint16_t group, std::uint16_t elem, std::uint16_t v) {
    element(group, elem, "US", std::string(reinterpret_cast<const char*>(&v), 2));
  }
  // A sequence of defined length whose items are the given data sets (DicomWriter::take()).
  void sequence(std::uint16_t group, std::uint16_t elem, const std::vector<std::string>& items) {
    std::string value;
    for (const std::string& item : items) {
      put16(value, 0xFFFE);
      put16(value, 0xE000);
      put32(value, static_cast<std::uint32_t>(item.size()));
      value += item;
    }
    element(group, elem, "SQ", value);
  }
  // The whole file: preamble, "DICM", the meta group `meta`, then these elements.
  std::string file(const std::string& meta) const {
    std::string body;
    for (const auto& [tag, e] : elements_) body += e;
    return std::string(128, '\0') + "DICM" + meta + body;
  }
  std::string take() {
    std::string body;
    for (const auto& [tag, e] : elements_) body += e;
    elements_.clear();
    return body;
  }

 private:
  static void put16(std::string& s, std::uint16_t v) {
    s.append(reinterpret_cast<const char*>(&v), 2);
  }
  static void put32(std::string& s, std::uint32_t v) {
    s.append(reinterpret_cast<const char*>(&v), 4);
  }
  std::map<std::uint32_t, std::string> elements_;
};

// The meta group (with its group length) of a file of `sopClass` in `syntax`.
inline std::string dicomMetaGroup(const std::string& sopClass, const std::string& instance,
                                  const std::string& syntax = "1.2.840.10008.1.2.1") {
  DicomWriter meta;
  meta.element(0x0002, 0x0001, "OB", std::string("\0\1", 2));
  meta.element(0x0002, 0x0002, "UI", sopClass);
  meta.element(0x0002, 0x0003, "UI", instance);
  meta.element(0x0002, 0x0010, "UI", syntax);
  meta.element(0x0002, 0x0012, "UI", "1.2.3.4");
  std::string body = meta.take();
  DicomWriter group;
  const auto length = static_cast<std::uint32_t>(body.size());
  group.element(0x0002, 0x0000, "UL", std::string(reinterpret_cast<const char*>(&length), 4));
  return group.take() + body;
}

inline std::string numbers(std::initializer_list<double> v) {
  std::string s;
  for (double x : v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    s += (s.empty() ? "" : "\\") + std::string(buf);
  }
  return s;
}

inline std::uint16_t rampValue(int i, int j, int k) {
  return static_cast<std::uint16_t>(i + 3 * j + 7 * k);
}

// Slice k of a series: cols x rows voxels with value(i, j, k) (i along the row, j down the
// column; default i + 3 j + 7 k), at `position` + k * 2.5 along the normal of the given
// row/column directions, pixels 0.8 apart along a row and 0.6 down a column.
inline std::string dicomSlice(int k, int cols, int rows, glm::dvec3 rowDir, glm::dvec3 colDir,
                              glm::dvec3 position,
                              std::uint16_t (*value)(int, int, int) = rampValue) {
  const glm::dvec3 normal = glm::cross(rowDir, colDir);
  const glm::dvec3 p = position + normal * (2.5 * k);
  const std::string sopClass = "1.2.840.10008.5.1.4.1.1.2";
  const std::string instance = "1.2.3.4.5." + std::to_string(k + 1);
  const std::string metaGroup = dicomMetaGroup(sopClass, instance);
  DicomWriter d;
  d.element(0x0008, 0x0016, "UI", sopClass);
  d.element(0x0008, 0x0018, "UI", instance);
  d.element(0x0008, 0x0060, "CS", "CT");
  d.element(0x0018, 0x0050, "DS", "2.5");
  d.element(0x0020, 0x000D, "UI", "1.2.3.4.1");
  d.element(0x0020, 0x000E, "UI", "1.2.3.4.2");
  d.element(0x0020, 0x0013, "IS", std::to_string(k + 1));
  d.element(0x0020, 0x0032, "DS", numbers({p.x, p.y, p.z}));
  d.element(0x0020, 0x0037, "DS",
            numbers({rowDir.x, rowDir.y, rowDir.z, colDir.x, colDir.y, colDir.z}));
  d.us(0x0028, 0x0002, 1);
  d.element(0x0028, 0x0004, "CS", "MONOCHROME2");
  d.us(0x0028, 0x0010, static_cast<std::uint16_t>(rows));
  d.us(0x0028, 0x0011, static_cast<std::uint16_t>(cols));
  d.element(0x0028, 0x0030, "DS", numbers({0.6, 0.8}));  // between rows, between columns
  d.us(0x0028, 0x0100, 16);
  d.us(0x0028, 0x0101, 16);
  d.us(0x0028, 0x0102, 15);
  d.us(0x0028, 0x0103, 0);
  std::string pixels;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const std::uint16_t v = value(i, j, k);
      pixels.append(reinterpret_cast<const char*>(&v), 2);
    }
  }
  d.element(0x7FE0, 0x0010, "OW", pixels);
  return d.file(metaGroup);
}

inline void writeDicomSlice(const std::filesystem::path& file, int k, int cols, int rows,
                            glm::dvec3 rowDir, glm::dvec3 colDir, glm::dvec3 position,
                            std::uint16_t (*value)(int, int, int) = rampValue) {
  std::ofstream(file, std::ios::binary)
      << dicomSlice(k, cols, rows, rowDir, colDir, position, value);
}

}  // namespace voxflow::test
