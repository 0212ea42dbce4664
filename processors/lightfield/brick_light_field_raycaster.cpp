#include "lightfield/brick_light_field_raycaster.hpp"

#include <chrono>
#include <cstdio>
#include <limits>

#include "voxflow/core/background.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow {

namespace {
// A sub-buffer atlas beyond this many pixels (16 bytes each) is refused with an error.
constexpr std::size_t kMaxSubBufferPixels = std::size_t{64} << 20;
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

const ProcessorInfo& BrickLightFieldRaycaster::processorInfo() {
  static const ProcessorInfo info{
      "BrickLightFieldRaycaster",
      "Brick Light-Field Raycaster",
      "raycasting",
      "The brick-based light-field ray caster (thesis §5.3). The CPU orders the active bricks "
      "once (by distance from the camera plane's centre), makes per view a front-to-back "
      "render list with screen rectangles, and groups each list into sub-buffers that keep the "
      "compositing order (modules/lightfield). The GPU then ray casts each brick into the views "
      "it shows in, a brick's views side by side, each sample going to the brick its position "
      "falls in, so the samples are exactly brute force's; jobs (a brick in one view) that never "
      "write the same sub-buffer pixel share a dispatch (a pass, passPlan), so a frame takes "
      "about as many dispatches as the most bricks one pixel sees, not one per brick. A last "
      "pass composites each view's sub-buffers front to back. Early ray termination acts "
      "within a sub-buffer only (a later sub-buffer cannot know what lies in front of it), so "
      "it may composite up to 1 - ertThreshold more light than brute force; so ertThreshold "
      "defaults to 1 here (lossless: brute force's image), and 0.99 is a speed option. Needs "
      "entry points "
      "that carry their views (MultiViewEntryExitPoints, or EntryExitPoints for one view).",
      false,
      true};
  return info;
}

BrickLightFieldRaycaster::BrickLightFieldRaycaster()
    : subBufferGrowth("subBufferGrowth", "Sub-buffer growth", 1.0, 1.0, 1e9,
                      "A brick shares a sub-buffer only while the grown buffer stays within this "
                      "many times the area its bricks' projections would take one buffer each. "
                      "1: the atlas never exceeds one buffer per brick projection; large: fewest "
                      "sub-buffers (less compositing, more memory)."),
      passPlan("passPlan", "Pass plan",
               {{PassPlan::ByView, "byView",
                 "Each job (a brick in one view) in the first pass after the jobs before it in "
                 "its view's front-to-back list that write the same pixels; a view's bricks "
                 "share one sub-buffer wherever that takes no more memory than one buffer per "
                 "brick (no sub-buffers to composite, early termination as brute force's)."},
                {PassPlan::ByBrick, "byBrick",
                 "A brick's views in one pass (the thesis's brick-major order: a brick read once "
                 "for all views); sub-buffers then also follow the overall brick order, so there "
                 "are more of them to composite."},
                {PassPlan::OneBrickEach, "oneBrickEach",
                 "One pass per brick, the thesis's loop (for comparison: a GPU synchronisation "
                 "per brick)."}},
               PassPlan::ByView,
               "How the brick passes are grouped into dispatches; every plan gives each pixel "
               "its bricks front to back, so the samples and their order are the same.") {
  addPort(brickInfo);
  addProperty(subBufferGrowth);
  addProperty(passPlan);
  // Lossless by default: early termination acts per sub-buffer here, so at 0.99 it composites up
  // to 1% more light than brute force (2.5/255 on a few per cent of pixels); 0.99 is the speed
  // option.
  ertThreshold.setDefault(1.0);
  ertThreshold.resetToDefault();
  // Only the active bricks on the GPU (thesis §5.3): the brick pool, in bricks of poolBrickSize
  // whatever the ESS brick size.
  volumeSampling.setDefault("pool");
  volumeSampling.resetToDefault();
}

double BrickLightFieldRaycaster::longestSampleRun(const Volume& vol,
                                                  const ess::BrickInfo* info) const {
  if (!info) return RaycasterBase::longestSampleRun(vol, info);
  const glm::dvec3 brick =
      glm::min(glm::dvec3(info->stats->brickSize + 2), glm::dvec3(vol.dimensions())) /
      glm::dvec3(vol.dimensions());
  return glm::length(glm::dmat3(vol.textureToWorld()) * brick);
}

// The brick schedule of this frame: made ahead while the previous frame rendered when that
// frame's ESS info promised this one, else now; and the next frame's started in the background
// when its ESS info is on its way.
std::shared_ptr<const lightfield::BrickSchedule> BrickLightFieldRaycaster::scheduleFor(
    const ess::BrickInfo& info, const Volume& vol, const ViewLayout& layout, bool& madeAhead) {
  std::shared_ptr<const lightfield::BrickSchedule> schedule;
  if (const auto l = lookahead_.take([&](const Lookahead& a) {
        return a.info == info.identity && a.textureToWorld == vol.textureToWorld() &&
               a.layout == layout && a.growth == subBufferGrowth.get() && a.order == passOrder();
      })) {
    schedule = l->schedule;
  }
  madeAhead = schedule != nullptr;
  if (!schedule) {
    schedule = std::make_shared<const lightfield::BrickSchedule>(
        lightfield::scheduleBricks(*info.stats, info.active, vol.textureToWorld(), layout,
                                   subBufferGrowth.get(), passOrder()));
  }
  if (info.next.valid()) {
    lookahead_.start([next = info.next, t2w = vol.textureToWorld(), lay = layout,
                      growth = subBufferGrowth.get(),
                      order = passOrder()]() -> std::shared_ptr<Lookahead> {
      std::shared_ptr<ess::BrickInfo> n;
      try {
        n = next.get();
      } catch (...) {
        return nullptr;
      }
      if (!n) return nullptr;
      auto l = std::make_shared<Lookahead>();
      l->info = n->identity;
      l->textureToWorld = t2w;
      l->layout = lay;
      l->growth = growth;
      l->order = order;
      l->schedule = std::make_shared<const lightfield::BrickSchedule>(
          lightfield::scheduleBricks(*n->stats, n->active, t2w, lay, growth, order));
      return l;
    });
  }
  return schedule;
}

lightfield::PassOrder BrickLightFieldRaycaster::passOrder() const {
  return passPlan.value() == PassPlan::ByView ? lightfield::PassOrder::View
                                              : lightfield::PassOrder::Brick;
}

namespace {
// What the GPU passes read, laid out from a schedule: the sub-buffer table and atlas offsets,
// per view its range of the table, the jobs (one per brick and view it shows in, grouped by
// pass, in render order within a pass) and their pixels in chunks of 64, one work group each.
// A pass's jobs' pixels are numbered one after the other (each job's row by row), so a work
// group's invocations are busy whatever the rectangles' shapes: at many views a brick covers a
// few pixels of a view, and one work group per 8x8 tile of each job left most of them idle.
struct JobLists {
  std::vector<glm::ivec4> table;
  std::vector<glm::ivec2> viewRanges;
  std::vector<glm::ivec4> jobs;      // 3 per job; jobs[3 j].x: the job's first pixel number
  std::vector<std::int32_t> chunks;  // per chunk: its first pixel's job
  // Per job pixel, a byte (four to a word, the first in the low bits): its job minus its
  // chunk's first job.
  std::vector<std::uint32_t> jobOffsets;
  std::vector<glm::ivec4> passes;  // per pass: (first chunk, chunks, first pixel, pixel end)
  // The composite's lists: per kCompositeTile x kCompositeTile tile of each view (views in
  // order, tiles row by row), (first entry, count) of the sub-buffers that touch it, in order.
  std::vector<glm::ivec2> tileRanges;
  std::vector<std::int32_t> tileEntries;
  std::size_t pixels = 0, perBrickPixels = 0;
};

constexpr int kChunk = 64;  // the brick shader's work-group size
constexpr int kCell = 8;    // planPasses's overlap cells
// The composite's tiles (glsl/light_field_composite.comp): a pixel tests the sub-buffers that
// touch its tile. At many views a view has hundreds of sub-buffers of a few pixels each; lists
// per 4 x 4 tile, made here once per schedule, replaced lists per 8 x 8 work group that one
// invocation built on the GPU for every frame.
constexpr int kCompositeTile = 4;

// Per tile of each view, the sub-buffers of `table` (view v's are viewRanges[v]) that touch it.
void compositeTileLists(const std::vector<glm::ivec4>& table,
                        const std::vector<glm::ivec2>& viewRanges, glm::ivec2 tileSize,
                        std::vector<glm::ivec2>& ranges, std::vector<std::int32_t>& entries) {
  const glm::ivec2 tiles = (tileSize + kCompositeTile - 1) / kCompositeTile;
  const std::size_t perView = static_cast<std::size_t>(tiles.x) * tiles.y;
  ranges.assign(viewRanges.size() * perView, glm::ivec2(0));
  // Count, then fill in order (each view's sub-buffers in compositing order).
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      std::int32_t at = 0;
      for (glm::ivec2& r : ranges) {
        r.x = at;
        at += r.y;
        r.y = 0;
      }
      entries.assign(static_cast<std::size_t>(at), 0);
    }
    for (std::size_t v = 0; v < viewRanges.size(); ++v) {
      for (int k = viewRanges[v].x; k < viewRanges[v].x + viewRanges[v].y; ++k) {
        const glm::ivec4 r = table[2 * static_cast<std::size_t>(k)];  // (lo, size)
        if (r.z <= 0 || r.w <= 0) continue;
        const glm::ivec2 lo = glm::ivec2(r.x, r.y) / kCompositeTile;
        const glm::ivec2 hi = (glm::ivec2(r.x + r.z, r.y + r.w) - 1) / kCompositeTile;
        for (int ty = lo.y; ty <= hi.y; ++ty) {
          for (int tx = lo.x; tx <= hi.x; ++tx) {
            glm::ivec2& range = ranges[v * perView + static_cast<std::size_t>(ty) * tiles.x + tx];
            if (pass == 1) entries[static_cast<std::size_t>(range.x + range.y)] = k;
            ++range.y;
          }
        }
      }
    }
  }
}

