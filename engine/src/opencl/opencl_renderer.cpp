// The OpenCL renderer of one device: the frame (opencl_renderer.h).
#include "opencl/opencl_renderer.h"

#include "label_slots.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include "frame_budget.h"
#include "volcast/compatibility.h"
#include "gradient_volume.h"
#include "invariant.h"
#include "opencl/frame.h"
#include "opencl/kernel_params.h"
#include "opencl/multi_device.h"
#include "opencl/program_cache.h"
#include "opencl/skipping.h"
#include "preintegration.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/error.h"

namespace volcast::ocl {

OpenClRenderer::OpenClRenderer(const OpenClOptions& options, int device_index)
    : options_(options), device_(device_context(device_index)), volume_(device_) {
  packet_lanes(device_->info, options_.packet_lanes);  // (a bad width throws here, before any frame)
}

OpenClRenderer::~OpenClRenderer() = default;

RenderResult OpenClRenderer::render(const Scene& scene, const ProgressFn& progress) {
  std::lock_guard<std::mutex> lock(render_mutex_);
  std::unique_lock<std::mutex> turn;  // (PoCL's basic device: one frame at a time in the process)
  if (runs_inline(device_->info)) turn = std::unique_lock<std::mutex>(device_->turn);
  refuse_brick_scene(scene);
  check_renderable(scene, true);
  check_frame_memory(scene, true);
  cancel_ = false;
  try {
    RenderResult result = render_checked(scene, progress);
    check_finite_image(result.image, "OpenCL");
    return result;
  } catch (const cl::Error& e) {
    rethrow(e, device_->info.label());
  }
}

bool frame_tabulates(const Scene& scene) {
  return scene.transfer.kind() == TransferFunction::Kind::points && scene.render.transfer_table > 0 &&
         scene.render.mode == RenderMode::composite && scene.render.classification == Classification::post &&
         (!scene.by_label || label_slots_tabulated(scene));
}

void OpenClRenderer::prefetch(const Scene& next) {
  auto made = std::make_shared<HostDerived>(derive_on_host(next, options_.skip_along_rays));
  std::lock_guard<std::mutex> lock(prefetch_mutex_);
  prefetched_ = std::move(made);
}

std::shared_ptr<HostDerived> OpenClRenderer::take_prefetched(const Scene& scene) {
  std::lock_guard<std::mutex> lock(prefetch_mutex_);
  if (!prefetched_ || prefetched_->volume != scene.volume.get() || prefetched_->generation != scene.volume->generation())
    return nullptr;
  return std::move(prefetched_);
}

OpenClRenderer::Frame OpenClRenderer::prepare(const Scene& scene, const BrickFrame* brick) {
  Frame f;
  // What the kernel samples: the volume, or one derived from it, uploaded once (or a brick
  // of it, model 15)
  f.upload_bytes = brick ? volume_.ensure_brick(scene, brick->voxels, brick->value_range, brick->sample_range,
                                                brick->gradient_scale)
                         : volume_.ensure(scene, take_prefetched(scene));
  VcRenderParams& params = f.params;
  params = make_params(scene);
  params.grid.image_scale = volume_.image_scale();
  put_value_rows(params, volume_.dtype(), volume_.value_range());
  if (brick) {
    // The brick's voxels; positions, the box and the chords stay the whole volume's
    for (int a = 0; a < 3; ++a) {
      params.grid.dims[a] = brick->brick.dims[std::size_t(a)];
      params.brick.lo[a] = brick->brick.lo[std::size_t(a)];
      params.brick.hi[a] = brick->brick.hi[std::size_t(a)];
      params.brick.offset[a] = vc_f32(brick->brick.first[std::size_t(a)]);
    }
  }
  // Tabulated control points (model 5(d)) for composite rays with post-classification
  // (by label where every label's function is control points)
  if (frame_tabulates(scene)) {
    const auto [lo, hi] = sample_range(volume_.sample_range(), scene.render.interpolation == Interpolation::catmull_rom);
    // By label (model 5(g)): one table a slot on one node grid; slot 0's gives the grid
    if (scene.by_label) {
      f.slot_tables = label_slot_tables(scene, lo, hi);
      f.table.emplace(f.slot_tables.front());
    } else {
      // The last frame's table while its function, value range, step and size are the same
      TableCache& c = table_cache_;
      if (!c.table || c.transfer != scene.transfer || c.lo != lo || c.hi != hi || c.step != scene.render.step ||
          c.size != scene.render.transfer_table) {
        c.table.emplace(build_transfer_table(scene.transfer, lo, hi, scene.render.step, scene.render.transfer_table));
        c.transfer = scene.transfer, c.lo = lo, c.hi = hi, c.step = scene.render.step, c.size = scene.render.transfer_table;
      }
      f.table = c.table;
    }
    params.table.size = f.table->size;
    params.table.lo = vc_f32(f.table->x_lo);
    params.table.scale = vc_f32(f.table->scale);
    // The transparent ends of the table as the kernel reads it: with m the first visible
    // node and M the last, a coordinate q < m - 1 blends nodes below m and q >= M + 1 nodes
    // above M (or, clamped to N - 1, node N - 1 at weight 1), all alpha 0
    // (by label: the node coordinates some slot's table has visible)
    std::vector<const TransferTable*> tables{&*f.table};
    if (!f.slot_tables.empty()) {
      tables.clear();
      for (const TransferTable& t : f.slot_tables) tables.push_back(&t);
    }
    int first = -1, last = -1;
    for (const TransferTable* t : tables) {
      const auto [visible_lo, visible_hi] = t->visible_nodes();
      if (visible_lo < 0) continue;
      first = first < 0 ? visible_lo : std::min(first, visible_lo);
      last = std::max(last, visible_hi);
    }
    params.table.visible_lo = first < 0 ? 0.0f : vc_f32(first - 1);
    params.table.visible_hi = first < 0 ? 0.0f : vc_f32(last + 1);
  }
  // Empty-space skipping: the blocks' transparency for this transfer function every frame
  f.skip = volume_.skipping().plan(scene, volume_.sampled(), f.table ? &*f.table : nullptr, options_.skip_along_rays,
                                   f.slot_tables.empty() ? nullptr : &f.slot_tables);
  params.skip.shift = f.skip.shift;
  if (f.skip.shift >= 0) {
    params.skip.blocks_x = f.skip.blocks_x;
    params.skip.blocks_y = f.skip.blocks_y;
    params.skip.octant_blocks = vc_i32(f.skip.blocks);
    for (int a = 0; a < 3; ++a) {
      params.skip.lo[a] = vc_f32(f.skip.lo[a]);
      params.skip.hi[a] = vc_f32(f.skip.hi[a]);
    }
    params.skip.in_ray = f.skip.in_ray ? 1 : 0;
  }
  // By label (model 5(g)): each voxel's slot, sent when the labels change
  if (scene.by_label) volume_.label_slots(scene, f.upload_bytes);
  // Precomputed gradients (model 7): made and uploaded once per upload
  if (!uses_precomputed_gradients(scene)) volume_.drop_spare_gradients();
  if (uses_precomputed_gradients(scene)) {
    volume_.gradients(f.upload_bytes);
    params.shade.precomputed_gradients = 1;
    params.shade.gradient_unscale = vc_f32(volume_.gradient_unscale());
  }
  // Packets on CPU devices (GPUs keep one ray per work-item) where they shade in vector
  // lanes: unshaded, or shaded without shadow rays from precomputed gradients (elsewhere the
  // lanes shade one by one, slower than one ray per work-item on PoCL, docs/performance.md);
  // wherever covered when forced
  const bool vector_shading = !params.shade.shading || (!params.shade.shadows && params.shade.precomputed_gradients);
  f.packets = !brick && options_.packets != 0 && packets_cover(params, volume_.image()) &&
              (options_.packets > 0 || (device_->info.type == "cpu" && vector_shading));
  f.lanes = f.packets ? packet_lanes(device_->info, options_.packet_lanes) : 1;
  f.options = build_options(params, volume_.dtype(), volume_.image(), options_.specialise, scene.render.kernel_math) +
              (f.packets ? " -DVC_PACKETS=1 -DVC_LANES=" + std::to_string(f.lanes) : "") + (brick ? " -DVC_BRICK=1" : "");
  f.built = get_program(*device_, "kernels/raycast.cl", kKernel_raycast, f.options);
  f.need_blocks = params.march.mode == VC_MODE_COMPOSITE && params.shade.shading;
  preintegration(scene, params);
  return f;
}

// Pre-integrated classification: the table for this transfer function and step (tens of
// ms to build: kept while the transfer function, step and volume stay)
void OpenClRenderer::preintegration(const Scene& scene, VcRenderParams& params) {
  if (!params.transfer.preintegrated) return;
  const PreintegrationKey key = PreintegrationKey::of(scene, volume_.value_range());
  if (!(preint_.key && *preint_.key == key)) {
    const PreintegrationTable table =
        build_preintegration_table(scene.transfer, key.range.first, key.range.second, scene.render.step);
    const std::vector<float> entries = table.as_float();
    preint_.buffer = cl::Buffer(device_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                entries.size() * sizeof(float), const_cast<float*>(entries.data()));
    preint_.key = key;
    preint_.size = table.size;
    preint_.lo = table.x_lo;
    preint_.scale = double(table.size - 1) / (table.x_hi - table.x_lo);
  }
  params.preint.size = preint_.size;
  params.preint.lo = vc_f32(preint_.lo);
  params.preint.scale = vc_f32(preint_.scale);
}


// Makes the frame's buffers and sets the kernel's arguments in kernels/raycast.cl's order;
// returns the kernel, and in `tile_arg` the first of the tile arguments that follow
cl::Kernel OpenClRenderer::bind(const Scene& scene, const Frame& f, Buffers& b, int& tile_arg,
                                const cl::Buffer* brick_state, bool reuse_outputs) {
  cl::Context& ctx = device_->context;
  const std::size_t pixels = std::size_t(scene.camera.width) * std::size_t(scene.camera.height);
  const KernelTransfer transfer =
      kernel_transfer(scene, f.params, f.table ? &*f.table : nullptr, f.slot_tables.empty() ? nullptr : &f.slot_tables);
  b.values = input_buffer(ctx, transfer.values);
  b.colors = input_buffer(ctx, transfer.colors);
  b.full_step = input_buffer(ctx, transfer.full_step);
  b.log1m = input_buffer(ctx, transfer.log1m);
  b.lights = input_buffer(ctx, light_table(scene));
  if (reuse_outputs && outputs_.pixels == pixels) {
    b.image = outputs_.image, b.depth = outputs_.depth, b.counts = outputs_.counts;
  } else {
    if (reuse_outputs) outputs_ = Outputs{};  // (the last size's, released before the new ones are made)
    b.image = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * 4 * sizeof(float));
    b.depth = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float));
    b.counts = cl::Buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_uint));
    if (reuse_outputs) outputs_ = Outputs{pixels, b.image, b.depth, b.counts};
  }
  b.empty = input_buffer(ctx, f.skip.flags);
  // (a one-element stand-in where a table is not used)
  b.preint = f.params.transfer.preintegrated ? preint_.buffer : input_buffer(ctx, std::vector<float>(4, 0.0f));
  b.blocks = f.need_blocks ? volume_.uniform_blocks() : input_buffer(ctx, std::vector<cl_uchar>(1, 0));
  b.gradients = f.params.shade.precomputed_gradients ? volume_.gradient_buffer() : input_buffer(ctx, std::vector<cl_ushort>(4, 0));
  b.slot_points = input_buffer(ctx, transfer.slot_points.empty() ? std::vector<std::int32_t>(4, 0) : transfer.slot_points);
  std::uint64_t uploaded = 0;  // (counted when prepare sent them)
  b.label_slots = scene.by_label ? volume_.label_slots(scene, uploaded) : input_buffer(ctx, std::vector<cl_uchar>(1, 0));
  b.host_depth = input_buffer(ctx, scene.host ? scene.host->depth : std::vector<float>(1, 0.0f));
  b.host_rgba = input_buffer(ctx, scene.host && !scene.host->rgba.empty() ? scene.host->rgba : std::vector<float>(4, 0.0f));
  b.params = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof f.params,
                        const_cast<VcRenderParams*>(&f.params));
  b.brick_state = brick_state ? *brick_state : input_buffer(ctx, std::vector<float>(8, 0.0f));
  const Dims n = volume_.sampled().dims();  // (a brick's own)
  const cl_int bx = cl_int((n[0] + kUniformBlock - 1) / kUniformBlock), by = cl_int((n[1] + kUniformBlock - 1) / kUniformBlock);
  cl::Kernel kernel(f.built.program, f.packets ? "vc_raycast_packets" : "vc_raycast");
  int arg = 0;
  kernel.setArg(arg++, b.params);
  if (volume_.image()) kernel.setArg(arg++, volume_.image3d());
  else kernel.setArg(arg++, volume_.buffer());
  for (const cl::Buffer* buffer : {&b.preint, &b.empty, &b.values, &b.colors, &b.full_step, &b.log1m, &b.lights, &b.blocks})
    kernel.setArg(arg++, *buffer);
  kernel.setArg(arg++, bx);
  kernel.setArg(arg++, by);
  kernel.setArg(arg++, b.gradients);
  kernel.setArg(arg++, b.label_slots);
  for (const cl::Buffer* buffer : {&b.slot_points, &b.image, &b.depth, &b.counts, &b.host_depth, &b.host_rgba, &b.brick_state})
    kernel.setArg(arg++, *buffer);
  tile_arg = arg;
  return kernel;
}

