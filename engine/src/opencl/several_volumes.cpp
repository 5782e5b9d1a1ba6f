// The OpenCL renderer's frames of several volumes (model 14): every volume's voxels in one
// buffer (float32, or half under storage half) or each in its own image (the image sampler),
// their precomputed gradients where asked, their grids and transparency flags, one ray over all
// the boxes (kernels/drivers/volumes.cl).
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "gradient_volume.h"
#include "label_slots.h"
#include "opencl/device_volume.h"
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

// Whether the frame reads precomputed gradients (model 14: asked for; auto keeps them on the fly)
bool volumes_precompute(const Scene& scene) { return scene.render.gradients == Gradients::precomputed; }

// The parameters and build options of a frame of several volumes (model 14): the isosurface's
// epsilon from the finest spacing of all the volumes, no single-volume skipping (each volume has
// its own transparent blocks), half voxels under storage half, an image a volume under the image
// sampler, the precomputed gradients where
// asked (each volume's own 1 / (2 s) is in its floats), 32-bit voxel indices only where every
// volume, not only the first, has fewer than 2^32, and -DVC_VOLUMES=1
std::string volumes_options(const Scene& scene, bool specialise, VcRenderParams& params) {
  double finest = std::min({scene.volume->spacing().x, scene.volume->spacing().y, scene.volume->spacing().z});
  for (const SceneVolume& sv : scene.more_volumes)
    finest = std::min({finest, sv.volume->spacing().x, sv.volume->spacing().y, sv.volume->spacing().z});
  params.march.epsilon = float(0.01 * finest);
  params.skip.shift = -1;
  // (each volume's function is its own, model 14: the scene's kind, the first volume's, would
  // make the single volume's label map or boxes of every volume)
  params.transfer.kind = VC_TRANSFER_POINTS;
  params.shade.precomputed_gradients = volumes_precompute(scene) ? 1 : 0;
  const int dtype = scene.render.storage == Storage::half ? VC_DTYPE_HALF : VC_DTYPE_FLOAT32;
  std::string options =
      build_options(params, dtype, scene.render.sampler == Sampler::image, specialise, scene.render.kernel_math);
  for (const SceneVolume& sv : scene.more_volumes)
    if (sv.volume->voxel_count() >= (std::uint64_t(1) << 32))
      if (const auto at = options.find(" -DVC_INDEX32=1"); at != std::string::npos) options.erase(at, 15);
  return options + " -DVC_VOLUMES=1";
}

// The first and the last of the 8^3 blocks not flagged transparent in `empty` (x fastest) per
// axis, x, y, z then x, y, z; the first past the last where every block is (model 6: every
// sample outside their box is transparent)
std::array<cl_int, 6> visible_blocks(const std::vector<std::uint8_t>& empty, const Dims& n) {
  const std::uint64_t bx = (n[0] + kVolumesBlock - 1) / kVolumesBlock, by = (n[1] + kVolumesBlock - 1) / kVolumesBlock,
                      bz = (n[2] + kVolumesBlock - 1) / kVolumesBlock;
  std::array<std::uint64_t, 3> lo{bx, by, bz}, hi{0, 0, 0};
  bool any = false;
  for (std::uint64_t z = 0; z < bz; ++z)
    for (std::uint64_t y = 0; y < by; ++y)
      for (std::uint64_t x = 0; x < bx; ++x) {
        if (empty[x + bx * (y + by * z)]) continue;
        any = true;
        lo = {std::min(lo[0], x), std::min(lo[1], y), std::min(lo[2], z)};
        hi = {std::max(hi[0], x), std::max(hi[1], y), std::max(hi[2], z)};
      }
  if (!any) return {1, 1, 1, 0, 0, 0};
  return {cl_int(lo[0]), cl_int(lo[1]), cl_int(lo[2]), cl_int(hi[0]), cl_int(hi[1]), cl_int(hi[2])};
}

