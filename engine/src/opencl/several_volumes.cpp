// The OpenCL renderer's frames of several volumes (model 14): every volume's voxels as
// float32 in one buffer, their grids and transparency flags, one ray over all the boxes
// (kernels/drivers/volumes.cl).
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "opencl/frame.h"
#include "opencl/kernel_params.h"
#include "opencl/opencl_renderer.h"
#include "opencl/program_cache.h"
#include "opencl/skipping.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/error.h"

namespace volcast::ocl {

// The block side of the several-volumes kernel's transparency flags (VC_VOLUMES_BLOCK_SHIFT)
constexpr int kVolumesBlock = 8;
static_assert(VC_MAX_VOLUMES == kMaxVolumes, "the kernel's volumes a ray and the scene's limit differ");

namespace {

// Appends the voxels of `v` as float32, x fastest
void append_as_float(const Volume& v, std::vector<float>& voxels) {
  const Dims n = v.dims();
  std::size_t i = voxels.size();
  voxels.resize(i + std::size_t(v.voxel_count()));
  for (std::uint64_t z = 0; z < n[2]; ++z)
    for (std::uint64_t y = 0; y < n[1]; ++y)
      for (std::uint64_t x = 0; x < n[0]; ++x) voxels[i++] = float(v.value(x, y, z));
}

// The parameters and build options of a frame of several volumes (model 14): the isosurface's
// epsilon from the finest spacing of all the volumes, no single-volume skipping (each volume has
// its own transparent blocks), 32-bit voxel indices only where every volume, not only the
// first, has fewer than 2^32, and -DVC_VOLUMES=1
std::string volumes_options(const Scene& scene, bool specialise, VcRenderParams& params) {
  double finest = std::min({scene.volume->spacing().x, scene.volume->spacing().y, scene.volume->spacing().z});
  for (const SceneVolume& sv : scene.more_volumes)
    finest = std::min({finest, sv.volume->spacing().x, sv.volume->spacing().y, sv.volume->spacing().z});
  params.march.epsilon = float(0.01 * finest);
  params.skip.shift = -1;
  std::string options = build_options(params, VC_DTYPE_FLOAT32, false, specialise, scene.render.kernel_math);
  for (const SceneVolume& sv : scene.more_volumes)
    if (sv.volume->voxel_count() >= (std::uint64_t(1) << 32))
      if (const auto at = options.find(" -DVC_INDEX32=1"); at != std::string::npos) options.erase(at, 15);
  return options + " -DVC_VOLUMES=1";
}

// What identifies the volumes' voxels on the device: each volume, its data and its generation
std::vector<std::tuple<const Volume*, const std::byte*, std::uint64_t>> volumes_key(const Scene& scene) {
  std::vector<std::tuple<const Volume*, const std::byte*, std::uint64_t>> key;
  key.emplace_back(scene.volume.get(), scene.volume->data(), scene.volume->generation());
  for (const SceneVolume& sv : scene.more_volumes) key.emplace_back(sv.volume.get(), sv.volume->data(), sv.volume->generation());
  return key;
}

}  // namespace

RenderResult OpenClRenderer::render_volumes(const Scene& scene, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  const DeviceInfo& info = device_->info;
  VcRenderParams params = make_params(scene);
  const std::string options = volumes_options(scene, options_.specialise, params);
  const BuiltProgram built = get_program(*device_, "kernels/raycast.cl", kKernel_raycast, options);
  // Every volume's voxels as float32, with its geometry box-centred on the first's box (as the
  // camera of make_params) and its control points
  const Vec3d centre = scene.volume->box_centre();
  std::vector<float> voxels, vflt, values, colors;
  std::vector<cl_int> vint;
  std::vector<std::uint8_t> flags;  // each volume's transparent blocks
  // (the voxels converted and sent only when a volume changed since the last frame)
  const auto key = volumes_key(scene);
  // (what is sampled: each volume's own B-spline coefficients for bspline, model 14)
  const bool bspline = scene.render.interpolation == Interpolation::bspline;
  const bool send = !(volumes_.voxels() && volumes_.key == key && volumes_.bspline == bspline);
  std::uint64_t total = 0;
  std::vector<BlockRanges> ranges;  // (made again only with the voxels)
  std::size_t added = 0;
  auto add = [&](const std::shared_ptr<const Volume>& volume, const TransferFunction& tf) {
    const Volume& v = *volume;
    const std::shared_ptr<const Volume> sampled = send ? sampled_volume(volume, scene.render, false) : nullptr;
    if (send) ranges.push_back(block_ranges(*sampled, kVolumesBlock));
    const BlockRanges& r = send ? ranges.back() : volumes_.ranges[added++];
    const std::uint64_t first = total;
    total += v.voxel_count();
    const Dims n = v.dims();
    if (send) append_as_float(*sampled, voxels);
    for (std::uint64_t d : n) vint.push_back(cl_int(d));
    vint.push_back(cl_int(std::uint32_t(first & 0xffffffffu)));
    vint.push_back(cl_int(std::uint32_t(first >> 32)));
    vint.push_back(cl_int(values.size()));
    vint.push_back(cl_int(tf.points().size()));
    // Its 8^3 blocks where every sample is transparent under its function (model 6), exact
    Scene alone = scene;
    alone.more_volumes.clear();
    alone.volume = std::shared_ptr<const Volume>(std::shared_ptr<const Volume>{}, &v);
    alone.transfer = tf;
    const std::vector<std::uint8_t> empty = empty_blocks(r, alone, nullptr);
    vint.push_back(cl_int(flags.size()));
    flags.insert(flags.end(), empty.begin(), empty.end());
    const Vec3d o = v.origin() - centre, sp = v.spacing(), lo = v.box_lo() - centre, hi = v.box_hi() - centre;
    for (double x : {o.x, o.y, o.z, 1 / sp.x, 1 / sp.y, 1 / sp.z, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z,
                     1 / tf.opacity_unit_distance(), volume_gradient_threshold(scene, v), 0.0, 0.0})
      vflt.push_back(float(x));
    for (const ControlPoint& cp : tf.points()) {
      values.push_back(float(cp.value));
      for (double ch : {cp.rgba.r, cp.rgba.g, cp.rgba.b, cp.rgba.a}) colors.push_back(float(ch));
    }
  };
  add(scene.volume, scene.transfer);
  for (const SceneVolume& sv : scene.more_volumes) add(sv.volume, sv.transfer);
  if (total * sizeof(float) > info.max_allocation)
    throw RuntimeError("volumes: the volumes need " + std::to_string(total * sizeof(float)) +
                       " bytes as float32 but device " + info.label() + " allows at most " +
                       std::to_string(info.max_allocation) + " in one allocation");
  cl::Context& ctx = device_->context;
  const std::size_t pixels = std::size_t(scene.camera.width) * std::size_t(scene.camera.height);
  const cl::Buffer params_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof params, &params);
  if (send) {
    volumes_.key.clear();
    volumes_.voxels = input_buffer(ctx, voxels);
    volumes_.ranges = std::move(ranges);
    volumes_.key = key;
    volumes_.bspline = bspline;
  }
  const cl::Buffer& voxel_buffer = volumes_.voxels;
  const cl::Buffer vint_buffer = input_buffer(ctx, vint),
                   vflt_buffer = input_buffer(ctx, vflt), values_buffer = input_buffer(ctx, values),
                   colors_buffer = input_buffer(ctx, colors);
  const cl::Buffer host_depth = input_buffer(ctx, scene.host ? scene.host->depth : std::vector<float>(1, 0.0f));
  const cl::Buffer host_rgba =
      input_buffer(ctx, scene.host && !scene.host->rgba.empty() ? scene.host->rgba : std::vector<float>(4, 0.0f));
  cl::Buffer image(ctx, CL_MEM_WRITE_ONLY, pixels * 4 * sizeof(float)), depth(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float)),
      counts(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_uint));
  cl::Kernel kernel(built.program, "vc_raycast_volumes");
  int arg = 0;
  const cl::Buffer lights = input_buffer(ctx, light_table(scene)), flags_buffer = input_buffer(ctx, flags);
  for (const cl::Buffer* b :
       {&params_buffer, &voxel_buffer, &vint_buffer, &vflt_buffer, &values_buffer, &colors_buffer, &lights, &flags_buffer})
    kernel.setArg(arg++, *b);
  kernel.setArg(arg++, cl_int(scene.more_volumes.size() + 1));
  for (const cl::Buffer* b : std::initializer_list<const cl::Buffer*>{&image, &depth, &counts, &host_depth, &host_rgba})
    kernel.setArg(arg++, *b);
  const double kernel_seconds = dispatch(kernel, arg, 1, scene, progress);

  RenderResult result = read_back(scene, image, depth, counts);
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.stats.kernel_seconds = kernel_seconds;
  result.stats.build_seconds = built.build_seconds;
  result.stats.upload_bytes = send ? total * sizeof(float) : 0;
  result.stats.backend = "opencl";
  result.stats.device = info.name + " (" + info.platform + ")";
  result.stats.build_options = options;
  fill_metadata(result.image, scene, result.stats, "volcast opencl");
  return result;
}

}  // namespace volcast::ocl
