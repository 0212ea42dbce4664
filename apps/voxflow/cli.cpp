#include "cli.hpp"
#include "cli_internal.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <new>
#include <sstream>

#include "output/image_export.hpp"
#include "register_processors.hpp"
#include "sources/volume_sequence_source.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/registry.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/version.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"
#include "voxflow/lookingglass/calibration.hpp"
#include "voxflow/runtime/session.hpp"

namespace voxflow::cli {

namespace fs = std::filesystem;

namespace {

const char* kMainHelp =
    "usage: voxflow <command> [options]\n"
    "\n"
    "commands:\n"
    "  run WORKSPACE       evaluate a workspace headless and write its exports\n"
    "  describe [TYPE]     list processors with their ports and properties\n"
    "  validate WORKSPACE  check a workspace without rendering\n"
    "  info FILE|WORKSPACE what was read: format, voxels, geometry, values (--json)\n"
    "  save WORKSPACE -o OUT  write WORKSPACE (after --set) in canonical form to OUT\n"
    "  compare A B         image metrics (RMSE, PSNR, max error, failing pixels) and a diff\n"
    "  regress             render the regression cases and compare them with references\n"
    "  bench WORKSPACE     error against run time over sweeps and camera orbits\n"
    "  calibration [FILE]  a Looking Glass calibration (a visual.json or a preset) and the\n"
    "                      values the swizzler derives from it\n"
    "\n"
    "Run 'voxflow <command> --help' for a command's options.\n"
    "\n"
    "global option (any command):\n"
    "  --max-memory SIZE   the most one volume, image or decompressed file may take (512M, 8G;\n"
    "                      default: VOXFLOW_MAX_MEMORY, else 3/4 of the machine's memory)\n"
    "\n"
    "Exit codes: 0 success, 1 bad input, 2 bad command line, 3 no GL backend or GL failure,\n"
    "4 output not writable, 5 images differ beyond the tolerance, 6 more memory needed than\n"
    "the budget.\n";

const char* kRunHelp =
    "usage: voxflow run WORKSPACE [-o OUT] [--set proc.prop=value ...] [--gl auto|egl|osmesa]\n"
    "                   [--frames A:B] [--quiet]\n"
    "\n"
    "Evaluates WORKSPACE headless: runs only the processors that feed an export, writes the\n"
    "exports and prints each processor's wall and GPU time.\n"
    "\n"
    "  -o, --output OUT   output file of the workspace's single ImageExport; with several\n"
    "                     exports, a folder that receives each export's file name\n"
    "  --set P.PROP=VAL   set a property before running (VAL in YAML syntax, e.g.\n"
    "                     --set raycaster.samplingRate=4 --set eep.imageSize=[256,256]);\n"
    "                     relative file paths are relative to the current folder\n"
    "  --gl BACKEND       auto (EGL, else OSMesa; default), egl or osmesa\n"
    "  --frames A:B       render frames A to B (0-based, inclusive) of every\n"
    "                     VolumeSequenceSource; each export writes NAME_NNNN.EXT per frame\n"
    "  -q, --quiet        print nothing but errors\n";

const char* kDescribeHelp =
    "usage: voxflow describe [TYPE] [--markdown-dir DIR]\n"
    "\n"
    "Prints every processor type (or TYPE) with its ports and its properties: type, default,\n"
    "valid range or options, invalidation level and help.\n"
    "\n"
    "  --markdown-dir DIR  write one Markdown page per processor and an index (README.md) to DIR\n";

const char* kCalibrationHelp =
    "usage: voxflow calibration [visual.json | --preset ID] [--json] | --list\n"
    "\n"
    "Reads a Looking Glass calibration (a panel's visual.json, or a built-in preset) and prints\n"
    "it with the values the LookingGlassSwizzler derives from it (pitchU, tiltU, subp, centerU,\n"
    "sub-pixel order, display aspect) and, for presets, the standard quilt. --json prints the\n"
    "same as JSON; --list lists the presets.\n";

const char* kValidateHelp =
    "usage: voxflow validate WORKSPACE [--set proc.prop=value ...]\n"
    "\n"
    "Loads WORKSPACE and checks it without rendering: processor types, properties and values,\n"
    "connections, required inports, input files present and output folders writable. Prints\n"
    "the processors a run would execute.\n";

const char* kSaveHelp =
    "usage: voxflow save WORKSPACE -o OUT [--set proc.prop=value ...]\n"
    "\n"
    "Loads WORKSPACE, applies the --set assignments and writes the result to OUT in canonical\n"
    "form: non-default values only, shortest exact numbers, file paths relative to OUT's folder.\n"
    "OUT may be WORKSPACE itself.\n";

int exitCodeFor(ErrorKind k) {
  switch (k) {
    case ErrorKind::Input:
      return kInputError;
    case ErrorKind::Usage:
      return kUsageError;
    case ErrorKind::Backend:
      return kBackendError;
    case ErrorKind::Output:
      return kOutputError;
    case ErrorKind::Resource:
      return kResourceError;
  }
  return kInputError;
}

}  // namespace

Options parse(const std::vector<std::string>& args, std::size_t first, unsigned allowed,
              const std::vector<std::string>& valueOptions, const std::vector<std::string>& flags) {
  Options o;
  for (std::size_t i = first; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const char* name) -> std::string {
      const auto eq = a.find('=');
      if (a.rfind("--", 0) == 0 && eq != std::string::npos) return a.substr(eq + 1);
      if (i + 1 >= args.size()) throw usage(std::string(name) + " needs a value");
      return args[++i];
    };
    auto is = [&](const std::string& name) { return a == name || a.rfind(name + "=", 0) == 0; };
    if (a == "-h" || a == "--help") {
      o.help = true;
    } else if ((allowed & kSet) && is("--set")) {
      o.sets.push_back(value("--set"));
    } else if ((allowed & kOutput) && (a == "-o" || is("--output"))) {
      o.output = value("--output");
    } else if ((allowed & kBackend) && is("--gl")) {
      o.gl = value("--gl");
    } else if ((allowed & kQuiet) && (a == "-q" || a == "--quiet")) {
      o.quiet = true;
    } else if ((allowed & kMarkdown) && is("--markdown-dir")) {
      o.markdownDir = value("--markdown-dir");
    } else if (auto v = std::find_if(valueOptions.begin(), valueOptions.end(), is);
               v != valueOptions.end()) {
      o.values[*v].push_back(value(v->c_str()));
    } else if (std::find(flags.begin(), flags.end(), a) != flags.end()) {
      o.flags.insert(a);
    } else if (!a.empty() && a[0] == '-') {
      throw usage("unknown option '" + a + "'");
    } else {
      o.positional.push_back(a);
    }
  }
  return o;
}

