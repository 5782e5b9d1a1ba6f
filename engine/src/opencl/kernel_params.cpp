// The kernel's parameter block, light table and build options for a scene (kernel_params.h).
#include "opencl/kernel_params.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "block_distance.h"
#include "invariant.h"
#include "occlusion_directions.h"
#include "opencl/skipping.h"
#include "volcast/error.h"
#include "volcast/settings.h"

namespace volcast::ocl {

// The constants host and kernel share must agree
static_assert(VC_MAX_DEPTH_LIMIT == kMaxDepthLimit, "the kernel's Whitted stack and the settings' limit differ");
static_assert((std::uint64_t(1) << VC_BLOCK_SHIFT) == kUniformBlock, "the kernel's uniform block and the host's differ");
static_assert(VC_SKIP_RUN_BASE == kSkipRunBase, "the kernel's skipping flags and the host's differ");
static_assert(VC_MAX_CLIP_PLANES == kMaxClipPlanes, "the kernel's clip planes and the settings' limit differ");

int dtype_code(DataType t) {
  switch (t) {
    case DataType::uint8: return VC_DTYPE_UINT8;
    case DataType::uint16: return VC_DTYPE_UINT16;
    case DataType::int16: return VC_DTYPE_INT16;
    case DataType::float32: return VC_DTYPE_FLOAT32;
  }
  VOLCAST_UNREACHABLE("a DataType outside the enumeration");
}

namespace {

void put4(vc_f32 (&out)[4], const Vec3d& v, double w = 0) {
  out[0] = vc_f32(v.x);
  out[1] = vc_f32(v.y);
  out[2] = vc_f32(v.z);
  out[3] = vc_f32(w);
}

// Modes, shading, the material, the accuracy switches and clipping (docs/model.md sections 3
// and 7 to 10), box-centred as the camera part of make_params
void put_modes_and_lighting(const Scene& s, VcRenderParams& p) {
  const Grid v = s.geometry();
  const Vec3d b = v.box_centre();
  const RenderSettings& r = s.render;
  switch (r.mode) {
    case RenderMode::composite: p.march.mode = VC_MODE_COMPOSITE; break;
    case RenderMode::isosurface: p.march.mode = VC_MODE_ISOSURFACE; break;
    case RenderMode::mip: p.march.mode = VC_MODE_MIP; break;
    case RenderMode::minip: p.march.mode = VC_MODE_MINIP; break;
    case RenderMode::average: p.march.mode = VC_MODE_AVERAGE; break;
  }
  // The isosurface mode always shades its hits; composite only when the scene asks
  p.shade.shading = r.mode == RenderMode::isosurface || (r.mode == RenderMode::composite && s.shading_enabled()) ? 1 : 0;
  p.shade.shadows = r.shadows && p.shade.shading ? 1 : 0;
  p.shade.light_count = p.shade.shading ? int(s.lights.size()) : 0;
  // Ambient occlusion: its directions follow the lights in the lights buffer (light_table)
  if (p.shade.shading && r.ambient_occlusion) {
    p.shade.occlusion_directions = r.ambient_occlusion->directions;
    p.shade.occlusion_radius = vc_f32(r.ambient_occlusion->radius);
    p.shade.occlusion_first = 2 * int(s.lights.size());
  }
  const Material& m = s.material;
  p.shade.specular_model = m.model == SpecularModel::cook_torrance ? VC_MODEL_COOK_TORRANCE : VC_MODEL_BLINN_PHONG;
  p.march.iso_refinements = r.iso_refinements;
  p.march.max_depth = r.max_depth;
  p.march.iso_value = vc_f32(r.iso_value);
  p.shade.gradient_threshold = vc_f32(s.gradient_threshold());
  p.shade.shadow_step = vc_f32(s.shadow_step());
  p.material.ka = vc_f32(m.ka);
  p.material.kd = vc_f32(m.kd);
  p.material.ks = vc_f32(m.ks);
  p.material.kt = vc_f32(m.kt);
  p.material.roughness = vc_f32(m.roughness);
  p.material.f0 = vc_f32(m.fresnel_f0());
  p.material.shininess = vc_f32(m.shininess);
  p.material.ior = vc_f32(m.refraction_index());
  p.material.transmitted_highlight = r.mode == RenderMode::isosurface && m.transmitted_highlight && m.kt > 0 ? 1 : 0;
  const Vec3d sp = v.spacing;
  p.march.epsilon = vc_f32(0.01 * std::min({sp.x, sp.y, sp.z}));
  put4(p.shade.ambient, s.ambient);
  switch (r.quadrature) {
    case Quadrature::midpoint: p.march.quadrature = VC_QUADRATURE_MIDPOINT; break;
    case Quadrature::left: p.march.quadrature = VC_QUADRATURE_LEFT; break;
    case Quadrature::jittered: p.march.quadrature = VC_QUADRATURE_JITTERED; break;
  }
  p.march.seed = r.seed;
  p.march.optical_depth = r.accumulation == Accumulation::optical_depth ? 1 : 0;
  p.transfer.preintegrated = r.classification == Classification::preintegrated ? 1 : 0;
  // Pre-classification blends the classified voxels of the trilinear cell; with nearest
  // sampling it is post-classification (model 5(e))
  if (r.interpolation == Interpolation::trilinear) {
    if (r.classification == Classification::pre) p.transfer.preclassified = VC_PRECLASSIFIED_PRE;
    if (r.classification == Classification::pre_weighted) p.transfer.preclassified = VC_PRECLASSIFIED_WEIGHTED;
  }
  p.grid.image_scale = 1;
  // Clipping (model 3), box-centred: the plane's offset n . (q - b) in double
  p.clip.plane_count = int(r.clip_planes.size());
  for (std::size_t i = 0; i < r.clip_planes.size(); ++i) {
    const Vec3d n = normalize(r.clip_planes[i].normal);
    put4(p.clip.planes[i], n, dot(n, r.clip_planes[i].point - b));
  }
  if (r.crop) {
    p.clip.crop = r.crop->invert ? VC_CROP_INVERT : VC_CROP_KEEP;
    put4(p.clip.crop_lo, r.crop->min - b);
    put4(p.clip.crop_hi, r.crop->max - b);
  }
}

}  // namespace

VcRenderParams make_params(const Scene& s) {
  VcRenderParams p;
  std::memset(&p, 0, sizeof p);
  const Grid v = s.geometry();  // (a brick's whole volume's: positions, the box, the chords)
  for (int a = 0; a < 3; ++a) p.grid.dims[a] = s.volume->dims()[std::size_t(a)];
  const Camera& c = s.camera;
  // Box-centred coordinates (docs/model.md section 2): every position minus the box centre b,
  // in double, then rounded to float; the anchor plane through b without cancellation
  const Vec3d b = v.box_centre();
  const double along = dot(c.center - b, c.w());
  p.camera.anchor_distance = vc_f32(length(c.eye - c.center) + along);
  put4(p.camera.anchor, (c.center - b) - along * c.w());
  put4(p.camera.u, c.u());
  put4(p.camera.v, c.v());
  put4(p.camera.w, c.w());
  put4(p.grid.box_lo, v.box_lo() - b);
  put4(p.grid.box_hi, v.box_hi() - b);
  put4(p.grid.origin, v.origin - b);
  put4(p.grid.spacing, v.spacing);
  put4(p.march.background, s.render.background.value_or(Vec3d(0, 0, 0)));
  p.camera.aspect = vc_f32(double(c.width) / double(c.height));
  p.camera.half_height = vc_f32(c.projection == Projection::orthographic ? c.view_height / 2
                                                                  : std::tan(c.fov_y * 3.14159265358979323846 / 360));
  p.march.step = vc_f32(s.render.step);
  p.march.early_termination = vc_f32(s.render.early_termination);
  p.transfer.opacity_unit_distance = vc_f32(s.transfer.opacity_unit_distance());
  p.camera.width = c.width;
  p.camera.height = c.height;
  p.camera.projection = c.projection == Projection::perspective ? VC_PROJECTION_PERSPECTIVE : VC_PROJECTION_ORTHOGRAPHIC;
  switch (s.render.interpolation) {
    case Interpolation::nearest: p.grid.interpolation = VC_INTERPOLATION_NEAREST; break;
    case Interpolation::trilinear: p.grid.interpolation = VC_INTERPOLATION_TRILINEAR; break;
    case Interpolation::catmull_rom: p.grid.interpolation = VC_INTERPOLATION_CATMULL_ROM; break;
    case Interpolation::bspline: p.grid.interpolation = VC_INTERPOLATION_BSPLINE; break;
  }
  const bool labels = s.transfer.kind() == TransferFunction::Kind::labels;
  const bool boxes = s.transfer.kind() == TransferFunction::Kind::boxes;
  p.transfer.kind = labels ? VC_TRANSFER_LABELS : boxes ? VC_TRANSFER_BOXES : s.by_label ? VC_TRANSFER_BY_LABEL : VC_TRANSFER_POINTS;
  p.march.has_background = s.render.background ? 1 : 0;
  p.transfer.point_count = labels ? 0 : boxes ? int(s.transfer.boxes().size()) : int(s.transfer.points().size());
  if (labels) {
    const auto [lo, hi] = type_limits(s.volume->type());
    p.transfer.label_min = int(lo);
    p.transfer.label_count = int(hi - lo + 1);
  }
  put_modes_and_lighting(s, p);
  // The host's opaque geometry (model 10): its buffers are bound by the renderer
  p.clip.host_depth = s.host ? 1 : 0;
  p.clip.host_colour = s.host && !s.host->rgba.empty() ? 1 : 0;
  return p;
}

std::vector<float> light_table(const Scene& s) {
  std::vector<float> t;
  for (const Light& l : s.lights) {
    const bool point = l.type == Light::Type::point;
    const Vec3d g = point ? l.position - s.geometry().box_centre() : -normalize(l.direction);
    for (double x : {g.x, g.y, g.z, double(point ? VC_LIGHT_POINT : VC_LIGHT_DIRECTIONAL), l.intensity.x,
                     l.intensity.y, l.intensity.z, 0.0})
      t.push_back(float(x));
  }
  if (s.render.ambient_occlusion)
    for (const Vec3d& d : occlusion_directions(s.render.ambient_occlusion->directions))
      for (double x : {d.x, d.y, d.z, 0.0}) t.push_back(float(x));
  if (t.empty()) t.assign(8, 0.0f);
  return t;
}

std::string build_options(const VcRenderParams& p, int dtype, bool image, bool specialise, KernelMath math) {
  std::string o = "-cl-std=CL1.2 -DVC_DTYPE=" + std::to_string(dtype);
  if (image) o += " -DVC_IMAGE=1";
  // Label fetches on the chord need no clamp while q's rounding stays far below half a voxel
  if (std::max({p.grid.dims[0], p.grid.dims[1], p.grid.dims[2]}) <= (std::uint64_t(1) << 22)) o += " -DVC_SHORT_AXES=1";
  if (math == KernelMath::fast) o += " -cl-fast-relaxed-math";
  if (math == KernelMath::native) o += " -DVC_NATIVE_MATH=1";
  if (specialise) {
    // Labels are always sampled nearest, so interpolation is only a switch for points
    const bool labels = p.transfer.kind == VC_TRANSFER_LABELS;
    o += " -DVC_SPECIALISED=1";
    o += " -DVC_PERSPECTIVE=" + std::to_string(p.camera.projection == VC_PROJECTION_PERSPECTIVE ? 1 : 0);
    o += " -DVC_TRILINEAR=" + std::to_string(!labels && p.grid.interpolation == VC_INTERPOLATION_TRILINEAR ? 1 : 0);
    const int cubic = labels ? 0
                      : p.grid.interpolation == VC_INTERPOLATION_CATMULL_ROM ? 1
                      : p.grid.interpolation == VC_INTERPOLATION_BSPLINE     ? 2
                                                                        : 0;
    o += " -DVC_CUBIC=" + std::to_string(cubic);
    o += " -DVC_PREINTEGRATED=" + std::to_string(p.transfer.preintegrated);
    o += " -DVC_PRECLASSIFIED=" + std::to_string(p.transfer.preclassified);
    const bool value_rows = p.transfer.preclassified != 0 && p.transfer.kind == VC_TRANSFER_POINTS && p.transfer.label_count > 0;
    o += " -DVC_VALUE_ROWS=" + std::to_string(value_rows ? 1 : 0);
    o += " -DVC_SKIP=" + std::to_string(p.skip.shift < 0 ? 0 : p.skip.in_ray ? 2 : 1);
    o += " -DVC_LABELS=" + std::to_string(labels ? 1 : 0);
    o += " -DVC_BOXES=" + std::to_string(p.transfer.kind == VC_TRANSFER_BOXES ? 1 : 0);
    o += " -DVC_BY_LABEL=" + std::to_string(p.transfer.kind == VC_TRANSFER_BY_LABEL ? 1 : 0);
    o += " -DVC_BACKGROUND=" + std::to_string(p.march.has_background);
    o += " -DVC_MODE=" + std::to_string(p.march.mode);
    o += " -DVC_SHADING=" + std::to_string(p.shade.shading);
    o += " -DVC_SHADOWS=" + std::to_string(p.shade.shadows);
    o += " -DVC_COOK_TORRANCE=" + std::to_string(p.shade.specular_model == VC_MODEL_COOK_TORRANCE ? 1 : 0);
    const bool iso = p.march.mode == VC_MODE_ISOSURFACE;
    o += " -DVC_REFLECT=" + std::to_string(iso && p.material.ks > 0 && p.march.max_depth > 0 ? 1 : 0);
    o += " -DVC_REFRACT=" + std::to_string(iso && p.material.kt > 0 && p.march.max_depth > 0 ? 1 : 0);
    o += " -DVC_QUADRATURE=" + std::to_string(p.march.quadrature);
    o += " -DVC_OPTICAL_DEPTH=" + std::to_string(p.march.optical_depth);
    o += " -DVC_TABLE=" + std::to_string(p.table.size > 0 ? 1 : 0);
    o += " -DVC_GRADIENTS=" + std::to_string(p.shade.precomputed_gradients);
    o += " -DVC_OCCLUSION=" + std::to_string(p.shade.occlusion_directions > 0 ? 1 : 0);
    o += " -DVC_CLIP=" + std::to_string(p.clip.plane_count > 0 || p.clip.crop != VC_CROP_NONE ? 1 : 0);
    o += " -DVC_HOST_DEPTH=" + std::to_string(p.clip.host_depth) + " -DVC_HOST_COLOUR=" + std::to_string(p.clip.host_colour);
    if (p.grid.dims[0] * p.grid.dims[1] * p.grid.dims[2] < (std::uint64_t(1) << 32)) o += " -DVC_INDEX32=1";
  }
  return o;
}

bool packets_cover(const VcRenderParams& p, bool image) {
  const bool labels = p.transfer.kind == VC_TRANSFER_LABELS;
  const bool sampled = labels || p.grid.interpolation == VC_INTERPOLATION_NEAREST || p.grid.interpolation == VC_INTERPOLATION_TRILINEAR;
  const std::uint64_t longest = std::max({p.grid.dims[0], p.grid.dims[1], p.grid.dims[2]});
  // Labels, the tabulated control points, or the control points themselves (pre-classified
  // voxels, model 5(e), or samples without the table)
  const bool classified = labels || p.table.size > 0 || p.transfer.kind == VC_TRANSFER_POINTS;
  return p.march.mode == VC_MODE_COMPOSITE && !p.transfer.preintegrated && p.shade.occlusion_directions == 0 &&
         classified && sampled && !image &&
         !p.march.optical_depth && p.grid.dims[0] * p.grid.dims[1] * p.grid.dims[2] < (std::uint64_t(1) << 32) &&
         longest <= (std::uint64_t(1) << 22);
}

int packet_lanes(const DeviceInfo& device, int requested) {
  if (requested == 8 || requested == 16) return requested;
  if (requested != 0)
    throw RuntimeError("OpenClOptions::packet_lanes: expected 0 (the device's width), 8 or 16 rays per packet, got " +
                       std::to_string(requested));
  return std::max(device.native_float_width, device.preferred_float_width) >= 16 ? 16 : 8;
}

}  // namespace volcast::ocl
