// The OpenCL renderer's frames of a volume streamed from its file (docs/model.md section
// 15.1): bricks sized to the host cache and the device, each skipped unread where its value
// range is transparent, else read from the file (or found in the cache) and marched in depth
// order as a bricked frame's bricks are (bricked_frames.cpp).
#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bricks.h"
#include "frame_budget.h"
#include "gradient_volume.h"
#include "memory_budget.h"
#include "opencl/frame.h"
#include "opencl/opencl_renderer.h"
#include "opencl/skipping.h"
#include "render_common.h"
#include "transfer_table.h"
#include "volcast/compatibility.h"
#include "volcast/error.h"

namespace volcast::ocl {

bool frame_tabulates(const Scene& scene);  // (opencl_renderer.cpp)

namespace {

// What the frame may hold (model 15.1): the cache's bound, at most half of what the budget
// leaves beside the frame's own buffers, and bricks whose held voxels' bytes (their read: the
// file's bytes and the kept copy; the last brick's host copy, which the device's upload holds
// until the next; two device copies, the last brick's freed when the next is bound) fit the
// cache, and whose device copy fits the device
struct StreamPlan {
  std::uint64_t cache = 0;
  BrickGrid grid;
};

StreamPlan plan_stream(const Scene& scene, const DeviceInfo& info) {
  const StreamedVolume& sv = *scene.streamed;
  std::string why;
  const std::uint64_t budget = memory_budget(&why), frame = frame_bytes(scene, true);
  const std::uint64_t most = budget > frame ? (budget - frame) / 2 : 0;
  StreamPlan p;
  p.cache = scene.render.cache_bytes > 0 ? scene.render.cache_bytes : budget > 0 ? std::min(budget / 4, most) : 0;
  if (budget > 0 && p.cache > most)
    throw InputError("render.cache_bytes: " + std::to_string(p.cache) + " bytes is more than half of what the memory "
                     "budget (" + std::to_string(budget) + " bytes " + why + ") leaves beside the frame's own " +
                     std::to_string(frame) + " bytes, and a brick's read and copies come on top of the cache "
                     "(docs/model.md section 15.1); give at most " + std::to_string(most) +
                     ", or 0 for a quarter of the budget");
  const VoxelBytes per = device_bytes_per_voxel(scene);
  std::uint64_t device = std::min<std::uint64_t>(info.global_memory, info.max_allocation / per.largest * per.total);
  if (scene.render.max_device_bytes > 0) device = std::min<std::uint64_t>(device, scene.render.max_device_bytes);
  const std::uint64_t host_per_voxel = sv.source_bytes_per_voxel + 2 * bytes_per_voxel(sv.type) + 2 * per.total;
  const std::uint64_t by_cache = p.cache / host_per_voxel, by_device = device / per.total;
  try {
    p.grid = plan_bricks(sv.grid.dims, 1, std::min(by_cache, by_device), brick_ghost(scene));
  } catch (const InputError& e) {
    if (by_device < by_cache) throw;
    throw InputError("render.cache_bytes: the cache of " + std::to_string(p.cache) + " bytes holds no brick of " +
                     std::to_string(kMinBrickVoxels) + " voxels an axis with its ghosts (" +
                     std::to_string(host_per_voxel) + " bytes a voxel: its read, two host and two device copies; "
                     "docs/model.md section 15.1): give more cache bytes, or raise the memory budget");
  }
  return p;
}

// 1 for the bricks whose held voxels' value range is transparent under the transfer function
// (the kernel's own test of a block, skipping.h, over the brick's range from the file's blocks);
// all 0 where the scene does not skip (mip, minip, average, pre-integration)
std::vector<std::uint8_t> transparent_bricks(const Scene& scene, const BrickGrid& grid) {
  const StreamedVolume& sv = *scene.streamed;
  std::vector<std::uint8_t> none(std::size_t(grid.size()), 0);
  if (!skipping(scene)) return none;
  BlockRanges r;
  r.side = 1;
  r.nx = std::uint64_t(grid.size()), r.ny = r.nz = 1;
  for (int i = 0; i < grid.size(); ++i) {
    const Brick b = grid.brick(i, sv.grid.dims);
    const auto [lo, hi] = sv.range_of(b.first, b.dims);
    r.lo.push_back(float(lo));
    r.hi.push_back(float(hi));
  }
  // The table the kernel reads (prepare's: over the whole volume's sample range)
  std::optional<TransferTable> table;
  if (frame_tabulates(scene)) {
    const auto [lo, hi] = sample_range(sv.value_range, scene.render.interpolation == Interpolation::catmull_rom);
    table.emplace(build_transfer_table(scene.transfer, lo, hi, scene.render.step, scene.render.transfer_table));
  }
  return empty_blocks(r, scene, table ? &*table : nullptr);
}

}  // namespace

RenderResult OpenClRenderer::render_streamed(const Scene& given, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  const DeviceInfo& info = device_->info;
  // Automatic gradients go on the fly: precomputed ones take the whole volume's scale (model 7)
  Scene scene = given;
  if (scene.render.gradients == Gradients::automatic && uses_precomputed_gradients(scene))
    scene.render.gradients = Gradients::on_the_fly;
  const StreamedVolume& sv = *scene.streamed;
  std::string why = refusal(scene, RenderPath::bricks);
  if (why.empty()) why = brick_value_refusal(scene, brick_ghost(scene));
  if (!why.empty())
    throw InputError("the volume file '" + sv.path + "' is larger than the memory budget and streams brick by brick "
                     "(docs/model.md section 15.1), but " + why);
  const StreamPlan plan = plan_stream(scene, info);
  const BrickGrid& grid = plan.grid;
  stream_cache_.use(given.streamed, grid.label(), plan.cache);
  const std::vector<std::uint8_t> skip = transparent_bricks(scene, grid);
  const std::vector<int> order = brick_order(grid, sv.grid, scene.camera);
  const cl::Buffer state = start_state(scene);
  BrickFrame bf;
  bf.value_range = bf.sample_range = sv.value_range;
  RenderStats stats;
  stats.cache_bytes = plan.cache;
  stats.cache_peak_bytes = stream_cache_.bytes();
  double kernel_seconds = 0, build_seconds = 0;
  std::uint64_t uploaded = 0;
  BrickPass pass;
  bool marched = false;
  for (std::size_t n = 0; n < order.size(); ++n) {
    const int index = order[n];
    if (skip[std::size_t(index)]) {
      ++stats.bricks_skipped;
      continue;
    }
    bf.brick = grid.brick(index, sv.grid.dims);
    bf.voxels = stream_cache_.find(index);
    if (!bf.voxels) {
      bf.voxels = std::make_shared<const Volume>(sv.read(bf.brick.first, bf.brick.dims));
      ++stats.bricks_read;
      stats.bytes_read += bf.voxels->size_bytes();
      stream_cache_.insert(index, bf.voxels);
      stats.cache_peak_bytes = std::max(stats.cache_peak_bytes, stream_cache_.bytes());
    }
    const ProgressFn part = progress ? ProgressFn([&](double x) { progress((double(n) + x) / double(order.size())); })
                                     : ProgressFn();
    kernel_seconds += march_voxels(scene, bf, state, pass, part);
    build_seconds += pass.f.built.build_seconds;
    uploaded += pass.f.upload_bytes;
    marched = true;
  }
  bf.voxels.reset();
  if (!marched) {
    // Every brick transparent: the write pass bound over the stand-in, a brick owning nothing
    bf.voxels = scene.volume;
    bf.brick = Brick();
    bf.brick.dims = scene.volume->dims();
    for (std::size_t a = 0; a < 3; ++a) bf.brick.lo[a] = bf.brick.hi[a] = -kBrickUnbounded;
    march_voxels(scene, bf, state, pass, ProgressFn(), false);
  }
  return finish_bricked(scene, pass, kernel_seconds, build_seconds, uploaded, grid, start, stats);
}

}  // namespace volcast::ocl