std::vector<ImageExport*> exports(Network& net) {
  std::vector<ImageExport*> out;
  for (const auto& p : net.processors()) {
    if (auto* e = dynamic_cast<ImageExport*>(p.get())) out.push_back(e);
  }
  return out;
}

std::unique_ptr<Network> loadWithSets(const Options& o) {
  if (o.positional.size() != 1) throw usage("expected exactly one WORKSPACE argument");
  auto net = loadWorkspace(o.positional[0]);
  for (const std::string& s : o.sets) applyPropertyAssignment(*net, s);
  return net;
}

void applyOutput(Network& net, const std::string& output) {
  if (output.empty()) return;
  auto ex = exports(net);
  if (ex.empty()) throw usage("-o given but the workspace has no ImageExport");
  if (ex.size() == 1) {
    applyPropertyAssignment(net, ex[0]->identifier() + ".file=\"" + output + "\"");
    return;
  }
  for (ImageExport* e : ex) {
    const std::string name = fs::path(e->file.get()).filename().string();
    applyPropertyAssignment(
        net, e->identifier() + ".file=\"" + (fs::path(output) / name).string() + "\"");
  }
}

namespace {
// Every output file of `processors` can be written (its folder exists and takes files): found
// before any work, not after a long render.
void checkOutputsWritable(const std::vector<Processor*>& processors) {
  for (Processor* p : processors) {
    for (Property* prop : p->properties()) {
      auto* fp = dynamic_cast<FilePathProperty*>(prop);
      if (!fp || fp->get().empty() || fp->mode() != FilePathProperty::Mode::Output) continue;
      try {
        checkWritable(fp->path());
      } catch (const Error& e) {
        throw e.nestedIn(fp->errorContext());
      }
    }
  }
}

}  // namespace

