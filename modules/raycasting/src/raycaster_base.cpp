#include "voxflow/raycasting/raycaster_base.hpp"
#include "voxflow/gl/bindings.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "sampling_loop_cpu.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/distributed/partition.hpp"
#include "voxflow/gl/brick_pool.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/volume_texture.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace voxflow {

namespace {
// Refined chords follow the trilinear field to 1e-6 of the value range: at 5e-5 the chords' own
// error still showed (3/255) on rays that run along a narrow feature's iso-surface, and the
// chords cost little against the pieces' fetches (docs/accuracy.md).
constexpr double kRefineTolerance = 1.0e-6;
// Entries of the prefix integrals pre-integrated casters difference (2 x 32 bytes each: 4 MiB):
// tau is constant over an entry, 1/65535 of the value range.
constexpr int kPrefixSize = 65536;

// The rays of the sampling loop alone and of its C++ twin: along the volume's z axis, through
// its world depth, at the caster's step, the same samples each.
struct LoopRays {
  double depth = 0, dt = 0;
  int samples = 0;
};
LoopRays loopRays(const Volume& vol, double samplingRate) {
  LoopRays r;
  r.dt = vol.referenceLength() / samplingRate;
  r.depth = glm::length(glm::dmat3(vol.textureToWorld()) * glm::dvec3(0, 0, 1));
  r.samples = std::max(1, static_cast<int>(std::floor(r.depth / r.dt)));
  return r;
}
}  // namespace

// The GL resources a ray caster keeps between frames, each with the identities it was made for
// (the cache rule: identities, never addresses).
struct RaycasterBase::GpuState {
  std::shared_ptr<gl::Texture> lut;
  std::uint64_t lutContext = 0;
  std::shared_ptr<gl::Buffer> prefix;  // classification preintegrated: prefix integrals
  std::uint64_t prefixContext = 0;
  TransferFunction prefixTf;
  std::shared_ptr<gl::BrickPool> pool;
  std::shared_ptr<gl::Sampler> nearest;  // volumeFilter nearest through texture filtering
  std::uint64_t nearestContext = 0;
  // What the pool holds: the volume's, the ESS info's and the context's identities.
  struct PoolKey {
    std::uint64_t volume = 0, info = 0, context = 0;
  } poolKey;
  bool poolFromInfo = false;
  int poolBrickSize = 0;
  bool poolDilated = false;  // the pool holds the active bricks' neighbours too
  // Rendering in pieces over ranks (docs/distributed.md): from prepareDispatch to publishOutput.
  distributed::DistributedRender* ranks = nullptr;
  distributed::DistributedRender* viewRanks = nullptr;  // a view-parallel run's service
  std::unique_ptr<distributed::KdPartition> partition;
  long long pieceBricks = 0, pieceActive = 0;
  int pieceBrickSize = 0;
  std::size_t pieceVolumeBytes = 0;  // the volume's GPU storage on this rank
  distributed::BrickBox poolPiece;   // the piece the pool holds bricks for
  PixelFormat pictureFormat = PixelFormat::RGBA32F;
  std::chrono::steady_clock::time_point pieceStart;
  // Dense sampling in pieces: the voxels the piece's samples read, [pieceBoxLo, pieceBoxHi), as
  // a volume of their own whose textures the GPU holds instead of the whole volume's.
  std::shared_ptr<Volume> pieceVolume;
  std::uint64_t pieceVolumeOf = 0;
  glm::ivec3 pieceBoxLo{0}, pieceBoxHi{0};
};

namespace {
// The brick grid a piece is cut from where no ESS info gives one: whole bricks of the pool's
// default size, so a piece could later be uploaded by itself.
constexpr int kPieceBrickSize = 32;
// What an inactive brick weighs against an active one when pieces are balanced: its traversal
// and upload cost something, its samples nothing.
constexpr double kInactiveBrickWeight = 1.0 / 64.0;
// The most composites a ray may make before its sum keeps a Kahan carry (COMPENSATED in
// glsl/lib/raycasting.glsl): n plain float additions of terms at most 1 are off by at most
// about 2n 2^-24, here 2.4e-4 (0.06/255; docs/accuracy.md). Below it the carry costs a tenth
// of a visible sample and buys nothing an image can show.
constexpr double kPlainCompositingSamples = 2048.0;
// The most samples a ray takes along a run of `run` world units at `rate` samples per voxel
// length, with the two that rounding may add at its ends.
double samplesAlong(double run, const Volume& vol, double rate) {
  return std::ceil(run / (vol.referenceLength() / rate)) + 2.0;
}
}  // namespace

