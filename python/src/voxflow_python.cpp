// voxflow's Python extension `voxflow._voxflow` (nanobind): the C++ runtime (voxflow::Session)
// under the pure-Python package in python/voxflow (docs/python.md). This layer converts between
// numpy and voxflow's types, releases the GIL while voxflow works, and turns voxflow::Error
// into the package's exceptions; the Python layer builds the user-facing API on it.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>

#include "lookingglass/quilt_source.hpp"
#include "output/image_export.hpp"
#include "sources/volume_source.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/registry.hpp"
#include "voxflow/core/version.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/io/stored_voxels.hpp"
#include "voxflow/io/world_frame.hpp"
#include "voxflow/lookingglass/calibration.hpp"
#include "voxflow/runtime/session.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace voxflow::python {
namespace {

// --- exceptions -----------------------------------------------------------------------------

// The package's exception classes (voxflow.Error and one per ErrorKind), made at import.
struct Exceptions {
  PyObject* base = nullptr;
  PyObject* input = nullptr;
  PyObject* usage = nullptr;
  PyObject* backend = nullptr;
  PyObject* output = nullptr;
  PyObject* resource = nullptr;
};
Exceptions& exceptions() {
  static Exceptions e;
  return e;
}

PyObject* makeException(nb::module_& m, const char* name, PyObject* base, PyObject* builtin,
                        const char* doc) {
  PyObject* bases = builtin ? PyTuple_Pack(2, base, builtin) : PyTuple_Pack(1, base);
  const std::string qualified = std::string("voxflow.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases, nullptr);
  Py_DECREF(bases);
  if (!cls) throw nb::python_error();
  m.attr(name) = nb::handle(cls);
  return cls;
}

PyObject* exceptionFor(ErrorKind kind) {
  const Exceptions& e = exceptions();
  switch (kind) {
    case ErrorKind::Input:
      return e.input;
    case ErrorKind::Usage:
      return e.usage;
    case ErrorKind::Backend:
      return e.backend;
    case ErrorKind::Output:
      return e.output;
    case ErrorKind::Resource:
      return e.resource;
  }
  return e.base;
}

// --- the session ----------------------------------------------------------------------------

// One Session per process: one GL context, made on first use with the chosen backend. GL work
// is serialised (the context is current on one thread at a time); the GIL is released meanwhile.
struct Engine {
  std::mutex mutex;
  std::string backend = "auto";
  std::unique_ptr<Session> session;
  bool contextMade = false;

  Session& get() {
    if (!session) {
      SessionOptions options;
      options.backend = backend;
      options.onGlContext = [this](const std::string&) { contextMade = true; };
      session = std::make_unique<Session>(std::move(options));
    }
    return *session;
  }
};
Engine& engine() {
  // Never destroyed: networks that Python still holds at exit may own GL objects of its context.
  static auto* e = new Engine;
  return *e;
}

// Makes the GL context current on this thread for a scope, and releases it at the end: Python
// may call from any thread, and EGL refuses a context that is current on another.
struct CurrentContext {
  Engine& engine;
  explicit CurrentContext(Engine& e) : engine(e) {
    if (engine.contextMade) engine.session->context().get<gl::Context>().makeCurrent();
  }
  ~CurrentContext() {
    if (engine.contextMade) engine.session->context().get<gl::Context>().releaseCurrent();
  }
  CurrentContext(const CurrentContext&) = delete;
  CurrentContext& operator=(const CurrentContext&) = delete;
};

// Runs `work` with the GIL released and the GL context current on this thread.
template <class Work>
auto withEngine(Work&& work) {
  nb::gil_scoped_release release;
  Engine& e = engine();
  std::lock_guard lock(e.mutex);
  Session& session = e.get();
  CurrentContext current(e);
  return work(session);
}

// --- networks -------------------------------------------------------------------------------

struct Workspace;
void releaseNetwork(std::unique_ptr<Network>& network);

struct Workspace {
  std::unique_ptr<Network> network;
  Workspace() = default;
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;
  ~Workspace() { releaseNetwork(network); }
};

// A network's GL objects go with the context current and no render running beside.
void releaseNetwork(std::unique_ptr<Network>& network) {
  if (!network) return;
  const bool holdsGil = Py_IsInitialized() && PyGILState_Check();
  std::optional<nb::gil_scoped_release> release;
  if (holdsGil) release.emplace();
  Engine& e = engine();
  std::lock_guard lock(e.mutex);
  CurrentContext current(e);
  network.reset();
}

Processor& processorOf(Workspace& ws, const std::string& id) {
  return ws.network->get(id);
}

nb::object yamlToPython(const YAML::Node& node, bool scalarsAreStrings) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return nb::none();
    case YAML::NodeType::Sequence: {
      nb::list list;
      for (const auto& item : node) list.append(yamlToPython(item, scalarsAreStrings));
      return list;
    }
    case YAML::NodeType::Map: {
      nb::dict dict;
      for (const auto& item : node) {
        dict[nb::str(item.first.as<std::string>().c_str())] =
            yamlToPython(item.second, scalarsAreStrings);
      }
      return dict;
    }
    case YAML::NodeType::Scalar:
      break;
  }
  const std::string s = node.Scalar();
  if (scalarsAreStrings || node.Tag() == "!") return nb::str(s.c_str());
  if (s == "true") return nb::bool_(true);
  if (s == "false") return nb::bool_(false);
  char* end = nullptr;
  const long long i = std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && end && *end == '\0') return nb::int_(i);
  const double d = std::strtod(s.c_str(), &end);
  if (!s.empty() && end && *end == '\0') return nb::float_(d);
  if (s == ".nan") return nb::float_(std::nan(""));
  if (s == ".inf") return nb::float_(INFINITY);
  if (s == "-.inf") return nb::float_(-INFINITY);
  return nb::str(s.c_str());
}