// Dispatches the kernel over the rows [row_begin, row_end) (all of them on one device) in
// pieces, so the progress bar moves, cancel() is honoured and no dispatch runs long; returns
// the kernels' time from the profiling events. With tile_size 0 the pieces are bands of whole
// rows, each sized from the time per pixel measured before it to take about
// kDispatchSeconds; otherwise square tiles of tile_size.
double OpenClRenderer::dispatch(cl::Kernel& kernel, int tile_arg, int lanes, const Scene& scene,
                                const ProgressFn& progress, const PixelRect* rect) {
  const int height = scene.camera.height;
  int row_begin = std::clamp(rows_.first, 0, height), row_end = std::clamp(rows_.second, row_begin, height);
  int col_begin = 0, col_end = scene.camera.width;
  if (rect) {
    row_begin = std::max(row_begin, rect->y0), row_end = std::max(row_begin, std::min(row_end, rect->y1));
    col_begin = std::clamp(rect->x0, 0, col_end), col_end = std::clamp(rect->x1, col_begin, col_end);
  }
  const int width = col_end - col_begin;
  // One piece: its kernel seconds
  auto run = [&](int x0, int y0, int w, int h) {
    if (cancel_) throw Cancelled("render cancelled");
    kernel.setArg(tile_arg, x0);
    kernel.setArg(tile_arg + 1, y0);
    kernel.setArg(tile_arg + 2, w);
    kernel.setArg(tile_arg + 3, h);
    cl::NDRange local = cl::NullRange;
    std::size_t gx = std::size_t((w + lanes - 1) / lanes), gy = std::size_t(h);
    const int shape = lanes > 1 ? 4 : 8;  // the defaults of OpenClOptions::local_x, local_y
    const int local_x = options_.local_x < 0 ? shape : options_.local_x;
    const int local_y = options_.local_y < 0 ? shape : options_.local_y;
    if (local_x > 0 && local_y > 0) {
      const std::size_t lx = std::size_t(local_x), ly = std::size_t(local_y);
      gx = (gx + lx - 1) / lx * lx;
      gy = (gy + ly - 1) / ly * ly;
      local = cl::NDRange(lx, ly);
    }
    cl::Event event;
    const auto start = std::chrono::steady_clock::now();
    device_->queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(gx, gy), local, nullptr, &event);
    event.wait();
    // The device's own times; where it has none for a finished event (PoCL 3.1's basic device,
    // renders on several threads sharing its queue: CL_PROFILING_INFO_NOT_AVAILABLE, seen once
    // in the api suite), the wall time of the enqueue and the wait
    try {
      const cl_ulong t0 = event.getProfilingInfo<CL_PROFILING_COMMAND_START>();
      const cl_ulong t1 = event.getProfilingInfo<CL_PROFILING_COMMAND_END>();
      return double(t1 - t0) * 1e-9;
    } catch (const cl::Error&) {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
  };
  double seconds = 0;
  if (options_.tile_size > 0) {
    const int tile = options_.tile_size;
    const int tiles_x = (width + tile - 1) / tile, tiles_y = (row_end - row_begin + tile - 1) / tile;
    const int total = std::max(1, tiles_x * tiles_y);
    int done = 0;
    for (int ty = 0; ty < tiles_y; ++ty)
      for (int tx = 0; tx < tiles_x; ++tx) {
        const int x0 = col_begin + tx * tile, y0 = row_begin + ty * tile;
        seconds += run(x0, y0, std::min(tile, col_end - x0), std::min(tile, row_end - y0));
        if (progress) progress(double(++done) / total);
      }
    return seconds;
  }
  if (width <= 0) return 0;
  // Bands: the first from the last call's time per pixel (a fresh renderer's: kFirstBandPixels),
  // each next from this call's so far, none more than kBandGrowth times the one before
  const double total = double(width) * double(row_end - row_begin);
  double done = 0, last = 0;
  for (int y0 = row_begin; y0 < row_end;) {
    const double rate = done > 0 && seconds > 0 ? seconds / done : seconds_per_pixel_;
    double pixels = rate > 0 ? kDispatchSeconds / rate : kFirstBandPixels;
    pixels = std::min(pixels, last > 0 ? kBandGrowth * last : kMaxFirstBandPixels);
    const int rows = int(std::clamp(pixels / width, 1.0, double(row_end - y0)));
    seconds += run(col_begin, y0, width, rows);
    last = double(width) * rows;
    done += last;
    y0 += rows;
    if (progress) progress(done / total);
  }
  if (seconds > 0) seconds_per_pixel_ = seconds / done;
  return seconds;
}