RaycasterBase::RaycasterBase()
    : transferFunction("transferFunction", "Transfer function", defaultTransferFunction(),
                       "Colour and opacity over normalised value; alpha is opacity per voxel "
                       "length (the smallest spacing)."),
      samplingRate("samplingRate", "Sampling rate", 2.0, 0.001, 1000.0,
                   "Samples per voxel length: dt = smallest voxel spacing / samplingRate. Below 1 "
                   "steps skip voxels; very high rates cost time in proportion."),
      ertThreshold("ertThreshold", "Early termination", 0.99, 0.01, 1.0,
                   "Stop a ray once its accumulated opacity reaches this; 1 disables early "
                   "termination in practice."),
      shading("shading", "Shading", false,
              "Blinn-Phong shading with a headlight (compiles a shader variant).",
              InvalidationLevel::Resources),
      ambient("ambient", "Ambient", 0.3, 0.0, 1.0, "Ambient light coefficient (shading)."),
      diffuse("diffuse", "Diffuse", 0.7, 0.0, 4.0, "Diffuse light coefficient (shading)."),
      specular("specular", "Specular", 0.2, 0.0, 4.0, "Specular light coefficient (shading)."),
      shininess("shininess", "Shininess", 20.0, 1.0, 512.0, "Specular exponent (shading)."),
      background("background", "Background", glm::dvec4(0.0, 0.0, 0.0, 1.0),
                 "Colour (straight RGBA) composited behind the volume."),
      camera(
          "camera", "Camera", Camera{},
          "Only a fall-back: the reference comparison uses the cameras the entry points say made "
          "them (voxflow's always do), and the headlight shines back along each ray."),
      transferFunctionResolution("transferFunctionResolution", "TF resolution", 1024, 2, 65536,
                                 "Entries of the transfer-function lookup table."),
      outputFormat("outputFormat", "Output format",
                   {{OutputFormat::RGBA32F, "rgba32f", "32-bit float per channel"},
                    {OutputFormat::RGBA8, "rgba8", "8 bits per channel (a quarter of the memory)"}},
                   OutputFormat::RGBA32F, "Storage of the rendered image.",
                   InvalidationLevel::Resources),
      volumeSampling("volumeSampling", "Volume sampling",
                     {{VolumeSampling::Dense, "dense", "one 3D texture of the whole volume"},
                      {VolumeSampling::Pool, "pool",
                       "a brick pool with a page table: only active bricks on the GPU; "
                       "volumes beyond the 3D-texture limit fit"}},
                     VolumeSampling::Dense, "How the volume is stored on the GPU.",
                     InvalidationLevel::Resources),
      poolBrickSize("poolBrickSize", "Pool brick size", 32, 4, 256,
                    "Brick size of the pool (volumeSampling: pool), independent of the ESS "
                    "brick size: a pool brick is resident when it holds voxels of an active "
                    "ESS brick (every brick without brickInfo)."),
      poolStreaming("poolStreaming", "Pool streaming", true,
                    "When a new frame or transfer function comes with ESS info saying which "
                    "bricks changed, upload only those and the newly resident ones into the "
                    "existing pool; off: rebuild the pool (for comparison)."),
      volumeFilter("volumeFilter", "Volume filter",
                   {{VolumeFilter::Linear, "linear", "trilinear interpolation"},
                    {VolumeFilter::Nearest, "nearest",
                     "the nearest voxel: for label volumes, where interpolating between two "
                     "labels would pass through the labels in between"}},
                   VolumeFilter::Linear, "How the volume is sampled between voxels."),
      classification(
          "classification", "Classification",
          {{Classification::Pointwise, "pointwise", "the transfer function at each sample's value"},
           {Classification::PreIntegrated, "preintegrated",
            "the transfer function integrated over the values between consecutive samples "
            "(prefix integrals in double): narrow transfer-function features are resolved at "
            "any step"}},
          Classification::Pointwise,
          "How samples are classified (docs/accuracy.md). Pre-integrated converges at second "
          "order in the step for any transfer function; point sampling misses TF features "
          "narrower than the value change between two samples.",
          InvalidationLevel::Resources),
      volumePrecision(
          "volumePrecision", "Volume precision",
          {{VolumePrecision::Full, "full",
            "trilinear weights and values in float from the voxels (texelFetch): what the "
            "reference renderer computes"},
           {VolumePrecision::Hardware, "hardware",
            "the GPU's texture filtering: 8-bit weights (and on llvmpipe 8-bit results for 8-bit "
            "volumes); faster where filtering is hardware, off by up to 1/256 of a voxel"}},
          VolumePrecision::Full, "How a sample's value is interpolated between voxels.",
          InvalidationLevel::Resources),
      refinement(
          "refinement", "Adaptive refinement", 1, 1, 48,
          "Pre-integrated only: 1 is off; 3, 6, ..., 48 follow the trilinear field between two "
          "samples instead of taking it as linear: each step is cut at the voxel-cell faces it "
          "crosses and each piece into up to this many chords, as many as the piece's curvature "
          "needs to stay within 1e-6 of the value range. Resolves TF features narrower than "
          "a voxel's value change at rate 1; costs about three fetches per piece "
          "(docs/accuracy.md).",
          InvalidationLevel::Resources),
      gradients(
          "gradients", "Gradients",
          {{Gradients::Precomputed, "precomputed",
            "the voxels' central differences in a half-float RGBA texture (8 bytes per voxel), "
            "interpolated: one fetch per shaded sample (through the brick pool, gradient slots "
            "beside its value slots); where the volume is sampled through texture filtering "
            "and has no NaN voxels, else on the fly"},
           {Gradients::OnTheFly, "onTheFly",
            "central differences of six samples one voxel either side of each shaded sample: "
            "no extra memory, full float precision"}},
          Gradients::Precomputed,
          "Shading only: where the gradients of the shaded samples come from "
          "(docs/performance.md).",
          InvalidationLevel::Resources) {
  gpu_ = std::make_unique<GpuState>();
  addPort(volume);
  addPort(entry);
  addPort(exit);
  addPort(image);
  for (Property* p : std::initializer_list<Property*>{&transferFunction,
                                                      &samplingRate,
                                                      &ertThreshold,
                                                      &shading,
                                                      &ambient,
                                                      &diffuse,
                                                      &specular,
                                                      &shininess,
                                                      &background,
                                                      &camera,
                                                      &transferFunctionResolution,
                                                      &outputFormat,
                                                      &volumeSampling,
                                                      &poolBrickSize,
                                                      &poolStreaming,
                                                      &volumeFilter,
                                                      &classification,
                                                      &volumePrecision,
                                                      &refinement,
                                                      &gradients}) {
    addProperty(*p);
  }
}

RenderDescription RaycasterBase::renderDescription() const {
  RenderDescription d;
  d.volume = volume.data();
  d.transferFunction = d.volume ? classificationFor(*d.volume) : transferFunction.get();
  d.camera = camera.get();
  if (auto e = entry.data()) {
    d.imageSize = e->size();
    // Entry points say which camera made each pixel; that, not the camera property, is what
    // was rendered. Several views: the reference renders each tile with its own camera.
    if (const auto& layout = e->viewLayout(); layout && !layout->cameras.empty()) {
      d.camera = layout->cameras.front();
      if (layout->viewCount() > 1) d.views = layout;
    }
  }
  d.samplingRate = samplingRate.get();
  d.ertThreshold = ertThreshold.get();
  d.background = background.get();
  d.shading = {shading.get(), ambient.get(), diffuse.get(), specular.get(), shininess.get()};
  d.nearestSampling = volumeFilter.value() == VolumeFilter::Nearest;
  d.classification = classification.value();
  if (d.classification == Classification::PreIntegrated && refinement.get() > 1) {
    d.refinement = {refinement.get(), refineTolerance()};
  }
  return d;
}

double RaycasterBase::refineTolerance() const {
  return kRefineTolerance;
}

void RaycasterBase::checkSettings() const {
  auto where = [this](const Property& p) {
    ErrorContext c;
    c.processor = identifier();
    c.property = p.identifier();
    return c;
  };
  const bool preIntegrated = classification.value() == Classification::PreIntegrated;
  const int r = refinement.get();
  if (r == 1) return;
  if (!preIntegrated) {
    throw Error("refinement " + std::to_string(r) +
                    " refines pre-integrated stretches: set classification preintegrated, or "
                    "refinement 1",
                where(refinement));
  }
  if (r % 3 != 0) {
    throw Error("refinement " + std::to_string(r) +
                    " is not a multiple of 3 (a refined cell piece is cut into 3, 6, 9, ... "
                    "chords): use 1 (off), 3, 6, 12, 24 or 48",
                where(refinement));
  }
  if (volumePrecision.value() != VolumePrecision::Full ||
      volumeFilter.value() == VolumeFilter::Nearest) {
    throw Error(
        "refinement follows the trilinear field: it needs volumePrecision full and "
        "volumeFilter linear (or refinement 1)",
        where(refinement));
  }
}