bool holdsText(const Property& p) {
  const std::string t = p.typeName();
  return t == "string" || t == "file path" || t == "option";
}

nb::dict describeProperty(const Property& p, bool withValue) {
  nb::dict d;
  d["name"] = p.identifier();
  d["display_name"] = p.displayName();
  d["type"] = p.typeName();
  d["description"] = p.help();
  d["constraints"] = p.constraints();
  d["default"] = yamlToPython(p.defaultYaml(), holdsText(p));
  if (withValue) d["value"] = yamlToPython(p.toYaml(), holdsText(p));
  return d;
}

nb::list describePorts(const auto& ports) {
  nb::list list;
  for (const auto* port : ports) {
    nb::dict d;
    d["name"] = port->identifier();
    d["type"] = port->dataTypeName();
    d["description"] = port->help();
    list.append(d);
  }
  return list;
}

nb::list registryDescription() {
  nb::list list;
  {
    nb::gil_scoped_release release;
    engine().get();  // registers the processors
  }
  for (const ProcessorInfo& info : ProcessorRegistry::instance().list()) {
    auto p = ProcessorRegistry::instance().create(info.classIdentifier);
    nb::dict d;
    d["type"] = info.classIdentifier;
    d["name"] = info.displayName;
    d["category"] = info.category;
    d["description"] = info.description;
    d["uses_gpu"] = info.usesGpu;
    nb::list props;
    for (const Property* prop : p->properties()) props.append(describeProperty(*prop, false));
    d["properties"] = props;
    d["inports"] = describePorts(p->inports());
    d["outports"] = describePorts(p->outports());
    list.append(d);
  }
  return list;
}

// --- images ---------------------------------------------------------------------------------