// Whether the several volumes' packets (vc_raycast_volumes_packets) cover the frame: the
// composite mode with product accumulation from buffers (not the image sampler), 32-bit voxel
// indices (every volume under 2^32 voxels) and short axes, as the one volume's packets
// (packets_cover); every classification, filter and shading the one-ray march takes
bool volumes_packets_cover(const Scene& scene, const VcRenderParams& p) {
  if (p.march.mode != VC_MODE_COMPOSITE || p.march.optical_depth || scene.render.sampler == Sampler::image) return false;
  std::vector<const Volume*> volumes{scene.volume.get()};
  for (const SceneVolume& sv : scene.more_volumes) volumes.push_back(sv.volume.get());
  for (const Volume* v : volumes) {
    const Dims n = v->dims();
    if (v->voxel_count() >= (std::uint64_t(1) << 32) || std::max({n[0], n[1], n[2]}) > (std::uint64_t(1) << 22))
      return false;
  }
  return true;
}

// What identifies the volumes' voxels on the device: each volume, its data and its generation
std::vector<std::tuple<const Volume*, const std::byte*, std::uint64_t>> volumes_key(const Scene& scene) {
  std::vector<std::tuple<const Volume*, const std::byte*, std::uint64_t>> key;
  key.emplace_back(scene.volume.get(), scene.volume->data(), scene.volume->generation());
  for (const SceneVolume& sv : scene.more_volumes) key.emplace_back(sv.volume.get(), sv.volume->data(), sv.volume->generation());
  return key;
}

// The device's one allocation holds `bytes` of `what`, or a RuntimeError naming both
void check_allocation(const DeviceInfo& info, std::uint64_t bytes, const std::string& what) {
  if (bytes > info.max_allocation)
    throw RuntimeError("volumes: " + what + " need " + std::to_string(bytes) + " bytes but device " + info.label() +
                       " allows at most " + std::to_string(info.max_allocation) + " in one allocation");
}

}  // namespace

// The tables of a frame of several volumes (kernels/drivers/volumes.cl's layout), each volume
// added in the scene's order; the voxels (or images), their block ranges and the gradients only
// when `send`
struct OpenClRenderer::VolumesTables {
  VolumesTables(const Scene& s, const DeviceContext& d, bool sending, bool precomputing, std::vector<BlockRanges>* blocks)
      : scene(s), device(d), send(sending), precomputed(precomputing), image(s.render.sampler == Sampler::image),
        ranges(blocks), centre(s.volume->box_centre()) {}
  const Scene& scene;
  const DeviceContext& device;
  bool send, precomputed, image;
  std::vector<BlockRanges>* ranges;  // send: filled; else the cached ones, read
  Vec3d centre;
  std::vector<float> voxels, vflt, values, colors;  // (voxels as float32: halved when sent)
  std::vector<cl_ushort> gradients;                 // 4 halves a voxel, every volume's
  std::vector<double> unscale;                      // each volume's 1 / (2 s) (cached with the gradients)
  std::vector<cl::Image3D> images;                  // the image sampler's, a volume each (sent)
  std::vector<float> image_scales;                  // each image's read scale (cached with them)
  std::uint64_t image_bytes = 0;
  std::vector<cl_int> vint;
  std::vector<cl_int> slot_points;  // by label (the first volume): each slot's first point, from its own, and count
  std::vector<std::uint8_t> flags;  // each volume's transparent blocks
  std::uint64_t total = 0;