void RaycasterBase::checkStatically() const {
  checkSettings();
  const Inport* in = inport("brickInfo");
  if (!in || !in->isConnected()) return;
  const Processor* generator = in->connections().front()->owner();
  if (!generator) return;
  // The generator's classification from its properties (ESSInfoGenerator's; another producer
  // of BrickInfo without them is checked when it runs).
  const auto* tf =
      dynamic_cast<const TransferFunctionProperty*>(generator->property("transferFunction"));
  const auto* bins = dynamic_cast<const IntProperty*>(generator->property("bins"));
  const auto* lut =
      dynamic_cast<const IntProperty*>(generator->property("transferFunctionResolution"));
  if (!tf || !bins || !lut || bins->get() < 64 || bins->get() % 64 != 0) return;
  // Functions in data units are compared once the volume's range is known (checkInputs).
  if (tf->get().units() == TFUnits::Data || transferFunction.get().units() == TFUnits::Data) return;
  try {
    ess::requireClassificationCovered(ess::contributesMask(tf->get(), bins->get(), lut->get()),
                                      bins->get(), generator->identifier(), transferFunction.get(),
                                      transferFunctionResolution.get(), identifier());
  } catch (const Error& e) {
    ErrorContext where;
    where.processor = identifier();
    throw e.withContext(where);
  }
}

double RaycasterBase::longestSampleRun(const Volume& vol, const ess::BrickInfo*) const {
  return glm::length(glm::dmat3(vol.textureToWorld()) * glm::dvec3(1.0));
}

RaycasterBase::~RaycasterBase() = default;

void RaycasterBase::checkInputs(const Volume& vol, const Image& entryImg, const Image& exitImg,
                                const ess::BrickInfo* info) const {
  if (entryImg.size() != exitImg.size()) throw Error("entry and exit images differ in size");
  if (!info) return;
  if (info->stats->volumeDims != vol.dimensions()) {
    throw Error("brickInfo's brick grid was computed for a volume of another size");
  }
  // The ESS info must describe this volume and a classification that covers this caster's:
  // otherwise bricks it would sample are skipped and the image is wrong without a word.
  if (info->volume != 0 && info->volume != vol.identity()) {
    throw Error(
        "brickInfo describes another volume than the one on 'volume' (connect the "
        "ESS info generator to the same volume source)");
  }
  ess::requireClassificationCovered(*info, classificationFor(vol), transferFunctionResolution.get(),
                                    identifier());
}

bool RaycasterBase::checkLoopLimit(const gl::Context& glctx, const Volume& vol,
                                   const ess::BrickInfo* info) {
  // A driver that ends loops early would cut long rays short without a word: refuse instead.
  loopBudgetLeft_ = std::numeric_limits<double>::infinity();
  const bool preIntegrated = classification.value() == Classification::PreIntegrated;
  const bool windowsPossible = !preIntegrated && takesSampleWindows();
  const int limit = gl::loopIterationLimit(glctx);
  if (limit <= 0) return windowsPossible;
  // llvmpipe's limit counts every loop's iterations together. Refined, each step runs inner
  // loops too: at most 5 cell pieces per step at rates >= 1 (8 below), each with one iteration
  // and up to `refinement` chords. Point samples in windows (takeWindow in
  // glsl/lib/raycasting.glsl) take one iteration to filter each sample, one to integrate it
  // and one per window of 32; where that does not fit, they keep one loop over the samples.
  // The octree's walk gathers windows of 32 either way.
  constexpr double kPerWindow = 1.0 / 32.0;
  const bool refined = refinement.get() > 1 && preIntegrated;
  const double perStep =
      (refined ? 1.0 + (samplingRate.get() >= 1.0 ? 5.0 : 8.0) * (1.0 + refinement.get()) : 1.0) +
      kPerWindow;
  constexpr double kPerWindowedSample = 2.0 + kPerWindow;
  const double samples = samplesAlong(longestSampleRun(vol, info), vol, samplingRate.get());
  // A few iterations for the loops around the samples, and what a traversal needs at least
  // (it gets whatever is left: loopBudgetLeft()).
  const double overhead = 4.0 + traversalLoopIterations(vol, info);
  if (windowsPossible && samples * kPerWindowedSample + overhead <= limit) {
    loopBudgetLeft_ = limit - samples * kPerWindowedSample - 4.0;
    return true;
  }
  if (samples * perStep + overhead <= limit) {
    loopBudgetLeft_ = limit - samples * perStep - 4.0;
    return false;
  }
  // The suggested rate leaves room for the three samples that rounding may add.
  const double rate =
      samplingRate.get() * std::max(limit - overhead - 3.0 * perStep, 0.0) / perStep / samples;
  std::ostringstream msg;
  msg << "at samplingRate " << samplingRate.get() << " a ray takes up to "
      << static_cast<long long>(samples) << " samples in one loop"
      << (refined ? " (refined: up to " + std::to_string(static_cast<int>(perStep)) +
                        " loop iterations each)"
                  : std::string())
      << ", but this GL driver (" << glctx.renderer() << ") ends a shader loop after " << limit
      << " iterations, which would cut rays short: use samplingRate <= "
      << std::floor(rate * 100.0) / 100.0 << (refined ? " or a lower refinement" : "")
      << " (or BrickLightFieldRaycaster, whose loops run over one brick)";
  throw Error(msg.str(), {}, ErrorKind::Backend);
}