JobLists jobListsFor(const lightfield::BrickSchedule& schedule, const ViewLayout& layout,
                     const lightfield::PassPlan& plan, std::size_t maxPixels) {
  JobLists l;
  // Per view and list entry, its job's three ivec4 (the first pixel number filled in below).
  std::vector<std::vector<glm::ivec4>> jobOf(schedule.views.size());
  struct Listing {
    std::uint32_t view, index;
  };
  std::vector<std::vector<Listing>> listings(schedule.renderOrder.size());
  for (int v = 0; v < layout.viewCount(); ++v) {
    const lightfield::ViewSchedule& vs = schedule.views[static_cast<std::size_t>(v)];
    l.viewRanges.emplace_back(static_cast<int>(l.table.size() / 2),
                              static_cast<int>(vs.subBuffers.size()));
    const glm::ivec2 origin = layout.tileOrigin(v);
    std::vector<glm::ivec4>& jobs = jobOf[static_cast<std::size_t>(v)];
    jobs.resize(3 * vs.bricks.size());
    for (const lightfield::SubBuffer& sb : vs.subBuffers) {
      const glm::ivec2 size = sb.rect.hi - sb.rect.lo;
      l.table.emplace_back(sb.rect.lo, size);
      l.table.emplace_back(static_cast<int>(l.pixels), 0, 0, 0);
      for (std::uint32_t i = sb.first; i < sb.first + sb.count; ++i) {
        const lightfield::PixelRect& r = vs.rects[i];
        jobs[3 * i] = glm::ivec4(v, r.lo, static_cast<int>(vs.bricks[i]));
        jobs[3 * i + 1] = glm::ivec4(r.hi - r.lo, static_cast<int>(l.pixels), size.x);
        jobs[3 * i + 2] = glm::ivec4(sb.rect.lo, origin);
        l.perBrickPixels += static_cast<std::size_t>(r.hi.x - r.lo.x) * (r.hi.y - r.lo.y);
        listings[schedule.renderIndex[vs.bricks[i]]].push_back({static_cast<std::uint32_t>(v), i});
      }
      l.pixels += static_cast<std::size_t>(size.x) * size.y;
      if (l.pixels > maxPixels) {
        throw Error("the sub-buffers would need more than " + std::to_string(maxPixels >> 20) +
                    " M pixels; use larger bricks, smaller tiles or fewer views");
      }
    }
  }
  // Jobs by pass; within a pass in render order, a brick's views one after another (on a GPU,
  // neighbouring work groups then read the same brick).
  std::vector<std::vector<Listing>> passJobs(plan.passes);
  for (const auto& brickListings : listings) {
    for (const Listing& li : brickListings) passJobs[plan.passOf[li.view][li.index]].push_back(li);
  }
  std::int64_t pixel = 0;  // job pixels numbered over all passes
  for (const auto& pass : passJobs) {
    const int firstChunk = static_cast<int>(l.chunks.size());
    const std::int64_t passStart = pixel;
    const int firstJob = static_cast<int>(l.jobs.size() / 3);
    for (const Listing& li : pass) {
      const glm::ivec4* job = &jobOf[li.view][3 * static_cast<std::size_t>(li.index)];
      l.jobs.emplace_back(static_cast<int>(pixel), job[0].y, job[0].z, job[0].w);
      l.jobs.push_back(job[1]);
      l.jobs.push_back(job[2]);
      pixel += static_cast<std::int64_t>(job[1].x) * job[1].y;
      if (pixel > std::numeric_limits<int>::max()) {
        throw Error(
            "the brick passes would ray cast more than 2^31 pixels; use larger bricks, "
            "smaller tiles or fewer views");
      }
    }
    const int jobEnd = static_cast<int>(l.jobs.size() / 3);
    // Each chunk's first job: the last job starting at or before the chunk's first pixel.
    int job = firstJob;
    for (std::int64_t c = passStart; c < pixel; c += kChunk) {
      while (job + 1 < jobEnd && l.jobs[3 * static_cast<std::size_t>(job + 1)].x <= c) ++job;
      l.chunks.push_back(job);
    }
    l.passes.emplace_back(firstChunk, static_cast<int>(l.chunks.size()) - firstChunk,
                          static_cast<int>(passStart), static_cast<int>(pixel));
    l.jobOffsets.resize(static_cast<std::size_t>((pixel + 3) / 4), 0u);
    for (int j = firstJob; j < jobEnd; ++j) {
      const glm::ivec4 head = l.jobs[3 * static_cast<std::size_t>(j)];
      const glm::ivec4 size = l.jobs[3 * static_cast<std::size_t>(j) + 1];
      for (std::int64_t p = head.x; p < head.x + static_cast<std::int64_t>(size.x) * size.y; ++p) {
        const int chunkFirstJob =
            l.chunks[static_cast<std::size_t>(firstChunk + (p - passStart) / kChunk)];
        const auto offset = static_cast<std::uint32_t>(j - chunkFirstJob);  // 0 to kChunk - 1
        l.jobOffsets[static_cast<std::size_t>(p / 4)] |= offset << (8 * (p % 4));
      }
    }
  }
  compositeTileLists(l.table, l.viewRanges, layout.tileSize, l.tileRanges, l.tileEntries);
  return l;
}
}  // namespace

