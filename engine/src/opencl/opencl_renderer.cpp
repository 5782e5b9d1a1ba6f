// The OpenCL renderer: uploads the volume and transfer function, builds the ray-cast
// program specialised to the scene, dispatches it in tiles and reads the image back.
#include <algorithm>
#include <exception>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../../../kernels/shared/raycast_params.h"
#include "opencl/device.h"
#include "opencl/program_cache.h"
#include "preintegration.h"
#include "reference/reference.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "transfer_table.h"
#include "block_distance.h"
#include "gradient_volume.h"
#include "volcast/error.h"
#include "volcast/renderer.h"

namespace volcast::ocl {
extern const char* const kKernel_raycast;
}

namespace volcast {

namespace {

int dtype_code(DataType t) {
  switch (t) {
    case DataType::uint8: return VC_DTYPE_UINT8;
    case DataType::uint16: return VC_DTYPE_UINT16;
    case DataType::int16: return VC_DTYPE_INT16;
    case DataType::float32: return VC_DTYPE_FLOAT32;
  }
  return -1;
}

void put4(vc_f32 (&out)[4], const Vec3d& v, double w = 0) {
  out[0] = vc_f32(v.x);
  out[1] = vc_f32(v.y);
  out[2] = vc_f32(v.z);
  out[3] = vc_f32(w);
}

// The parameter block of docs/model.md's quantities for this scene (camera frame in double,
// then stored as float: the kernel's arithmetic is float).
VcRenderParams make_params(const Scene& s) {
  VcRenderParams p;
  std::memset(&p, 0, sizeof p);
  const Volume& v = *s.volume;
  for (int a = 0; a < 3; ++a) p.dims[a] = v.dims()[std::size_t(a)];
  const Camera& c = s.camera;
  // Box-centred coordinates (docs/model.md section 2): every position minus the box centre b,
  // in double, then rounded to float; the anchor plane through b without cancellation
  const Vec3d b = v.box_centre();
  const double along = dot(c.center - b, c.w());
  p.anchor_distance = vc_f32(length(c.eye - c.center) + along);
  put4(p.anchor, (c.center - b) - along * c.w());
  put4(p.cam_u, c.u());
  put4(p.cam_v, c.v());
  put4(p.cam_w, c.w());
  put4(p.box_lo, v.box_lo() - b);
  put4(p.box_hi, v.box_hi() - b);
  put4(p.grid_origin, v.origin() - b);
  put4(p.grid_spacing, v.spacing());
  put4(p.background, s.render.background.value_or(Vec3d(0, 0, 0)));
  p.aspect = vc_f32(double(c.width) / double(c.height));
  p.half_height = vc_f32(c.projection == Projection::orthographic ? c.view_height / 2
                                                                  : std::tan(c.fov_y * 3.14159265358979323846 / 360));
  p.step = vc_f32(s.render.step);
  p.early_termination = vc_f32(s.render.early_termination);
  p.opacity_unit_distance = vc_f32(s.transfer.opacity_unit_distance());
  p.width = c.width;
  p.height = c.height;
  p.projection = c.projection == Projection::perspective ? VC_PROJECTION_PERSPECTIVE : VC_PROJECTION_ORTHOGRAPHIC;
  switch (s.render.interpolation) {
    case Interpolation::nearest: p.interpolation = VC_INTERPOLATION_NEAREST; break;
    case Interpolation::trilinear: p.interpolation = VC_INTERPOLATION_TRILINEAR; break;
    case Interpolation::catmull_rom: p.interpolation = VC_INTERPOLATION_CATMULL_ROM; break;
    case Interpolation::bspline: p.interpolation = VC_INTERPOLATION_BSPLINE; break;
  }
  const bool labels = s.transfer.kind() == TransferFunction::Kind::labels;
  p.transfer_kind = labels ? VC_TRANSFER_LABELS : VC_TRANSFER_POINTS;
  p.has_background = s.render.background ? 1 : 0;
  p.point_count = labels ? 0 : int(s.transfer.points().size());
  if (labels) {
    const auto [lo, hi] = type_limits(v.type());
    p.label_min = int(lo);
    p.label_count = int(hi - lo + 1);
  }
  // Modes, shading and the material (docs/model.md sections 7 to 9)
  const RenderSettings& r = s.render;
  switch (r.mode) {
    case RenderMode::composite: p.mode = VC_MODE_COMPOSITE; break;
    case RenderMode::isosurface: p.mode = VC_MODE_ISOSURFACE; break;
    case RenderMode::mip: p.mode = VC_MODE_MIP; break;
    case RenderMode::minip: p.mode = VC_MODE_MINIP; break;
    case RenderMode::average: p.mode = VC_MODE_AVERAGE; break;
  }
  // The isosurface mode always shades its hits; composite only when the scene asks
  p.shading = r.mode == RenderMode::isosurface || (r.mode == RenderMode::composite && s.shading_enabled()) ? 1 : 0;
  p.shadows = r.shadows && p.shading ? 1 : 0;
  p.light_count = p.shading ? int(s.lights.size()) : 0;
  const Material& m = s.material;
  p.specular_model = m.model == SpecularModel::cook_torrance ? VC_MODEL_COOK_TORRANCE : VC_MODEL_BLINN_PHONG;
  p.iso_refinements = r.iso_refinements;
  p.max_depth = r.max_depth;
  p.iso_value = vc_f32(r.iso_value);
  p.gradient_threshold = vc_f32(s.gradient_threshold());
  p.shadow_step = vc_f32(s.shadow_step());
  p.ka = vc_f32(m.ka);
  p.kd = vc_f32(m.kd);
  p.ks = vc_f32(m.ks);
  p.kt = vc_f32(m.kt);
  p.roughness = vc_f32(m.roughness);
  p.f0 = vc_f32(m.fresnel_f0());
  p.shininess = vc_f32(m.shininess);
  p.ior = vc_f32(m.refraction_index());
  const Vec3d sp = v.spacing();
  p.epsilon = vc_f32(0.01 * std::min({sp.x, sp.y, sp.z}));
  put4(p.ambient, s.ambient);
  switch (r.quadrature) {
    case Quadrature::midpoint: p.quadrature = VC_QUADRATURE_MIDPOINT; break;
    case Quadrature::left: p.quadrature = VC_QUADRATURE_LEFT; break;
    case Quadrature::jittered: p.quadrature = VC_QUADRATURE_JITTERED; break;
  }
  p.seed = r.seed;
  p.optical_depth = r.accumulation == Accumulation::optical_depth ? 1 : 0;
  p.preintegrated = r.classification == Classification::preintegrated ? 1 : 0;
  p.image_scale = 1;
  return p;
}

// Two float4 per light: (position or the direction towards the light, type), (intensity)
std::vector<float> light_table(const Scene& s) {
  std::vector<float> t;
  for (const Light& l : s.lights) {
    const bool point = l.type == Light::Type::point;
    const Vec3d g = point ? l.position - s.volume->box_centre() : -normalize(l.direction);
    for (double x : {g.x, g.y, g.z, double(point ? VC_LIGHT_POINT : VC_LIGHT_DIRECTIONAL), l.intensity.x,
                     l.intensity.y, l.intensity.z, 0.0})
      t.push_back(float(x));
  }
  if (t.empty()) t.assign(8, 0.0f);
  return t;
}

// Build options: the voxel type always; with specialisation every feature switch too.
// `dtype` is the VC_DTYPE_* of the buffer the kernel samples; `image` the sampler image.
std::string build_options(const VcRenderParams& p, int dtype, bool image, bool specialise, KernelMath math) {
  std::string o = "-cl-std=CL1.2 -DVC_DTYPE=" + std::to_string(dtype);
  if (image) o += " -DVC_IMAGE=1";
  // Label fetches on the chord need no clamp while q's rounding stays far below half a voxel
  if (std::max({p.dims[0], p.dims[1], p.dims[2]}) <= (std::uint64_t(1) << 22)) o += " -DVC_SHORT_AXES=1";
  if (math == KernelMath::fast) o += " -cl-fast-relaxed-math";
  if (math == KernelMath::native) o += " -DVC_NATIVE_MATH=1";
  if (specialise) {
    // Labels are always sampled nearest, so interpolation is only a switch for points
    const bool labels = p.transfer_kind == VC_TRANSFER_LABELS;
    o += " -DVC_SPECIALISED=1";
    o += " -DVC_PERSPECTIVE=" + std::to_string(p.projection == VC_PROJECTION_PERSPECTIVE ? 1 : 0);
    o += " -DVC_TRILINEAR=" + std::to_string(!labels && p.interpolation == VC_INTERPOLATION_TRILINEAR ? 1 : 0);
    const int cubic = labels ? 0
                      : p.interpolation == VC_INTERPOLATION_CATMULL_ROM ? 1
                      : p.interpolation == VC_INTERPOLATION_BSPLINE     ? 2
                                                                        : 0;
    o += " -DVC_CUBIC=" + std::to_string(cubic);
    o += " -DVC_PREINTEGRATED=" + std::to_string(p.preintegrated);
    o += " -DVC_SKIP=" + std::to_string(p.skip_shift < 0 ? 0 : p.skip_in_ray ? 2 : 1);
    o += " -DVC_LABELS=" + std::to_string(labels ? 1 : 0);
    o += " -DVC_BACKGROUND=" + std::to_string(p.has_background);
    o += " -DVC_MODE=" + std::to_string(p.mode);
    o += " -DVC_SHADING=" + std::to_string(p.shading);
    o += " -DVC_SHADOWS=" + std::to_string(p.shadows);
    o += " -DVC_COOK_TORRANCE=" + std::to_string(p.specular_model == VC_MODEL_COOK_TORRANCE ? 1 : 0);
    const bool iso = p.mode == VC_MODE_ISOSURFACE;
    o += " -DVC_REFLECT=" + std::to_string(iso && p.ks > 0 && p.max_depth > 0 ? 1 : 0);
    o += " -DVC_REFRACT=" + std::to_string(iso && p.kt > 0 && p.max_depth > 0 ? 1 : 0);
    o += " -DVC_QUADRATURE=" + std::to_string(p.quadrature);
    o += " -DVC_OPTICAL_DEPTH=" + std::to_string(p.optical_depth);
    o += " -DVC_TABLE=" + std::to_string(p.table_size > 0 ? 1 : 0);
    o += " -DVC_GRADIENTS=" + std::to_string(p.precomputed_gradients);
    if (p.dims[0] * p.dims[1] * p.dims[2] < (std::uint64_t(1) << 32)) o += " -DVC_INDEX32=1";
  }
  return o;
}

// The side of a uniform block in voxels: VC_BLOCK_SHIFT in kernels/raycast.cl
constexpr std::uint64_t kBlock = 8;

template <class V>
std::vector<cl_uchar> uniform_blocks_of(const Volume& v, std::uint64_t bx, std::uint64_t by, std::uint64_t bz) {
  // A block is uniform when every voxel within 2 of it (the reach of the trilinear gradient
  // stencil of any sample whose voxel coordinate falls in the block) holds the same value
  const Dims n = v.dims();
  const V* d = v.data_as<V>();
  std::vector<cl_uchar> flags(std::size_t(bx * by * bz), 0);
  for (std::uint64_t k = 0; k < bz; ++k)
    for (std::uint64_t j = 0; j < by; ++j)
      for (std::uint64_t i = 0; i < bx; ++i) {
        auto lo = [](std::uint64_t b) { return b * kBlock >= 2 ? b * kBlock - 2 : 0; };
        auto hi = [&](std::uint64_t b, std::uint64_t size) { return std::min(size - 1, b * kBlock + kBlock + 2); };
        const V first = d[lo(i) + n[0] * (lo(j) + n[1] * lo(k))];
        bool uniform = true;
        for (std::uint64_t z = lo(k); uniform && z <= hi(k, n[2]); ++z)
          for (std::uint64_t y = lo(j); uniform && y <= hi(j, n[1]); ++y)
            for (std::uint64_t x = lo(i); x <= hi(i, n[0]); ++x)
              if (!(d[x + n[0] * (y + n[1] * z)] == first)) {
                uniform = false;
                break;
              }
        flags[std::size_t(i + bx * (j + by * k))] = uniform ? 1 : 0;
      }
  return flags;
}

std::vector<cl_uchar> uniform_blocks(const Volume& v, std::uint64_t bx, std::uint64_t by, std::uint64_t bz) {
  switch (v.type()) {
    case DataType::uint8: return uniform_blocks_of<std::uint8_t>(v, bx, by, bz);
    case DataType::uint16: return uniform_blocks_of<std::uint16_t>(v, bx, by, bz);
    case DataType::int16: return uniform_blocks_of<std::int16_t>(v, bx, by, bz);
    case DataType::float32: return uniform_blocks_of<float>(v, bx, by, bz);
  }
  return {};
}

// The value range of every block of `side` voxels (docs/model.md section 6, empty-space
// skipping): over voxels [b side - 1, (b + 1) side + 1] per axis, clamped to the volume: the
// reach of every filter for samples whose voxel coordinate falls in the block.
struct BlockRanges {
  int side = 0;
  std::uint64_t nx = 0, ny = 0, nz = 0;
  std::vector<float> lo, hi;
};

template <class V>
BlockRanges block_ranges_of(const Volume& v, int side) {
  BlockRanges r;
  r.side = side;
  const Dims n = v.dims();
  const std::uint64_t s = std::uint64_t(side);
  r.nx = (n[0] + s - 1) / s;
  r.ny = (n[1] + s - 1) / s;
  r.nz = (n[2] + s - 1) / s;
  auto first = [&](std::uint64_t b) { return b * s >= 1 ? b * s - 1 : 0; };
  auto last = [&](std::uint64_t b, std::uint64_t size) { return std::min(size - 1, (b + 1) * s + 1); };
  // Separable: ranges over the x reach per (block x, y, z), then over y, then over z
  const V* d = v.data_as<V>();
  std::vector<float> lo_x(std::size_t(r.nx * n[1] * n[2])), hi_x(lo_x.size());
  for (std::uint64_t z = 0; z < n[2]; ++z)
    for (std::uint64_t y = 0; y < n[1]; ++y) {
      const V* row = d + n[0] * (y + n[1] * z);
      for (std::uint64_t i = 0; i < r.nx; ++i) {
        float lo = float(row[first(i)]), hi = lo;
        for (std::uint64_t x = first(i); x <= last(i, n[0]); ++x) {
          lo = std::min(lo, float(row[x]));
          hi = std::max(hi, float(row[x]));
        }
        lo_x[std::size_t(i + r.nx * (y + n[1] * z))] = lo;
        hi_x[std::size_t(i + r.nx * (y + n[1] * z))] = hi;
      }
    }
  std::vector<float> lo_y(std::size_t(r.nx * r.ny * n[2])), hi_y(lo_y.size());
  for (std::uint64_t z = 0; z < n[2]; ++z)
    for (std::uint64_t j = 0; j < r.ny; ++j)
      for (std::uint64_t i = 0; i < r.nx; ++i) {
        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
        for (std::uint64_t y = first(j); y <= last(j, n[1]); ++y) {
          lo = std::min(lo, lo_x[std::size_t(i + r.nx * (y + n[1] * z))]);
          hi = std::max(hi, hi_x[std::size_t(i + r.nx * (y + n[1] * z))]);
        }
        lo_y[std::size_t(i + r.nx * (j + r.ny * z))] = lo;
        hi_y[std::size_t(i + r.nx * (j + r.ny * z))] = hi;
      }
  r.lo.resize(std::size_t(r.nx * r.ny * r.nz));
  r.hi.resize(r.lo.size());
  for (std::uint64_t k = 0; k < r.nz; ++k)
    for (std::uint64_t j = 0; j < r.ny; ++j)
      for (std::uint64_t i = 0; i < r.nx; ++i) {
        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
        for (std::uint64_t z = first(k); z <= last(k, n[2]); ++z) {
          lo = std::min(lo, lo_y[std::size_t(i + r.nx * (j + r.ny * z))]);
          hi = std::max(hi, hi_y[std::size_t(i + r.nx * (j + r.ny * z))]);
        }
        r.lo[std::size_t(i + r.nx * (j + r.ny * k))] = lo;
        r.hi[std::size_t(i + r.nx * (j + r.ny * k))] = hi;
      }
  return r;
}

BlockRanges block_ranges(const Volume& v, int side) {
  switch (v.type()) {
    case DataType::uint8: return block_ranges_of<std::uint8_t>(v, side);
    case DataType::uint16: return block_ranges_of<std::uint16_t>(v, side);
    case DataType::int16: return block_ranges_of<std::int16_t>(v, side);
    case DataType::float32: return block_ranges_of<float>(v, side);
  }
  return {};
}

// Opacity 0 for every value in [lo, hi] under the control points (clamped outside them):
// at both ends and at every point inside, which bounds the linear pieces between. Points
// that round together in float keep their order (the later still wins at a step). Made once
// per frame, asked once per block.
class TransparencyTest {
 public:
  explicit TransparencyTest(const TransferFunction& tf)
      : points_(as_kernel_gets(tf.points())),
        classify_(TransferFunction::from_points(points_, tf.opacity_unit_distance())) {}
  bool transparent_on(double lo, double hi) const {
    // The model's classification (the oracle's) of those points
    if (classify_(lo).opacity > 0 || classify_(hi).opacity > 0) return false;
    for (const ControlPoint& p : points_)
      if (p.value >= lo && p.value <= hi && p.rgba.a > 0) return false;
    return true;
  }