std::vector<Processor*> checkLikeARun(Network& net, const std::string& workspace) {
  Evaluator evaluator(net);
  const auto schedule = evaluator.schedule();
  if (schedule.empty())
    throw Error("the workspace has no export, so a run would do nothing",
                ErrorContext{workspace, 0, {}, {}});
  for (Processor* p : schedule) {
    ErrorContext where;
    where.processor = p->identifier();
    p->checkStatically();
    for (Inport* in : p->inports()) {
      if (!in->isOptional() && !in->isConnected()) {
        throw Error(
            "inport '" + in->identifier() + "' (" + in->dataTypeName() + ") is not connected",
            where);
      }
    }
  }
  checkOutputsWritable(schedule);
  return schedule;
}

namespace {
std::function<void(EvaluationContext&)>& contextHook() {
  static std::function<void(EvaluationContext&)> hook;
  return hook;
}
std::function<bool(int)>& frameFilter() {
  static std::function<bool(int)> filter;
  return filter;
}
}  // namespace

namespace {
bool& writesResultsFlag() {
  static bool writes = true;
  return writes;
}
std::function<void(const std::string&)>& benchHook() {
  static std::function<void(const std::string&)> hook;
  return hook;
}
}  // namespace

void setWritesResults(bool writes) {
  writesResultsFlag() = writes;
}
bool writesResults() {
  return writesResultsFlag();
}
void setBenchResultsHook(std::function<void(const std::string& dir)> hook) {
  benchHook() = std::move(hook);
}
const std::function<void(const std::string& dir)>& benchResultsHook() {
  return benchHook();
}

void setContextHook(std::function<void(EvaluationContext&)> hook) {
  contextHook() = std::move(hook);
}

void setFrameFilter(std::function<bool(int frame)> filter) {
  frameFilter() = std::move(filter);
}

std::unique_ptr<EvaluationContext> makeEvaluationContext(const std::string& backendName, bool quiet,
                                                         std::ostream& out, std::ostream& err) {
  SessionOptions options;
  options.backend = backendName;
  if (!quiet) {
    options.onGlContext = [&out](const std::string& gl) { out << "GL: " << gl << "\n"; };
    options.log = [&err](const std::string& m) { err << "voxflow: " << m << "\n"; };
  }
  auto ctx = voxflow::makeEvaluationContext(std::move(options));
  if (contextHook()) contextHook()(*ctx);
  return ctx;
}

Evaluator::GpuTimerFactory gpuTimers(EvaluationContext& ctx) {
  return [&ctx](const Processor& p) -> std::unique_ptr<GpuTimer> {
    if (!p.info().usesGpu) return nullptr;
    auto& glc = ctx.get<gl::Context>();
    glc.makeCurrent();
    // OSMesa's llvmpipe timestamps are not meaningful: report wall time only there.
    return std::make_unique<gl::TimerQuery>(glc.backend() != gl::Backend::OSMesa);
  };
}