// H x W x 4, top row first (numpy's and image files' order; voxflow's is bottom-up). uint8:
// straight alpha, as a PNG holds it; float32: linear premultiplied RGBA, as an EXR holds it.
nb::object imageToArray(const Image& image, bool asFloat) {
  const auto w = static_cast<std::size_t>(image.size().x);
  const auto h = static_cast<std::size_t>(image.size().y);
  // A rendered image's pixels may still be on the GPU: fetch them with the context current.
  const std::vector<float>* color = withEngine([&](Session&) { return &image.color(); });
  const std::size_t row = w * 4;
  if (asFloat) {
    auto* out = new std::vector<float>(w * h * 4);
    for (std::size_t y = 0; y < h; ++y) {
      std::memcpy(out->data() + y * row, color->data() + (h - 1 - y) * row, row * sizeof(float));
    }
    nb::capsule owner(out, [](void* p) noexcept { delete static_cast<std::vector<float>*>(p); });
    return nb::cast(nb::ndarray<nb::numpy, float, nb::ndim<3>>(out->data(), {h, w, 4}, owner));
  }
  auto* out = new std::vector<std::uint8_t>(w * h * 4);
  auto byte = [](float v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
  };
  for (std::size_t y = 0; y < h; ++y) {
    const float* src = color->data() + (h - 1 - y) * row;
    std::uint8_t* dst = out->data() + y * row;
    for (std::size_t x = 0; x < w; ++x) {
      const float a = src[4 * x + 3];
      const float unpremultiply = a > 0.0f ? 1.0f / a : 0.0f;
      for (int c = 0; c < 3; ++c) dst[4 * x + c] = byte(src[4 * x + c] * unpremultiply);
      dst[4 * x + 3] = byte(a);
    }
  }
  nb::capsule owner(out,
                    [](void* p) noexcept { delete static_cast<std::vector<std::uint8_t>*>(p); });
  return nb::cast(nb::ndarray<nb::numpy, std::uint8_t, nb::ndim<3>>(out->data(), {h, w, 4}, owner));
}

// An H x W x 4 array (uint8 straight alpha, or float32 premultiplied), top row first.
std::shared_ptr<Image> arrayToImage(nb::ndarray<nb::ro, nb::device::cpu> a) {
  if (a.ndim() != 3 || a.shape(2) != 4) {
    throw nb::value_error("an image must be an H x W x 4 (RGBA) array");
  }
  const bool isByte = a.dtype() == nb::dtype<std::uint8_t>();
  if (!isByte && a.dtype() != nb::dtype<float>()) {
    throw nb::type_error(
        "an image must be uint8 (straight alpha, as a PNG) or float32 "
        "(premultiplied, as an EXR)");
  }
  const auto h = a.shape(0), w = a.shape(1);
  if (w == 0 || h == 0 || w > 65536 || h > 65536) {
    throw nb::value_error("an image must be 1 to 65536 pixels wide and high");
  }
  std::vector<float> rgba(w * h * 4);
  for (std::size_t y = 0; y < h; ++y) {
    for (std::size_t x = 0; x < w; ++x) {
      float px[4];
      for (std::size_t c = 0; c < 4; ++c) {
        const auto offset = static_cast<std::int64_t>(y) * a.stride(0) +
                            static_cast<std::int64_t>(x) * a.stride(1) +
                            static_cast<std::int64_t>(c) * a.stride(2);
        px[c] = isByte ? static_cast<const std::uint8_t*>(a.data())[offset] / 255.0f
                       : static_cast<const float*>(a.data())[offset];
      }
      if (isByte) {
        for (int c = 0; c < 3; ++c) px[c] *= px[3];
      }
      std::memcpy(&rgba[((h - 1 - y) * w + x) * 4], px, sizeof px);
    }
  }
  auto image = std::make_shared<Image>(glm::ivec2(static_cast<int>(w), static_cast<int>(h)),
                                       isByte ? PixelFormat::RGBA8 : PixelFormat::RGBA32F);
  image->setColor(std::move(rgba));
  return image;
}

// --- volumes --------------------------------------------------------------------------------

// Keeps a numpy array alive for as long as a volume borrows its voxels; the last reference may
// go on any thread, so it takes the GIL to let go.
struct ArrayKeeper {
  PyObject* array;
  explicit ArrayKeeper(nb::handle h) : array(h.ptr()) { Py_INCREF(array); }
  ~ArrayKeeper() {
    if (!Py_IsInitialized()) return;
    nb::gil_scoped_acquire acquire;
    Py_DECREF(array);
  }
};