 private:
  // The control points as the kernel gets them: rounded to float, values below float's
  // normal range as 0 (a device may flush them)
  static std::vector<ControlPoint> as_kernel_gets(std::vector<ControlPoint> points) {
    for (ControlPoint& p : points) {
      const float f = float(p.value);
      p.value = std::abs(f) < std::numeric_limits<float>::min() ? 0.0 : double(f);
    }
    return points;
  }
  std::vector<ControlPoint> points_;
  reference::PointsClassifier<double> classify_;
};

// 1 for the blocks in which every sample is transparent under this transfer function. The
// value interval of a block is widened for what the float kernel may compute beyond the
// voxels: Catmull-Rom's negative weights (the tensor weights' positive sum is below 1.5, so
// values stay within half the block's spread beyond it), and a relative 1e-5 for rounding
// (of the sample and of the control points to float).
// The values a sample in block b can take: its voxels' range, for Catmull-Rom widened by half
// its spread on each side (the tensor weights' positive sum is below 1.5)
std::pair<double, double> sample_interval(const BlockRanges& r, std::size_t b, bool catmull_rom) {
  return sample_range({r.lo[b], r.hi[b]}, catmull_rom);
}

std::vector<cl_uchar> empty_blocks(const BlockRanges& r, const Scene& scene, const TransferTable* table) {
  std::vector<cl_uchar> flags(r.lo.size(), 0);
  if (scene.transfer.kind() == TransferFunction::Kind::labels) {
    // Labels are sampled nearest: transparent when no label in [lo, hi] has opacity
    const auto [type_lo, type_hi] = type_limits(scene.volume->type());
    const std::int64_t base = std::int64_t(type_lo);
    std::vector<std::uint32_t> visible(std::size_t(type_hi - type_lo + 2), 0);  // prefix counts
    for (const auto& [label, c] : scene.transfer.labels())
      if (c.a > 0 && label >= base && label <= std::int64_t(type_hi)) visible[std::size_t(label - base + 1)] = 1;
    for (std::size_t i = 1; i < visible.size(); ++i) visible[i] += visible[i - 1];
    for (std::size_t b = 0; b < flags.size(); ++b) {
      const std::size_t lo = std::size_t(std::int64_t(r.lo[b]) - base), hi = std::size_t(std::int64_t(r.hi[b]) - base);
      flags[b] = visible[hi + 1] == visible[lo] ? 1 : 0;
    }
    return flags;
  }
  const bool catmull_rom = scene.render.interpolation == Interpolation::catmull_rom;
  if (scene.render.mode == RenderMode::isosurface) {
    // Isosurfaces: 1 where every sample of the block lies on one side of the iso value, so no
    // crossing can be found there (the ranges widened as below)
    const double iso = scene.render.iso_value;
    for (std::size_t b = 0; b < flags.size(); ++b) {
      const auto [lo, hi] = sample_interval(r, b, catmull_rom);
      const double slack = 1e-5 * (std::abs(lo) + std::abs(hi) + (hi - lo) + std::abs(iso));
      flags[b] = hi + slack < iso || lo - slack > iso ? 1 : 0;
    }
    return flags;
  }
  // Tabulated classification (model 5(d)): full steps read the table, so a block is also
  // transparent only if no node its values can reach with a nonzero weight has opacity:
  // nodes floor(q) to ceil(q) of the node coordinates q of [lo, hi], widened by more than the
  // rounding of the float q (an exact node, q integral, gives its neighbour weight 0)
  std::vector<std::uint32_t> opaque_nodes;  // prefix counts of nodes with float alpha > 0
  if (table) {
    opaque_nodes.assign(std::size_t(table->size) + 1, 0);
    for (int i = 0; i < table->size; ++i)
      opaque_nodes[std::size_t(i) + 1] = opaque_nodes[std::size_t(i)] + (float(table->rgba[4 * std::size_t(i) + 3]) > 0 ? 1 : 0);
  }
  auto table_transparent = [&](double lo, double hi) {
    if (!table) return true;
    const double top = table->size - 1;
    const double m = 1e-5 * ((std::abs(lo) + std::abs(hi) + std::abs(table->x_lo)) * table->scale + 1);
    const double m0 = (lo == hi && lo == table->x_lo) ? 0 : m;  // q = 0 exactly in float
    const double q0 = std::clamp(std::floor((lo - table->x_lo) * table->scale - m0), 0.0, top);
    const double q1 = std::clamp(std::ceil((hi - table->x_lo) * table->scale + m0), 0.0, top);
    return opaque_nodes[std::size_t(q1) + 1] == opaque_nodes[std::size_t(q0)];
  };
  const TransparencyTest test(scene.transfer);
  for (std::size_t b = 0; b < flags.size(); ++b) {
    const auto [lo, hi] = sample_interval(r, b, catmull_rom);
    const double slack = 1e-5 * (std::abs(lo) + std::abs(hi) + (hi - lo));  // 0 for a block of zeros: exact
    flags[b] = test.transparent_on(lo - slack, hi + slack) && table_transparent(lo - slack, hi + slack) ? 1 : 0;
  }
  return flags;
}

// Skipping applies to composite rays with post-classification (a pre-integrated segment
// spans two samples, so one transparent end says nothing about the segment), their shadow
// rays, and isosurface searches (primary, shadow and Whitted rays)
bool skipping(const Scene& scene) {
  const RenderSettings& r = scene.render;
  if (r.empty_space_block <= 0) return false;
  return (r.mode == RenderMode::composite && r.classification == Classification::post) ||
         r.mode == RenderMode::isosurface;
}

// Whether rays also test the blocks they cross, beyond clipping to the box of the
// non-transparent blocks (one slab test per ray). A test costs about as much as 2.5
// unshaded label or trilinear samples on PoCL, paid at every block a ray crosses, and saves
// only the samples in transparent blocks inside the box (docs/performance.md): so it is
// made when at least half of the box's blocks are transparent, or a fifth where samples
// are expensive (shaded or tricubic).
bool skip_in_ray(const Scene& scene, double transparent_fraction_in_box) {
  const Interpolation i = scene.render.interpolation;
  const bool cubic = scene.transfer.kind() == TransferFunction::Kind::points &&
                     (i == Interpolation::catmull_rom || i == Interpolation::bspline);
  const bool expensive = scene.shading_enabled() || cubic;
  return transparent_fraction_in_box >= (expensive ? 0.2 : 0.5);
}

// Whether the packet kernel (vc_raycast_packets, 8 rays per work-item in float8 lanes)
// covers the frame: composite, post-classification from a table (labels or tabulated
// control points), nearest or trilinear from a buffer, product accumulation, 32-bit voxel
// indices and short axes
bool packets_cover(const VcRenderParams& p, bool image) {
  const bool labels = p.transfer_kind == VC_TRANSFER_LABELS;
  const bool sampled = labels || p.interpolation == VC_INTERPOLATION_NEAREST || p.interpolation == VC_INTERPOLATION_TRILINEAR;
  const std::uint64_t longest = std::max({p.dims[0], p.dims[1], p.dims[2]});
  return p.mode == VC_MODE_COMPOSITE && !p.preintegrated && (labels || p.table_size > 0) && sampled && !image &&
         !p.optical_depth && p.dims[0] * p.dims[1] * p.dims[2] < (std::uint64_t(1) << 32) &&
         longest <= (std::uint64_t(1) << 22);
}

class OpenClRenderer final : public Renderer {
 public:
  OpenClRenderer(const OpenClOptions& options, int device_index)
      : options_(options), device_(ocl::device_context(device_index)) {}