struct BrickLightFieldRaycaster::FrameLists {
  std::uint64_t info = 0;
  glm::dmat4 textureToWorld{1.0};
  ViewLayout layout;
  double growth = 0.0;
  BrickLightFieldRaycaster::PassPlan passPlan = BrickLightFieldRaycaster::PassPlan::ByView;
  std::shared_ptr<const lightfield::BrickSchedule> schedule;
  JobLists lists;
};

void BrickLightFieldRaycaster::process(EvaluationContext& ctx) {
  auto info = brickInfo.require();
  auto vol = volume.require();
  auto entryImg = entry.require();
  const auto layout = entryImg->viewLayout();
  if (!layout || layout->cameras.size() != static_cast<std::size_t>(layout->viewCount()) ||
      layout->imageSize() != entryImg->size()) {
    throw Error(
        "the entry points do not say which views they hold; feed this ray caster from "
        "MultiViewEntryExitPoints or EntryExitPoints");
  }
  // Through the pool and pointwise, every sample of a brick pass lies in the pass's ESS brick, and
  // so does each shaded sample's precomputed gradient (on-the-fly gradients and pre-integration's
  // front samples reach beyond it; prepareDispatch drops the define where gradients are made on
  // the fly): with pool bricks a multiple of the ESS bricks, the pass's pool brick is looked up
  // once, not per sample.
  gl::ShaderDefines defines;
  if (volumeSampling.value() == VolumeSampling::Pool &&
      (!shading.get() || gradients.value() == Gradients::Precomputed) &&
      classification.value() == Classification::Pointwise &&
      volumeFilter.value() == VolumeFilter::Linear &&
      poolBrickSize.get() % info->stats->brickSize == 0) {
    defines["POOL_FIXED_BRICK"] = "1";
  }
  Dispatch d = prepareDispatch(ctx, "light_field_brick.comp", defines, info);

  // CPU: render order, per-view lists, sub-buffers, and the jobs laid out from them; the last
  // frame's when nothing they depend on changed (a light field shown again, or rendered for
  // several outputs), as the octree caster keeps its codes while its brick info stays.
  const auto t0 = Clock::now();
  bool madeAhead = false;
  const distributed::BrickBox* piece = pieceOfThisRank();
  const bool reuse = lastLists_ && !piece && lastLists_->info == info->identity &&
                     lastLists_->textureToWorld == vol->textureToWorld() &&
                     lastLists_->layout == *layout && lastLists_->growth == subBufferGrowth.get() &&
                     lastLists_->passPlan == passPlan.value();
  std::shared_ptr<const FrameLists> frameLists;
  if (!reuse) {
    auto made = std::make_shared<FrameLists>();
    made->info = info->identity;
    made->textureToWorld = vol->textureToWorld();
    made->layout = *layout;
    made->growth = subBufferGrowth.get();
    made->passPlan = passPlan.value();
    if (piece) {
      // Over ranks, the passes of this rank's bricks only (docs/distributed.md).
      std::vector<std::uint8_t> mine = info->active;
      for (std::size_t b = 0; b < mine.size(); ++b) {
        if (!piece->contains(info->stats->coord(b))) mine[b] = 0;
      }
      made->schedule = std::make_shared<const lightfield::BrickSchedule>(lightfield::scheduleBricks(
          *info->stats, mine, vol->textureToWorld(), *layout, subBufferGrowth.get(), passOrder()));
    } else {
      made->schedule = scheduleFor(*info, *vol, *layout, madeAhead);
    }
    // Overlap cells: a pixel by view (a sub-buffer may be the whole view, and coarser cells
    // would chain unrelated bricks into extra passes); 8 by brick (small sub-buffers).
    const lightfield::PassPlan plan =
        passPlan.value() == PassPlan::OneBrickEach
            ? lightfield::onePassPerBrick(*made->schedule)
            : lightfield::planPasses(*made->schedule,
                                     passPlan.value() == PassPlan::ByView ? 1 : kCell);
    made->lists = jobListsFor(*made->schedule, *layout, plan, kMaxSubBufferPixels);
    lastLists_ = piece ? nullptr : made;
    frameLists = made;
  } else {
    frameLists = lastLists_;
  }
  const lightfield::BrickSchedule* schedule = frameLists->schedule.get();
  const JobLists& lists = frameLists->lists;
  stats_ = {};
  stats_.residentBricks = poolUpload().resident;
  stats_.uploadedBricks = poolUpload().bricks;
  stats_.uploadedBytes = poolUpload().bytes;
  stats_.streamed = poolUpload().streamed;
  stats_.uploadMs = poolUpload().ms;
  stats_.views = layout->viewCount();
  stats_.activeBricks = schedule->renderOrder.size();
  stats_.brickProjections = schedule->listedBricks();
  stats_.subBuffers = schedule->subBufferCount();
  stats_.passes = lists.passes.size();
  stats_.subBufferBytes = lists.pixels * 16;
  stats_.oneBufferPerBrickBytes = lists.perBrickPixels * 16;
  stats_.scheduleMs = msSince(t0);
  stats_.scheduledAhead = madeAhead;
  stats_.scheduleReused = reuse;

  const auto t1 = Clock::now();
  gl::Buffer atlas(std::max<std::size_t>(lists.pixels, 1) * 16);
  renderBricks(d, *info, lists.jobs, lists.chunks, lists.jobOffsets, lists.passes, atlas,
               ctx.progress);
  stats_.bricksMs = msSince(t1);
  const auto t2 = Clock::now();
  composite(ctx, d, *layout, lists.table, lists.tileRanges, lists.tileEntries, atlas);
  stats_.compositeMs = msSince(t2);
  if (ctx.log) logStatistics(ctx);
}

