#pragma once
// What every ray caster shares (docs/conventions.md §5): its ports for volume and entry/exit
// points, the properties that define the rendered image (transfer function, sampling rate, early
// termination, shading, background, output format, volume storage), the description the
// reference renderer and `voxflow compare` read, and the GL set-up of a ray-casting dispatch:
// volume storage (dense texture or brick pool), transfer-function LUT, common uniforms and
// bindings. A ray caster adds its own ports, properties and shader on top.
//
// GLSL side: glsl/lib/raycasting.glsl declares what prepareDispatch() binds and sets.
#include <memory>
#include <string>

#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/core/render_description.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/distributed/partition.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow {
namespace gl {
class Texture;
class BrickPool;
class Sampler;
class Context;
struct VolumeTexture;
struct ContextToken;
}  // namespace gl

// The choices of RaycasterBase's option properties (their workspace names in the .cpp).
enum class OutputFormat { RGBA32F, RGBA8 };
enum class VolumeSampling { Dense, Pool };
enum class VolumeFilter { Linear, Nearest };
enum class VolumePrecision { Full, Hardware };
enum class Gradients { Precomputed, OnTheFly };

// A ray caster that can count the samples its rays take: with its counting property on it writes
// a statistics image (RGBA32F) with the samples of each ray in one channel. `voxflow bench`
// renders once more with it on (untimed) to report samples per second.
class SampleCounting {
 public:
  virtual BoolProperty& countingProperty() = 0;
  virtual DataOutport<Image>& statisticsPort() = 0;
  virtual int samplesChannel() const = 0;  // 0 to 3: R, G, B, A

 protected:
  ~SampleCounting() = default;
};

class RaycasterBase : public Processor, public ReferenceComparable {
 public:
  RenderDescription renderDescription() const override;
  // Settings that contradict each other (checkSettings), and an ESS info generator on the inport
  // "brickInfo" must classify for a transfer function that covers this caster's
  // (ess::requireClassificationCovered), checked from the properties.
  void checkStatically() const override;

  // The sampling loop of this ray caster's shader variant (its shading, classification, storage
  // and precision as set) alone, on its current inputs (glsl/sampling_loop.comp,
  // docs/performance.md): rays along the volume's z axis, one per pixel of the entry image, all
  // taking the same number of samples, with no entry/exit points, traversal or early
  // termination. The most samples per second this driver takes for this work. Stages cut the
  // work short to split its cost. Needs a GL context and the inputs of a render; the best of
  // `repetitions` dispatches is kept.
  // The share (marchIfDense's measure) of the volume's voxels in active bricks.
  static double activeShare(const ess::BrickInfo& info);
  // What the last marchIfDense chose (-1: not asked yet, 0: skipping, 1: marching).
  int marching() const { return marching_; }

  enum class LoopStage { Fetch = 1, Classify = 2, Sample = 3 };
  struct LoopRate {
    double samples = 0;  // per dispatch
    double ms = 0;       // the fastest dispatch, wall time to glFinish
    double samplesPerSecond() const { return ms > 0 ? samples / (ms / 1000.0) : 0.0; }
  };
  LoopRate measureSamplingLoop(EvaluationContext& ctx, LoopStage stage, int repetitions = 3,
                               std::shared_ptr<Image>* loopImage = nullptr);
  // The same loop at stage Sample in C++ on this CPU's SIMD units (AVX2 and FMA where the CPU
  // has them, on every thread; src/sampling_loop_cpu.cpp), over a float copy of the volume: how
  // far the driver's compiler is from what this CPU can do with the loop. Point-sampled,
  // unshaded grey volumes of finite values with linear filtering only (cpuLoopCovers); throws
  // otherwise. `loopImage` receives the rays' colours (for comparison with the GL loop's).
  bool cpuLoopCovers() const;
  LoopRate measureCpuSamplingLoop(int repetitions = 3, std::shared_ptr<Image>* loopImage = nullptr,
                                  std::string* instructionSet = nullptr) const;

  DataInport<Volume> volume{"volume", "The volume to render."};
  DataInport<Image> entry{"entry",
                          "Entry points (from EntryExitPoints, or MultiViewEntryExitPoints for a "
                          "quilt of views)."};
  DataInport<Image> exit{"exit", "Exit points (from the same processor as the entry points)."};
  DataOutport<Image> image{"image", "Premultiplied linear RGBA rendering (RGBA32F or RGBA8)."};