VoxelFormat voxelFormatOf(const nb::dlpack::dtype& t) {
  if (t == nb::dtype<std::uint8_t>()) return VoxelFormat::U8;
  if (t == nb::dtype<std::uint16_t>()) return VoxelFormat::U16;
  if (t == nb::dtype<std::int16_t>()) return VoxelFormat::I16;
  if (t == nb::dtype<float>()) return VoxelFormat::F32;
  throw nb::type_error(
      "voxflow renders uint8, uint16, int16 or float32 voxels; convert the array first, for "
      "example volume.astype(numpy.float32)");
}

// The stored type of an array of several components, which is converted as a file's would be.
std::optional<io::StoredType> storedTypeOf(const nb::dlpack::dtype& t) {
  if (t == nb::dtype<std::uint8_t>()) return io::StoredType::U8;
  if (t == nb::dtype<std::int8_t>()) return io::StoredType::I8;
  if (t == nb::dtype<std::uint16_t>()) return io::StoredType::U16;
  if (t == nb::dtype<std::int16_t>()) return io::StoredType::I16;
  if (t == nb::dtype<std::uint32_t>()) return io::StoredType::U32;
  if (t == nb::dtype<std::int32_t>()) return io::StoredType::I32;
  if (t == nb::dtype<std::uint64_t>()) return io::StoredType::U64;
  if (t == nb::dtype<std::int64_t>()) return io::StoredType::I64;
  if (t == nb::dtype<float>()) return io::StoredType::F32;
  if (t == nb::dtype<double>()) return io::StoredType::F64;
  return std::nullopt;
}

// A volume over the voxels of `array`, indexed [x, y, z] and stored x fastest (Fortran order,
// as nibabel and VTK keep them): no copy. An array indexed [x, y, z, c] holds c components per
// voxel, in any order of the voxel and component axes as long as x is fastest of the three
// voxel axes (numpy.asfortranarray, or an [z, y, x, c] stack transposed to (2, 1, 0, 3)):
// `component` chooses one as VolumeSource's property does for a file (an index, "magnitude"
// or "colour"), converted the same way (a copy). `affine` (4 x 4, row-major; empty: the volume
// centred on the origin with `spacing`) maps voxel indices to the world positions of voxel
// centres.
std::shared_ptr<Volume> arrayToVolume(nb::handle array, std::vector<double> spacing,
                                      std::vector<double> affine, const std::string& component) {
  nb::ndarray<nb::ro, nb::device::cpu> a;
  try {
    a = nb::cast<nb::ndarray<nb::ro, nb::device::cpu>>(array);
  } catch (const nb::cast_error&) {
    throw nb::type_error(
        "a volume must be a numpy array (or anything with the buffer protocol "
        "or DLPack on the CPU)");
  }
  if (a.ndim() != 3 && a.ndim() != 4) {
    throw nb::value_error(("a volume must be a 3D array indexed [x, y, z] (or 4D, [x, y, z, c] "
                           "for c components a voxel); this one has " +
                           std::to_string(a.ndim()) + " dimension(s)" +
                           (a.ndim() == 2 ? " (one slice: pass slice[:, :, None])" : ""))
                              .c_str());
  }
  const io::ComponentChoice choice = io::ComponentChoice::parse(component);
  const int components = a.ndim() == 4 ? static_cast<int>(a.shape(3)) : 1;
  if (a.ndim() == 4 && components < 1) throw nb::value_error("a volume of 0 components");
  const glm::ivec3 dims(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)),
                        static_cast<int>(a.shape(2)));
  for (int i = 0; i < 3; ++i) {
    if (a.shape(i) < 1 || a.shape(i) > 65536) {
      throw nb::value_error("each of a volume's dimensions must be 1 to 65536 voxels");
    }
  }
  // x fastest: strides s, s*nx, s*nx*ny elements (a dimension of one voxel may have any
  // stride); s is 1 for one component, and any step for several (interleaved or planar).
  const std::int64_t step = a.ndim() == 4 && dims.x > 1 ? a.stride(0) : 1;
  const std::int64_t expected[3] = {step, step * dims.x,
                                    step * static_cast<std::int64_t>(dims.x) * dims.y};
  bool contiguous = step >= 1;
  for (int i = 0; i < 3; ++i)
    contiguous = contiguous && (a.shape(i) == 1 || a.stride(i) == expected[i]);
  if (!contiguous) {
    throw nb::value_error(
        "a volume's voxels must be contiguous with x fastest (Fortran order, as nibabel and "
        "VTK keep them), indexed [x, y, z]; this array is strided or C-ordered. Pass "
        "numpy.asfortranarray(volume) (a copy), or volume.T if it is indexed [z, y, x] (as "
        "tifffile and imageio read stacks; an RGB stack [z, y, x, c]: "
        "volume.transpose(2, 1, 0, 3))");
  }
  if (spacing.size() != 3 || std::any_of(spacing.begin(), spacing.end(),
                                         [](double s) { return !(std::isfinite(s) && s > 0.0); })) {
    throw nb::value_error("spacing must be three finite positive numbers");
  }
  std::shared_ptr<Volume> v;
  if (a.ndim() == 3 && choice.kind == io::ComponentChoice::Kind::Scalar) {
    const VoxelFormat format = voxelFormatOf(a.dtype());
    auto keeper = std::make_shared<ArrayKeeper>(array);
    nb::gil_scoped_release release;
    v = std::make_shared<Volume>(dims, format, static_cast<const std::byte*>(a.data()),
                                 std::shared_ptr<const void>(keeper, keeper.get()));
  } else {
    // Several components (or a choice made for one, which convertComponent refuses): converted
    // as VolumeSource converts a file's, so an array and a file of the same voxels read alike.
    const auto type = storedTypeOf(a.dtype());
    if (!type) {
      throw nb::type_error(
          "a volume of several components must hold integers (8 to 64 bits) or float32/64");
    }
    const std::int64_t componentStride = a.ndim() == 4 ? a.stride(3) : 1;
    if (componentStride < 0 || (components > 1 && componentStride == 0)) {
      throw nb::value_error("a volume's components must not overlap or run backwards");
    }
    const std::size_t count = static_cast<std::size_t>(dims.x) * dims.y * dims.z;
    nb::gil_scoped_release release;
    v = io::makeVolume(dims, io::convertComponent(static_cast<const std::byte*>(a.data()), count,
                                                  components, static_cast<std::size_t>(step),
                                                  static_cast<std::size_t>(componentStride), *type,
                                                  false, io::Scaling{}, choice, "the array"));
  }
  {
    nb::gil_scoped_release release;
    v->setSpacing({spacing[0], spacing[1], spacing[2]});
    v->computeRanges();
  }
  if (!affine.empty()) {
    if (affine.size() != 16) throw nb::value_error("an affine must be a 4 x 4 matrix");
    glm::dmat4 m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m[c][r] = affine[static_cast<std::size_t>(r * 4 + c)];
    }
    io::placeVoxelCentres(*v, m);
  }
  return v;
}