// GPU: the passes in order, each after the previous one's writes: one dispatch of one work group
// per chunk of 64 of the pass's job pixels.
void BrickLightFieldRaycaster::renderBricks(
    const Dispatch& d, const ess::BrickInfo& info, const std::vector<glm::ivec4>& jobs,
    const std::vector<std::int32_t>& chunks, const std::vector<std::uint32_t>& jobOffsets,
    const std::vector<glm::ivec4>& passes, const gl::Buffer& atlas,
    const std::function<void(const std::string&)>& progress) const {
  const ess::BrickStatistics& grid = *info.stats;
  const gl::Program& program = *d.program;
  gl::Buffer jobBuffer(std::max<std::size_t>(jobs.size(), 1) * sizeof(glm::ivec4), jobs.data());
  const std::int32_t noChunk = 0;
  const std::uint32_t none = 0;
  gl::Buffer chunkBuffer(std::max<std::size_t>(chunks.size(), 1) * sizeof(std::int32_t),
                         chunks.empty() ? &noChunk : chunks.data());
  gl::Buffer offsetBuffer(std::max<std::size_t>(jobOffsets.size(), 1) * sizeof(std::uint32_t),
                          jobOffsets.empty() ? &none : jobOffsets.data());
  offsetBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_JOB_OFFSETS);
  glClearNamedBufferData(atlas.id(), GL_RGBA32F, GL_RGBA, GL_FLOAT, nullptr);
  jobBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_JOBS);
  chunkBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_CHUNKS);
  atlas.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_SUB_BUFFERS);
  // Pre-integrated only: which bricks are active (a pass takes the sample after its last one
  // when that sample's brick has no pass of its own).
  std::unique_ptr<gl::Buffer> activeBuffer;
  if (classification.value() == Classification::PreIntegrated) {
    std::vector<std::uint32_t> activeBits((info.active.size() + 31) / 32 + 1, 0u);
    for (std::size_t b = 0; b < info.active.size(); ++b) {
      if (info.active[b]) activeBits[b / 32] |= 1u << (b % 32);
    }
    activeBuffer =
        std::make_unique<gl::Buffer>(activeBits.size() * sizeof(std::uint32_t), activeBits.data());
    activeBuffer->bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_ACTIVE_BRICKS);
  }
  program.set("gridScale",
              glm::vec3(glm::dvec3(grid.volumeDims) / static_cast<double>(grid.brickSize)));
  program.set("gridDims", grid.gridDims);
  program.set("essBrickSize", grid.brickSize);
  bool checked = false;
  const std::size_t passCount = passes.size();
  // Work groups per dispatch row: within every driver's minimum of 65535.
  constexpr int kRow = 32768;
  for (std::size_t p = 0; p < passCount; ++p) {
    if (progress && p % 64 == 0) {
      progress("pass " + std::to_string(p) + " of " + std::to_string(passCount) + " (" +
               identifier() + ")");
    }
    const glm::ivec4 pass = passes[p];
    const int count = pass.y;
    if (count == 0) continue;
    program.set("chunkOffset", pass.x);
    program.set("chunkCount", count);
    program.set("pixelStart", pass.z);
    program.set("pixelEnd", pass.w);
    if (!checked) program.requireAllSet();  // once: the per-pass uniforms change, not the set
    checked = true;
    program.use();
    glDispatchCompute(static_cast<GLuint>(std::min(count, kRow)),
                      static_cast<GLuint>((count + kRow - 1) / kRow), 1u);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  }
  glFinish();
}