double parseFraction(const std::string& text, const std::string& what) {
  try {
    std::size_t used = 0;
    const auto slash = text.find('/');
    double v;
    if (slash == std::string::npos) {
      v = std::stod(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
    } else {
      const double num = std::stod(text.substr(0, slash), &used);
      if (used != slash) throw std::invalid_argument(text);
      const std::string den = text.substr(slash + 1);
      v = num / std::stod(den, &used);
      if (used != den.size()) throw std::invalid_argument(text);
    }
    if (!(v >= 0.0) || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw usage(what + " must be a non-negative number or fraction like 1/255, got '" + text + "'");
  }
}

namespace {

// The processors of `schedule` that read input files (a VolumeSource in file mode, a
// VolumeSequenceSource, a QuiltSource): validate reads them, so that what a run would reject
// it rejects with the same message.
std::vector<const Processor*> fileReaders(const std::vector<Processor*>& schedule) {
  std::vector<const Processor*> readers;
  for (Processor* p : schedule) {
    if (!p->inports().empty() || p->info().usesGpu) continue;
    if (auto* v = dynamic_cast<VolumeSource*>(p);
        v && v->effectiveMode() != VolumeSource::Mode::File) {
      continue;
    }
    for (Property* prop : p->properties()) {
      auto* fp = dynamic_cast<FilePathProperty*>(prop);
      if (fp && !fp->get().empty() && fp->mode() == FilePathProperty::Mode::Input) {
        readers.push_back(p);
        break;
      }
    }
  }
  return readers;
}

void printTimes(const EvaluationRecord& rec, std::ostream& out) {
  out << std::left << std::setw(18) << "processor" << std::setw(26) << "type" << std::setw(5)
      << "ran" << std::right << std::setw(11) << "wall ms" << std::setw(11) << "gpu ms"
      << "\n";
  for (const ProcessorRecord& r : rec.processors) {
    out << std::left << std::setw(18) << r.identifier << std::setw(26) << r.classIdentifier
        << std::setw(5) << (r.ran ? "yes" : "no") << std::right << std::fixed
        << std::setprecision(2) << std::setw(11) << r.wallMs;
    if (r.gpuMs >= 0.0) {
      out << std::setw(11) << r.gpuMs;
    } else {
      out << std::setw(11) << "-";
    }
    out << "\n";
  }
  out << std::left << std::setw(49) << "total" << std::right << std::setw(11) << rec.wallMs << "\n";
}

int cmdRun(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.help) {
    out << kRunHelp;
    return kOk;
  }
  auto ctx = makeEvaluationContext(o.gl, o.quiet, out, err);  // checks --gl first
  auto net = loadWithSets(o);
  applyOutput(*net, o.output);
  Evaluator evaluator(*net);
  checkOutputsWritable(evaluator.schedule());
  evaluator.setGpuTimerFactory(gpuTimers(*ctx));
  // A status line on a terminal (rewritten in place, cleared at the end), nothing otherwise.
  const bool terminal = !o.quiet && ::isatty(STDERR_FILENO);
  auto status = std::make_shared<std::string>();  // "frame 3 of 10: "
  if (terminal) {
    ctx->progress = [&err, status](const std::string& what) {
      err << "\r\033[K" << *status << what << std::flush;
    };
  }
  auto endStatus = [&] {
    if (terminal) err << "\r\033[K" << std::flush;
  };
  if (!o.values.count("--frames")) {
    const EvaluationRecord rec = evaluator.evaluate(*ctx);
    endStatus();
    if (!o.quiet) printTimes(rec, out);
    return kOk;
  }
  // A sequence: every VolumeSequenceSource steps through frames A to B; each export writes
  // name_NNNN.ext (the frame number, four digits or more).
  const std::string range = o.value("--frames", "");
  const std::size_t colon = range.find(':');
  int first = 0, last = -1;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    first = std::stoi(range.substr(0, colon));
    last = std::stoi(range.substr(colon + 1));
  } catch (const std::exception&) {
    throw usage("--frames needs A:B (first and last frame, 0-based, inclusive), got '" + range +
                "'");
  }
  if (first < 0 || last < first) throw usage("--frames A:B needs 0 <= A <= B, got " + range);
  std::vector<VolumeSequenceSource*> sources;
  for (const auto& p : net->processors()) {
    if (auto* s = dynamic_cast<VolumeSequenceSource*>(p.get())) sources.push_back(s);
  }
  if (sources.empty()) throw usage("--frames given but the workspace has no VolumeSequenceSource");
  for (VolumeSequenceSource* s : sources) {
    if (last >= s->frames()) {
      throw Error("--frames " + range + " asks for frame " + std::to_string(last) + " but '" +
                      s->identifier() + "' has " + std::to_string(s->frames()) + " frames",
                  s->frame.errorContext());
    }
  }
  std::vector<std::pair<ImageExport*, fs::path>> outputs;
  for (ImageExport* e : exports(*net)) outputs.emplace_back(e, e->file.path());
  for (int f = first; f <= last; ++f) {
    if (frameFilter() && !frameFilter()(f)) continue;  // another rank's frame (voxflow-mpi)
    for (VolumeSequenceSource* s : sources) s->frame.set(f);
    char number[32];
    std::snprintf(number, sizeof number, "_%04d", f);
    for (auto& [e, base] : outputs) {
      e->file.set((base.parent_path() / (base.stem().string() + number + base.extension().string()))
                      .string());
    }
    *status = "frame " + std::to_string(f) + " (" + std::to_string(f - first + 1) + " of " +
              std::to_string(last - first + 1) + "): ";
    const EvaluationRecord rec = evaluator.evaluate(*ctx);
    endStatus();
    if (!o.quiet) {
      out << "frame " << f << " (" << (f - first + 1) << " of " << (last - first + 1) << ")\n";
      printTimes(rec, out);
    }
  }
  return kOk;
}

int cmdCalibration(const Options& o, std::ostream& out) {
  namespace lg = lookingglass;
  if (o.help) {
    out << kCalibrationHelp;
    return kOk;
  }
  if (o.flag("--list")) {
    for (const lg::DevicePreset& p : lg::devicePresets()) {
      out << std::left << std::setw(10) << p.id << p.name << ": " << p.calibration.screenW << "x"
          << p.calibration.screenH << ", quilt " << p.quilt.cols << "x" << p.quilt.rows << " at "
          << p.quilt.width << "x" << p.quilt.height << "\n";
    }
    return kOk;
  }
  const std::string preset = o.value("--preset");
  if (preset.empty() == o.positional.empty()) {
    throw usage("calibration needs a visual.json or --preset ID (not both)");
  }
  const lg::DevicePreset* dp = preset.empty() ? nullptr : &lg::devicePreset(preset);
  const lg::Calibration c =
      dp ? dp->calibration : lg::readCalibration(fs::path(o.positional.front()));
  const lg::DerivedUniforms u = lg::deriveUniforms(c);
  std::ostringstream d;
  d << std::setprecision(10);
  if (o.flag("--json")) {
    d << "{\n  \"calibration\": " << lg::calibrationJson(c)
      << ",\n  \"derived\": {\"pitchU\": " << u.pitchU << ", \"tiltU\": " << u.tiltU
      << ", \"subp\": " << u.subp << ", \"centerU\": " << u.centerU << ", \"ri\": " << u.ri
      << ", \"bi\": " << u.bi << ", \"displayAspect\": " << u.displayAspect << "}";
    if (dp) {
      d << ",\n  \"quilt\": {\"width\": " << dp->quilt.width << ", \"height\": " << dp->quilt.height
        << ", \"cols\": " << dp->quilt.cols << ", \"rows\": " << dp->quilt.rows
        << ", \"aspect\": " << dp->quilt.aspect << ", \"fovY\": " << dp->fovY << "}";
    }
    d << "\n}\n";
    out << d.str();
    return kOk;
  }
  d << (dp ? dp->name + " (preset '" + dp->id + "', nominal values)" : o.positional.front())
    << "\n  serial " << (c.serial.empty() ? "-" : c.serial) << ", screen " << c.screenW << " x "
    << c.screenH << " at " << c.dpi << " DPI\n  pitch " << c.pitch << ", slope " << c.slope
    << ", center " << c.center << ", view cone " << c.viewCone << " degrees\n  invView "
    << c.invView << ", flipImageX " << c.flipImageX << ", flipImageY " << c.flipImageY
    << ", flipSubp " << c.flipSubp << ", CellPatternMode " << c.cellPatternMode << " ("
    << c.subpixelCells.size() << " sub-pixel cells)\n"
    << "derived:\n  pitchU " << u.pitchU << "\n  tiltU " << u.tiltU << "\n  subp " << u.subp
    << "\n  centerU " << u.centerU << "\n  sub-pixel order " << (u.ri == 0 ? "RGB" : "BGR")
    << " (ri " << u.ri << ", bi " << u.bi << ")\n  display aspect " << u.displayAspect << "\n";
  if (dp) {
    const glm::ivec2 t = dp->quilt.tileSize();
    d << "quilt: " << dp->quilt.cols << " x " << dp->quilt.rows << " views at " << dp->quilt.width
      << " x " << dp->quilt.height << " (tiles " << t.x << " x " << t.y << ", aspect "
      << dp->quilt.aspect << ", file suffix "
      << lg::quiltSuffix(dp->quilt.cols, dp->quilt.rows, dp->quilt.aspect)
      << "), vertical field of view " << dp->fovY << " degrees\n";
  }
  out << d.str();
  return kOk;
}

int cmdValidate(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.help) {
    out << kValidateHelp;
    return kOk;
  }
  auto net = loadWithSets(o);
  const std::vector<Processor*> schedule = checkLikeARun(*net, o.positional[0]);
  // Read the input files as a run would.
  Evaluator evaluator(*net);
  auto ctx = makeEvaluationContext("auto", true, out, err);
  const auto readers = fileReaders(schedule);
  evaluator.evaluate(*ctx, readers);
  out << o.positional[0] << ": ok (" << net->processors().size() << " processors, "
      << net->connections().size() << " connections, " << net->links().size() << " links; "
      << readers.size() << " input file" << (readers.size() == 1 ? "" : "s")
      << " read); a run executes:";
  for (Processor* p : schedule) out << " " << p->identifier();
  out << "\n";
  return kOk;
}