void RaycasterBase::prepareBrickPool(gl::Context& glctx, const Volume& vol,
                                     const std::shared_ptr<const ess::BrickInfo>& info,
                                     bool withGradients) {
  GpuState& g = *gpu_;
  // The pool's bricks are its own size, not the ESS bricks': small ESS bricks skip space
  // finely, larger pool bricks keep the page table and the per-brick apron overhead small.
  const int size = poolBrickSize.get();
  // Shaded with gradients made on the fly, a gradient reads one voxel into the neighbours of an
  // active brick (the pool's gradient slots hold what a sample in the brick needs); pre-
  // integrated, a segment's front sample (and the sample after an active run) lies up to a step
  // beyond it. Either way the neighbours of active bricks are resident too.
  const bool dilate =
      (shading.get() && !withGradients) || classification.value() == Classification::PreIntegrated;
  const distributed::BrickBox piece =
      g.ranks ? g.partition->piece(g.ranks->rank()) : distributed::BrickBox{};
  const bool sameSetup = g.pool && g.poolKey.context == glctx.identity() &&
                         size == g.poolBrickSize && dilate == g.poolDilated &&
                         withGradients == g.pool->hasGradients() &&
                         g.poolFromInfo == (info != nullptr) && piece.lo == g.poolPiece.lo &&
                         piece.hi == g.poolPiece.hi;
  const bool current = sameSetup && g.poolKey.volume == vol.identity() &&
                       (info ? g.poolKey.info == info->identity : true);
  poolUpload_ = {};
  if (current) return;
  // The pool's grid: the ESS grid itself when the sizes agree, else one of its own (only the
  // shape is needed), whose bricks are resident where they hold voxels of a resident ESS brick.
  std::shared_ptr<const ess::BrickStatistics> stats =
      info && info->stats->brickSize == size ? info->stats : nullptr;
  if (!stats) {
    auto grid = std::make_shared<ess::BrickStatistics>();
    grid->volumeDims = vol.dimensions();
    grid->brickSize = size;
    grid->gridDims = (grid->volumeDims + size - 1) / size;
    grid->bins = 64;
    grid->wordsPerBrick = 1;
    const std::size_t n =
        static_cast<std::size_t>(grid->gridDims.x) * grid->gridDims.y * grid->gridDims.z;
    grid->minValue.assign(n, 0.0f);
    grid->maxValue.assign(n, 1.0f);
    grid->masks.assign(n, ~std::uint64_t{0});
    stats = grid;
  }
  std::vector<std::uint8_t> resident;
  std::vector<std::uint32_t> changed;
  if (!info) {
    resident.assign(stats->brickCount(), 1);  // no ESS info: every brick resident
  } else {
    std::vector<std::uint8_t> essResident =
        dilate ? ess::dilateBricks(info->stats->gridDims, info->active) : info->active;
    if (stats == info->stats) {
      resident = std::move(essResident);
      changed = info->changedBricks;
    } else {
      const ess::BrickStatistics& e = *info->stats;
      // Pool bricks overlapping voxels [first, last] of the volume.
      auto forPoolBricks = [&](glm::ivec3 first, glm::ivec3 last, auto&& f) {
        const glm::ivec3 lo = glm::max(first, glm::ivec3(0)) / size;
        const glm::ivec3 hi = glm::min(last, vol.dimensions() - 1) / size;
        for (int z = lo.z; z <= hi.z; ++z)
          for (int y = lo.y; y <= hi.y; ++y)
            for (int x = lo.x; x <= hi.x; ++x) f(stats->index({x, y, z}));
      };
      resident.assign(stats->brickCount(), 0);
      for (std::size_t b = 0; b < essResident.size(); ++b) {
        if (!essResident[b]) continue;
        const glm::ivec3 c = e.coord(b);
        forPoolBricks(e.firstVoxel(c), e.lastVoxel(c), [&](std::size_t p) { resident[p] = 1; });
      }
      // A changed ESS brick changed voxels of its own; pool bricks read them with their
      // one-voxel apron.
      std::vector<std::uint8_t> changedFlag(stats->brickCount(), 0);
      for (const std::uint32_t b : info->changedBricks) {
        const glm::ivec3 c = e.coord(b);
        forPoolBricks(e.firstVoxel(c) - 1, e.lastVoxel(c) + 1,
                      [&](std::size_t p) { changedFlag[p] = 1; });
      }
      for (std::size_t p = 0; p < changedFlag.size(); ++p) {
        if (changedFlag[p]) changed.push_back(static_cast<std::uint32_t>(p));
      }
    }
  }
  // Over ranks, only the bricks near this rank's piece: its samples, their trilinear and gradient
  // neighbours and pre-integrated fronts up to a step outside it (docs/distributed.md).
  if (g.ranks) keepPieceBricks(vol, *stats, resident, withGradients ? 2 : 1);
  // A new frame or transfer function whose ESS info says which bricks changed since the volume
  // the pool holds: stream only those (and the newly resident ones).
  const auto t0 = std::chrono::steady_clock::now();
  bool streamed = false;
  if (poolStreaming.get() && sameSetup && info && !info->allChanged &&
      info->changedSince == g.poolKey.volume) {
    streamed = g.pool->update(vol, *stats, resident, changed);
  }
  if (!streamed) {
    // Rebuilt while streaming (the resident set outgrew the slots): leave room to grow.
    std::size_t minSlots = 0;
    if (sameSetup && info) {
      std::size_t count = 0;
      for (std::uint8_t r : resident) count += r;
      minSlots = count + count / 2;
    }
    g.pool = std::make_shared<gl::BrickPool>(vol, *stats, resident, glctx, minSlots, withGradients);
  }
  poolUpload_ = {
      g.pool->uploadedBricks(), g.pool->uploadedBytes(), g.pool->residentBricks(), streamed,
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()};
  g.poolKey = {vol.identity(), info ? info->identity : 0, glctx.identity()};
  g.poolFromInfo = info != nullptr;
  g.poolBrickSize = size;
  g.poolDilated = dilate;
  g.poolPiece = piece;
}

void RaycasterBase::keepPieceBricks(const Volume& vol, const ess::BrickStatistics& grid,
                                    std::vector<std::uint8_t>& resident, int apron) const {
  const GpuState& g = *gpu_;
  const distributed::BrickBox& piece = g.partition->piece(g.ranks->rank());
  if (piece.empty()) {
    std::fill(resident.begin(), resident.end(), std::uint8_t{0});
    return;
  }
  const auto [lo, hi] = pieceVoxelBox(vol);
  // The kept bricks with what the pool reads around them (`apron`: its one-voxel apron, and
  // gradient slots one voxel more): read at once where the volume is read on demand, rather
  // than brick by brick.
  glm::ivec3 readLo = vol.dimensions(), readHi(0);
  for (std::size_t b = 0; b < resident.size(); ++b) {
    if (!resident[b]) continue;
    const glm::ivec3 c = grid.coord(b);
    const glm::ivec3 first = grid.firstVoxel(c), last = grid.lastVoxel(c);
    if (glm::any(glm::lessThan(last, lo)) || glm::any(glm::greaterThanEqual(first, hi))) {
      resident[b] = 0;
      continue;
    }
    readLo = glm::min(readLo, first - apron);
    readHi = glm::max(readHi, last + 1 + apron);
  }
  if (glm::all(glm::lessThan(readLo, readHi))) {
    requirePieceMemory(vol, readLo, readHi, bytesPerVoxel(vol.format()));
    vol.makeResident(readLo, readHi);
  }
}

void RaycasterBase::requirePieceMemory(const Volume& vol, glm::ivec3 lo, glm::ivec3 hi,
                                       std::size_t bytesPerPieceVoxel) const {
  const GpuState& g = *gpu_;
  const glm::u64vec3 n(glm::max(hi - lo, glm::ivec3(0)));
  const auto text = [](glm::ivec3 v) {
    return std::to_string(v.x) + " x " + std::to_string(v.y) + " x " + std::to_string(v.z);
  };
  requireMemory(n.x * n.y * n.z * bytesPerPieceVoxel,
                "rank " + std::to_string(g.ranks->rank()) + " of " +
                    std::to_string(g.ranks->ranks()) + ": its piece's " + text(hi - lo) +
                    " voxels (of the volume's " + text(vol.dimensions()) +
                    "; more ranks make smaller pieces)");
}