// Reads back the rows rendered (the others stay 0 in the image) and their sample counts
RenderResult OpenClRenderer::read_back(const Scene& scene, const cl::Buffer& image, const cl::Buffer& depth,
                                       const cl::Buffer& counts) {
  const int width = scene.camera.width, height = scene.camera.height;
  const int row_begin = std::clamp(rows_.first, 0, height), row_end = std::clamp(rows_.second, row_begin, height);
  RenderResult result;
  result.image = Image(width, height);
  const std::size_t first = std::size_t(row_begin) * std::size_t(width);
  const std::size_t count = std::size_t(row_end - row_begin) * std::size_t(width);
  std::vector<cl_uint> samples(count);
  if (count > 0) {
    cl::CommandQueue& queue = device_->queue;
    queue.enqueueReadBuffer(image, CL_TRUE, first * 4 * sizeof(float), count * 4 * sizeof(float),
                            result.image.rgba().data() + first * 4);
    queue.enqueueReadBuffer(depth, CL_TRUE, first * sizeof(float), count * sizeof(float), result.image.depth().data() + first);
    queue.enqueueReadBuffer(counts, CL_TRUE, first * sizeof(cl_uint), count * sizeof(cl_uint), samples.data());
  }
  for (cl_uint c : samples) result.stats.samples += c;
  read_back_bytes_ = 4 * (result.image.rgba().capacity() + result.image.depth().capacity() + samples.capacity());
  return result;
}