int cmdSave(const Options& o, std::ostream& out) {
  if (o.help) {
    out << kSaveHelp;
    return kOk;
  }
  if (o.output.empty()) throw usage("save needs -o OUT");
  auto net = loadWithSets(o);
  saveWorkspace(*net, o.output);
  out << "wrote " << o.output << "\n";
  return kOk;
}

int cmdDescribe(const Options& o, std::ostream& out) {
  if (o.help) {
    out << kDescribeHelp;
    return kOk;
  }
  std::vector<std::string> types;
  if (o.positional.size() > 1) throw usage("describe takes at most one TYPE");
  if (o.positional.size() == 1) {
    if (!ProcessorRegistry::instance().contains(o.positional[0])) {
      ProcessorRegistry::instance().create(o.positional[0]);  // throws with the known types
    }
    types.push_back(o.positional[0]);
  } else {
    for (const auto& info : ProcessorRegistry::instance().list())
      types.push_back(info.classIdentifier);
  }
  if (!o.markdownDir.empty()) {
    fs::create_directories(o.markdownDir);
    for (const auto& t : types) {
      writeFileAtomically(fs::path(o.markdownDir) / (snakeCase(t) + ".md"), describeMarkdown(t));
    }
    writeFileAtomically(fs::path(o.markdownDir) / "README.md", describeMarkdownIndex());
    out << "wrote " << types.size() << " processor pages to " << o.markdownDir << "\n";
    return kOk;
  }
  for (std::size_t i = 0; i < types.size(); ++i) out << (i ? "\n" : "") << describeText(types[i]);
  return kOk;
}

}  // namespace

