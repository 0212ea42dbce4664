// `voxflow info FILE|WORKSPACE [--json]`: what a reader made of a volume file (format, reader,
// voxels, geometry in voxflow's world, values), or the same for every source of a workspace
// plus each ESS generator's active-brick share. It reads through the same code as `run`, so a
// file `run` rejects is rejected here with the same message.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "cli.hpp"
#include "cli_internal.hpp"
#include "ess/ess_info_generator.hpp"
#include "sources/volume_sequence_source.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::cli {

namespace fs = std::filesystem;

namespace {

const char* kInfoHelp =
    "usage: voxflow info FILE|WORKSPACE [--json] [--set proc.prop=value ...]\n"
    "       voxflow info FILE [--component C] [--series S] [--json]\n"
    "\n"
    "For a volume file (or a DICOM or TIFF folder): its format and reader, dimensions, voxel\n"
    "type (in the file and as voxflow holds it), spacing, the first voxel's centre and the axes\n"
    "in voxflow's world (RAS for anatomical data, docs/conventions.md section 8), the world\n"
    "bounds, the value range, a histogram summary, the count of NaN/Inf voxels, frames and what\n"
    "the reader noted. For a workspace (.vfw): the same for every source a run reads, and each\n"
    "ESS generator's share of active bricks. --json prints the same as JSON.\n"
    "--component and --series read a file as a VolumeSource with those properties does: a\n"
    "component index, magnitude or colour for files of several components; a DICOM series of a\n"
    "folder (an error lists the series when a folder holds several).\n";

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  if (std::abs(v) < 1e-12) v = 0.0;  // rounding dust of rotations (6e-17), shown as 0
  std::ostringstream o;
  o << std::setprecision(8) << v;
  return o.str();
}

std::string vec3(const glm::dvec3& v, bool json) {
  return (json ? "[" : "(") + number(v.x) + ", " + number(v.y) + ", " + number(v.z) +
         (json ? "]" : ")");
}

// Percentiles of the finite voxels: exact up to 4 M voxels, of an even subsample beyond.
struct ValueSummary {
  double p1 = 0, p50 = 0, p99 = 0;
  double atMinimum = 0;  // share of voxels at the minimum (background)
};

ValueSummary summarise(const Volume& v) {
  constexpr std::size_t kMaxSamples = std::size_t{1} << 22;
  const std::size_t n = v.voxelCount();
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaxSamples - 1) / kMaxSamples);
  std::vector<double> values;
  values.reserve(n / stride + 1);
  std::size_t atMin = 0;
  for (std::size_t i = 0; i < n; i += stride) {
    const double x = v.voxelAsDouble(i);
    if (!std::isfinite(x)) continue;
    values.push_back(x);
    atMin += x == v.dataRange().min ? 1 : 0;
  }
  ValueSummary s;
  if (values.empty()) return s;
  auto percentile = [&](double q) {
    const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
    std::nth_element(values.begin(), values.begin() + k, values.end());
    return values[static_cast<std::size_t>(k)];
  };
  s.p1 = percentile(0.01);
  s.p50 = percentile(0.5);
  s.p99 = percentile(0.99);
  s.atMinimum = static_cast<double>(atMin) / static_cast<double>(values.size());
  return s;
}