// GPU: each pixel composites its view's sub-buffers front to back over the background.
void BrickLightFieldRaycaster::composite(EvaluationContext& ctx, const Dispatch& d,
                                         const ViewLayout& layout,
                                         const std::vector<glm::ivec4>& table,
                                         const std::vector<glm::ivec2>& tileRanges,
                                         const std::vector<std::int32_t>& tileEntries,
                                         const gl::Buffer& atlas) {
  gl::ShaderDefines defines;
  defines["OUTPUT_FORMAT"] = d.format == PixelFormat::RGBA8 ? "rgba8" : "rgba32f";
  auto program = ctx.get<gl::ShaderCache>().compute("light_field_composite.comp", defines);
  gl::Buffer tableBuffer(std::max<std::size_t>(table.size(), 1) * sizeof(glm::ivec4), table.data());
  gl::Buffer rangeBuffer(std::max<std::size_t>(tileRanges.size(), 1) * sizeof(glm::ivec2),
                         tileRanges.data());
  const std::int32_t none = 0;
  gl::Buffer entryBuffer(std::max<std::size_t>(tileEntries.size(), 1) * sizeof(std::int32_t),
                         tileEntries.empty() ? &none : tileEntries.data());
  tableBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_SUB_BUFFER_TABLE);
  atlas.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_SUB_BUFFERS);
  rangeBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_TILE_RANGES);
  entryBuffer.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_LF_TILE_ENTRIES);
  program->set("compositeTile", kCompositeTile);
  program->set("tiles", layout.tiles);
  program->set("tileSize", layout.tileSize);
  const glm::dvec4 bg = background.get();
  // Over ranks the background goes behind the composited picture, not behind each part.
  program->set("background", pieceOfThisRank()
                                 ? glm::vec4(0.0f)
                                 : glm::vec4(glm::dvec4(glm::dvec3(bg) * bg.a, bg.a)));
  d.output->bindImage(gl::binding::IMG_OUTPUT, GL_WRITE_ONLY);
  program->dispatchCovering(glm::ivec3(d.size, 1), glm::ivec3(8, 8, 1));
  publishOutput(d);
  glFinish();
}