  void add(const std::shared_ptr<const Volume>& volume, const TransferFunction& tf, std::size_t index) {
    const Volume& v = *volume;
    // (a label map's voxels as they are, sampled nearest: model 5(b))
    const bool labels = tf.kind() == TransferFunction::Kind::labels;
    const std::shared_ptr<const Volume> sampled =
        !send ? nullptr : labels ? volume : sampled_volume_of(volume, scene.render, index);
    if (send) {
      ranges->push_back(block_ranges(*sampled, kVolumesBlock));
      if (image) {
        // Its own image (model 14, as model 4's sampler), its errors naming its entry
        try {
          VolumeImage made = volume_image(device, *sampled);
          images.push_back(std::move(made.image));
          image_scales.push_back(made.scale);
          image_bytes += made.bytes;
        } catch (const RuntimeError& e) {
          throw RuntimeError("volumes[" + std::to_string(index) + "]: " + e.what());
        }
      } else {
        append_as_float(*sampled, voxels);
      }
      if (precomputed) {
        // Its own gradients (model 14, as model 7): its sampled voxels' differences, its own s
        const GradientVolume gv = build_gradient_volume(*sampled);
        gradients.insert(gradients.end(), gv.halves.begin(), gv.halves.end());
        unscale.push_back(1 / (2 * gv.scale));
      }
    }
    const BlockRanges& r = (*ranges)[index];
    const std::uint64_t first = total;
    total += v.voxel_count();
    for (std::uint64_t d : v.dims()) vint.push_back(cl_int(d));
    vint.push_back(cl_int(std::uint32_t(first & 0xffffffffu)));
    vint.push_back(cl_int(std::uint32_t(first >> 32)));
    const std::size_t first_colour = colors.size() / 4, first_value = values.size();
    std::int64_t label_min = 0, rows = 0;
    const bool by_label = index == 0 && scene.by_label;
    if (by_label) {
      add_slots();
    } else {
      add_function(tf, v.type(), label_min, rows);
    }
    vint.push_back(cl_int(first_colour));
    vint.push_back(cl_int(colors.size() / 4 - first_colour));
    // Its 8^3 blocks where every sample is transparent under its function (model 6; by label,
    // under every label's), exact
    Scene alone = scene;
    alone.more_volumes.clear();
    if (!by_label) alone.by_label = nullptr;
    alone.volume = std::shared_ptr<const Volume>(std::shared_ptr<const Volume>{}, &v);
    alone.transfer = tf;
    const std::vector<std::uint8_t> empty = empty_blocks(r, alone, nullptr);
    vint.push_back(cl_int(flags.size()));
    flags.insert(flags.end(), empty.begin(), empty.end());
    const int kind = by_label ? VC_TRANSFER_BY_LABEL
                     : labels ? VC_TRANSFER_LABELS : tf.kind() == TransferFunction::Kind::boxes ? VC_TRANSFER_BOXES
                                                                                                : VC_TRANSFER_POINTS;
    for (std::int64_t x : {std::int64_t(kind), std::int64_t(first_value), label_min, rows - 1}) vint.push_back(cl_int(x));
    for (cl_int x : visible_blocks(empty, v.dims())) vint.push_back(x);
    if (vint.size() != VC_VOLUME_INTS * (index + 1)) throw std::logic_error("several volumes: vint out of step with VC_VOLUME_INTS");
    const Vec3d o = v.origin() - centre, sp = v.spacing(), lo = v.box_lo() - centre, hi = v.box_hi() - centre;
    const double u = precomputed ? unscale[index] : 0.0, image_scale = image ? double(image_scales[index]) : 0.0;
    for (double x : {o.x, o.y, o.z, 1 / sp.x, 1 / sp.y, 1 / sp.z, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z,
                     1 / tf.opacity_unit_distance(), volume_gradient_threshold(scene, v), u, image_scale})
      vflt.push_back(float(x));
  }

  // The first volume's functions by label (model 5(g)): every slot's control points one after
  // another, each slot's first (from the volume's first value) and count in slot_points
  void add_slots() {
    const std::size_t first = values.size();
    for (const TransferFunction& f : label_slot_functions(scene)) {
      slot_points.push_back(cl_int(values.size() - first));
      slot_points.push_back(cl_int(f.points().size()));
      std::int64_t unused_min = 0, unused_rows = 0;  // (a label's function is control points)
      add_function(f, DataType::float32, unused_min, unused_rows);
    }
  }

  // Its function in the kernel's tables (model 14): control points (a value and a colour each),
  // 2D boxes (four bounds and a colour each, model 5(f)) or a label map (a colour a value of
  // its type from label_min, `rows` of them, transparent where not listed, model 5(b))
  void add_function(const TransferFunction& tf, DataType type, std::int64_t& label_min, std::int64_t& rows) {
    auto colour = [&](const Rgba& c) {
      for (double ch : {c.r, c.g, c.b, c.a}) colors.push_back(float(ch));
    };
    if (tf.kind() == TransferFunction::Kind::labels) {
      const auto [lo, hi] = type_limits(type);
      label_min = std::int64_t(lo);
      rows = std::int64_t(hi - lo + 1);
      const std::size_t first = colors.size();
      colors.resize(first + 4 * std::size_t(rows), 0.0f);
      for (const auto& [label, c] : tf.labels())
        if (label >= label_min && label < label_min + rows)
          for (std::size_t ch = 0; ch < 4; ++ch)
            colors[first + 4 * std::size_t(label - label_min) + ch] = float(ch == 0 ? c.r : ch == 1 ? c.g : ch == 2 ? c.b : c.a);
    } else if (tf.kind() == TransferFunction::Kind::boxes) {
      for (const TransferBox& b : tf.boxes()) {
        for (double x : {b.value_lo, b.value_hi, b.gradient_lo, std::min(b.gradient_hi, 1e300)})
          values.push_back(float(x));  // (a bound beyond float's range becomes infinity)
        colour(b.rgba);
      }
    } else {
      for (const ControlPoint& cp : tf.points()) {
        values.push_back(float(cp.value));
        colour(cp.rgba);
      }
    }
  }
};