// One volume's description, as text lines or as a JSON object.
void describeVolume(const Volume& v, const std::string& name, int frames, bool json,
                    std::ostream& out, const std::string& indent) {
  const SourceDescription& src = v.source();
  const glm::ivec3 d = v.dimensions();
  const glm::dmat4 m = v.modelMatrix();
  const glm::dvec3 s = v.spacing();
  const glm::dmat4 t = v.textureToWorld();
  const glm::dvec3 first(t * glm::dvec4((glm::dvec3(0.5) / glm::dvec3(d)), 1.0));
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 corner(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    const glm::dvec3 w(t * glm::dvec4(corner, 1.0));
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
  const ValueSummary vs = summarise(v);
  const std::string frame =
      src.frame == AnatomicalFrame::None
          ? "none declared: the file's coordinates are kept"
          : std::string("RAS") + (src.frame == AnatomicalFrame::RAS
                                      ? ""
                                      : " (converted from the file's " + toString(src.frame) + ")");
  const std::string stored = src.storedType.empty() ? toString(v.format()) : src.storedType;
  if (json) {
    const std::string i2 = indent + "  ";
    out << indent << "{\n"
        << i2 << "\"name\": " << jsonString(name) << ",\n"
        << i2 << "\"format\": " << jsonString(src.format) << ",\n"
        << i2 << "\"reader\": " << jsonString(src.reader) << ",\n"
        << i2 << "\"dimensions\": [" << d.x << ", " << d.y << ", " << d.z << "],\n"
        << i2 << "\"voxelType\": " << jsonString(toString(v.format())) << ",\n"
        << i2 << "\"storedType\": " << jsonString(stored) << ",\n"
        << i2 << "\"components\": " << src.components << ",\n"
        << i2 << "\"spacing\": " << vec3(s, true) << ",\n"
        << i2 << "\"firstVoxelCentre\": " << vec3(first, true) << ",\n"
        << i2 << "\"axes\": [" << vec3(glm::dvec3(m[0]), true) << ", "
        << vec3(glm::dvec3(m[1]), true) << ", " << vec3(glm::dvec3(m[2]), true) << "],\n"
        << i2 << "\"worldBounds\": [" << vec3(lo, true) << ", " << vec3(hi, true) << "],\n"
        << i2 << "\"fileFrame\": " << jsonString(toString(src.frame)) << ",\n"
        << i2
        << "\"worldFrame\": " << jsonString(src.frame == AnatomicalFrame::None ? "file" : "RAS")
        << ",\n"
        << i2 << "\"dataRange\": [" << number(v.dataRange().min) << ", "
        << number(v.dataRange().max) << "],\n"
        << i2 << "\"valueRange\": [" << number(v.valueRange().min) << ", "
        << number(v.valueRange().max) << "],\n"
        << i2 << "\"percentiles\": {\"1\": " << number(vs.p1) << ", \"50\": " << number(vs.p50)
        << ", \"99\": " << number(vs.p99) << "},\n"
        << i2 << "\"shareAtMinimum\": " << number(vs.atMinimum) << ",\n"
        << i2 << "\"nonFinite\": " << v.nonFiniteCount() << ",\n"
        << i2 << "\"frames\": " << frames << ",\n"
        << i2 << "\"notes\": [";
    for (std::size_t n = 0; n < src.notes.size(); ++n) {
      out << (n ? ", " : "") << jsonString(src.notes[n]);
    }
    out << "]\n" << indent << "}";
    return;
  }
  out << indent << name << "\n";
  auto line = [&](const char* key, const std::string& value) {
    out << indent << "  " << std::left << std::setw(11) << key << value << "\n";
  };
  line("format", (src.format.empty() ? "generated" : src.format) +
                     (src.reader.empty() ? "" : " (reader: " + src.reader + ")"));
  line("voxels", std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z) +
                     " " + toString(v.format()) +
                     (src.format.empty()
                          ? std::string()
                          : " (in the file: " + stored + ", " + std::to_string(src.components) +
                                " component" + (src.components == 1 ? "" : "s") + ")"));
  line("spacing", vec3(s, false));
  line("first", vec3(first, false) + "  (the first voxel's centre in the world)");
  line("axes", "x " + vec3(glm::dvec3(m[0]), false) + "  y " + vec3(glm::dvec3(m[1]), false) +
                   "  z " + vec3(glm::dvec3(m[2]), false));
  line("bounds", "[" + number(lo.x) + ", " + number(hi.x) + "] x [" + number(lo.y) + ", " +
                     number(hi.y) + "] x [" + number(lo.z) + ", " + number(hi.z) + "]");
  line("frame", frame);
  line("values", number(v.dataRange().min) + " .. " + number(v.dataRange().max) +
                     " (transfer function range " + number(v.valueRange().min) + " .. " +
                     number(v.valueRange().max) + ")");
  line("histogram", "1% " + number(vs.p1) + ", median " + number(vs.p50) + ", 99% " +
                        number(vs.p99) + "; " + number(std::round(vs.atMinimum * 1000) / 10) +
                        "% of voxels at the minimum");
  line("non-finite", std::to_string(v.nonFiniteCount()) + " voxels (NaN or Inf)");
  line("frames", std::to_string(frames));
  for (const std::string& note : src.notes) line("note", note);
}