std::pair<glm::ivec3, glm::ivec3> RaycasterBase::pieceVoxelBox(const Volume& vol) const {
  const GpuState& g = *gpu_;
  const distributed::BrickBox& piece = g.partition->piece(g.ranks->rank());
  if (piece.empty()) return {glm::ivec3(0), glm::ivec3(0)};
  // Voxels a sample inside the piece may read: one beyond it for trilinear filtering, one more
  // for a gradient, and a step more for a pre-integrated stretch's front.
  int apron = 2;
  if (classification.value() == Classification::PreIntegrated) {
    apron += static_cast<int>(std::ceil(1.0 / samplingRate.get())) + 1;
  }
  const int brick = g.pieceBrickSize;
  return {glm::max(piece.lo * brick - apron, glm::ivec3(0)),
          glm::min(piece.hi * brick + apron, vol.dimensions())};
}

std::shared_ptr<const gl::VolumeTexture> RaycasterBase::pieceTexture(const gl::Context& glctx,
                                                                     const Volume& vol,
                                                                     bool widenU8) {
  GpuState& g = *gpu_;
  auto [lo, hi] = pieceVoxelBox(vol);
  if (glm::any(glm::lessThanEqual(hi, lo))) hi = lo + 1;  // nothing to sample: one voxel
  if (!g.pieceVolume || g.pieceVolumeOf != vol.identity() || g.pieceBoxLo != lo ||
      g.pieceBoxHi != hi) {
    // Its voxels on the host and, as texels, on the GPU.
    requirePieceMemory(
        vol, lo, hi,
        bytesPerVoxel(vol.format()) +
            gl::texelLayout(vol, widenU8 && vol.format() == VoxelFormat::U8).texelBytes);
    auto piece = std::make_shared<Volume>(hi - lo, vol.format(), vol.voxelsOf(lo, hi));
    // The whole volume's ranges: the same texel layout and value map as one process's.
    piece->setRanges(vol.dataRange(), vol.nonFiniteCount());
    piece->setValueRange(vol.valueRange());
    g.pieceVolume = std::move(piece);
    g.pieceVolumeOf = vol.identity();
    g.pieceBoxLo = lo;
    g.pieceBoxHi = hi;
  }
  return gl::volumeTexture(*g.pieceVolume, glctx, widenU8);
}

TransferFunction RaycasterBase::classificationFor(const Volume& vol) const {
  return transferFunction.resolvedFor(vol.valueRange().min, vol.valueRange().max);
}

std::vector<glm::vec4> RaycasterBase::prepareClassification(const gl::Context& glctx,
                                                            const TransferFunction& tf) {
  GpuState& g = *gpu_;
  const int lutSize = transferFunctionResolution.get();
  auto lutData = tf.opticalDepthLut(lutSize);
  if (!g.lut || g.lut->size().x != lutSize || g.lutContext != glctx.identity()) {
    g.lut = std::make_shared<gl::Texture>(GL_TEXTURE_1D, GL_RGBA32F, glm::ivec3(lutSize, 1, 1),
                                          GL_LINEAR);
    g.lutContext = glctx.identity();
  }
  g.lut->upload(GL_RGBA, GL_FLOAT, lutData.data());
  if (classification.value() != Classification::PreIntegrated) {
    g.prefix.reset();
  } else if (!g.prefix || g.prefixContext != glctx.identity() || !(g.prefixTf == tf)) {
    const auto prefix = tf.prefixIntegrals(kPrefixSize);
    g.prefix = std::make_shared<gl::Buffer>(prefix.size() * sizeof(glm::dvec4), prefix.data());
    g.prefixContext = glctx.identity();
    g.prefixTf = tf;
  }
  return lutData;
}

void RaycasterBase::setSamplingUniforms(const gl::Program& program, const Volume& vol,
                                        const gl::VolumeTexture* volTex,
                                        const std::vector<glm::vec4>& lutData) const {
  const double dt = vol.referenceLength() / samplingRate.get();
  const glm::dvec4 bg = background.get();
  if (volTex) program.set("valueMap", volTex->valueMap);
  glProgramUniform1d(program.id(), program.location("stepSize"), dt);
  program.set("textureToWorldLinear", glm::mat3(glm::dmat3(vol.textureToWorld())));
  program.set("stepRatio", static_cast<float>(1.0 / samplingRate.get()));
  program.set("ertThreshold", static_cast<float>(ertThreshold.get()));
  program.set("background", glm::vec4(glm::dvec4(glm::dvec3(bg) * bg.a, bg.a)));
  program.set("transferFunctionSize", static_cast<int>(lutData.size()));
  if (classification.value() == Classification::PreIntegrated) {
    program.set("tfBelow", lutData.front());
    program.set("tfAbove", lutData.back());
    program.set("prefixSize", kPrefixSize);
    if (refinement.get() > 1) {
      program.set("maxSubsteps", refinement.get());
      program.set("volumeDims", vol.dimensions());
      program.set("refineTolerance", static_cast<float>(refineTolerance()));
    }
  }
  if (shading.get()) {
    // The headlight needs no camera: it shines back along each ray (glsl/lib/raycasting.glsl),
    // so one dispatch shades every view of a quilt.
    const glm::dmat4 t2w = vol.textureToWorld();
    program.set("voxelStep", glm::vec3(1.0 / glm::dvec3(vol.dimensions())));
    program.set("gradientToWorld", glm::mat3(glm::transpose(glm::inverse(glm::dmat3(t2w)))));
    program.set("lightCoefficients",
                glm::vec4(ambient.get(), diffuse.get(), specular.get(), shininess.get()));
  }
}