  std::string name() const override { return "opencl"; }
  void cancel() override { cancel_ = true; }

  // Renders only rows [begin, end) of later images (the multi-device renderer's share)
  void set_rows(int begin, int end) { rows_ = {begin, end}; }
  const DeviceInfo& device() const { return device_->info; }

  RenderResult render(const Scene& scene, const ProgressFn& progress) override {
    // One render at a time per renderer: the uploaded volume and its tables are shared state
    std::lock_guard<std::mutex> lock(render_mutex_);
    check_renderable(scene, true);
    check_frame_memory(scene, true);
    cancel_ = false;
    try {
      RenderResult result = render_checked(scene, progress);
      check_finite_image(result.image, "OpenCL");
      return result;
    } catch (const cl::Error& e) {
      ocl::rethrow(e, device_->info.label());
    }
  }

 private:
  RenderResult render_checked(const Scene& scene, const ProgressFn& progress) {
    const auto start = std::chrono::steady_clock::now();
    const DeviceInfo& info = device_->info;
    const Volume& volume = *scene.volume;
    const int width = scene.camera.width, height = scene.camera.height;
    const std::size_t pixels = std::size_t(width) * std::size_t(height);

    // What the kernel samples: the volume, or one derived from it (B-spline coefficients,
    // half floats), made and uploaded once per (volume, derivation, sampler)
    const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
    const UploadKey key{scene.volume.get(), volume.data(), volume.generation(),
                        !labels && scene.render.interpolation == Interpolation::bspline,
                        !labels && scene.render.storage == Storage::half, scene.render.sampler == Sampler::image};
    std::uint64_t upload_bytes = 0;
    if (uploaded_volume_ != scene.volume || !(key == uploaded_key_)) {
      uploaded_volume_.reset();
      upload_bytes = upload(scene, key);
      uploaded_volume_ = scene.volume;
      uploaded_key_ = key;
    }

    // Program specialised to the scene, cached per (device, options)
    VcRenderParams params = make_params(scene);
    params.image_scale = image_scale_;
    // Tabulated control points (model 5(d)) for composite rays with post-classification
    std::optional<TransferTable> tf_table;
    if (!labels && scene.render.transfer_table > 0 && params.mode == VC_MODE_COMPOSITE && !params.preintegrated) {
      const auto [lo, hi] = sample_range(sample_range_, scene.render.interpolation == Interpolation::catmull_rom);
      tf_table.emplace(build_transfer_table(scene.transfer, lo, hi, scene.render.step, scene.render.transfer_table));
      params.table_size = tf_table->size;
      params.table_lo = vc_f32(tf_table->x_lo);
      params.table_scale = vc_f32(tf_table->scale);
    }
    // Empty-space skipping: the blocks' value ranges once per upload and block size, their
    // transparency for this transfer function every frame
    std::vector<cl_uchar> empty(1, 0);
    params.skip_shift = -1;
    if (skipping(scene)) {
      if (block_ranges_.side != scene.render.empty_space_block)
        block_ranges_ = block_ranges(*sampled_, scene.render.empty_space_block);
      empty = empty_blocks(block_ranges_, scene, tf_table ? &*tf_table : nullptr);
      int shift = 0;
      while ((1 << shift) < block_ranges_.side) ++shift;
      params.skip_shift = shift;
      params.skip_blocks_x = int(block_ranges_.nx);
      params.skip_blocks_y = int(block_ranges_.ny);
      // The box of the non-transparent blocks in voxel coordinates, widened by more than
      // the rounding of q; far away and empty when every block is transparent
      std::uint64_t lo[3] = {~0ull, ~0ull, ~0ull}, hi[3] = {0, 0, 0};
      bool any = false;
      for (std::uint64_t k = 0; k < block_ranges_.nz; ++k)
        for (std::uint64_t jj = 0; jj < block_ranges_.ny; ++jj)
          for (std::uint64_t i = 0; i < block_ranges_.nx; ++i)
            if (!empty[std::size_t(i + block_ranges_.nx * (jj + block_ranges_.ny * k))]) {
              const std::uint64_t b[3] = {i, jj, k};
              for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], b[a]);
                hi[a] = std::max(hi[a], b[a]);
              }
              any = true;
            }
      const double side = block_ranges_.side;
      const Dims n = sampled_->dims();
      const double margin = 1e-3 + 1e-6 * double(std::max({n[0], n[1], n[2]}));
      for (int a = 0; a < 3; ++a) {
        params.skip_lo[a] = any ? vc_f32(double(lo[a]) * side - margin) : -1e30f;
        params.skip_hi[a] = any ? vc_f32(double(hi[a] + 1) * side + margin) : -1e30f;
      }
      // The transparent share of the blocks inside the box decides the test along the ray
      std::uint64_t inside = 0, transparent = 0;
      if (any)
        for (std::uint64_t k = lo[2]; k <= hi[2]; ++k)
          for (std::uint64_t jj = lo[1]; jj <= hi[1]; ++jj)
            for (std::uint64_t i = lo[0]; i <= hi[0]; ++i) {
              ++inside;
              transparent += empty[std::size_t(i + block_ranges_.nx * (jj + block_ranges_.ny * k))];
            }
      // (isosurface searches test blocks along every ray: most blocks hold no crossing)
      const bool iso = scene.render.mode == RenderMode::isosurface;
      const bool along = options_.skip_along_rays < 0 ? iso || skip_in_ray(scene, double(transparent) / double(inside))
                                                      : options_.skip_along_rays > 0;
      params.skip_in_ray = (any || iso) && along ? 1 : 0;
      // Along the ray the flags are distances: a ray in a transparent block leaps the cube of
      // transparent blocks around it (model section 6)
      if (params.skip_in_ray) empty = chessboard_distances(empty, block_ranges_.nx, block_ranges_.ny, block_ranges_.nz);
    }
    // Precomputed gradients (model 7): made and uploaded once per upload
    if (uses_precomputed_gradients(scene)) {
      if (!gradients_buffer_()) {
        const GradientVolume gv = build_gradient_volume(*sampled_);
        if (gv.bytes() > info.max_allocation)
          throw RuntimeError("render.gradients: the precomputed gradients need " + std::to_string(gv.bytes()) +
                             " bytes but device " + info.label() + " allows at most " +
                             std::to_string(info.max_allocation) + " in one allocation; use gradients on-the-fly");
        gradients_buffer_ = cl::Buffer(device_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, std::size_t(gv.bytes()),
                                       const_cast<std::uint16_t*>(gv.halves.data()));
        gradient_unscale_ = 1 / (2 * gv.scale);
        upload_bytes += gv.bytes();
      }
      params.precomputed_gradients = 1;
      params.gradient_unscale = vc_f32(gradient_unscale_);
    }
    // Packets on CPU devices (GPUs keep one ray per work-item) where they shade in vector
    // lanes: unshaded, or shaded without shadow rays from precomputed gradients (elsewhere the
    // lanes shade one by one, slower than one ray per work-item on PoCL, docs/performance.md);
    // wherever covered when forced
    const bool vector_shading = !params.shading || (!params.shadows && params.precomputed_gradients);
    const bool packets = options_.packets != 0 && packets_cover(params, key.image) &&
                         (options_.packets > 0 || (info.type == "cpu" && vector_shading));
    const std::string options =
        build_options(params, sampled_dtype_, key.image, options_.specialise, scene.render.kernel_math) +
        (packets ? " -DVC_PACKETS=1" : "");
    const ocl::BuiltProgram built = ocl::get_program(*device_, "kernels/raycast.cl", ocl::kKernel_raycast, options);
    cl::Kernel kernel(built.program, packets ? "vc_raycast_packets" : "vc_raycast");
    const int lanes = packets ? 8 : 1;  // VC_LANES: pixels of a row per work-item