// Sends what `t` made (the voxels, as halves under storage half, or the images, and the
// gradients) and keeps it for the next frames of the same volumes; returns the bytes sent
std::uint64_t OpenClRenderer::send_volumes(const Scene& scene, VolumesTables& t) {
  const DeviceInfo& info = device_->info;
  cl::Context& ctx = device_->context;
  const bool half = scene.render.storage == Storage::half;
  const std::uint64_t voxel_bytes = t.image ? t.image_bytes : t.total * (half ? sizeof(cl_half) : sizeof(float));
  if (!t.image) check_allocation(info, voxel_bytes, std::string("the volumes as ") + (half ? "half floats" : "float32"));
  if (t.precomputed) check_allocation(info, t.total * 4 * sizeof(cl_ushort), "the volumes' precomputed gradients");
  volumes_.key.clear();
  volumes_.images = std::move(t.images);
  volumes_.image_scales = t.image_scales;
  volumes_.image = t.image;
  if (t.image) {
    volumes_.voxels = input_buffer(ctx, std::vector<float>(1, 0.0f));  // (the kernel reads the images)
  } else if (half) {
    std::vector<cl_half> halves(t.voxels.size());
    half_bits_of(t.voxels.data(), halves.size(), halves.data());
    volumes_.voxels = input_buffer(ctx, halves);
  } else {
    volumes_.voxels = input_buffer(ctx, t.voxels);
  }
  volumes_.gradients = t.precomputed ? input_buffer(ctx, t.gradients) : cl::Buffer();
  volumes_.unscale = t.unscale;
  volumes_.bspline = scene.render.interpolation == Interpolation::bspline;
  volumes_.half = half;
  volumes_.key = volumes_key(scene);
  return voxel_bytes + (t.precomputed ? t.total * 4 * sizeof(cl_ushort) : 0);
}