RaycasterBase::Dispatch RaycasterBase::prepareDispatch(
    EvaluationContext& ctx, const std::string& shader, gl::ShaderDefines defines,
    const std::shared_ptr<const ess::BrickInfo>& info) {
  auto vol = volume.require();
  auto entryImg = entry.require();
  auto exitImg = exit.require();
  checkInputs(*vol, *entryImg, *exitImg, info.get());
  auto& glctx = ctx.get<gl::Context>();
  glctx.makeCurrent();
  checkSettings();
  const bool sampleWindows = checkLoopLimit(glctx, *vol, info.get());
  const TransferFunction tf = classificationFor(*vol);

  // The shader variant: only the features this scene uses.
  const bool nearest = volumeFilter.value() == VolumeFilter::Nearest;
  if (shading.get()) defines["SHADING"] = "1";
  if (classification.value() == Classification::PreIntegrated) {
    defines["PREINTEGRATED"] = "1";
    if (refinement.get() > 1) defines["ADAPTIVE_REFINEMENT"] = "1";
    if (tf.hasOpaqueInterval()) defines["TF_OPAQUE"] = "1";
  }
  // Refined, a step may composite many chords: always compensated.
  const double raySamples =
      samplesAlong(longestSampleRun(*vol, info.get()), *vol, samplingRate.get());
  if ((classification.value() == Classification::PreIntegrated && refinement.get() > 1) ||
      raySamples > kPlainCompositingSamples) {
    defines["COMPENSATED"] = "1";
  }
  if (classification.value() != Classification::PreIntegrated) {
    // Point samples in value bins the transfer function leaves transparent skip the LUT fetch
    // (glsl/lib/transfer_function.glsl): the same test as the ESS bricks', per sample.
    defines["VALUE_BINS"] = "1";
    // Filtered in windows before they are integrated, where the loop limit leaves room.
    if (sampleWindows) defines["VISIBLE_WINDOWS"] = "1";
  }
  // Full precision through texture filtering where this driver filters 16-bit textures exactly
  // (u8 volumes then go up widened), else from eight texelFetch per sample.
  const bool exactFiltering = gl::filtersExactly(glctx);
  const bool manualFiltering = volumePrecision.value() == VolumePrecision::Full && !exactFiltering;
  if (manualFiltering) defines["FULL_PRECISION"] = "1";
  // The voxel a sample falls in: by texelFetch at full precision, else through a nearest
  // sampler (the brick pool then takes that voxel's brick's slot).
  if (nearest) defines["NEAREST_VOXEL"] = "1";
  // Over ranks, each renders its piece into a float partial image without background; the
  // picture takes the format asked for when the partials are composited.
  GpuState& gs = *gpu_;
  // A view-parallel run renders whole views (the entry points of other ranks' views miss);
  // only a data-parallel one renders in pieces.
  auto* service = ctx.has<distributed::DistributedRender>()
                      ? &ctx.get<distributed::DistributedRender>()
                      : nullptr;
  gs.ranks = service && !service->splitsViews() ? service : nullptr;
  gs.viewRanks = service && service->splitsViews() ? service : nullptr;
  if (gs.viewRanks) gs.pieceStart = std::chrono::steady_clock::now();
  if (gs.ranks) definePiece(*vol, info.get(), defines);
  const bool rgba8 = !gs.ranks && outputFormat.value() == OutputFormat::RGBA8;
  defines["OUTPUT_FORMAT"] = rgba8 ? "rgba8" : "rgba32f";

  // The volume on the GPU: a brick pool, or one dense texture.
  GpuState& g = *gpu_;
  const bool usePool = volumeSampling.value() == VolumeSampling::Pool;
  std::shared_ptr<const gl::VolumeTexture> volTex;
  if (vol->hasColour()) {
    if (usePool) {
      throw Error(
          "the volume carries colour (component: colour), which the brick pool does not "
          "hold: set volumeSampling: dense to render it",
          volumeSampling.errorContext());
    }
    defines["COLOUR_VOLUME"] = "1";
  }
  // Precomputed gradients where the voxels' differences equal the samples' (texture
  // filtering, every voxel finite): a dense texture of them, or the pool's gradient slots.
  const bool wantGradients =
      shading.get() && gradients.value() == Gradients::Precomputed && !manualFiltering && !nearest;
  if (usePool) {
    prepareBrickPool(glctx, *vol, info, wantGradients && vol->nonFiniteCount() == 0);
    defines["VOLUME_POOL"] = "1";
    if (g.pool->hasInvalidVoxels()) defines["POOL_INVALID_VOXELS"] = "1";
  } else {
    g.pool.reset();
    // In pieces, the GPU holds only the voxels the piece's samples read.
    volTex = gs.ranks ? pieceTexture(glctx, *vol, exactFiltering)
                      : gl::volumeTexture(*vol, glctx, exactFiltering);
    if (gs.ranks) defines["VOLUME_SUBBOX"] = "1";
    if (volTex->hasInvalidVoxels) defines["INVALID_VOXELS"] = "1";
  }
  if (gs.ranks) {
    gs.pieceVolumeBytes = usePool ? g.pool->poolBytes() : volTex->texture->byteSize();
    // Read and discard decodes the whole file: "whole" in the table.
    const VoxelRegionReader* reader = vol->regionReader();
    gs.ranks->recordFileBytes(reader && !reader->readsWholeFile()
                                  ? static_cast<long long>(vol->bytesReadOnDemand())
                                  : -1);
  }
  // The volume the dense textures are made of: the piece's voxels in pieces.
  const Volume& textured = gs.ranks && !usePool ? *g.pieceVolume : *vol;
  const bool precomputedGradients =
      wantGradients && (usePool ? g.pool->hasGradients() : !volTex->hasInvalidVoxels);
  if (precomputedGradients) defines["GRADIENT_TEXTURE"] = "1";
  // A caster that fixes each invocation's pool brick (POOL_FIXED_BRICK) may do so when shaded
  // only where the gradients are fetched at the sample itself, from the pool's gradient slots:
  // differences on the fly read a voxel beyond the brick.
  if (shading.get() && !precomputedGradients) defines.erase("POOL_FIXED_BRICK");
  Dispatch d;
  d.program = ctx.get<gl::ShaderCache>().compute(shader, defines);
  takeResourcesInvalid();
  d.size = entryImg->size();
  d.format = rgba8 ? PixelFormat::RGBA8 : PixelFormat::RGBA32F;
  d.output = std::make_shared<gl::Texture>(GL_TEXTURE_2D, rgba8 ? GL_RGBA8 : GL_RGBA32F,
                                           glm::ivec3(d.size, 1), GL_LINEAR);
  const auto lutData = prepareClassification(glctx, tf);
  setSamplingUniforms(*d.program, *vol, volTex.get(), lutData);
  if (gs.ranks) {
    if (!ownsSamplesByBrick()) {
      const auto piece = distributed::pieceBounds(*gs.partition, gs.ranks->rank(),
                                                  vol->dimensions(), pieceBrickSize(info.get()));
      d.program->set("pieceLo", piece.lo);
      d.program->set("pieceHi", piece.hi);
    }
    if (!usePool) {
      // Texture space of the whole volume to that of the piece's voxels.
      const glm::vec3 sub(g.pieceBoxHi - g.pieceBoxLo);
      d.program->set("subBoxScale", glm::vec3(vol->dimensions()) / sub);
      d.program->set("subBoxOffset", -glm::vec3(g.pieceBoxLo) / sub);
      d.program->set("subBoxLo", g.pieceBoxLo);
      d.program->set("volumeDims", vol->dimensions());
    }
    d.program->set("background", glm::vec4(0.0f));  // behind the composited picture only
    gs.pieceStart = std::chrono::steady_clock::now();
  }
  if (defines.count("VALUE_BINS")) {
    const std::uint64_t bins = ess::contributesMask(tf, 64, transferFunctionResolution.get())[0];
    glProgramUniform2ui(d.program->id(), d.program->location("contributingBins"),
                        static_cast<GLuint>(bins & 0xffffffffu), static_cast<GLuint>(bins >> 32));
  }

  // Bindings (voxflow/gl/bindings.hpp).
  gl::imageTexture(*entryImg)->bind(gl::binding::TEX_ENTRY_POINTS);
  gl::imageTexture(*exitImg)->bind(gl::binding::TEX_EXIT_POINTS);
  if (usePool) {
    g.pool->bind(*d.program, gl::binding::TEX_VOLUME, gl::binding::TEX_PAGE_TABLE,
                 gl::binding::TEX_GRADIENT);
  } else {
    volTex->texture->bind(gl::binding::TEX_VOLUME);
  }
  if (vol->hasColour()) gl::colourTexture(*vol, glctx)->texture->bind(gl::binding::TEX_COLOUR);
  if (precomputedGradients && !usePool) {
    gl::gradientTexture(textured, glctx)->texture->bind(gl::binding::TEX_GRADIENT);
  }
  g.lut->bind(gl::binding::TEX_TRANSFER_FUNCTION);
  if (g.prefix) g.prefix->bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_TF_PREFIX);
  if (nearest && !manualFiltering) {
    // A sampler on the volume's unit overrides the texture's linear filtering (the page table
    // is nearest anyway); publishOutput takes it off again.
    if (!g.nearest || g.nearestContext != glctx.identity()) {
      g.nearest = std::make_shared<gl::Sampler>(GL_NEAREST);
      g.nearestContext = glctx.identity();
    }
    g.nearest->bind(gl::binding::TEX_VOLUME);
    if (vol->hasColour()) g.nearest->bind(gl::binding::TEX_COLOUR);
  }
  d.output->bindImage(gl::binding::IMG_OUTPUT, GL_WRITE_ONLY);
  return d;
}