    cl::Context& ctx = device_->context;
    cl::CommandQueue& queue = device_->queue;
    const Volume& sampled = *sampled_;
    // Uniform blocks, for shaded composites only: computed once per volume
    const std::uint64_t bx = (volume.dims()[0] + kBlock - 1) / kBlock, by = (volume.dims()[1] + kBlock - 1) / kBlock,
                        bz = (volume.dims()[2] + kBlock - 1) / kBlock;
    const bool need_blocks = params.mode == VC_MODE_COMPOSITE && params.shading;
    if (need_blocks && !blocks_buffer_()) {
      std::vector<cl_uchar> flags = uniform_blocks(sampled, bx, by, bz);
      blocks_buffer_ = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, flags.size(), flags.data());
    }
    cl::Buffer no_blocks;
    if (!need_blocks) {
      cl_uchar none = 0;
      no_blocks = cl::Buffer(ctx, cl_mem_flags(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR), std::size_t(1), &none);
    }
    std::vector<float> tf_values;
    std::vector<float> tf_colors;
    std::vector<float> tf_full_step(4, 0.0f);
    std::vector<float> tf_log1m(1, 0.0f);
    if (params.transfer_kind == VC_TRANSFER_LABELS) {
      tf_values.push_back(0.0f);
      tf_colors.assign(4 * std::size_t(params.label_count), 0.0f);
      tf_full_step.assign(4 * std::size_t(params.label_count), 0.0f);
      tf_log1m.assign(std::size_t(params.label_count), 0.0f);
      const double d_over_unit = scene.render.step / scene.transfer.opacity_unit_distance();
      for (const auto& [label, c] : scene.transfer.labels()) {
        const std::int64_t i = label - params.label_min;
        if (i < 0 || i >= params.label_count) continue;
        const float rgba[4] = {float(c.r), float(c.g), float(c.b), float(c.a)};
        std::copy(rgba, rgba + 4, tf_colors.begin() + 4 * i);
        // The opacity of one full step, 1 - (1 - a)^(step / unit), and the premultiplied colour
        const double alpha = c.a >= 1 ? 1.0 : -std::expm1(d_over_unit * std::log1p(-c.a));
        const float full[4] = {float(c.r * alpha), float(c.g * alpha), float(c.b * alpha), float(alpha)};
        std::copy(full, full + 4, tf_full_step.begin() + 4 * i);
        // log(1 - a) for the shadow rays' logarithmic transmittance (-inf when opaque)
        tf_log1m[std::size_t(i)] = c.a >= 1 ? -std::numeric_limits<float>::infinity() : float(std::log1p(-c.a));
      }
    } else {
      for (const ControlPoint& cp : scene.transfer.points()) {
        tf_values.push_back(float(cp.value));
        for (double ch : {cp.rgba.r, cp.rgba.g, cp.rgba.b, cp.rgba.a}) tf_colors.push_back(float(ch));
      }
      if (tf_table) {
        tf_full_step = tf_table->rgba_float();
        tf_log1m = tf_table->log1m_float();
      }
    }
    cl::Buffer values_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, tf_values.size() * sizeof(float),
                             tf_values.data());
    cl::Buffer colors_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, tf_colors.size() * sizeof(float),
                             tf_colors.data());
    cl::Buffer full_step_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, tf_full_step.size() * sizeof(float),
                                tf_full_step.data());
    cl::Buffer log1m_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, tf_log1m.size() * sizeof(float),
                            tf_log1m.data());
    const std::vector<float> lights = light_table(scene);
    cl::Buffer lights_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, lights.size() * sizeof(float),
                             const_cast<float*>(lights.data()));
    cl::Buffer image_buffer(ctx, CL_MEM_WRITE_ONLY, pixels * 4 * sizeof(float));
    cl::Buffer depth_buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(float));
    cl::Buffer counts_buffer(ctx, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_uint));
    cl::Buffer empty_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, empty.size(), empty.data());

    // Pre-integrated classification: the table for this transfer function and step
    // (tens of ms to build: kept while the transfer function, step and volume stay)
    if (params.preintegrated) {
      const bool same = preint_.buffer() && preint_.step == scene.render.step && preint_.range == sampled_range_ &&
                        preint_.unit == scene.transfer.opacity_unit_distance() &&
                        preint_.points.size() == scene.transfer.points().size() &&
                        std::equal(preint_.points.begin(), preint_.points.end(), scene.transfer.points().begin(),
                                   [](const ControlPoint& a, const ControlPoint& b) {
                                     return a.value == b.value && a.rgba.r == b.rgba.r && a.rgba.g == b.rgba.g &&
                                            a.rgba.b == b.rgba.b && a.rgba.a == b.rgba.a;
                                   });
      if (!same) {
        const PreintegrationTable table = build_preintegration_table(scene.transfer, sampled_range_.first,
                                                                     sampled_range_.second, scene.render.step);
        const std::vector<float> entries = table.as_float();
        preint_.buffer = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, entries.size() * sizeof(float),
                                    const_cast<float*>(entries.data()));
        preint_.step = scene.render.step;
        preint_.range = sampled_range_;
        preint_.unit = scene.transfer.opacity_unit_distance();
        preint_.points = scene.transfer.points();
        preint_.size = table.size;
        preint_.lo = table.x_lo;
        preint_.scale = double(table.size - 1) / (table.x_hi - table.x_lo);
      }
      params.preint_size = preint_.size;
      params.preint_lo = vc_f32(preint_.lo);
      params.preint_scale = vc_f32(preint_.scale);
    }
    const float no_table[4] = {0, 0, 0, 0};
    cl::Buffer preint_buffer = params.preintegrated
                                   ? preint_.buffer
                                   : cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof no_table,
                                                const_cast<float*>(no_table));
    cl::Buffer params_buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof params,
                             const_cast<VcRenderParams*>(&params));
    int arg = 0;
    kernel.setArg(arg++, params_buffer);
    if (key.image) kernel.setArg(arg++, volume_image_);
    else kernel.setArg(arg++, volume_buffer_);
    kernel.setArg(arg++, preint_buffer);
    kernel.setArg(arg++, empty_buffer);
    kernel.setArg(arg++, values_buffer);
    kernel.setArg(arg++, colors_buffer);
    kernel.setArg(arg++, full_step_buffer);
    kernel.setArg(arg++, log1m_buffer);
    kernel.setArg(arg++, lights_buffer);
    kernel.setArg(arg++, need_blocks ? blocks_buffer_ : no_blocks);
    kernel.setArg(arg++, cl_int(bx));
    kernel.setArg(arg++, cl_int(by));
    cl::Buffer no_gradients;
    if (!params.precomputed_gradients) {
      const cl_ushort none[4] = {0, 0, 0, 0};
      no_gradients = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof none, const_cast<cl_ushort*>(none));
    }
    kernel.setArg(arg++, params.precomputed_gradients ? gradients_buffer_ : no_gradients);
    kernel.setArg(arg++, image_buffer);
    kernel.setArg(arg++, depth_buffer);
    kernel.setArg(arg++, counts_buffer);
    const int tile_arg = arg;

    // Dispatch in tiles over the rows [row_begin, row_end) (all of them on one device): the
    // progress bar moves, cancel() is honoured, no dispatch runs long
    const int row_begin = std::clamp(rows_.first, 0, height), row_end = std::clamp(rows_.second, row_begin, height);
    const int tile = std::max(1, options_.tile_size);
    const int tiles_x = (width + tile - 1) / tile, tiles_y = (row_end - row_begin + tile - 1) / tile;
    const int total = std::max(1, tiles_x * tiles_y);
    double kernel_seconds = 0;
    int done = 0;
    for (int ty = 0; ty < tiles_y; ++ty)
      for (int tx = 0; tx < tiles_x; ++tx) {
        if (cancel_) throw Cancelled("render cancelled");
        const int x0 = tx * tile, y0 = row_begin + ty * tile;
        const int w = std::min(tile, width - x0), h = std::min(tile, row_end - y0);
        kernel.setArg(tile_arg, x0);
        kernel.setArg(tile_arg + 1, y0);
        kernel.setArg(tile_arg + 2, w);
        kernel.setArg(tile_arg + 3, h);
        cl::NDRange local = cl::NullRange;
        std::size_t gx = std::size_t((w + lanes - 1) / lanes), gy = std::size_t(h);
        if (options_.local_x > 0 && options_.local_y > 0) {
          const std::size_t lx = std::size_t(options_.local_x), ly = std::size_t(options_.local_y);
          gx = (gx + lx - 1) / lx * lx;
          gy = (gy + ly - 1) / ly * ly;
          local = cl::NDRange(lx, ly);
        }
        cl::Event event;
        queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(gx, gy), local, nullptr, &event);
        event.wait();
        const cl_ulong t0 = event.getProfilingInfo<CL_PROFILING_COMMAND_START>();
        const cl_ulong t1 = event.getProfilingInfo<CL_PROFILING_COMMAND_END>();
        kernel_seconds += double(t1 - t0) * 1e-9;
        if (progress) progress(double(++done) / total);
      }

    // Read back the rows rendered (the others stay 0 in the image)
    RenderResult result;
    result.image = Image(width, height);
    const std::size_t first = std::size_t(row_begin) * std::size_t(width);
    const std::size_t count = std::size_t(row_end - row_begin) * std::size_t(width);
    std::vector<cl_uint> counts(count);
    if (count > 0) {
      queue.enqueueReadBuffer(image_buffer, CL_TRUE, first * 4 * sizeof(float), count * 4 * sizeof(float),
                              result.image.rgba().data() + first * 4);
      queue.enqueueReadBuffer(depth_buffer, CL_TRUE, first * sizeof(float), count * sizeof(float),
                              result.image.depth().data() + first);
      queue.enqueueReadBuffer(counts_buffer, CL_TRUE, first * sizeof(cl_uint), count * sizeof(cl_uint), counts.data());
    }
    for (cl_uint c : counts) result.stats.samples += c;

    result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.stats.kernel_seconds = kernel_seconds;
    result.stats.build_seconds = built.build_seconds;
    result.stats.upload_bytes = upload_bytes;
    result.stats.backend = "opencl";
    result.stats.device = info.name + " (" + info.platform + ")";
    result.stats.build_options = options;
    fill_metadata(result.image, scene, result.stats, "volcast opencl");
    return result;
  }

  // What was uploaded: the volume object, and how it is sampled
  struct UploadKey {
    const Volume* volume = nullptr;
    const std::byte* voxels = nullptr;
    std::uint64_t generation = 0;  // unique per content in the process (Volume::generation)
    bool bspline = false, half = false, image = false;
    bool operator==(const UploadKey& o) const {
      return volume == o.volume && voxels == o.voxels && generation == o.generation && bspline == o.bspline &&
             half == o.half && image == o.image;
    }
  };

  // Derives the sampled volume and uploads it as a buffer or a 3D image; returns the bytes sent
  std::uint64_t upload(const Scene& scene, const UploadKey& key) {
    const DeviceInfo& info = device_->info;
    const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
    sampled_ = sampled_volume(scene.volume, scene.render, labels);
    sampled_range_ = scene.volume->range();  // the values (not B-spline coefficients)
    sample_range_ = sampled_->range();       // what the kernel samples (B-spline coefficients)
    block_ranges_ = BlockRanges();
    blocks_buffer_ = cl::Buffer();
    gradients_buffer_ = cl::Buffer();
    volume_buffer_ = cl::Buffer();
    volume_image_ = cl::Image3D();
    const Volume& v = *sampled_;
    std::vector<cl_half> halves;
    if (key.half) {
      halves.resize(std::size_t(v.voxel_count()));
      const float* d = v.data_as<float>();
      for (std::size_t i = 0; i < halves.size(); ++i) halves[i] = half_bits(d[i]);
    }
    sampled_dtype_ = key.half ? VC_DTYPE_HALF : dtype_code(v.type());
    const std::uint64_t bytes = key.half ? v.voxel_count() * 2 : v.size_bytes();
    // The volume must fit one allocation of this device (bricking is later work)
    if (bytes > info.max_allocation || bytes > info.global_memory)
      throw RuntimeError("the volume needs " + std::to_string(bytes) + " bytes but device " + info.label() +
                         " allows at most " + std::to_string(info.max_allocation) + " bytes in one allocation (" +
                         std::to_string(info.global_memory) + " bytes of memory)");
    void* host = key.half ? static_cast<void*>(halves.data()) : const_cast<std::byte*>(v.data());
    cl::Context& ctx = device_->context;
    if (!key.image) {
      volume_buffer_ = cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, std::size_t(bytes), host);
      image_scale_ = 1;
      return bytes;
    }
    return upload_image(v);
  }

  // The sampler image: a one-channel 3D image in a format the device filters linearly
  // (storage half is refused with the image sampler: check_renderable)
  std::uint64_t upload_image(const Volume& v) {
    const DeviceInfo& info = device_->info;
    const cl::Device& dev = device_->device;
    if (!dev.getInfo<CL_DEVICE_IMAGE_SUPPORT>())
      throw RuntimeError("render.sampler image: device " + info.label() + " has no image support; use sampler buffer");
    const std::size_t limits[3] = {dev.getInfo<CL_DEVICE_IMAGE3D_MAX_WIDTH>(), dev.getInfo<CL_DEVICE_IMAGE3D_MAX_HEIGHT>(),
                                   dev.getInfo<CL_DEVICE_IMAGE3D_MAX_DEPTH>()};
    for (int a = 0; a < 3; ++a)
      if (v.dims()[std::size_t(a)] > limits[a])
        throw RuntimeError("render.sampler image: volume.dims[" + std::to_string(a) + "] = " +
                           std::to_string(v.dims()[std::size_t(a)]) + " exceeds device " + info.label() +
                           "'s 3D image limit of " + std::to_string(limits[a]) + "; use sampler buffer");
    std::vector<cl::ImageFormat> formats;
    device_->context.getSupportedImageFormats(CL_MEM_READ_ONLY, CL_MEM_OBJECT_IMAGE3D, &formats);
    auto supported = [&](cl_channel_type t) {
      return std::any_of(formats.begin(), formats.end(), [&](const cl::ImageFormat& f) {
        return f.image_channel_order == CL_R && f.image_channel_data_type == t;
      });
    };
    // Normalised integers keep the voxel's bytes (read back times the scale); int16 and
    // float voxels go as float
    cl_channel_type type = CL_FLOAT;
    image_scale_ = 1;
    std::vector<float> as_float;
    void* host = const_cast<std::byte*>(v.data());
    if (v.type() == DataType::uint8 && supported(CL_UNORM_INT8)) type = CL_UNORM_INT8, image_scale_ = 255;
    else if (v.type() == DataType::uint16 && supported(CL_UNORM_INT16)) type = CL_UNORM_INT16, image_scale_ = 65535;
    if (!supported(type))
      throw RuntimeError("render.sampler image: device " + info.label() +
                         " cannot hold this volume in a one-channel 3D image format; use sampler buffer");
    if (type == CL_FLOAT && v.type() != DataType::float32) {
      as_float.resize(std::size_t(v.voxel_count()));
      const Dims n = v.dims();
      for (std::uint64_t k = 0; k < n[2]; ++k)
        for (std::uint64_t j = 0; j < n[1]; ++j)
          for (std::uint64_t i = 0; i < n[0]; ++i) as_float[std::size_t(v.index(i, j, k))] = float(v.value(i, j, k));
      host = as_float.data();
    }
    volume_image_ = cl::Image3D(device_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, cl::ImageFormat(CL_R, type),
                                std::size_t(v.dims()[0]), std::size_t(v.dims()[1]), std::size_t(v.dims()[2]), 0, 0,
                                host);
    return v.voxel_count() * (type == CL_FLOAT ? 4 : type == CL_UNORM_INT16 ? 2 : 1);
  }

  OpenClOptions options_;
  std::pair<int, int> rows_{0, std::numeric_limits<int>::max()};
  std::shared_ptr<ocl::DeviceContext> device_;
  std::atomic<bool> cancel_{false};
  std::mutex render_mutex_;
  std::shared_ptr<const Volume> uploaded_volume_;
  UploadKey uploaded_key_;
  std::shared_ptr<const Volume> sampled_;          // what the kernel samples
  std::pair<double, double> sampled_range_{0, 0};  // the volume's value range (pre-integration table)
  std::pair<double, double> sample_range_{0, 0};   // sampled_'s value range (the transfer table)
  int sampled_dtype_ = VC_DTYPE_FLOAT32;
  float image_scale_ = 1;
  cl::Buffer volume_buffer_;
  cl::Image3D volume_image_;
  BlockRanges block_ranges_;  // of sampled_, for empty-space skipping (side 0: not made yet)
  struct PreintegrationCache {  // the last pre-integration table and what it was built from
    cl::Buffer buffer;
    double step = 0, unit = 0, lo = 0, scale = 0;
    std::pair<double, double> range{0, 0};
    std::vector<ControlPoint> points;
    int size = 0;
  } preint_;
  cl::Buffer blocks_buffer_;  // uniform-block flags of uploaded_volume_, made on first shaded render
  cl::Buffer gradients_buffer_;  // precomputed gradients of sampled_, made on first use
  double gradient_unscale_ = 1;  // 1 / (2 s) of gradients_buffer_
};