void BrickLightFieldRaycaster::logStatistics(EvaluationContext& ctx) const {
  char upload[96] = "";
  if (volumeSampling.value() == VolumeSampling::Pool) {
    std::snprintf(upload, sizeof upload, "%zu bricks %s (%.1f MB, %.1f ms), ",
                  stats_.uploadedBricks, stats_.streamed ? "streamed" : "uploaded",
                  static_cast<double>(stats_.uploadedBytes) / 1e6, stats_.uploadMs);
  }
  char buf[420];
  std::snprintf(buf, sizeof buf,
                "LFDVR: %d views, %zu active bricks, %.1f on screen and %.1f sub-buffers per "
                "view; atlas %.1f MB (one buffer per brick: %.1f MB); %sschedule %.1f ms%s, "
                "bricks %.1f ms in %zu passes, composite %.1f ms",
                stats_.views, stats_.activeBricks,
                static_cast<double>(stats_.brickProjections) / stats_.views,
                static_cast<double>(stats_.subBuffers) / stats_.views,
                static_cast<double>(stats_.subBufferBytes) / 1e6,
                static_cast<double>(stats_.oneBufferPerBrickBytes) / 1e6, upload, stats_.scheduleMs,
                stats_.scheduleReused   ? " (the last frame's)"
                : stats_.scheduledAhead ? " (made ahead)"
                                        : "",
                stats_.bricksMs, stats_.passes, stats_.compositeMs);
  ctx.log(buf);
}

}  // namespace voxflow