RaycasterBase::LoopRate RaycasterBase::measureSamplingLoop(EvaluationContext& ctx, LoopStage stage,
                                                           int repetitions,
                                                           std::shared_ptr<Image>* loopImage) {
  // The ESS info feeds the brick pool where the caster samples through one, so the loop finds
  // the pool the caster renders with (one without it would be built and thrown away).
  std::shared_ptr<const ess::BrickInfo> info;
  if (auto* port = dynamic_cast<DataInport<ess::BrickInfo>*>(inport("brickInfo"))) {
    info = port->data();
  }
  gl::ShaderDefines defines{{"LOOP_STAGE", std::to_string(static_cast<int>(stage))}};
  const Dispatch d = prepareDispatch(ctx, "sampling_loop.comp", defines, info);
  const LoopRays rays = loopRays(*volume.data(), samplingRate.get());
  d.program->set("loopDirection", glm::vec3(0.0f, 0.0f, static_cast<float>(1.0 / rays.depth)));
  d.program->set("loopSamples", rays.samples);
  LoopRate rate;
  rate.samples = static_cast<double>(rays.samples) * d.size.x * d.size.y;
  for (int i = 0; i < std::max(repetitions, 1); ++i) {
    glFinish();
    const auto t0 = std::chrono::steady_clock::now();
    d.program->dispatchCovering(glm::ivec3(d.size, 1), glm::ivec3(8, 8, 1));
    glFinish();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    rate.ms = i == 0 ? ms : std::min(rate.ms, ms);
  }
  gl::Sampler::unbind(gl::binding::TEX_VOLUME);
  gl::Sampler::unbind(gl::binding::TEX_COLOUR);
  gl::checkError("the sampling loop");
  if (loopImage) {
    glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT);
    *loopImage = gl::imageFromTexture(d.output, d.format);
  }
  return rate;
}

bool RaycasterBase::cpuLoopCovers() const {
  const auto vol = volume.data();
  return vol && !vol->hasColour() && vol->nonFiniteCount() == 0 && !shading.get() &&
         classification.value() == Classification::Pointwise &&
         volumeFilter.value() == VolumeFilter::Linear && entry.data();
}

RaycasterBase::LoopRate RaycasterBase::measureCpuSamplingLoop(int repetitions,
                                                              std::shared_ptr<Image>* loopImage,
                                                              std::string* instructionSet) const {
  if (!cpuLoopCovers()) {
    throw Error(
        "the C++ sampling loop covers point-sampled, unshaded grey volumes of finite "
        "values with linear filtering only, after a render",
        {{}, 0, identifier(), {}});
  }
  const Volume& vol = *volume.data();
  const glm::ivec2 size = entry.data()->size();
  // The normalised value of every voxel, as the texture holds it (NaN stays NaN: transparent).
  std::vector<float> values(vol.voxelCount());
  const ValueRange r = vol.valueRange();
  const double width = r.max > r.min ? r.max - r.min : 1.0;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, values.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& b) {
                      for (std::size_t i = b.begin(); i < b.end(); ++i) {
                        values[i] = static_cast<float>((vol.voxelAsDouble(i) - r.min) / width);
                      }
                    });
  const auto lut = classificationFor(vol).opticalDepthLut(transferFunctionResolution.get());
  const LoopRays rays = loopRays(vol, samplingRate.get());
  detail::CpuSamplingLoop loop;
  loop.values = values.data();
  loop.dims = vol.dimensions();
  loop.lut = lut.data();
  loop.lutSize = static_cast<int>(lut.size());
  loop.stepRatio = static_cast<float>(1.0 / samplingRate.get());
  loop.sampleStep = static_cast<float>(rays.dt / rays.depth);
  loop.samples = rays.samples;
  loop.rays = size;
  LoopRate rate;
  rate.samples = static_cast<double>(loop.samples) * size.x * size.y;
  std::vector<float> rgba;
  for (int i = 0; i < std::max(repetitions, 1); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string isa = detail::runCpuSamplingLoop(loop, &rgba);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    rate.ms = i == 0 ? ms : std::min(rate.ms, ms);
    if (instructionSet) *instructionSet = isa;
  }
  if (loopImage) {
    auto img = std::make_shared<Image>(size, PixelFormat::RGBA32F);
    img->setColor(std::move(rgba));
    *loopImage = std::move(img);
  }
  return rate;
}