// Several devices at once (docs/performance.md): each renders a band of rows, sized by the
// rows per second it managed in the previous frame (equal bands in the first), all at
// the same time; the bands are copied into one image. Every pixel is computed as its
// device computes it alone, so identical devices give the single-device image exactly.
class MultiDeviceRenderer final : public Renderer {
 public:
  MultiDeviceRenderer(const OpenClOptions& options, const std::vector<DeviceInfo>& devices) {
    for (const DeviceInfo& d : devices) parts_.push_back({std::make_unique<OpenClRenderer>(options, d.index), 0.0});
  }

  std::string name() const override { return "opencl"; }
  void cancel() override {
    for (Part& p : parts_) p.renderer->cancel();
  }

  RenderResult render(const Scene& scene, const ProgressFn& progress) override {
    std::lock_guard<std::mutex> lock(mutex_);
    check_renderable(scene, true);
    check_frame_memory(scene, true);
    const auto start = std::chrono::steady_clock::now();
    const int height = scene.camera.height;
    // Bands proportional to the measured speeds (kernel rows per second of the last frame a
    // device rendered; one not measured yet counts as the mean of those measured, or 1),
    // every device at least one row when there are enough rows
    double measured = 0;
    int measured_count = 0;
    for (const Part& p : parts_)
      if (p.rows_per_second > 0) {
        measured += p.rows_per_second;
        ++measured_count;
      }
    const double fallback = measured_count ? measured / measured_count : 1.0;
    std::vector<double> speed;
    double total_speed = 0;
    for (const Part& p : parts_) {
      speed.push_back(p.rows_per_second > 0 ? p.rows_per_second : fallback);
      total_speed += speed.back();
    }
    const int n = int(parts_.size());
    const bool one_each = height >= n;
    std::vector<int> edges{0};
    double acc = 0;
    for (int i = 0; i < n; ++i) {
      acc += speed[std::size_t(i)];
      int edge = i + 1 == n ? height : int(std::lround(height * acc / total_speed));
      // Leave at least one row for this device and for each one after it
      if (one_each) edge = std::clamp(edge, edges.back() + 1, height - (n - 1 - i));
      edge = std::clamp(edge, edges.back(), height);
      edges.push_back(edge);
    }
    std::vector<RenderResult> results(parts_.size());
    std::vector<std::exception_ptr> failures(parts_.size());
    std::vector<double> fraction(parts_.size(), 0.0);
    std::mutex progress_mutex;
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < parts_.size(); ++i) {
      parts_[i].renderer->set_rows(edges[i], edges[i + 1]);
      threads.emplace_back([&, i] {
        try {
          ProgressFn mine;
          if (progress)
            mine = [&, i](double f) {
              std::lock_guard<std::mutex> guard(progress_mutex);
              fraction[i] = f;
              double done = 0;
              for (std::size_t k = 0; k < parts_.size(); ++k) done += fraction[k] * (edges[k + 1] - edges[k]);
              progress(done / std::max(1, height));
            };
          results[i] = parts_[i].renderer->render(scene, mine);
        } catch (...) {
          failures[i] = std::current_exception();
          cancel();
        }
      });
    }
    for (std::thread& t : threads) t.join();
    // A real failure before the cancellations it caused
    for (const std::exception_ptr& f : failures)
      if (f) {
        try {
          std::rethrow_exception(f);
        } catch (const Cancelled&) {
        }
      }
    for (const std::exception_ptr& f : failures)
      if (f) std::rethrow_exception(f);