// Takes the global --max-memory SIZE (any command, anywhere after it) out of `args`.
std::vector<std::string> takeGlobalOptions(const std::vector<std::string>& in) {
  std::vector<std::string> args;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::string& a = in[i];
    if (a == "--max-memory" || a.rfind("--max-memory=", 0) == 0) {
      std::string value;
      if (a == "--max-memory") {
        if (i + 1 >= in.size()) throw usage("--max-memory needs a value (e.g. 8G)");
        value = in[++i];
      } else {
        value = a.substr(std::string("--max-memory=").size());
      }
      setMemoryBudget(parseByteSize(value));
      continue;
    }
    args.push_back(a);
  }
  return args;
}

int run(const std::vector<std::string>& allArgs, std::ostream& out, std::ostream& err) {
  registerBuiltinProcessors();
  try {
    const std::vector<std::string> args = takeGlobalOptions(allArgs);
    memoryBudget();  // a bad VOXFLOW_MAX_MEMORY is a usage error before any work
    if (args.empty()) {
      err << kMainHelp;
      return kUsageError;
    }
    const std::string& cmd = args[0];
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
      out << kMainHelp;
      return kOk;
    }
    if (cmd == "--version") {
      out << "voxflow " << VOXFLOW_VERSION << " (workspace format " << kWorkspaceFormatVersion
          << ")\n";
      return kOk;
    }
    if (cmd == "run") {
      return cmdRun(parse(args, 1, kSet | kOutput | kBackend | kQuiet, {"--frames"}), out, err);
    }
    if (cmd == "validate") return cmdValidate(parse(args, 1, kSet), out, err);
    if (cmd == "info") {
      return cmdInfo(parse(args, 1, kSet, {"--component", "--series"}, {"--json"}), out, err);
    }
    if (cmd == "describe") return cmdDescribe(parse(args, 1, kMarkdown), out);
    if (cmd == "save") return cmdSave(parse(args, 1, kSet | kOutput), out);
    if (cmd == "compare") {
      return cmdCompare(
          parse(args, 1, 0, {"--threshold", "--max-fail-fraction", "--diff", "--amplify"}), out,
          err);
    }
    if (cmd == "bench") {
      return cmdBench(parse(args, 1, kSet | kOutput | kBackend | kQuiet,
                            {"--sweep", "--orbit", "--frames", "--rounds", "--reference-rate",
                             "--reference-tolerance", "--reference-max-rate", "--baseline"},
                            {"--no-reference", "--warm-up-once", "--write-reference", "--peak"}),
                      out, err);
    }
    if (cmd == "regress") {
      return cmdRegress(parse(args, 1, kOutput | kBackend | kQuiet, {"--config"}, {"--update"}),
                        out, err);
    }
    if (cmd == "calibration") {
      return cmdCalibration(parse(args, 1, 0, {"--preset"}, {"--json", "--list"}), out);
    }
    throw usage("unknown command '" + cmd +
                "' (commands: run, describe, validate, info, save, compare, regress, bench, "
                "calibration)");
  } catch (const Error& e) {
    err << "voxflow: error: " << e.what() << "\n";
    if (e.kind() == ErrorKind::Usage) err << "(see 'voxflow --help')\n";
    return exitCodeFor(e.kind());
  } catch (const std::bad_alloc&) {
    err << "voxflow: error: out of memory (the memory budget is " << formatBytes(memoryBudget())
        << "; lower it with --max-memory to fail early with the size asked)\n";
    return kResourceError;
  } catch (const std::exception& e) {
    err << "voxflow: error: " << e.what() << "\n";
    return kInputError;
  }
}

}  // namespace voxflow::cli