double RaycasterBase::activeShare(const ess::BrickInfo& info) {
  const ess::BrickStatistics& s = *info.stats;
  double voxels = 0.0;
  for (std::size_t i = 0; i < s.brickCount(); ++i) {
    if (!info.active[i]) continue;
    const glm::ivec3 b = s.coord(i);
    const glm::dvec3 n(s.lastVoxel(b) - s.firstVoxel(b) + 1);
    voxels += n.x * n.y * n.z;
  }
  const glm::dvec3 dims(s.volumeDims);
  return voxels / (dims.x * dims.y * dims.z);
}

bool RaycasterBase::chooseMarch(EvaluationContext& ctx, const ess::BrickInfo& info,
                                double threshold, const char* how) {
  const double share = activeShare(info);
  const int march = share > threshold ? 1 : 0;
  if (march != marching_ && ctx.log) {
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "%s: active bricks hold %.1f%% of the voxels (marchAboveOccupancy %.0f%%): %s",
                  identifier().c_str(), 100.0 * share, 100.0 * threshold,
                  march ? how : "skipping empty space");
    ctx.log(buf);
  }
  marching_ = march;
  return march == 1;
}

bool RaycasterBase::marchIfDense(EvaluationContext& ctx,
                                 const std::shared_ptr<const ess::BrickInfo>& info,
                                 double threshold, bool counting, int samplesChannel,
                                 DataOutport<Image>& statistics) {
  if (!chooseMarch(ctx, *info, threshold, "every sample, no traversal")) return false;
  gl::ShaderDefines defines{{"SAMPLES_CHANNEL", std::to_string(samplesChannel)}};
  if (counting) defines["TRAVERSAL_STATISTICS"] = "1";
  const Dispatch d = prepareDispatch(ctx, "volume_raycaster.comp", defines, info);
  finishDispatch(d, counting, statistics);
  return true;
}

void RaycasterBase::finishDispatch(const Dispatch& d) {
  d.program->dispatchCovering(glm::ivec3(d.size, 1), glm::ivec3(16, 16, 1));
  publishOutput(d);
}

void RaycasterBase::finishDispatch(const Dispatch& d, bool counting,
                                   DataOutport<Image>& statistics) {
  std::shared_ptr<gl::Texture> tex;
  if (counting) {
    tex =
        std::make_shared<gl::Texture>(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(d.size, 1), GL_NEAREST);
    tex->bindImage(gl::binding::IMG_STATISTICS, GL_WRITE_ONLY);
  }
  finishDispatch(d);
  if (counting) {
    statistics.setData(gl::imageFromTexture(tex, PixelFormat::RGBA32F));
  } else {
    statistics.clear();
  }
}

int RaycasterBase::pieceBrickSize(const ess::BrickInfo* info) {
  return info ? info->stats->brickSize : kPieceBrickSize;
}

void RaycasterBase::definePiece(const Volume& vol, const ess::BrickInfo* info,
                                gl::ShaderDefines& defines) {
  GpuState& g = *gpu_;
  const int brick = pieceBrickSize(info);
  g.pieceBrickSize = brick;
  const glm::ivec3 grid = info ? info->stats->gridDims : (vol.dimensions() + brick - 1) / brick;
  std::vector<double> weights;
  if (info) {
    weights.reserve(info->active.size());
    for (std::uint8_t a : info->active) weights.push_back(a ? 1.0 : kInactiveBrickWeight);
  }
  g.partition = std::make_unique<distributed::KdPartition>(grid, g.ranks->ranks(), weights);
  const distributed::BrickBox& box = g.partition->piece(g.ranks->rank());
  g.pieceBricks = box.count();
  g.pieceActive = g.pieceBricks;
  if (info) {
    g.pieceActive = 0;
    for (int z = box.lo.z; z < box.hi.z; ++z) {
      for (int y = box.lo.y; y < box.hi.y; ++y) {
        for (int x = box.lo.x; x < box.hi.x; ++x) {
          g.pieceActive += info->active[info->stats->index(glm::ivec3(x, y, z))] ? 1 : 0;
        }
      }
    }
  }
  g.pictureFormat =
      outputFormat.value() == OutputFormat::RGBA8 ? PixelFormat::RGBA8 : PixelFormat::RGBA32F;
  if (!ownsSamplesByBrick()) defines["VOLUME_PIECE"] = "1";
}

const distributed::BrickBox* RaycasterBase::pieceOfThisRank() const {
  const GpuState& g = *gpu_;
  return g.ranks && g.partition ? &g.partition->piece(g.ranks->rank()) : nullptr;
}

std::shared_ptr<Image> RaycasterBase::compositePieces(std::shared_ptr<Image> partial) {
  GpuState& g = *gpu_;
  distributed::PartialImage p;
  p.rgba = partial->color();  // reads back: the render is done
  g.ranks->recordRender(
      g.pieceBricks, g.pieceActive, g.pieceVolumeBytes,
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - g.pieceStart)
          .count());
  p.size = partial->size();
  p.entry = entry.data();
  p.exit = exit.data();
  p.partition = g.partition.get();
  const glm::dvec4 bg = background.get();
  p.background = glm::vec4(glm::dvec4(glm::dvec3(bg) * bg.a, bg.a));
  p.format = g.pictureFormat;
  p.ertThreshold = static_cast<float>(ertThreshold.get());
  auto picture = g.ranks->composite(p);
  // Only the root holds the picture; the others publish their partial (their exports are off).
  return picture ? picture : partial;
}

void RaycasterBase::publishOutput(const Dispatch& d) {
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT |
                  GL_TEXTURE_UPDATE_BARRIER_BIT);
  gl::Sampler::unbind(gl::binding::TEX_VOLUME);
  gl::Sampler::unbind(gl::binding::TEX_COLOUR);
  std::shared_ptr<Image> out = gl::imageFromTexture(d.output, d.format);
  if (GpuState& g = *gpu_; g.ranks) {
    out = compositePieces(std::move(out));
  } else if (g.viewRanks) {
    out->setViewLayout(entry.data() ? entry.data()->viewLayout() : nullptr);
    int views = 0;
    const int count = out->viewLayout() ? out->viewLayout()->viewCount() : 1;
    for (int v = 0; v < count; ++v) views += g.viewRanks->ownsView(v) ? 1 : 0;
    g.viewRanks->recordViews(views, std::chrono::duration<double, std::milli>(
                                        std::chrono::steady_clock::now() - g.pieceStart)
                                        .count());
    // Only the root holds the picture; the others publish their own views (exports are off).
    if (auto picture = g.viewRanks->gatherViews(*out)) out = std::move(picture);
  }
  // The rendering holds the views its entry points hold (a quilt stays a quilt downstream).
  if (auto e = entry.data()) out->setViewLayout(e->viewLayout());
  image.setData(std::move(out));
}

}  // namespace voxflow