  TransferFunctionProperty transferFunction;
  FloatProperty samplingRate;
  FloatProperty ertThreshold;
  BoolProperty shading;
  FloatProperty ambient;
  FloatProperty diffuse;
  FloatProperty specular;
  FloatProperty shininess;
  ColorProperty background;
  CameraProperty camera;
  IntProperty transferFunctionResolution;
  EnumProperty<OutputFormat> outputFormat;
  EnumProperty<VolumeSampling> volumeSampling;
  IntProperty poolBrickSize;
  BoolProperty poolStreaming;
  EnumProperty<VolumeFilter> volumeFilter;
  EnumProperty<Classification> classification;
  EnumProperty<VolumePrecision> volumePrecision;
  IntProperty refinement;
  EnumProperty<Gradients> gradients;

 protected:
  // Throws where properties contradict each other whatever the data (refinement without
  // pre-integration, a pre-integration table too large, ...): validate and every render check it.
  void checkSettings() const;
  // The chords' tolerance of adaptive refinement (normalised value).
  double refineTolerance() const;

  // Adds the shared ports (volume, entry, exit, image) and properties, in that order.
  RaycasterBase();
  ~RaycasterBase() override;

  struct Dispatch {
    std::shared_ptr<gl::Program> program;
    std::shared_ptr<gl::Texture> output;
    glm::ivec2 size{0};
    PixelFormat format = PixelFormat::RGBA32F;
  };
  // Prepares `shader` (extra `defines` on top of the shared ones) for a dispatch over the entry
  // image: uploads the volume (dense, or through a brick pool holding the bricks `info` marks
  // active; every brick without `info`) and the LUT, sets the shared uniforms, binds texture
  // units 0-5 and image unit 0. Texture unit 6 and up, image unit 1 and up and every buffer
  // binding are free for the caller.
  Dispatch prepareDispatch(EvaluationContext& ctx, const std::string& shader,
                           gl::ShaderDefines defines,
                           const std::shared_ptr<const ess::BrickInfo>& info);
  // What the last prepareDispatch() sent to the brick pool (nothing when the pool was current).
  struct PoolUpload {
    std::size_t bricks = 0;
    std::size_t bytes = 0;
    std::size_t resident = 0;  // bricks the pool holds after the upload
    bool streamed = false;     // only changed and newly resident bricks (BrickPool::update)
    double ms = 0;             // CPU time of the upload calls
  };
  const PoolUpload& poolUpload() const { return poolUpload_; }
  // The most samples one shader loop of this ray caster takes along a ray (world length of
  // the longest run, divided by the step): the volume's diagonal by default; a ray caster that
  // loops per brick says less. Checked against the driver's loop limit before each dispatch.
  virtual double longestSampleRun(const Volume& vol, const ess::BrickInfo* info) const;
  // The loop iterations a ray's traversal needs at least beyond its samples: none by default.
  // Drivers with a loop limit count them too; a traversal that may run longer caps itself at
  // loopBudgetLeft() and marches the rest.
  virtual double traversalLoopIterations(const Volume&, const ess::BrickInfo*) const { return 0.0; }
  // Whether the shader takes its point samples through takeWindow (glsl/lib/raycasting.glsl),
  // which filters them in windows before it integrates them (VISIBLE_WINDOWS).
  virtual bool takesSampleWindows() const { return true; }
  // Loop iterations the driver's limit leaves a ray beyond its samples, from the last
  // prepareDispatch(): infinite where the driver has no limit.
  double loopBudgetLeft() const { return loopBudgetLeft_; }
  // Over ranks (docs/distributed.md), a ray caster renders the samples of its rank's piece.
  // It owns them by each sample's position in the piece's box (VOLUME_PIECE, the default), or
  // by the brick that owns each sample, rendering the piece's bricks alone (the piece's box is
  // made of whole bricks of the ESS grid, so the two split the same way).
  virtual bool ownsSamplesByBrick() const { return false; }
  // Over ranks, after prepareDispatch(): this rank's piece (bricks of the ESS grid); null in a
  // run on one process.
  const distributed::BrickBox* pieceOfThisRank() const;
  // Runs `d` over the image (8x8 work groups) and publishes the result on `image`.
  void finishDispatch(const Dispatch& d);
  // finishDispatch for a ray caster with a counting shader variant: with `counting`, an RGBA32F
  // image the size of d's is bound to IMG_STATISTICS for the shader and published on
  // `statistics` afterwards; without, `statistics` is cleared.
  void finishDispatch(const Dispatch& d, bool counting, DataOutport<Image>& statistics);
  // Publishes d.output on `image` (for ray casters that fill it their own way).
  void publishOutput(const Dispatch& d);