    RenderResult out;
    out.image = Image(scene.camera.width, height);
    const std::size_t w = std::size_t(scene.camera.width);
    std::string devices;
    for (std::size_t i = 0; i < parts_.size(); ++i) {
      const RenderResult& r = results[i];
      const std::size_t first = std::size_t(edges[i]) * w, count = std::size_t(edges[i + 1] - edges[i]) * w;
      std::copy_n(r.image.rgba().begin() + std::ptrdiff_t(first * 4), count * 4,
                  out.image.rgba().begin() + std::ptrdiff_t(first * 4));
      std::copy_n(r.image.depth().begin() + std::ptrdiff_t(first), count, out.image.depth().begin() + std::ptrdiff_t(first));
      out.stats.samples += r.stats.samples;
      out.stats.kernel_seconds = std::max(out.stats.kernel_seconds, r.stats.kernel_seconds);
      out.stats.build_seconds = std::max(out.stats.build_seconds, r.stats.build_seconds);
      out.stats.upload_bytes += r.stats.upload_bytes;
      devices += (i ? " + " : "") + r.stats.device + " [" + std::to_string(edges[i + 1] - edges[i]) + " rows]";
      // The next frame's bands follow this one's kernel speeds (not the first frame's build
      // and upload)
      if (r.stats.kernel_seconds > 0 && edges[i + 1] > edges[i])
        parts_[i].rows_per_second = double(edges[i + 1] - edges[i]) / r.stats.kernel_seconds;
    }
    out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.stats.backend = "opencl";
    out.stats.device = devices;
    out.stats.build_options = results.front().stats.build_options;
    fill_metadata(out.image, scene, out.stats, "volcast opencl (" + std::to_string(parts_.size()) + " devices)");
    return out;
  }

 private:
  struct Part {
    std::unique_ptr<OpenClRenderer> renderer;
    double rows_per_second;  // 0: not measured yet
  };
  std::vector<Part> parts_;
  std::mutex mutex_;
};

}  // namespace

std::unique_ptr<Renderer> make_opencl_renderer(const OpenClOptions& options) {
  const std::vector<DeviceInfo> devices = select_devices(options.device);
  if (devices.size() == 1) return std::make_unique<OpenClRenderer>(options, devices.front().index);
  return std::make_unique<MultiDeviceRenderer>(options, devices);
}

}  // namespace volcast
