// The OpenCL renderer's bricked frames (model 15): a volume beyond the device's allocation
// marched brick by brick in depth order, each pass continuing every pixel's march state.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "bricks.h"
#include "volcast/compatibility.h"
#include "gradient_volume.h"
#include "invariant.h"
#include "opencl/frame.h"
#include "opencl/opencl_renderer.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/error.h"

namespace volcast::ocl {


// Every pixel's march state (model 15) from vol_march_start's: C = 0, T = 1, no optical
// depth, no depth, no samples
cl::Buffer OpenClRenderer::start_state(const Scene& scene) {
  const std::size_t pixels = std::size_t(scene.camera.width) * std::size_t(scene.camera.height);
  cl::Buffer state(device_->context, CL_MEM_READ_WRITE, pixels * kBrickStateFloats * sizeof(float));
  const cl_float8 start{{0, 0, 0, 1, 0, 0, std::numeric_limits<float>::infinity(), 0}};
  static_assert(sizeof start == kBrickStateFloats * sizeof(float), "the state is a float8 a pixel");
  device_->queue.enqueueFillBuffer(state, start, 0, pixels * sizeof start);
  return state;
}

double OpenClRenderer::march_one(const Scene& scene, const Volume& sampled, BrickFrame& bf, const BrickGrid& grid,
                                 int index, const cl::Buffer& state, BrickPass& pass, const ProgressFn& progress) {
  const Grid whole = scene.geometry();
  bf.brick = grid.brick(index, whole.dims);
  // A rank whose shadow or occlusion rays leave its brick holds every voxel (model 15)
  const bool held = !scene.brick_of && brick_holds_whole(scene);
  if (held) bf.brick = held_whole(bf.brick, whole.dims);
  if (held) {
    bf.voxels = std::shared_ptr<const Volume>(std::shared_ptr<const Volume>{}, &sampled);
  } else if (scene.brick_of) {
    // The scene holds this brick alone: it must be the grid's brick `index`
    if (!(scene.brick_of->first == bf.brick.first && sampled.dims() == bf.brick.dims))
      throw InputError("data-parallel frames: the scene holds voxels " + std::to_string(scene.brick_of->first[0]) + ", " +
                       std::to_string(scene.brick_of->first[1]) + ", " + std::to_string(scene.brick_of->first[2]) +
                       " on, not brick " + std::to_string(index) + " of a " + grid.label() + " grid");
    bf.voxels = std::shared_ptr<const Volume>(std::shared_ptr<const Volume>{}, &sampled);
  } else {
    bf.voxels = crop_brick(sampled, bf.brick);
  }
  // By label (model 5(g)): the slots of the brick's voxels, from the same box of the label volume
  Scene labelled;
  if (scene.by_label && !held) {
    labelled = scene;
    auto l = std::make_shared<LabelTransfer>(*scene.by_label);
    l->labels = crop_brick(*scene.by_label->labels, bf.brick);
    labelled.by_label = std::move(l);
  }
  return march_voxels(scene.by_label && !held ? labelled : scene, bf, state, pass, progress);
}

double OpenClRenderer::march_voxels(const Scene& scene, const BrickFrame& bf, const cl::Buffer& state, BrickPass& pass,
                                    const ProgressFn& progress, bool march) {
  pass.f = prepare(scene, &bf);
  pass.b = Buffers();
  pass.kernel = bind(scene, pass.f, pass.b, pass.tile_arg, &state);
  pass.state = state;
  pass.width = scene.camera.width, pass.height = scene.camera.height;
  if (!march) return 0;
  // Only the pixels whose rays can meet the brick
  const PixelRect rect = brick_footprint(bf.brick, scene.geometry(), scene.camera);
  return dispatch(pass.kernel, pass.tile_arg, 1, scene, progress, &rect);
}

namespace {

// The whole volume as sampled (B-spline coefficients are the whole volume's), its ranges and
// gradient scale, for its bricks
std::shared_ptr<const Volume> whole_sampled(const Scene& scene, double* gradient_scale_of) {
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  std::shared_ptr<const Volume> sampled = sampled_volume(scene.volume, scene.render, labels);
  *gradient_scale_of = uses_precomputed_gradients(scene) ? gradient_scale(*sampled) : 0;
  return sampled;
}

}  // namespace

// The pass after the last brick (brick.last 1: no march): every pixel written from its state;
// adds the kernel's seconds
RenderResult OpenClRenderer::write_pass(const Scene& scene, BrickPass& pass, double& kernel_seconds) {
  pass.f.params.brick.last = 1;
  device_->queue.enqueueWriteBuffer(pass.b.params, CL_TRUE, 0, sizeof pass.f.params, &pass.f.params);
  kernel_seconds += dispatch(pass.kernel, pass.tile_arg, 1, scene, ProgressFn());
  return read_back(scene, pass.b.image, pass.b.depth, pass.b.counts);
}

RenderResult OpenClRenderer::render_bricked(const Scene& scene, const BrickGrid& grid, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  BrickFrame bf;
  const std::shared_ptr<const Volume> sampled = whole_sampled(scene, &bf.gradient_scale);
  bf.value_range = scene.volume->range();
  bf.sample_range = sampled.get() == scene.volume.get() ? bf.value_range : sampled->range();
  const std::vector<int> order = brick_order(grid, scene.geometry(), scene.camera);
  // Every pixel's march state, carried from brick to brick
  const cl::Buffer state = start_state(scene);
  double kernel_seconds = 0, build_seconds = 0;
  std::uint64_t uploaded = 0;
  BrickPass pass;
  for (std::size_t n = 0; n < order.size(); ++n) {
    const ProgressFn part = progress ? ProgressFn([&](double x) { progress((double(n) + x) / double(order.size())); })
                                     : ProgressFn();
    kernel_seconds += march_one(scene, *sampled, bf, grid, order[n], state, pass, part);
    build_seconds += pass.f.built.build_seconds;
    uploaded += pass.f.upload_bytes;
  }
  return finish_bricked(scene, pass, kernel_seconds, build_seconds, uploaded, grid, start, RenderStats{});
}

RenderResult OpenClRenderer::finish_bricked(const Scene& scene, BrickPass& pass, double kernel_seconds, double build_seconds,
                                            std::uint64_t uploaded, const BrickGrid& grid,
                                            std::chrono::steady_clock::time_point start, const RenderStats& base) {
  const DeviceInfo& info = device_->info;
  RenderResult result = write_pass(scene, pass, kernel_seconds);
  const std::uint64_t samples = result.stats.samples;  // (all the read-back sets)
  result.stats = base;
  result.stats.samples = samples;
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.stats.kernel_seconds = kernel_seconds;
  result.stats.build_seconds = build_seconds;
  result.stats.upload_bytes = uploaded;
  result.stats.backend = "opencl";
  result.stats.device = info.name + " (" + info.platform + ")";
  result.stats.build_options = pass.f.options;
  result.stats.bricks = grid.label();
  fill_metadata(result.image, scene, result.stats, "volcast opencl");
  return result;
}

std::vector<float> OpenClRenderer::march_brick(const Scene& scene, const BrickGrid& grid, int index, RenderStats& stats) {
  std::lock_guard<std::mutex> lock(render_mutex_);
  const auto start = std::chrono::steady_clock::now();
  check_renderable(scene, true);
  refuse_streamed_scene(scene, "a data-parallel frame");
  // Data-parallel frames render bricks (docs/model.md section 15): what they take is the
  // compatibility table's
  if (const std::string why = refusal(scene, RenderPath::rank); !why.empty())
    throw InputError("data-parallel frames: " + why);
  if (const std::string why = brick_value_refusal(scene, grid.ghost, !scene.brick_of && brick_holds_whole(scene));
      !why.empty())
    throw InputError("data-parallel frames: " + why);
  VOLCAST_CHECK(index >= 0 && index < grid.size());
  cancel_ = false;
  try {
    BrickFrame bf;
    const std::shared_ptr<const Volume> sampled = whole_sampled(scene, &bf.gradient_scale);
    bf.value_range = scene.brick_of ? scene.brick_of->value_range : scene.volume->range();
    bf.sample_range = scene.brick_of ? scene.brick_of->sample_range : sampled->range();
    part_ = std::make_unique<BrickPass>();
    const cl::Buffer state = start_state(scene);
    stats = RenderStats();
    stats.kernel_seconds = march_one(scene, *sampled, bf, grid, index, state, *part_, ProgressFn());
    std::vector<float> out(std::size_t(scene.camera.width) * std::size_t(scene.camera.height) * kBrickStateFloats);
    device_->queue.enqueueReadBuffer(state, CL_TRUE, 0, out.size() * sizeof(float), out.data());
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats.build_seconds = part_->f.built.build_seconds;
    stats.upload_bytes = part_->f.upload_bytes;
    stats.backend = "opencl";
    stats.device = device_->info.name + " (" + device_->info.platform + ")";
    stats.build_options = part_->f.options;
    stats.bricks = grid.label();
    return out;
  } catch (const cl::Error& e) {
    rethrow(e, device_->info.label());
  }
}

RenderResult OpenClRenderer::finish_bricks(const Scene& scene, const std::vector<float>& state) {
  std::lock_guard<std::mutex> lock(render_mutex_);
  VOLCAST_CHECK(part_ && part_->width == scene.camera.width && part_->height == scene.camera.height);
  VOLCAST_CHECK_EQ(state.size(), std::size_t(scene.camera.width) * std::size_t(scene.camera.height) * kBrickStateFloats);
  try {
    BrickPass& pass = *part_;
    device_->queue.enqueueWriteBuffer(pass.state, CL_TRUE, 0, state.size() * sizeof(float), state.data());
    double kernel_seconds = 0;
    RenderResult result = write_pass(scene, pass, kernel_seconds);
    check_finite_image(result.image, "OpenCL");
    result.stats.kernel_seconds = kernel_seconds;
    result.stats.backend = "opencl";
    result.stats.device = device_->info.name + " (" + device_->info.platform + ")";
    result.stats.build_options = pass.f.options;
    fill_metadata(result.image, scene, result.stats, "volcast opencl");
    part_.reset();
    return result;
  } catch (const cl::Error& e) {
    rethrow(e, device_->info.label());
  }
}

}  // namespace volcast::ocl