  // The occupancy-driven choice of the empty-space-skipping casters (docs/performance.md): where
  // the active bricks hold more than `threshold` of the volume's voxels, skipping saves fewer
  // samples than its traversal costs, so the caster renders as VolumeRaycaster does (its shader,
  // every sample, the same image) and returns true; else returns false and renders nothing.
  // Counting, the statistics image carries the samples in `samplesChannel`, 0 elsewhere. Logs
  // when the choice changes.
  bool marchIfDense(EvaluationContext& ctx, const std::shared_ptr<const ess::BrickInfo>& info,
                    double threshold, bool counting, int samplesChannel,
                    DataOutport<Image>& statistics);
  // marchIfDense's choice alone, for a caster that marches its own way (`how`, for the log):
  // true where the active bricks hold more than `threshold` of the voxels.
  bool chooseMarch(EvaluationContext& ctx, const ess::BrickInfo& info, double threshold,
                   const char* how);

 private:
  // prepareDispatch's parts.
  // The transfer function on `vol`'s normalised value (points in data units resolved for its
  // value range): what every classification of this caster uses.
  TransferFunction classificationFor(const Volume& vol) const;
  void checkInputs(const Volume& vol, const Image& entryImg, const Image& exitImg,
                   const ess::BrickInfo* info) const;
  // Throws where the longest ray would pass the driver's loop limit; true where point samples
  // may go in filtering windows (sets loopBudgetLeft_).
  bool checkLoopLimit(const gl::Context& glctx, const Volume& vol, const ess::BrickInfo* info);
  // Rendering in pieces: the voxels [lo, hi) that the samples of this rank's piece may read
  // (the piece's bricks with the apron filtering, gradients and pre-integration reach; empty
  // for an empty piece), and the dense texture of just those.
  std::pair<glm::ivec3, glm::ivec3> pieceVoxelBox(const Volume& vol) const;
  std::shared_ptr<const gl::VolumeTexture> pieceTexture(const gl::Context& glctx, const Volume& vol,
                                                        bool widenU8);
  // Throws ErrorKind::Resource, naming the rank and the piece, when the voxels [lo, hi), at
  // `bytesPerPieceVoxel` each (host voxels, and texels where they go to a texture), exceed the
  // memory budget.
  void requirePieceMemory(const Volume& vol, glm::ivec3 lo, glm::ivec3 hi,
                          std::size_t bytesPerPieceVoxel) const;
  // With `gradients`, the pool also holds the voxels' gradients (gl::BrickPool).
  void prepareBrickPool(gl::Context& glctx, const Volume& vol,
                        const std::shared_ptr<const ess::BrickInfo>& info, bool withGradients);
  // Uploads the LUT (and the prefix integrals when pre-integrated); returns the LUT's entries.
  std::vector<glm::vec4> prepareClassification(const gl::Context& glctx,
                                               const TransferFunction& tf);
  // Over ranks: this rank's piece (the partition of the ESS bricks, or of bricks of 32) and the
  // shader's VOLUME_PIECE; after the render, the partial images composited (the picture on the
  // root rank, the partial elsewhere).
  static int pieceBrickSize(const ess::BrickInfo* info);
  void definePiece(const Volume& vol, const ess::BrickInfo* info, gl::ShaderDefines& defines);
  std::shared_ptr<Image> compositePieces(std::shared_ptr<Image> partial);
  // Clears the residency of the pool bricks (of `grid`) too far from this rank's piece to be read.
  void keepPieceBricks(const Volume& vol, const ess::BrickStatistics& grid,
                       std::vector<std::uint8_t>& resident, int apron) const;
  void setSamplingUniforms(const gl::Program& program, const Volume& vol,
                           const gl::VolumeTexture* volTex,
                           const std::vector<glm::vec4>& lutData) const;

  // The GL resources kept between frames (in the .cpp: casters never touch them).
  struct GpuState;
  std::unique_ptr<GpuState> gpu_;
  PoolUpload poolUpload_;
  double loopBudgetLeft_ = 0.0;
  int marching_ = -1;
};

// The property of the ESS casters that sets marchIfDense's threshold.
inline constexpr const char* kMarchAboveOccupancyHelp =
    "Skip empty space only while the active bricks hold at most this share of the volume's "
    "voxels; above it, render every sample as VolumeRaycaster does (the same image), since the "
    "traversal then costs more than it saves: on llvmpipe the casters broke even at about half "
    "(docs/performance.md). 1: always skip.";

}  // namespace voxflow