RenderResult OpenClRenderer::render_volumes(const Scene& scene, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  const DeviceInfo& info = device_->info;
  VcRenderParams params = make_params(scene);
  const std::string options = volumes_options(scene, options_.specialise, params);
  // Jumps over the blocks transparent in every volume (models 6 and 14; skip_along_rays 0: none)
  params.skip.volumes_jump = options_.skip_along_rays != 0 ? 1 : 0;
  // Packets of 8 or 16 rays (vc_raycast_volumes_packets, OpenClOptions::packet_lanes) on CPU devices where they cover the frame,
  // lit or not, without shadow rays or ambient occlusion (shaded lane by lane, they still beat
  // one ray per work-item on PoCL lit: 269 against 562 ms; with shadow rays 2421 against 2176,
  // docs/performance.md), and wherever they cover it when forced; GPUs one ray per work-item
  const bool secondary = params.shade.shadows || params.shade.occlusion_directions > 0;
  const bool packets = options_.packets != 0 && volumes_packets_cover(scene, params) &&
                       (options_.packets > 0 || (device_->info.type == "cpu" && !secondary));
  const int lanes = packets ? packet_lanes(device_->info, options_.packet_lanes) : 1;
  const std::string program_options = options + (packets ? " -DVC_PACKETS=1 -DVC_LANES=" + std::to_string(lanes) : "");
  const BuiltProgram built = get_program(*device_, "kernels/raycast.cl", kKernel_raycast, program_options);
  // Every volume's voxels (each its own B-spline coefficients for bspline, rounded to half under
  // storage half, its own image under the image sampler, model 14), sent only when a volume or
  // what is sampled changed since the last frame, or gradients are asked that were not made;
  // its geometry box-centred on the first's box (as the camera of make_params), its control points
  const bool precomputed = volumes_precompute(scene);
  const bool send = !(volumes_.voxels() && volumes_.key == volumes_key(scene) &&
                      volumes_.bspline == (scene.render.interpolation == Interpolation::bspline) &&
                      volumes_.half == (scene.render.storage == Storage::half) &&
                      volumes_.image == (scene.render.sampler == Sampler::image) &&
                      (!precomputed || volumes_.gradients()));
  std::vector<BlockRanges> ranges;  // (made again only with the voxels)
  VolumesTables t(scene, *device_, send, precomputed, send ? &ranges : &volumes_.ranges);
  if (!send) t.unscale = volumes_.unscale, t.image_scales = volumes_.image_scales;
  t.add(scene.volume, scene.transfer, 0);
  for (std::size_t i = 0; i < scene.more_volumes.size(); ++i)
    t.add(scene.more_volumes[i].volume, scene.more_volumes[i].transfer, i + 1);
  std::uint64_t slots_sent = 0;
  const std::uint64_t sent = send ? send_volumes(scene, t) : 0;
  if (send) volumes_.ranges = std::move(ranges);
  cl::Context& ctx = device_->context;
  const std::size_t pixels = std::size_t(scene.camera.width) * std::size_t(scene.camera.height);
  const cl::Buffer params_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof params, &params);
  const cl::Buffer vint_buffer = input_buffer(ctx, t.vint), vflt_buffer = input_buffer(ctx, t.vflt),
                   values_buffer = input_buffer(ctx, t.values), colors_buffer = input_buffer(ctx, t.colors);
  const cl::Buffer host_depth = input_buffer(ctx, scene.host ? scene.host->depth : std::vector<float>(1, 0.0f));
  const cl::Buffer host_rgba =
      input_buffer(ctx, scene.host && !scene.host->rgba.empty() ? scene.host->rgba : std::vector<float>(4, 0.0f));
  const cl::Buffer gradients = precomputed ? volumes_.gradients : input_buffer(ctx, std::vector<cl_ushort>(4, 0));
  cl::Buffer image(ctx, CL_MEM_WRITE_ONLY, pixels * 4 * sizeof(float)), depth(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float)),
      counts(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_uint));
  cl::Kernel kernel(built.program, packets ? "vc_raycast_volumes_packets" : "vc_raycast_volumes");
  int arg = 0;
  const cl::Buffer lights = input_buffer(ctx, light_table(scene)), flags_buffer = input_buffer(ctx, t.flags);
  using BufferList = std::initializer_list<const cl::Buffer*>;
  for (const cl::Buffer* b : BufferList{&params_buffer, &volumes_.voxels, &vint_buffer, &vflt_buffer, &values_buffer,
                                     &colors_buffer, &lights, &flags_buffer})
    kernel.setArg(arg++, *b);
  kernel.setArg(arg++, cl_int(scene.more_volumes.size() + 1));
  kernel.setArg(arg++, gradients);
  // The first volume's label slots and each slot's points (by label, model 5(g)), else a stand-in
  const cl::Buffer label_slots =
      scene.by_label ? volume_.label_slots(scene, slots_sent) : input_buffer(ctx, std::vector<cl_uchar>(1, 0));
  const cl::Buffer slot_points = input_buffer(ctx, t.slot_points.empty() ? std::vector<cl_int>(2, 0) : t.slot_points);
  kernel.setArg(arg++, label_slots);
  kernel.setArg(arg++, slot_points);
  // The image sampler's images, VC_MAX_VOLUMES of them (the first again where there are fewer)
  if (volumes_.image)
    for (std::size_t k = 0; k < VC_MAX_VOLUMES; ++k)
      kernel.setArg(arg++, volumes_.images[k < volumes_.images.size() ? k : 0]);
  for (const cl::Buffer* b : BufferList{&image, &depth, &counts, &host_depth, &host_rgba}) kernel.setArg(arg++, *b);
  const double kernel_seconds = dispatch(kernel, arg, lanes, scene, progress);

  RenderResult result = read_back(scene, image, depth, counts);
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.stats.kernel_seconds = kernel_seconds;
  result.stats.build_seconds = built.build_seconds;
  result.stats.upload_bytes = sent + slots_sent;
  result.stats.backend = "opencl";
  result.stats.device = info.name + " (" + info.platform + ")";
  result.stats.build_options = program_options;
  fill_metadata(result.image, scene, result.stats, "volcast opencl");
  return result;
}

}  // namespace volcast::ocl