namespace {

// The several volumes' device copies (model 14), each volume counted as one volume's would be
std::uint64_t volumes_device_bytes(const Scene& scene) {
  Scene one = scene;
  one.more_volumes.clear();
  std::uint64_t sum = scene.volume->voxel_count() * device_bytes_per_voxel(one).total;
  for (const SceneVolume& v : scene.more_volumes) {
    one.volume = v.volume;
    one.transfer = v.transfer;
    sum += v.volume->voxel_count() * device_bytes_per_voxel(one).total;
  }
  return sum;
}

}  // namespace

RenderResult OpenClRenderer::render_checked(const Scene& scene, const ProgressFn& progress) {
  // A volume file larger than the memory budget streams from the file (model 15.1)
  if (scene.streamed) return render_streamed(scene, progress);
  if (!scene.more_volumes.empty()) {
    // Several volumes beyond render.max_device_bytes would go into bricks (model 15), which
    // they do not yet: the compatibility table's reason
    const std::uint64_t cap = scene.render.max_device_bytes, needed = volumes_device_bytes(scene);
    if (cap > 0 && needed > cap)
      throw RuntimeError("the volumes need " + std::to_string(needed) + " bytes on device " + device_->info.label() +
                         ", which allows " + std::to_string(cap) +
                         " (render.max_device_bytes); bricks (docs/model.md section 15) would split them, but " +
                         refusal(scene, RenderPath::bricks));
    return render_volumes(scene, progress);
  }
  // A volume whose device copy does not fit goes brick by brick (model 15)
  {
    const DeviceInfo& info = device_->info;
    const VoxelBytes per = device_bytes_per_voxel(scene);
    const std::uint64_t cap = scene.render.max_device_bytes;
    std::uint64_t budget = std::min<std::uint64_t>(info.global_memory, info.max_allocation / per.largest * per.total);
    if (cap > 0) budget = std::min(budget, cap);
    const std::uint64_t needed = scene.volume->voxel_count() * per.total;
    // auto gradients that do not fit go on the fly (model 7) rather than the volume into
    // bricks, whose gradients would be made again every frame
    if (needed > budget && scene.render.gradients == Gradients::automatic && uses_precomputed_gradients(scene)) {
      Scene on_the_fly = scene;
      on_the_fly.render.gradients = Gradients::on_the_fly;
      return render_checked(on_the_fly, progress);
    }
    if (needed > budget) {
      std::string why = refusal(scene, RenderPath::bricks);
      if (why.empty()) why = brick_value_refusal(scene, brick_ghost(scene));
      if (!why.empty())
        throw RuntimeError("the volume needs " + std::to_string(needed) + " bytes on device " + info.label() +
                           ", which allows " + std::to_string(budget) +
                           (cap > 0 && cap == budget ? " (render.max_device_bytes)" : " (its largest allocation and memory)") +
                           "; bricks (docs/model.md section 15) would split it, but " + why);
      return render_bricked(scene, plan_bricks(scene.volume->dims(), per.total, budget, brick_ghost(scene)), progress);
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const DeviceInfo& info = device_->info;
  Frame f = prepare(scene);
  Buffers b;
  int tile_arg = 0;
  cl::Kernel kernel = bind(scene, f, b, tile_arg, nullptr, true);
  const double kernel_seconds = dispatch(kernel, tile_arg, f.lanes, scene, progress);

  RenderResult result = read_back(scene, b.image, b.depth, b.counts);
  last_frame_bytes_ = read_back_bytes_ + (&volume_.sampled() == scene.volume.get() ? 0 : volume_.sampled().size_bytes()) +
                      distinct_bytes({&b.params, &b.values, &b.colors, &b.full_step, &b.log1m, &b.lights, &b.empty,
                                      &b.image, &b.depth, &b.counts, &b.preint, &b.blocks, &b.gradients, &b.label_slots,
                                      &b.slot_points, &b.host_depth, &b.host_rgba, &b.brick_state, &volume_.buffer(),
                                      &volume_.image3d(), &volume_.gradient_buffer()});

  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.stats.kernel_seconds = kernel_seconds;
  result.stats.build_seconds = f.built.build_seconds;
  result.stats.upload_bytes = f.upload_bytes;
  result.stats.backend = "opencl";
  result.stats.device = info.name + " (" + info.platform + ")";
  result.stats.build_options = f.options;
  fill_metadata(result.image, scene, result.stats, "volcast opencl");
  return result;
}

}  // namespace volcast::ocl

namespace volcast {

std::unique_ptr<Renderer> make_opencl_renderer(const OpenClOptions& options) {
  const std::vector<DeviceInfo> devices = select_devices(options.device);
  if (devices.size() == 1) return std::make_unique<ocl::OpenClRenderer>(options, devices.front().index);
  return std::make_unique<ocl::MultiDeviceRenderer>(options, devices);
}

}  // namespace volcast