bool isWorkspace(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".vfw" || e == ".yaml" || e == ".yml";
}

// The volume sources and ESS generators of a workspace's run, evaluated as a run would (the
// same errors), without GL.
int infoWorkspace(const Options& o, std::ostream& out, std::ostream& err) {
  auto net = loadWithSets(o);
  Evaluator evaluator(*net);
  std::vector<const Processor*> targets;
  for (Processor* p : checkLikeARun(*net, o.positional[0])) {
    if (dynamic_cast<VolumeSource*>(p) || dynamic_cast<VolumeSequenceSource*>(p) ||
        dynamic_cast<ESSInfoGenerator*>(p)) {
      targets.push_back(p);
    }
  }
  auto ctx = makeEvaluationContext(o.gl, true, out, err);
  evaluator.evaluate(*ctx, targets);
  const bool json = o.flag("--json");
  if (json) out << "{\n  \"workspace\": " << jsonString(o.positional[0]) << ",\n  \"sources\": [\n";
  bool firstSource = true;
  for (const Processor* p : targets) {
    std::shared_ptr<const Volume> v;
    int frames = 1;
    if (const auto* s = dynamic_cast<const VolumeSource*>(p)) {
      v = s->volume.data();
      if (v) frames = v->source().frames;
    } else if (auto* q = dynamic_cast<VolumeSequenceSource*>(const_cast<Processor*>(p))) {
      v = q->volume.data();
      frames = q->frames();
    }
    if (!v) continue;
    if (json) out << (firstSource ? "" : ",\n");
    describeVolume(*v, p->identifier() + " (" + p->info().classIdentifier + ")", frames, json, out,
                   json ? "    " : "");
    firstSource = false;
  }
  if (json) out << "\n  ],\n  \"essGenerators\": [";
  bool firstGenerator = true;
  for (const Processor* p : targets) {
    const auto* g = dynamic_cast<const ESSInfoGenerator*>(p);
    if (!g || !g->brickInfo.data()) continue;
    const ess::BrickInfo& b = *g->brickInfo.data();
    const double share = b.active.empty() ? 0.0
                                          : static_cast<double>(b.activeCount) /
                                                static_cast<double>(b.active.size());
    if (json) {
      out << (firstGenerator ? "\n" : ",\n") << "    {\"name\": " << jsonString(g->identifier())
          << ", \"bricks\": " << b.active.size() << ", \"active\": " << b.activeCount
          << ", \"activeShare\": " << number(share) << "}";
    } else {
      out << g->identifier() << " (ESSInfoGenerator)\n  active     " << b.activeCount << " of "
          << b.active.size() << " bricks (" << number(std::round(share * 1000) / 10)
          << "%) for its transfer function\n";
    }
    firstGenerator = false;
  }
  if (json) out << (firstGenerator ? "" : "\n  ") << "]\n}\n";
  return kOk;
}

}  // namespace

int cmdInfo(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.help) {
    out << kInfoHelp;
    return kOk;
  }
  if (o.positional.size() != 1) throw usage("info needs exactly one FILE or WORKSPACE");
  const fs::path path = o.positional[0];
  if (isWorkspace(path)) return infoWorkspace(o, out, err);
  if (!o.sets.empty()) throw usage("--set applies to a workspace, not to a volume file");
  // A file's reading choices, as a VolumeSource's 'component' and 'series' make them.
  io::ReadOptions options;
  options.component = io::ComponentChoice::parse(o.value("--component"));
  options.series = o.value("--series");
  const auto volume = io::readVolume(path, options);
  describeVolume(*volume, path.string(), volume->source().frames, o.flag("--json"), out, "");
  if (o.flag("--json")) out << "\n";
  return kOk;
}

}  // namespace voxflow::cli