// --- module ---------------------------------------------------------------------------------

void translate(const std::exception_ptr& p, void*) {
  try {
    std::rethrow_exception(p);
  } catch (const Error& e) {
    PyErr_SetString(exceptionFor(e.kind()), e.what());
  }
}

std::string outportPath(const Outport& port) {
  return port.owner()->identifier() + "." + port.identifier();
}

}  // namespace
}  // namespace voxflow::python

NB_MODULE(_voxflow, m) {
  using namespace voxflow;
  using namespace voxflow::python;
  m.doc() = "voxflow's C++ runtime; use the `voxflow` package, not this module.";

  Exceptions& e = exceptions();
  e.base = makeException(m, "Error", PyExc_RuntimeError, nullptr,
                         "A voxflow error: bad input, GL failure, unwritable output, memory.");
  e.input = makeException(m, "InputError", e.base, PyExc_ValueError,
                          "Bad workspace, data or value (the CLI's exit code 1).");
  e.usage = makeException(m, "UsageError", e.base, PyExc_ValueError,
                          "A bad request, such as an unknown GL backend (exit code 2).");
  e.backend =
      makeException(m, "GLError", e.base, nullptr, "No GL backend, or a GL failure (exit code 3).");
  e.output = makeException(m, "OutputError", e.base, PyExc_OSError,
                           "An output that cannot be written (exit code 4).");
  e.resource = makeException(m, "MemoryBudgetError", e.base, PyExc_MemoryError,
                             "More memory needed than the budget (exit code 6).");
  nb::register_exception_translator(&translate);

  m.attr("__version__") = VOXFLOW_VERSION;

  m.def(
      "set_gl_backend",
      [](const std::string& backend) {
        gl::backendFromString(backend);  // a bad name throws here
        Engine& en = engine();
        std::lock_guard lock(en.mutex);
        if (en.contextMade && backend != en.backend) {
          throw Error("the GL context is already made with backend '" + en.backend +
                          "'; choose the backend before the first render",
                      {}, ErrorKind::Usage);
        }
        if (backend != en.backend) en.session.reset();
        en.backend = backend;
      },
      "backend"_a, "Chooses the GL backend: 'auto' (EGL, else OSMesa), 'egl' or 'osmesa'.");
  m.def("gl_backend", [] { return engine().backend; });
  m.def(
      "gl_description", [] { return withEngine([](Session& s) { return s.glDescription(); }); },
      "The GL context's description, making the context if needed.");
  m.def("registry", &registryDescription,
        "Every processor type with its properties and ports (the registry's self-description).");

  m.def(
      "encode_image",
      [](nb::ndarray<nb::ro, nb::device::cpu> array, const std::string& extension) {
        auto image = arrayToImage(array);
        std::vector<unsigned char> bytes;
        {
          nb::gil_scoped_release release;
          bytes = io::encodeImage(*image, extension);
        }
        return nb::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
      },
      "image"_a, "extension"_a, "The bytes of an image file (.png, .exr, .tif) of an image array.");
  m.def(
      "write_image",
      [](nb::ndarray<nb::ro, nb::device::cpu> array, const std::string& path) {
        auto image = arrayToImage(array);
        nb::gil_scoped_release release;
        io::writeImage(*image, path);
      },
      "image"_a, "path"_a, "Writes an image array to a .png, .exr or .tif file.");

  m.def(
      "device_presets",
      [] {
        nb::dict presets;
        for (const lookingglass::DevicePreset& d : lookingglass::devicePresets()) {
          nb::dict q;
          q["tiles"] = nb::make_tuple(d.quilt.cols, d.quilt.rows);
          q["size"] = nb::make_tuple(d.quilt.width, d.quilt.height);
          q["aspect"] = d.quilt.aspect;
          q["name"] = d.name;
          presets[nb::str(d.id.c_str())] = q;
        }
        return presets;
      },
      "The Looking Glass presets: their quilts' tiles (columns, rows), sizes and view aspects.");

  nb::class_<Workspace>(m, "Network", "A processor network (voxflow::Network).")
      .def_static(
          "load",
          [](const std::string& path) {
            auto ws = std::make_unique<Workspace>();
            ws->network = withEngine([&](Session& s) { return s.load(path); });
            return ws;
          },
          "path"_a)
      .def_static(
          "parse",
          [](const std::string& text, const std::string& file) {
            auto ws = std::make_unique<Workspace>();
            ws->network = withEngine([&](Session&) { return parseWorkspace(text, file); });
            return ws;
          },
          "text"_a, "file"_a)
      .def("processors",
           [](Workspace& ws) {
             std::vector<std::pair<std::string, std::string>> list;
             for (const auto& p : ws.network->processors()) {
               list.emplace_back(p->identifier(), p->info().classIdentifier);
             }
             return list;
           })
      .def("connections",
           [](Workspace& ws) {
             std::vector<std::pair<std::string, std::string>> list;
             for (const Connection& c : ws.network->connections()) {
               list.emplace_back(outportPath(*c.from),
                                 c.to->owner()->identifier() + "." + c.to->identifier());
             }
             return list;
           })
      .def("properties",
           [](Workspace& ws, const std::string& id) {
             nb::list list;
             for (const Property* p : processorOf(ws, id).properties()) {
               list.append(describeProperty(*p, true));
             }
             return list;
           })
      .def("get",
           [](Workspace& ws, const std::string& path) {
             const Property& p = ws.network->property(path);
             return yamlToPython(p.toYaml(), holdsText(p));
           })
      .def("set", [](Workspace& ws,
                     const std::string& assignment) { Session::set(*ws.network, assignment); })
      .def("serialize",
           [](Workspace& ws, const std::string& baseDir) {
             return serializeWorkspace(*ws.network, baseDir);
           })
      .def("save", [](Workspace& ws, const std::string& file) { saveWorkspace(*ws.network, file); })
      .def("holds_given_data",
           [](Workspace& ws) {
             std::vector<std::string> ids;
             for (const auto& p : ws.network->processors()) {
               const auto* source = dynamic_cast<const VolumeSource*>(p.get());
               if (source && source->mode.value() == VolumeSource::Mode::Memory) {
                 ids.push_back(p->identifier());
               }
             }
             return ids;
           })
      .def(
          "image",
          [](Workspace& ws, const std::string& outport, bool asFloat) {
            auto image = withEngine([&](Session& s) { return s.image(*ws.network, outport); });
            return imageToArray(*image, asFloat);
          },
          "outport"_a, "as_float"_a = false)
      .def(
          "run",
          [](Workspace& ws, bool write, bool asFloat) {
            // The outports feeding the ImageExports, else every image outport nothing reads.
            std::vector<std::pair<std::string, const Outport*>> outputs;
            for (const auto& p : ws.network->processors()) {
              if (!dynamic_cast<const ImageExport*>(p.get())) continue;
              for (const Inport* in : p->inports()) {
                for (const Outport* out : in->connections()) {
                  outputs.emplace_back(p->identifier(), out);
                }
              }
            }
            if (outputs.empty()) {
              for (const auto& p : ws.network->processors()) {
                for (const Outport* out : p->outports()) {
                  const bool read = std::any_of(ws.network->connections().begin(),
                                                ws.network->connections().end(),
                                                [&](const Connection& c) { return c.from == out; });
                  if (!read && out->dataType() == typeid(Image)) {
                    outputs.emplace_back(outportPath(*out), out);
                  }
                }
              }
            }
            if (outputs.empty()) throw Error("the network has no image output");
            nb::dict images;
            EvaluationRecord record = withEngine([&](Session& s) {
              if (write) return s.run(*ws.network);
              std::vector<const Processor*> sinks;
              for (const auto& [name, out] : outputs) sinks.push_back(out->owner());
              return Evaluator(*ws.network).evaluate(s.context(), sinks);
            });
            for (const auto& [name, out] : outputs) {
              auto image = std::static_pointer_cast<const Image>(out->rawData());
              if (!image) throw Error("'" + outportPath(*out) + "' produced no image");
              images[nb::str(name.c_str())] = imageToArray(*image, asFloat);
            }
            nb::list timings;
            for (const ProcessorRecord& r : record.processors) {
              timings.append(nb::make_tuple(r.identifier, r.classIdentifier, r.ran, r.wallMs));
            }
            return nb::make_tuple(images, timings, record.wallMs);
          },
          "write"_a = false, "as_float"_a = false)
      .def(
          "set_volume",
          [](Workspace& ws, const std::string& id, nb::handle array, std::vector<double> spacing,
             std::vector<double> affine, const std::string& component) {
            auto* source = dynamic_cast<VolumeSource*>(&processorOf(ws, id));
            if (!source) {
              throw Error("processor '" + id + "' is a " +
                          processorOf(ws, id).info().classIdentifier +
                          ", not a VolumeSource: only a VolumeSource takes a volume");
            }
            auto volume = arrayToVolume(array, std::move(spacing), std::move(affine), component);
            // The volume it replaces may hold GL objects: let go of it under the engine.
            withEngine([&](Session&) { source->provide(std::move(volume)); });
          },
          "processor"_a, "array"_a, "spacing"_a, "affine"_a, "component"_a = "")
      .def(
          "set_quilt",
          [](Workspace& ws, const std::string& id, nb::ndarray<nb::ro, nb::device::cpu> array) {
            auto* source = dynamic_cast<QuiltSource*>(&processorOf(ws, id));
            if (!source) throw Error("processor '" + id + "' is not a QuiltSource");
            auto image = arrayToImage(array);
            withEngine([&](Session&) { source->provide(std::move(image)); });
          },
          "processor"_a, "array"_a);
}
