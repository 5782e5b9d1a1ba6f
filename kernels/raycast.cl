/* volcast ray-cast kernel, OpenCL C 1.2: one work-item per pixel, docs/model.md.
 *
 * Written independently of the scalar oracle (engine/src/reference/); the helpers carry
 * the oracle's names with a vol_ prefix so the two can be read side by side. The host
 * specialises the program with build options:
 *   -DVC_DTYPE=VC_DTYPE_*       voxel type (always given)
 *   -DVC_IMAGE=1                the volume is a 3D image sampled with hardware linear
 *                               filtering (sampler image; trilinear only) instead of a buffer
 *   -DVC_SPECIALISED=1 with -DVC_PERSPECTIVE=0|1 -DVC_TRILINEAR=0|1 -DVC_CUBIC=0|1|2 (none,
 *       Catmull-Rom, B-spline) -DVC_LABELS=0|1 -DVC_PREINTEGRATED=0|1 -DVC_SKIP=0|1|2 (off, the
 *       box of the non-transparent blocks, and the blocks along the ray too)
 *       -DVC_BACKGROUND=0|1 -DVC_MODE=VC_MODE_* -DVC_SHADING=0|1 -DVC_SHADOWS=0|1
 *       -DVC_COOK_TORRANCE=0|1 -DVC_REFLECT=0|1 -DVC_REFRACT=0|1
 *                               compile in only what the scene uses; without
 *                               VC_SPECIALISED the kernel reads these from the parameters.
 *       -DVC_QUADRATURE=VC_QUADRATURE_* -DVC_OPTICAL_DEPTH=0|1 -DVC_TABLE=0|1 (control points
 *       tabulated, model 5(d)) -DVC_GRADIENTS=0|1 (precomputed shading gradients, model 7)
 *   -DVC_NATIVE_MATH=1          native_ exp/powr (and expm1, log1p from native exp/log) in
 *                               the opacity, shadow and shading code
 *   -DVC_INDEX32=1              voxel indices fit 32 bits (fewer than 2^32 voxels);
 *                               otherwise they are 64-bit, for volumes of any size.
 *   -DVC_BRICK=1                the buffer holds one brick of the volume (model section 15):
 *                               composite rays take the samples the brick owns and continue
 *                               the march state of the bricks before it (brick_state). */
#include "shared/raycast_params.h"

#if VC_DTYPE == VC_DTYPE_UINT8
typedef uchar vc_voxel;
typedef uchar16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_UINT16
typedef ushort vc_voxel;
typedef ushort16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_INT16
typedef short vc_voxel;
typedef short16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_FLOAT32
typedef float vc_voxel;
typedef float16 vc_voxel16;
#elif VC_DTYPE == VC_DTYPE_HALF
typedef half vc_voxel; /* only behind a pointer, read with vload_half: no cl_khr_fp16 needed */
#else
#error "VC_DTYPE must name a voxel type"
#endif

/* Voxel i of the buffer, as float */
#if VC_DTYPE == VC_DTYPE_HALF
#define vc_load(ptr, i) vload_half((i), (ptr))
#else
#define vc_load(ptr, i) ((float)(ptr)[i])
#endif

/* The sampler image travels as an extra parameter of every function taking the grid (an
 * image cannot be a struct member in OpenCL C) */
#ifndef VC_IMAGE
#define VC_IMAGE 0
#endif
#if VC_IMAGE
#define VC_IMG_PARAM , read_only image3d_t img
#define VC_IMG , img
__constant sampler_t vc_linear = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;
#else
#define VC_IMG_PARAM
#define VC_IMG
#endif

#ifndef VC_SPECIALISED
#define VC_SPECIALISED 0
#endif
#ifndef VC_BRICK
#define VC_BRICK 0
#endif

#if defined(VC_INDEX32) && VC_INDEX32
typedef uint vc_index;
#else
typedef ulong vc_index;
#endif

#if VC_SPECIALISED
#define VC_IS_PERSPECTIVE(p) (VC_PERSPECTIVE)
#define VC_IS_TRILINEAR(p) (VC_TRILINEAR)
#define VC_IS_CUBIC(p) (VC_CUBIC != 0)
#define VC_IS_BSPLINE(p) (VC_CUBIC == 2)
#define VC_IS_LABELS(p) (VC_LABELS)
#ifndef VC_BOXES
#define VC_BOXES 0
#endif
#define VC_IS_BOXES(p) (VC_BOXES)
#ifndef VC_BY_LABEL
#define VC_BY_LABEL 0
#endif
#define VC_IS_BY_LABEL(p) (VC_BY_LABEL)
#define VC_IS_PREINTEGRATED(p) (VC_PREINTEGRATED)
#ifndef VC_PRECLASSIFIED
#define VC_PRECLASSIFIED 0
#endif
#define VC_PRECLASSIFIED_OF(p) (VC_PRECLASSIFIED)
#define VC_HAS_SKIP(p) (VC_SKIP != 0)
#define VC_SKIP_IN_RAY(p) (VC_SKIP == 2)
#define VC_HAS_BACKGROUND(p) (VC_BACKGROUND)
#define VC_MODE_OF(p) (VC_MODE)
#define VC_HAS_SHADING(p) (VC_SHADING)
#define VC_HAS_SHADOWS(p) (VC_SHADOWS)
#define VC_IS_COOK_TORRANCE(p) (VC_COOK_TORRANCE)
#define VC_HAS_REFLECT(p) (VC_REFLECT)
#define VC_HAS_REFRACT(p) (VC_REFRACT)
#define VC_QUADRATURE_OF(p) (VC_QUADRATURE)
#define VC_IS_OPTICAL_DEPTH(p) (VC_OPTICAL_DEPTH)
#define VC_IS_TABLE(p) (VC_TABLE)
#define VC_HAS_GRADIENTS(p) (VC_GRADIENTS)
#ifndef VC_OCCLUSION
#define VC_OCCLUSION 0
#endif
#define VC_HAS_OCCLUSION(p) (VC_OCCLUSION)
#ifndef VC_CLIP
#define VC_CLIP 0
#endif
#define VC_HAS_CLIP(p) (VC_CLIP)
#ifndef VC_HOST_DEPTH
#define VC_HOST_DEPTH 0
#endif
#ifndef VC_HOST_COLOUR
#define VC_HOST_COLOUR 0
#endif
#define VC_HAS_HOST_DEPTH(p) (VC_HOST_DEPTH)
#define VC_HAS_HOST_COLOUR(p) (VC_HOST_COLOUR)
#else
#define VC_IS_PERSPECTIVE(p) ((p)->camera.projection == VC_PROJECTION_PERSPECTIVE)
#define VC_IS_TRILINEAR(p) ((p)->grid.interpolation == VC_INTERPOLATION_TRILINEAR)
#define VC_IS_CUBIC(p) ((p)->grid.interpolation == VC_INTERPOLATION_CATMULL_ROM || (p)->grid.interpolation == VC_INTERPOLATION_BSPLINE)
#define VC_IS_BSPLINE(p) ((p)->grid.interpolation == VC_INTERPOLATION_BSPLINE)
#define VC_IS_LABELS(p) ((p)->transfer.kind == VC_TRANSFER_LABELS)
#define VC_IS_BOXES(p) ((p)->transfer.kind == VC_TRANSFER_BOXES)
#define VC_IS_BY_LABEL(p) ((p)->transfer.kind == VC_TRANSFER_BY_LABEL)
#define VC_IS_PREINTEGRATED(p) ((p)->transfer.preintegrated != 0)
#define VC_PRECLASSIFIED_OF(p) ((p)->transfer.preclassified)
#define VC_HAS_SKIP(p) ((p)->skip.shift >= 0)
#define VC_SKIP_IN_RAY(p) ((p)->skip.in_ray != 0)
#define VC_HAS_BACKGROUND(p) ((p)->march.has_background != 0)
#define VC_MODE_OF(p) ((p)->march.mode)
#define VC_HAS_SHADING(p) ((p)->shade.shading != 0)
#define VC_HAS_SHADOWS(p) ((p)->shade.shadows != 0)
#define VC_IS_COOK_TORRANCE(p) ((p)->shade.specular_model == VC_MODEL_COOK_TORRANCE)
#define VC_HAS_REFLECT(p) ((p)->material.ks > 0.0f)
#define VC_HAS_REFRACT(p) ((p)->material.kt > 0.0f)
#define VC_QUADRATURE_OF(p) ((p)->march.quadrature)
#define VC_IS_OPTICAL_DEPTH(p) ((p)->march.optical_depth != 0)
#define VC_IS_TABLE(p) ((p)->table.size > 0)
#define VC_HAS_GRADIENTS(p) ((p)->shade.precomputed_gradients != 0)
#define VC_HAS_OCCLUSION(p) ((p)->shade.occlusion_directions > 0)
#define VC_HAS_CLIP(p) ((p)->clip.plane_count > 0 || (p)->clip.crop != VC_CROP_NONE)
#define VC_HAS_HOST_DEPTH(p) ((p)->clip.host_depth != 0)
#define VC_HAS_HOST_COLOUR(p) ((p)->clip.host_colour != 0)
#endif

/* Kernel math (docs/model.md): native_ functions of implementation-defined accuracy */
#if defined(VC_NATIVE_MATH) && VC_NATIVE_MATH
#define vc_exp native_exp
#define vc_sqrt sqrt
#define vc_powr native_powr
#define vc_expm1(x) (native_exp(x) - 1.0f)
#define vc_log1p(x) native_log(1.0f + (x))
#else
#define vc_exp exp
#define vc_sqrt sqrt
#define vc_powr powr
#define vc_expm1 expm1
#define vc_log1p log1p
#endif

typedef __constant const VcRenderParams* vc_params;

/* Everything a ray needs: the volume, its geometry and the tables, set up once per work-item */
typedef struct {
  vc_params p;
  __global const vc_voxel* data;
  __global const float* tf_values;     /* control point values (points) */
  __global const float4* tf_colors;    /* control point or label RGBA, straight */
  __global const float4* tf_full_step; /* labels, or the table's nodes (model 5(d)): premultiplied RGBA of one full step */
  __global const float4* lights;       /* 2 per light: (position or to_light, type), (intensity) */
  vc_index nx, nxy;
  vc_index last_voxel; /* nx ny nz - 1 */
  float3 q_max;        /* n - 1 per axis: the clamp of voxel coordinates */
  float3 cell_max;     /* max(n - 2, 0): the last cell origin trilinear may use */
  float3 grid_origin;  /* world */
  float3 inv_spacing;  /* voxels per world unit */
  float3 box_lo, box_hi;
  float3 background;   /* 0 without one */
  float inv_unit;      /* 1 / opacity_unit_distance */
  int label_min, label_max;  /* labels: table rows are value - label_min in [0, label_max] */
  __global const uchar* uniform_blocks;  /* shading: 1 where a block's gradient is exactly 0 */
  __global const float* tf_log1m;        /* labels or table nodes: log(1 - a) per row (shadow rays) */
  float log_shadow_stop;                 /* log(1 - early_termination): shadow rays stop below */
  int blocks_x, blocks_y;                /* blocks of VC_BLOCK voxels per axis */
  __global const float4* preint;         /* pre-integration table: premultiplied RGBA, N x N */
  __global const uchar* empty_blocks;    /* skipping: 1 where every sample of the block is transparent */
  __global const half* gradients;        /* precomputed: s D_x, s D_y, s D_z, 0 per voxel */
  __global const uchar* label_slots;     /* by label (model 5(g)): each voxel's slot */
  __global const int* slot_points;       /* by label: per slot, its first control point and their count */
} vc_grid;

/* ---- Sampling (model section 4), at voxel coordinates q = (p - origin) / spacing ---- */

/* Nearest: round(q) = floor(q + 0.5) of q clamped to [0, n - 1]; q + 0.5 >= 0, so the
 * conversion's truncation is the floor */
static float vol_voxel_nearest(const vc_grid* g, float3 q) {
  const float3 c = fmin(clamp(q, (float3)(0.0f), g->q_max) + 0.5f, g->q_max);
  return vc_load(g->data, (vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy);
}

static float vol_sample_nearest(const vc_grid* g, float3 q) { return vol_voxel_nearest(g, q); }

/* The label-table row of the nearest voxel for a sample on the chord (the composite march):
 * there q lies in [-e, n - 1 + e] with e the rounding of q, far below half a voxel, so
 * floor(q + 0.5) is already the model's round(clamp(q)) and no clamp is needed while every
 * axis is at most 2^22 voxels (-DVC_SHORT_AXES=1; rounding below 2^-2 voxel); the index is
 * still bounded by the last voxel so no input can read outside the volume. The table
 * spans the voxel type's whole range, so the row needs no clamp either. */
static int vol_label_row_on_chord(const vc_grid* g, float3 q) {
#if VC_DTYPE == VC_DTYPE_HALF
  return clamp((int)vol_voxel_nearest(g, q) - g->label_min, 0, g->label_max);  /* not reached: labels refuse half */
#else
#if defined(VC_SHORT_AXES) && VC_SHORT_AXES
  const uint3 c = convert_uint3(q + 0.5f);  /* q + 0.5 > 0 on the chord while axes are short */
  const vc_index i = min((vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy, g->last_voxel);
  return (int)g->data[i] - g->label_min;
#else
  /* An axis longer than 2^22 voxels: q's rounding may reach half a voxel, so clamp */
  return (int)vol_voxel_nearest(g, q) - g->label_min;
#endif
#endif
}

/* The trilinear cell of a clamped voxel coordinate q: its origin floor(q), kept below the
 * last voxel so the +1 neighbour exists (on an axis of one voxel q = 0 and both neighbours
 * are voxel 0), the fraction f within it, and the two indices per axis (y and z scaled by
 * the row and slice) */
static void vol_trilinear_cell(const vc_grid* g, float3 q, float3* f, vc_index* x0, vc_index* y0, vc_index* z0,
                               vc_index* x1, vc_index* y1, vc_index* z1) {
  const float3 c0 = fmin(floor(q), g->cell_max);
  *f = q - c0;
  const float3 c1 = fmin(c0 + 1.0f, g->q_max);
  *x0 = (vc_index)c0.x, *y0 = (vc_index)c0.y * g->nx, *z0 = (vc_index)c0.z * g->nxy;
  *x1 = (vc_index)c1.x, *y1 = (vc_index)c1.y * g->nx, *z1 = (vc_index)c1.z * g->nxy;
}

static float vol_sample_trilinear(const vc_grid* g VC_IMG_PARAM, float3 q_in) {
  const float3 q = clamp(q_in, (float3)(0.0f), g->q_max);
#if VC_IMAGE
  /* Hardware linear filtering: texel i's centre is at i + 0.5 */
  return read_imagef(img, vc_linear, (float4)(q + 0.5f, 0.0f)).x * g->p->grid.image_scale;
#else
  float3 f;
  vc_index x0, y0, z0, x1, y1, z1;
  vol_trilinear_cell(g, q, &f, &x0, &y0, &z0, &x1, &y1, &z1);
  __global const vc_voxel* d = g->data;
  const float v000 = vc_load(d, x0 + y0 + z0), v100 = vc_load(d, x1 + y0 + z0);
  const float v010 = vc_load(d, x0 + y1 + z0), v110 = vc_load(d, x1 + y1 + z0);
  const float v001 = vc_load(d, x0 + y0 + z1), v101 = vc_load(d, x1 + y0 + z1);
  const float v011 = vc_load(d, x0 + y1 + z1), v111 = vc_load(d, x1 + y1 + z1);
  const float a = mix(mix(v000, v100, f.x), mix(v010, v110, f.x), f.y);
  const float b = mix(mix(v001, v101, f.x), mix(v011, v111, f.x), f.y);
  return mix(a, b, f.z);
#endif
}

/* Weights of the 4 neighbours -1, 0, 1, 2 at fraction f, and their derivatives: Catmull-Rom,
 * or the cubic B-spline (applied to the host's prefiltered coefficients) */
static float4 vol_cubic_weights(int bspline, float f, float4* dw) {
  const float f2 = f * f, f3 = f2 * f;
  if (bspline) {
    const float h = 1.0f - f;
    *dw = (float4)(-h * h, 3.0f * f2 - 4.0f * f, -3.0f * f2 + 2.0f * f + 1.0f, f2) * 0.5f;
    return (float4)(h * h * h, 3.0f * f3 - 6.0f * f2 + 4.0f, -3.0f * f3 + 3.0f * f2 + 3.0f * f + 1.0f, f3) *
           (1.0f / 6.0f);
  }
  *dw = (float4)(-3.0f * f2 + 4.0f * f - 1.0f, 9.0f * f2 - 10.0f * f, -9.0f * f2 + 8.0f * f + 1.0f, 3.0f * f2 - 2.0f * f) *
        0.5f;
  return (float4)(-f3 + 2.0f * f2 - f, 3.0f * f3 - 5.0f * f2 + 2.0f, -3.0f * f3 + 4.0f * f2 + f, f3 - f2) * 0.5f;
}

/* Index j on an axis of n voxels: clamped (Catmull-Rom) or mirrored about 0 and n - 1 with
 * period 2 (n - 1) (B-spline; 0 when n = 1) */
static int vol_cubic_index(int bspline, int j, int n) {
  if (!bspline) return clamp(j, 0, n - 1);
  if (n <= 1) return 0;
  const int period = 2 * (n - 1);
  j %= period;
  if (j < 0) j += period;
  return j > n - 1 ? period - j : j;
}

/* Tricubic filter over the 4x4x4 voxels around q; with `grad`, also its gradient in voxel
 * units (the analytic derivative of the same filter) */
static float vol_sample_cubic(const vc_grid* g, float3 q_in, float3* grad) {
  const float3 q = clamp(q_in, (float3)(0.0f), g->q_max);
  const float3 c = fmin(floor(q), g->q_max);
  const float3 f = q - c;
  const int bspline = VC_IS_BSPLINE(g->p);
  float4 dx, dy, dz;
  const float4 wx = vol_cubic_weights(bspline, f.x, &dx), wy = vol_cubic_weights(bspline, f.y, &dy),
               wz = vol_cubic_weights(bspline, f.z, &dz);
  const int3 n = convert_int3(g->q_max) + 1;
  const int3 base = convert_int3(c);
  vc_index xs[4], ys[4], zs[4];
  for (int k = 0; k < 4; ++k) {
    xs[k] = (vc_index)vol_cubic_index(bspline, base.x + k - 1, n.x);
    ys[k] = (vc_index)vol_cubic_index(bspline, base.y + k - 1, n.y) * g->nx;
    zs[k] = (vc_index)vol_cubic_index(bspline, base.z + k - 1, n.z) * g->nxy;
  }
  const float wxa[4] = {wx.x, wx.y, wx.z, wx.w}, wya[4] = {wy.x, wy.y, wy.z, wy.w}, wza[4] = {wz.x, wz.y, wz.z, wz.w};
  const float dxa[4] = {dx.x, dx.y, dx.z, dx.w}, dya[4] = {dy.x, dy.y, dy.z, dy.w}, dza[4] = {dz.x, dz.y, dz.z, dz.w};
  float sum = 0.0f;
  float3 gsum = (float3)(0.0f);
  for (int z = 0; z < 4; ++z) {
    float plane = 0.0f, plane_dx = 0.0f, plane_dy = 0.0f;
    for (int y = 0; y < 4; ++y) {
      __global const vc_voxel* row = g->data + zs[z] + ys[y];
      const float v0 = vc_load(row, xs[0]), v1 = vc_load(row, xs[1]), v2 = vc_load(row, xs[2]), v3 = vc_load(row, xs[3]);
      const float line = wxa[0] * v0 + wxa[1] * v1 + wxa[2] * v2 + wxa[3] * v3;
      plane += wya[y] * line;
      if (grad) {
        plane_dx += wya[y] * (dxa[0] * v0 + dxa[1] * v1 + dxa[2] * v2 + dxa[3] * v3);
        plane_dy += dya[y] * line;
      }
    }
    sum += wza[z] * plane;
    if (grad) gsum += (float3)(wza[z] * plane_dx, wza[z] * plane_dy, dza[z] * plane);
  }
  if (grad) *grad = gsum;
  return sum;
}

/* The value the render samples: labels always nearest, so they never blend */
static float vol_sample(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_IS_LABELS(g->p)) return vol_sample_nearest(g, q);
  if (VC_IS_CUBIC(g->p)) return vol_sample_cubic(g, q, 0);
  return VC_IS_TRILINEAR(g->p) ? vol_sample_trilinear(g VC_IMG, q) : vol_sample_nearest(g, q);
}

static float3 vol_voxel_coord(const vc_grid* g, float3 world) { return (world - g->grid_origin) * g->inv_spacing; }

/* The per-pixel jitter: lowbias32 of (px + width py) ^ (seed * 0x9E3779B9), top 24 bits */
static float vol_jitter(uint px, uint py, uint width, uint seed) {
  uint x = (px + width * py) ^ (seed * 0x9E3779B9u);
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return (float)(x >> 8) * (1.0f / 16777216.0f);
}

/* ---- Classification (model section 5) ---- */

/* Piecewise-linear control points: clamp outside, linear between x_{i-1} <= x < x_i */
static float4 vol_classify_points_in(__global const float* xs, __global const float4* rgba, int n, float x) {
  if (x <= xs[0]) return rgba[0];
  if (x >= xs[n - 1]) return rgba[n - 1];
  int i = 1;
  while (x >= xs[i]) ++i;
  return mix(rgba[i - 1], rgba[i], (x - xs[i - 1]) / (xs[i] - xs[i - 1]));
}

static float4 vol_classify_points(const vc_grid* g, float x) {
  return vol_classify_points_in(g->tf_values, g->tf_colors, g->p->transfer.point_count, x);
}

/* Tabulated control points (model 5(d)): node coordinate q = (x - x_lo) scale clamped to
 * [0, N - 1] (NaN to 0), its cell i <= N - 2 and the fraction within it */
static float vol_table_coordinate(const vc_grid* g, float x, int* i) {
  const int n = g->p->table.size;
  const float top = (float)(n - 1);
  float q = (x - g->p->table.lo) * g->p->table.scale;
  q = q > 0.0f ? q : 0.0f;
  q = q < top ? q : top;
  *i = min((int)q, n - 2);
  return q - (float)*i;
}

/* By label (model 5(g)): the slot of the label volume's nearest voxel to q */
static int vol_label_slot(const vc_grid* g, float3 q) {
  const float3 c = fmin(clamp(q, (float3)(0.0f), g->q_max) + 0.5f, g->q_max);
  return g->label_slots[(vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy];
}

/* The first node of the table that classifies the sample at q: 0, or by label its slot's */
static int vol_table_base(const vc_grid* g, float3 q) {
  return VC_IS_BY_LABEL(g->p) ? vol_label_slot(g, q) * g->p->table.size : 0;
}

/* Premultiplied colour and full-step opacity of value x, linear between the nodes of the table
 * at node `base` (0; by label, the slot's table) */
static float4 vol_classify_table(const vc_grid* g, int base, float x) {
  int i;
  const float f = vol_table_coordinate(g, x, &i);
  i += base;
  float4 rgba = mix(g->tf_full_step[i], g->tf_full_step[i + 1], f);
  rgba.w = fmin(rgba.w, 1.0f);
  return rgba;
}

/* log(1 - a) of value x, linear between the nodes (an opaque node holds -1e30) */
static float vol_table_log1m(const vc_grid* g, int base, float x) {
  int i;
  const float f = vol_table_coordinate(g, x, &i);
  i += base;
  return mix(g->tf_log1m[i], g->tf_log1m[i + 1], f);
}

/* Label map: the table row of an integer voxel value */
static int vol_label_index(const vc_grid* g, float x) { return clamp((int)x - g->label_min, 0, g->label_max); }

/* Straight colour and opacity of a value */
static float4 vol_classify(const vc_grid* g, float x) {
  if (VC_IS_LABELS(g->p)) return g->tf_colors[vol_label_index(g, x)];
  return vol_classify_points(g, x);
}

/* Pre-classification (model 5(e)): the eight voxels of q's trilinear cell, as a float8 in
 * the order 000, 100, 010, 110, 001, 101, 011, 111 (x fastest), and the fractions *f */
static float8 vol_pre_voxels(const vc_grid* g, float3 q_in, float3* f) {
  vc_index x0, y0, z0, x1, y1, z1;
  vol_trilinear_cell(g, clamp(q_in, (float3)(0.0f), g->q_max), f, &x0, &y0, &z0, &x1, &y1, &z1);
  __global const vc_voxel* d = g->data;
  return (float8)(vc_load(d, x0 + y0 + z0), vc_load(d, x1 + y0 + z0), vc_load(d, x0 + y1 + z0),
                  vc_load(d, x1 + y1 + z0), vc_load(d, x0 + y0 + z1), vc_load(d, x1 + y0 + z1),
                  vc_load(d, x0 + y1 + z1), vc_load(d, x1 + y1 + z1));
}

/* Whether the cell's eight voxels hold one value: its classification is then the sample's
 * (the blends of equal terms are exact), for labels the full-step table row */
static int vol_pre_uniform(float8 u) { return all(u == (float8)(u.s0)); }

/* The straight colour and opacity: the blend along x, then y, then z of the eight voxels
 * classified (pre), or of their opacity-weighted colours and opacities, the colour then
 * divided by the opacity (pre-weighted) */
static float4 vol_pre_blend(const vc_grid* g, float8 u, float3 f) {
  const int weighted = VC_PRECLASSIFIED_OF(g->p) == VC_PRECLASSIFIED_WEIGHTED;
#define VC_PRE_VOXEL(name, value)        \
  float4 name = vol_classify(g, value);  \
  if (weighted) name.xyz *= name.w;
  VC_PRE_VOXEL(v000, u.s0) VC_PRE_VOXEL(v100, u.s1) VC_PRE_VOXEL(v010, u.s2) VC_PRE_VOXEL(v110, u.s3)
  VC_PRE_VOXEL(v001, u.s4) VC_PRE_VOXEL(v101, u.s5) VC_PRE_VOXEL(v011, u.s6) VC_PRE_VOXEL(v111, u.s7)
#undef VC_PRE_VOXEL
  const float4 a = mix(mix(v000, v100, f.x), mix(v010, v110, f.x), f.y);
  const float4 b = mix(mix(v001, v101, f.x), mix(v011, v111, f.x), f.y);
  float4 rgba = mix(a, b, f.z);
  if (weighted) rgba.xyz = rgba.w > 0.0f ? rgba.xyz / rgba.w : (float3)(0.0f);
  return rgba;
}

/* alpha = 1 - (1 - a)^(d / unit) in the expm1/log1p form; a = 1 is opaque */
static float vol_segment_alpha(float a, float d_over_unit) {
  return a >= 1.0f ? 1.0f : -vc_expm1(d_over_unit * vc_log1p(-a));
}

/* Pre-integrated classification (model section 5c): premultiplied RGBA of a segment whose
 * value runs from `front` to `back`, bilinear in the host's N x N table (entry front i,
 * back j at 4 (i + N j)); a partial segment, d_over_step < 1, takes
 * alpha' = 1 - (1 - alpha)^(d / step) and the colour scaled by alpha' / alpha */
static float4 vol_preintegrated(const vc_grid* g, float front, float back, float d_over_step) {
  const int n = g->p->preint.size;
  const float top = (float)(n - 1);
  float u = (front - g->p->preint.lo) * g->p->preint.scale, v = (back - g->p->preint.lo) * g->p->preint.scale;
  u = u == u ? clamp(u, 0.0f, top) : 0.0f;  /* NaN reads node 0, whatever the math flags */
  v = v == v ? clamp(v, 0.0f, top) : 0.0f;
  const int i = min((int)u, n - 2), j = min((int)v, n - 2);
  const float fu = u - (float)i, fv = v - (float)j;
  __global const float4* t = g->preint;
  const float4 lo = mix(t[i + n * j], t[i + 1 + n * j], fu);
  const float4 hi = mix(t[i + n * (j + 1)], t[i + 1 + n * (j + 1)], fu);
  float4 rgba = mix(lo, hi, fv);
  rgba.w = fmin(rgba.w, 1.0f);  /* a blend rounding above 1 would make log1p(-alpha) NaN */
  if (d_over_step < 1.0f && rgba.w > 0.0f) {
    const float alpha = rgba.w >= 1.0f ? 1.0f : -vc_expm1(d_over_step * vc_log1p(-rgba.w));
    rgba = (float4)(rgba.xyz * (alpha / rgba.w), alpha);
  }
  return rgba;
}

/* ---- Geometry (model section 3) ---- */

/* Robust slab test: axes with a zero direction component are tested by containment; the
 * entry is clamped to t_min (0, or the eye's parameter for an anchored camera ray) */
static int vol_intersect_box_from(float3 o, float3 d, float3 lo, float3 hi, float t_min, float* t_in, float* t_out) {
  const int3 parallel = (d == (float3)(0.0f));
  if (any(parallel & ((o < lo) | (o > hi)))) return 0;
  const float3 inv = 1.0f / d;
  const float3 ta = (lo - o) * inv, tb = (hi - o) * inv;
  const float3 t_near = select(fmin(ta, tb), (float3)(-INFINITY), parallel);
  const float3 t_far = select(fmax(ta, tb), (float3)(INFINITY), parallel);
  *t_in = fmax(t_min, fmax(t_near.x, fmax(t_near.y, t_near.z)));
  *t_out = fmin(t_far.x, fmin(t_far.y, t_far.z));
  return *t_out > *t_in;
}

static int vol_intersect_box(float3 o, float3 d, float3 lo, float3 hi, float* t_in, float* t_out) {
  return vol_intersect_box_from(o, d, lo, hi, 0.0f, t_in, t_out);
}

/* Clipping (model section 3): [*t0, *t1] cut by each plane's half-space n . x >= n . q, then
 * by the crop box (kept, or cut away: the open interval inside it removed); returns how many
 * intervals are left, 0, 1 or 2 (an inverted box may split the chord: the second in
 * [*t2, *t3]) */
static int vol_clip(vc_params p, float3 o, float3 d, float* t0, float* t1, float* t2, float* t3) {
  for (int i = 0; i < p->clip.plane_count; ++i) {
    const float3 n = vload3(0, p->clip.planes[i]);
    const float s = dot(n, d), c = p->clip.planes[i][3] - dot(n, o);
    if (s > 0.0f) *t0 = fmax(*t0, c / s);
    else if (s < 0.0f) *t1 = fmin(*t1, c / s);
    else if (c > 0.0f) return 0;
  }
  if (!(*t1 > *t0)) return 0;
  if (p->clip.crop == VC_CROP_NONE) return 1;
  float c_in, c_out;
  const int hit = vol_intersect_box_from(o, d, vload3(0, p->clip.crop_lo), vload3(0, p->clip.crop_hi), -INFINITY, &c_in,
                                         &c_out);
  if (p->clip.crop == VC_CROP_KEEP) {
    if (!hit) return 0;
    *t0 = fmax(*t0, c_in);
    *t1 = fmin(*t1, c_out);
    return *t1 > *t0;
  }
  if (!hit || c_out <= *t0 || c_in >= *t1) return 1;
  if (c_in > *t0) {
    if (c_out < *t1) {
      *t2 = c_out;
      *t3 = *t1;
      *t1 = c_in;
      return 2;
    }
    *t1 = c_in;
    return 1;
  }
  if (c_out < *t1) {
    *t0 = c_out;
    return 1;
  }
  return 0;
}

/* ---- Shading (model sections 7 and 8) ---- */

/* max(N.H, 0)^shininess (Blinn-Phong, model 7): for a whole shininess (32, the default, and
 * what users give) by binary powers, a few multiplications within about 2 log2(n) ulp of the
 * exact power, as good as powr's and a third of the shaded frame cheaper on PoCL; otherwise
 * powr. x^0 = 1 as the oracle's std::pow (powr(0, 0) would be NaN). */
#define VC_WHOLE_POWER(T)                                                                   \
  {                                                                                          \
    if (!(e == floor(e) && e <= 16777216.0f)) return vc_powr(x, e);                          \
    T r = (T)(1.0f), b = x;                                                                  \
    for (uint n = (uint)e; n != 0; n >>= 1) {                                                \
      if (n & 1) r *= b;                                                                     \
      b *= b;                                                                                \
    }                                                                                        \
    return r;                                                                                \
  }
static float vol_specular_power(float x, float e) VC_WHOLE_POWER(float)
static float8 vol_specular_power8(float8 x, float e) VC_WHOLE_POWER(float8)
#undef VC_WHOLE_POWER

/* The precomputed gradient: the voxels' central differences s D, interpolated trilinearly at
 * q as vol_sample_trilinear interpolates the voxels, times 1 / (2 s) per spacing; equal to
 * the central differences of the trilinear field one voxel apart (model 7) */
static float3 vol_gradient_precomputed(const vc_grid* g, float3 q_in) {
  float3 f;
  vc_index x0, y0, z0, x1, y1, z1;
  vol_trilinear_cell(g, clamp(q_in, (float3)(0.0f), g->q_max), &f, &x0, &y0, &z0, &x1, &y1, &z1);
  __global const half* d = g->gradients;
  const float4 v000 = vload_half4(x0 + y0 + z0, d), v100 = vload_half4(x1 + y0 + z0, d);
  const float4 v010 = vload_half4(x0 + y1 + z0, d), v110 = vload_half4(x1 + y1 + z0, d);
  const float4 v001 = vload_half4(x0 + y0 + z1, d), v101 = vload_half4(x1 + y0 + z1, d);
  const float4 v011 = vload_half4(x0 + y1 + z1, d), v111 = vload_half4(x1 + y1 + z1, d);
  const float4 a = mix(mix(v000, v100, f.x), mix(v010, v110, f.x), f.y);
  const float4 b = mix(mix(v001, v101, f.x), mix(v011, v111, f.x), f.y);
  return mix(a, b, f.z).xyz * g->p->shade.gradient_unscale * g->inv_spacing;
}

/* The gradient in world units: the analytic gradient of a tricubic filter, else central
 * differences of the trilinear field one voxel apart (labels: always the latter), on the fly
 * or precomputed */
static float3 vol_gradient(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_HAS_GRADIENTS(g->p)) return vol_gradient_precomputed(g, q);
  if (VC_IS_CUBIC(g->p)) {
    if (!VC_IS_LABELS(g->p)) {
      float3 grad;
      vol_sample_cubic(g, q, &grad);
      return grad * g->inv_spacing;
    }
  }
#if VC_BRICK
  /* In a brick the stencil's points are rounded as the whole grid's are (q + q_first is the
   * whole grid's coordinate exactly, and so is the difference back; model 15) */
  const float3 first = vload3(0, g->p->brick.offset), qw = q + first;
#define VC_STENCIL(e) (qw + (e) - first)
#else
#define VC_STENCIL(e) (q + (e))
#endif
  const float gx = vol_sample_trilinear(g VC_IMG, VC_STENCIL((float3)(1.0f, 0.0f, 0.0f))) -
                   vol_sample_trilinear(g VC_IMG, VC_STENCIL((float3)(-1.0f, 0.0f, 0.0f)));
  const float gy = vol_sample_trilinear(g VC_IMG, VC_STENCIL((float3)(0.0f, 1.0f, 0.0f))) -
                   vol_sample_trilinear(g VC_IMG, VC_STENCIL((float3)(0.0f, -1.0f, 0.0f)));
  const float gz = vol_sample_trilinear(g VC_IMG, VC_STENCIL((float3)(0.0f, 0.0f, 1.0f))) -
                   vol_sample_trilinear(g VC_IMG, VC_STENCIL((float3)(0.0f, 0.0f, -1.0f)));
#undef VC_STENCIL
  return (float3)(gx, gy, gz) * 0.5f * g->inv_spacing;
}

/* A 2D transfer function (model 5(f)): the boxes holding value x and gradient magnitude m,
 * in list order, opacities as independent media, colours weighted by opacity; straight
 * colour and opacity (transparent outside every box). tf_values holds each box's value and
 * gradient bounds, tf_colors its colour. */
static float4 vol_classify_boxes(const vc_grid* g, float x, float m) {
  float transmit = 1.0f, weight = 0.0f;
  float3 c = (float3)(0.0f);
  for (int i = 0; i < g->p->transfer.point_count; ++i) {
    const float4 b = vload4(i, g->tf_values);
    if (x >= b.x && x <= b.y && m >= b.z && m <= b.w) {
      const float4 rgba = g->tf_colors[i];
      transmit *= 1.0f - rgba.w;
      weight += rgba.w;
      c += rgba.w * rgba.xyz;
    }
  }
  if (!(weight > 0.0f)) return (float4)(0.0f);
  return (float4)(c * (1.0f / weight), 1.0f - transmit);
}

/* By label (model 5(g)): the control points of the slot of the label volume's nearest voxel
 * (slot 0: the labels not listed) at the sample's value */
static float4 vol_classify_by_label(const vc_grid* g VC_IMG_PARAM, float3 q) {
  const int slot = vol_label_slot(g, q);
  const int first = g->slot_points[2 * slot];
  return vol_classify_points_in(g->tf_values + first, g->tf_colors + first, g->slot_points[2 * slot + 1],
                                vol_sample(g VC_IMG, q));
}

/* The straight colour and opacity of the sample at q when it depends on more than the value:
 * the 2D transfer function, or the function of its label */
static float4 vol_classify_at(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_IS_BY_LABEL(g->p)) return vol_classify_by_label(g VC_IMG, q);
  return vol_classify_boxes(g, vol_sample(g VC_IMG, q), length(vol_gradient(g VC_IMG, q)));
}

/* Volumetric shadow: the transmittance of midpoint segments from p towards the light,
 * prod (1 - a_k)^(d_k / unit), accumulated as its logarithm sum (d_k / unit) log(1 - a_k):
 * labels read log(1 - a) from the host's table, so no transcendental per sample; the early
 * exit 1 - S >= et becomes sum <= log(1 - et) */
static ulong vol_block_span(const vc_grid* g, float3 q0, float3 dq, float3 inv_dq, float3 q, float t_in, float j,
                            float inv_step, ulong k, float margin, int* empty);

/* The block-exit margin of skipping (model section 6): more than the rounding of q */
static float vol_skip_margin(const vc_grid* g) { return 1e-3f + 1e-6f * fmax(g->q_max.x, fmax(g->q_max.y, g->q_max.z)); }

/* Volumetric shadow (see below), skipping along the shadow ray the blocks in which every
 * sample is transparent (model section 6): their segments add log(1 - 0) = 0 exactly */
/* One interval [t0, t1] of a shadow ray: adds its segments' d log(1 - a) to *sum; returns 1
 * when the ray is done (an opaque segment, *sum then -inf, or *sum at the early stop) */
static int vol_shadow_interval(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float t0, float t1, float* sum) {
  const float step = g->p->shade.shadow_step;
  const float stop = g->log_shadow_stop * g->p->transfer.opacity_unit_distance;  /* in units of d log(1 - a) */
  const float3 q0 = vol_voxel_coord(g, p), dq = L * g->inv_spacing;
  const ulong segments = (ulong)ceil((t1 - t0) / step);
  ulong k_check = 0;
  const float3 inv_dq = 1.0f / dq;
  const float inv_step = 1.0f / step, margin = vol_skip_margin(g);
  for (ulong k = 0; k < segments; ++k) {
    const float t_k = t0 + (float)k * step;
    const float d = fmin(step, t1 - t_k);
    if (!(d > 0.0f)) continue;
    const float3 q = q0 + (t_k + 0.5f * d) * dq;
    if (VC_SKIP_IN_RAY(g->p) && k >= k_check) {
      int empty;
      const ulong last = vol_block_span(g, q0, dq, inv_dq, q, t0, 0.5f, inv_step, k, margin, &empty);
      if (empty) {
        k = last;  /* segments k .. last lie in the block (the last one's midpoint is nearer still) */
        continue;
      }
      k_check = last + 1;
    }
    float log1m;
    if (VC_PRECLASSIFIED_OF(g->p)) {
      float3 f;
      const float8 u = vol_pre_voxels(g, q, &f);
      if (VC_IS_LABELS(g->p) && vol_pre_uniform(u)) {
        log1m = g->tf_log1m[vol_label_index(g, u.s0)];
      } else {
        const float a = vol_pre_blend(g, u, f).w;
        log1m = a >= 1.0f ? -INFINITY : vc_log1p(-a);
      }
    } else if (VC_IS_LABELS(g->p)) {
      log1m = g->tf_log1m[vol_label_index(g, vol_sample_nearest(g, q))];
    } else if (VC_IS_TABLE(g->p)) {
      log1m = vol_table_log1m(g, vol_table_base(g, q), vol_sample(g VC_IMG, q));
    } else if (VC_IS_BOXES(g->p) || VC_IS_BY_LABEL(g->p)) {
      const float a = vol_classify_at(g VC_IMG, q).w;
      log1m = a >= 1.0f ? -INFINITY : vc_log1p(-a);
    } else {
      const float a = vol_classify_points(g, vol_sample(g VC_IMG, q)).w;
      log1m = a >= 1.0f ? -INFINITY : vc_log1p(-a);
    }
    if (log1m < 0.0f) {
      if (log1m == -INFINITY) {  /* an opaque segment */
        *sum = -INFINITY;
        return 1;
      }
      *sum += d * log1m;
      if (*sum <= stop) return 1;
    }
  }
  return 0;
}

/* Volumetric shadow (see above), skipping along the shadow ray the blocks in which every
 * sample is transparent (model section 6): their segments add log(1 - 0) = 0 exactly; a
 * clipped ray (model 3) marches what the clip keeps, interval after interval */
static float vol_shadow_transmittance(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float light_distance) {
  float t0, t1, t2 = 0.0f, t3 = 0.0f;
  if (!vol_intersect_box(p, L, g->box_lo, g->box_hi, &t0, &t1)) return 1.0f;
  t1 = fmin(t1, light_distance);
  if (!(t1 > t0)) return 1.0f;
  const int pieces = VC_HAS_CLIP(g->p) ? vol_clip(g->p, p, L, &t0, &t1, &t2, &t3) : 1;
  float sum = 0.0f;  /* sum of d log(1 - a) */
  if (pieces > 0) {
    const int done = vol_shadow_interval(g VC_IMG, p, L, t0, t1, &sum);
    if (pieces > 1) {
      if (!done) vol_shadow_interval(g VC_IMG, p, L, t2, t3, &sum);
    }
  }
  return sum == -INFINITY ? 0.0f : vc_exp(sum * g->inv_unit);
}

static int vol_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max, float* t_hit, uint* samples);

/* The shadow factor of light i seen from p: volumetric (composite) or binary (isosurface) */
static float vol_shadow(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float light_distance) {
  if (!VC_HAS_SHADOWS(g->p)) return 1.0f;
  if (VC_MODE_OF(g->p) == VC_MODE_ISOSURFACE) {
    float t;
    return vol_find_iso(g VC_IMG, p, L, g->p->march.epsilon, light_distance, &t, 0) ? 0.0f : 1.0f;
  }
  return vol_shadow_transmittance(g VC_IMG, p, L, light_distance);
}

/* Ambient occlusion (model 7): the mean over the host's directions (after the lights in the
 * lights buffer) of the transmittance of [0, R] from pos, marched as a composite shadow
 * ray; at an isosurface the directions turned into N's hemisphere and the transmittance
 * binary, 0 where the isosurface is crossed within R */
static float vol_occlusion(const vc_grid* g VC_IMG_PARAM, float3 pos, float3 N) {
  vc_params p = g->p;
  const int n = p->shade.occlusion_directions;
  const float radius = p->shade.occlusion_radius;
  float sum = 0.0f;
  for (int i = 0; i < n; ++i) {
    float3 d = g->lights[p->shade.occlusion_first + i].xyz;
    if (VC_MODE_OF(p) == VC_MODE_ISOSURFACE) {
      if (dot(d, N) < 0.0f) d = -d;
      float t;
      if (!vol_find_iso(g VC_IMG, pos, d, p->march.epsilon, radius, &t, 0)) sum += 1.0f;
    } else {
      sum += vol_shadow_transmittance(g VC_IMG, pos, d, radius);
    }
  }
  return sum / (float)n;
}

/* The transmitted highlight's weight kt Rt max(N.H', 0)^m of a light behind the surface
 * (model 9): H' = sign(1 - beta) normalize(V + beta L); 0 without a refracting facet */
static float vol_transmitted_highlight(vc_params p, float3 N, float3 V, float3 L, float beta) {
  const float3 h = V + beta * L;
  const float len = length(h);
  if (beta == 1.0f || !(len > 0.0f)) return 0.0f;
  const float3 H = ((beta < 1.0f ? 1.0f : -1.0f) / len) * h;
  const float one_minus = 1.0f - fabs(dot(V, H));
  const float F = p->material.f0 + (1.0f - p->material.f0) * (one_minus * one_minus * one_minus * one_minus * one_minus);
  return p->material.kt * (1.0f - F) * vol_specular_power(fmax(dot(N, H), 0.0f), p->material.shininess);
}

/* f ka Ia c + sum S I (kd c (N.L) + spec) / d^2 over lights with N.L > 0; N faces V; f the
 * ambient occlusion coefficient (1 without occlusion); beta > 0 (isosurfaces: eta behind /
 * eta of the incoming ray's region) adds the transmitted highlight of lights with N.L < 0 */
static float3 vol_local_illumination(const vc_grid* g VC_IMG_PARAM, float3 c, float3 pos, float3 N, float3 V,
                                     float beta) {
  vc_params p = g->p;
  const float f = VC_HAS_OCCLUSION(p) ? vol_occlusion(g VC_IMG, pos, N) : 1.0f;
  float3 out = (p->material.ka * f) * vload3(0, p->shade.ambient) * c;
  for (int i = 0; i < p->shade.light_count; ++i) {
    const float4 geometry = g->lights[2 * i];
    const float3 intensity = g->lights[2 * i + 1].xyz;
    float3 L;
    float distance, falloff;
    if (geometry.w == (float)VC_LIGHT_POINT) {
      const float3 to = geometry.xyz - pos;
      distance = length(to);
      L = to / distance;
      falloff = 1.0f / (distance * distance);
    } else {
      L = geometry.xyz;
      distance = INFINITY;
      falloff = 1.0f;
    }
    const float n_dot_l = dot(N, L);
    if (beta > 0.0f && n_dot_l < 0.0f) {
      const float S = vol_shadow(g VC_IMG, pos, L, distance);
      if (S > 0.0f) out += (S * falloff) * intensity * vol_transmitted_highlight(p, N, V, L, beta);
    }
    if (!(n_dot_l > 0.0f)) continue;
    const float S = vol_shadow(g VC_IMG, pos, L, distance);
    if (!(S > 0.0f)) continue;
    const float3 H = normalize(L + V);
    const float n_dot_h = dot(N, H);
    float spec;
    if (VC_IS_COOK_TORRANCE(p)) {
      /* ks F D G / (pi max(N.V, 1e-4)): Schlick F, Beckmann D, Cook-Torrance G */
      const float n_dot_v = dot(N, V), v_dot_h = dot(V, H);
      spec = 0.0f;
      if (n_dot_h > 0.0f && v_dot_h > 0.0f) {
        const float m2 = p->material.roughness * p->material.roughness;
        const float one_minus = 1.0f - v_dot_h;
        const float F = p->material.f0 + (1.0f - p->material.f0) * (one_minus * one_minus * one_minus * one_minus * one_minus);
        const float cos2 = n_dot_h * n_dot_h;
        const float D = vc_exp((cos2 - 1.0f) / (cos2 * m2)) / (m2 * cos2 * cos2);
        const float G = fmin(1.0f, 2.0f * n_dot_h * fmin(n_dot_v, n_dot_l) / v_dot_h);
        spec = p->material.ks * F * D * G / (M_PI_F * fmax(n_dot_v, 1e-4f));
      }
    } else {
      spec = p->material.ks * vol_specular_power(fmax(n_dot_h, 0.0f), p->material.shininess);
    }
    out += (S * falloff) * intensity * (p->material.kd * n_dot_l * c + spec);
  }
  return out;
}

/* -g / |g|, flipped to face V */
static float3 vol_facing_normal(float3 grad, float3 V) {
  const float3 N = -normalize(grad);
  return dot(N, V) < 0.0f ? -N : N;
}

/* c' = (1 - w) c + w L_out(c), w = min(1, |g| / g_t); w = 0 leaves c (no normal formed) */
static float3 vol_shade(const vc_grid* g VC_IMG_PARAM, float3 c, float3 q, float3 pos, float3 V) {
  /* Where every voxel the gradient stencil can read holds one value, the gradient is exactly
   * 0 (trilinear blends of equal values are exact), so w = 0: skip the 48 voxel reads. The
   * host marks such blocks; this changes no pixel. */
  const int3 b = convert_int3(clamp(q, (float3)(0.0f), g->q_max)) >> VC_BLOCK_SHIFT;
  if (g->uniform_blocks[b.x + g->blocks_x * (b.y + g->blocks_y * b.z)]) return c;
  const float3 grad = vol_gradient(g VC_IMG, q);
  const float w = fmin(1.0f, length(grad) / g->p->shade.gradient_threshold);
  if (!(w > 0.0f)) return c;
  return mix(c, vol_local_illumination(g VC_IMG, c, pos, vol_facing_normal(grad, V), V, 0.0f), w);
}

/* ---- Isosurfaces (model section 9) ---- */

/* First crossing of iso_value on [t_start, min(box exit, t_max)], sampled every step, then
 * bisected iso_refinements times and linearly interpolated in the final bracket */
static int vol_find_iso_interval(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t0, float t1, float* t_hit,
                                 uint* samples);

static int vol_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max, float* t_hit, uint* samples) {
  float t0, t1, t2 = 0.0f, t3 = 0.0f;
  if (!vol_intersect_box_from(o, d, g->box_lo, g->box_hi, t_start, &t0, &t1)) return 0;
  t1 = fmin(t1, t_max);
  if (!(t1 > t0)) return 0;
  /* Clipped (model 3): the kept intervals in t order, each searched from its entry */
  const int pieces = VC_HAS_CLIP(g->p) ? vol_clip(g->p, o, d, &t0, &t1, &t2, &t3) : 1;
  if (pieces > 0 && vol_find_iso_interval(g VC_IMG, o, d, t0, t1, t_hit, samples)) return 1;
  if (pieces > 1) return vol_find_iso_interval(g VC_IMG, o, d, t2, t3, t_hit, samples);
  return 0;
}

/* The first crossing on one interval [t0, t1] of the ray */
static int vol_find_iso_interval(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t0, float t1, float* t_hit,
                                 uint* samples) {
  const float iso = g->p->march.iso_value, step = g->p->march.step;
  const float3 q0 = vol_voxel_coord(g, o), dq = d * g->inv_spacing;
  float t_prev = t0, f_prev = vol_sample(g VC_IMG, q0 + t0 * dq);
  const ulong n = (ulong)ceil((t1 - t0) / step);
  uint count = 1;
  int found = 0;
  ulong j_check = 1;  /* skipping: the next sample whose block is looked up */
  const float3 inv_dq = 1.0f / dq;
  const float inv_step = 1.0f / step, margin = vol_skip_margin(g);
  for (ulong j = 1; j <= n; ++j) {
    const float t_j = fmin(t0 + (float)j * step, t1);
    const float f_j = vol_sample(g VC_IMG, q0 + t_j * dq);
    ++count;
    if ((f_j >= iso) != (f_prev >= iso)) {
      float a = t_prev, fa = f_prev, b = t_j, fb = f_j;
      for (int r = 0; r < g->p->march.iso_refinements; ++r) {
        const float mid = 0.5f * (a + b), fm = vol_sample(g VC_IMG, q0 + mid * dq);
        if ((fm >= iso) == (fa >= iso)) {
          a = mid;
          fa = fm;
        } else {
          b = mid;
          fb = fm;
        }
      }
      *t_hit = fa == fb ? a : clamp(a + (b - a) * (iso - fa) / (fb - fa), a, b);
      found = 1;
      break;
    }
    t_prev = t_j;
    f_prev = f_j;
    /* Skipping (model section 6): in a block whose values stay on one side of the iso value,
     * samples j + 1 .. last are on f_j's side: no crossing among them; the march resumes from
     * the last one, taken as the next bracket's start */
    if (VC_SKIP_IN_RAY(g->p) && j >= j_check && j < n) {
      int one_side;
      const ulong last = vol_block_span(g, q0, dq, inv_dq, q0 + t_j * dq, t0, 0.0f, inv_step, j, margin, &one_side);
      if (one_side && last > j) {
        j = min(last, n);
        t_prev = fmin(t0 + (float)j * step, t1);
        f_prev = vol_sample(g VC_IMG, q0 + t_prev * dq);
        ++count;
      }
      j_check = last + 1;
    }
  }
  if (samples) *samples += count;
  return found;
}

/* Whitted recursion without recursion: colour = sum over the ray tree of weight x local,
 * plus weight x background for rays that leave; children past max_depth contribute black
 * and are never pushed, so depth-first the stack holds at most max_depth + 1 rays */
typedef struct {
  float3 o, d;
  float weight, t_start;
  int depth;
} vc_ray;

static vc_ray vc_make_ray(float3 o, float3 d, float weight, float t_start, int depth) {
  vc_ray r;
  r.o = o;
  r.d = d;
  r.weight = weight;
  r.t_start = t_start;
  r.depth = depth;
  return r;
}

static float3 vol_trace_isosurface(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_min, float t_host,
                                   float* depth_out, uint* samples) {
  vc_params p = g->p;
  vc_ray stack[VC_MAX_DEPTH_LIMIT + 1];
  int top = 0;
  stack[top++] = vc_make_ray(origin, dir, 1.0f, t_min, 0);
  float3 colour = (float3)(0.0f);
  const float3 c = vol_classify_points(g, p->march.iso_value).xyz;
  while (top > 0) {
    const vc_ray r = stack[--top];
    float t;
    /* The primary ray ends at the host's surface (model 10); the Whitted rays do not see it */
    if (!vol_find_iso(g VC_IMG, r.o, r.d, r.t_start, r.depth == 0 ? t_host : INFINITY, &t, r.depth == 0 ? samples : 0)) {
      if (r.depth > 0) colour += r.weight * g->background;
      continue;
    }
    if (r.depth == 0) *depth_out = t;
    const float3 pos = r.o + t * r.d, V = -r.d;
    const float3 grad = vol_gradient(g VC_IMG, vol_voxel_coord(g, pos));
    const float3 N = length(grad) > 0.0f ? vol_facing_normal(grad, V) : V;
    /* The transmitted highlight's beta = eta behind / eta of the incoming ray's region */
    const float beta = p->material.transmitted_highlight ? (dot(grad, r.d) > 0.0f ? p->material.ior : 1.0f / p->material.ior)
                                                        : 0.0f;
    colour += r.weight * vol_local_illumination(g VC_IMG, c, pos, N, V, beta);
    if (r.depth + 1 > p->march.max_depth) continue;
    if (VC_HAS_REFLECT(p) && p->material.ks > 0.0f)
      stack[top++] = vc_make_ray(pos, r.d - 2.0f * dot(r.d, N) * N, r.weight * p->material.ks, p->march.epsilon, r.depth + 1);
    if (VC_HAS_REFRACT(p) && p->material.kt > 0.0f) {
      /* Snell: eta = 1 / ior entering f > iso (the field grows along the ray), ior leaving */
      const float eta = dot(grad, r.d) > 0.0f ? 1.0f / p->material.ior : p->material.ior;
      const float c1 = -dot(r.d, N);
      const float k = 1.0f - eta * eta * (1.0f - c1 * c1);
      if (k >= 0.0f)
        stack[top++] = vc_make_ray(pos, normalize(eta * r.d + (eta * c1 - vc_sqrt(k)) * N), r.weight * p->material.kt, p->march.epsilon,
                                   r.depth + 1);
    }
  }
  return colour;
}

/* Premultiplied colour and opacity of the segment of length d at voxel coordinate q (world
 * position pos): classified, opacity-corrected and shaded. Labels and tabulated control
 * points take a full step's opacity (and, unshaded, its premultiplied colour) straight from
 * the host's table: no search over the points, no expm1/log1p. */
static float4 vol_segment_rgba(const vc_grid* g VC_IMG_PARAM, float3 q, float3 pos, float3 V, float d, int full_step) {
  if (VC_PRECLASSIFIED_OF(g->p)) {
    float3 f;
    const float8 u = vol_pre_voxels(g, q, &f);
    if (VC_IS_LABELS(g->p) && full_step && vol_pre_uniform(u)) {
      /* One label in the whole cell: its full step from the host's table, as post does */
      const int row = vol_label_index(g, u.s0);
      const float4 full = g->tf_full_step[row];
      if (!(full.w > 0.0f)) return (float4)(0.0f);
      if (!VC_HAS_SHADING(g->p)) return full;
      return (float4)(vol_shade(g VC_IMG, g->tf_colors[row].xyz, q, pos, V) * full.w, full.w);
    }
    float4 rgba = vol_pre_blend(g, u, f);
    if (!(rgba.w > 0.0f)) return (float4)(0.0f);
    rgba.w = vol_segment_alpha(rgba.w, d * g->inv_unit);
    if (VC_HAS_SHADING(g->p)) rgba.xyz = vol_shade(g VC_IMG, rgba.xyz, q, pos, V);
    return (float4)(rgba.xyz * rgba.w, rgba.w);
  }
  if (VC_IS_LABELS(g->p) && full_step) {
    const int row = vol_label_row_on_chord(g, q);
    const float4 full = g->tf_full_step[row];
    if (!VC_HAS_SHADING(g->p)) return full;
    /* Shaded: the table's full-step opacity, the straight colour shaded */
    if (!(full.w > 0.0f)) return (float4)(0.0f);
    return (float4)(vol_shade(g VC_IMG, g->tf_colors[row].xyz, q, pos, V) * full.w, full.w);
  }
  if (VC_IS_TABLE(g->p) && full_step) {
    const float4 full = vol_classify_table(g, vol_table_base(g, q), vol_sample(g VC_IMG, q));
    if (!(full.w > 0.0f)) return (float4)(0.0f);
    if (!VC_HAS_SHADING(g->p)) return full;
    /* Shaded: the straight colour is the premultiplied one over the opacity */
    return (float4)(vol_shade(g VC_IMG, full.xyz / full.w, q, pos, V) * full.w, full.w);
  }
  float4 rgba = VC_IS_BOXES(g->p) || VC_IS_BY_LABEL(g->p) ? vol_classify_at(g VC_IMG, q) : vol_classify(g, vol_sample(g VC_IMG, q));
  if (!(rgba.w > 0.0f)) return (float4)(0.0f);
  rgba.w = vol_segment_alpha(rgba.w, d * g->inv_unit);
  if (VC_HAS_SHADING(g->p)) rgba.xyz = vol_shade(g VC_IMG, rgba.xyz, q, pos, V);
  return (float4)(rgba.xyz * rgba.w, rgba.w);
}

/* Empty-space skipping (model section 6): the block of the sample at q, whether the host
 * found it transparent for this transfer function (every value a sample there can take has
 * opacity 0; the flag of the ray's octant of directions is the side R of the block's forward
 * cube, the blocks ahead of it along the ray's signs, that are transparent too; a
 * non-transparent block's flag VC_SKIP_RUN_BASE + R - 1 its forward cube that is not), and
 * the index of the last sample k' >= k that surely lies in that forward cube, which the ray
 * leaves through a far face: its position t_in + (k' + j) step is before the ray's exit from that box shrunk
 * by `margin`, larger than the rounding of q (whose operands are up to the longest axis in
 * size). Samples k .. k' of a transparent cube contribute exactly nothing, so skipping them
 * changes no bit of the image; in any other block they are all taken without looking at
 * the flags again. */
static ulong vol_block_span(const vc_grid* g, float3 q0, float3 dq, float3 inv_dq, float3 q, float t_in, float j,
                            float inv_step, ulong k, float margin, int* empty) {
  const int shift = g->p->skip.shift;
  const int3 b = convert_int3(clamp(q, (float3)(0.0f), g->q_max)) >> shift;
  /* The flags of the ray's octant of directions: its forward cube from b */
  const uint octant = (uint)(dq.x < 0.0f) | ((uint)(dq.y < 0.0f) << 1) | ((uint)(dq.z < 0.0f) << 2);
  const int d = g->empty_blocks[octant * (uint)g->p->skip.octant_blocks +
                                (uint)(b.x + g->p->skip.blocks_x * (b.y + g->p->skip.blocks_y * b.z))];
  *empty = d > 0 && d < VC_SKIP_RUN_BASE;
  const float side = (float)(1 << shift), reach = (float)(*empty ? d - 1 : max(d - VC_SKIP_RUN_BASE, 0)) * side;
  const float3 lo = convert_float3(b) * side - reach, hi = convert_float3(b) * side + side + reach;
  const float3 bound = select(lo + margin, hi - margin, dq > 0.0f);
  const float3 t_axis = select((bound - q0) * inv_dq, (float3)(INFINITY), dq == 0.0f);
  const float t_exit = fmin(t_axis.x, fmin(t_axis.y, t_axis.z));
  const float last = floor((t_exit - t_in) * inv_step - j);
  return last > (float)k ? (ulong)last : k;
}

/* The product accumulation's step T(1 - alpha) (model section 6), compensated: T -= T alpha
 * with the part of each decrement that rounding dropped kept in e and taken with the next
 * one (Kahan), so the float product does not drift over many segments (T *= 1 - alpha rounds
 * 1 - alpha the same way at every segment of a homogeneous medium: 2.4e-4 off after 150,000).
 * |e| <= 2^-25, so alpha = 1 leaves T within 2^-25 of 0 (1 - T rounds to 1), and the march
 * stops there */
static float vol_transmit(float T, float alpha, float* e) {
  const float y = T * alpha + *e;
  const float t = T - y;
  *e = (t - T) + y;
  return t;
}

/* Front-to-back compositing of one segment's premultiplied RGBA (model section 6):
 * C += T c, then T -= T alpha compensated (vol_transmit), or with optical-depth accumulation
 * the Kahan-summed tau += -log(1 - alpha) and T = exp(-tau); `compensation` is the running
 * compensation of whichever is accumulated */
static void vol_composite(vc_params p, float4 rgba, float3* C, float* T, float* tau, float* compensation) {
  *C += *T * rgba.xyz;
  if (VC_IS_OPTICAL_DEPTH(p)) {
    const float y = -vc_log1p(-rgba.w) - *compensation;
    const float sum = *tau + y;
    *compensation = (sum - *tau) - y;
    *tau = sum;
    *T = vc_exp(-*tau);
  } else {
    *T = vol_transmit(*T, rgba.w, compensation);
  }
}

/* ---- Rays (model sections 2 and 4) ---- */

/* A perspective ray's unit direction and length: for a squared length in [FLT_MIN, inf) the
 * built-ins' own arithmetic (PoCL's normalize and length: e * (1 / sqrt(l2)) and sqrt(l2),
 * the squares summed x, y, then z, unfused), written out so the packet kernel can do it in
 * vector lanes and agree to the bit on every device; the built-ins otherwise */
static float3 vol_unit_length(float3 e, float* len) {
  const float xx = e.x * e.x;
  const float yy = e.y * e.y;
  const float zz = e.z * e.z;
  const float xy = xx + yy;
  const float l2 = xy + zz;
  if (l2 >= FLT_MIN && l2 < INFINITY) {
    *len = sqrt(l2);
    return e * (1.0f / *len);
  }
  *len = length(e);
  return normalize(e);
}

/* The camera ray through the centre of pixel (px, py) (row 0 is the top), anchored where it
 * crosses the plane through the box centre: origin A, parameter s = t - t_A, the eye at
 * s = -t_A */
static void vol_camera_ray(vc_params p, int px, int py, float3* origin, float3* dir, float* t_a) {
  const float sx = (2.0f * ((float)px + 0.5f) / (float)p->camera.width - 1.0f) * p->camera.aspect * p->camera.half_height;
  const float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p->camera.height) * p->camera.half_height;
  const float3 anchor = vload3(0, p->camera.anchor), u = vload3(0, p->camera.u), v = vload3(0, p->camera.v),
               w = vload3(0, p->camera.w);
  const float D = p->camera.anchor_distance;
  const float3 offset = sx * u + sy * v;
  if (VC_IS_PERSPECTIVE(p)) {
    *origin = anchor + D * offset;
    float len;
    *dir = vol_unit_length(offset - w, &len);
    *t_a = D * len;
  } else {
    *origin = anchor + offset;
    *dir = -w;
    *t_a = D;
  }
}

/* Where in its segment the pixel's samples sit: j = 1/2 midpoint, 0 left, or its jitter */
static float vol_sample_fraction(vc_params p, int px, int py) {
  const int quadrature = VC_QUADRATURE_OF(p);
  return quadrature == VC_QUADRATURE_MIDPOINT ? 0.5f
         : quadrature == VC_QUADRATURE_LEFT   ? 0.0f
                                              : vol_jitter((uint)px, (uint)py, (uint)p->camera.width, p->march.seed);
}

/* The buffers every ray reads, as the kernels receive them */
#if VC_IMAGE
#define VC_VOLUME_PARAM read_only image3d_t img
#define VC_VOLUME_DATA 0
#else
#define VC_VOLUME_PARAM __global const vc_voxel* volume
#define VC_VOLUME_DATA volume
#endif
#define VC_KERNEL_PARAMS                                                                                           \
  vc_params p, VC_VOLUME_PARAM, __global const float4 *preint, __global const uchar *empty_blocks,             \
      __global const float *tf_values, __global const float4 *tf_colors, __global const float4 *tf_full_step,  \
      __global const float *tf_log1m, __global const float4 *lights, __global const uchar *uniform_blocks,      \
      int blocks_x, int blocks_y, __global const half *gradients, __global const uchar *label_slots,            \
      __global const int *slot_points, __global float4 *image,                                                  \
      __global float *depth_image, __global uint *sample_counts, __global const float *host_depth,                 \
      __global const float4 *host_rgba, __global float8 *brick_state, int tile_x0, int tile_y0, int tile_w,  \
      int tile_h
#define VC_GRID_ARGS                                                                                        \
  p, VC_VOLUME_DATA, preint, empty_blocks, tf_values, tf_colors, tf_full_step, tf_log1m, lights, uniform_blocks, \
      blocks_x, blocks_y, gradients, label_slots, slot_points

/* Everything a ray needs, set up once per work-item */
static vc_grid vol_make_grid(vc_params p, __global const vc_voxel* data, __global const float4* preint,
                             __global const uchar* empty_blocks, __global const float* tf_values,
                             __global const float4* tf_colors, __global const float4* tf_full_step,
                             __global const float* tf_log1m, __global const float4* lights,
                             __global const uchar* uniform_blocks, int blocks_x, int blocks_y,
                             __global const half* gradients, __global const uchar* label_slots,
                             __global const int* slot_points) {
  vc_grid g;
  g.gradients = gradients;
  g.label_slots = label_slots;
  g.slot_points = slot_points;
  g.p = p;
  g.data = data;
  g.preint = preint;
  g.empty_blocks = empty_blocks;
  g.tf_values = tf_values;
  g.tf_colors = tf_colors;
  g.tf_full_step = tf_full_step;
  g.lights = lights;
  g.nx = (vc_index)p->grid.dims[0];
  g.nxy = (vc_index)(p->grid.dims[0] * p->grid.dims[1]);
  g.last_voxel = (vc_index)(p->grid.dims[0] * p->grid.dims[1] * p->grid.dims[2] - 1);
  g.q_max = (float3)((float)(p->grid.dims[0] - 1), (float)(p->grid.dims[1] - 1), (float)(p->grid.dims[2] - 1));
  g.cell_max = fmax(g.q_max - 1.0f, (float3)(0.0f));
  g.grid_origin = vload3(0, p->grid.origin);
  g.inv_spacing = 1.0f / vload3(0, p->grid.spacing);
  g.box_lo = vload3(0, p->grid.box_lo);
  g.box_hi = vload3(0, p->grid.box_hi);
  g.background = VC_HAS_BACKGROUND(p) ? vload3(0, p->march.background) : (float3)(0.0f);
  g.inv_unit = 1.0f / p->transfer.opacity_unit_distance;
  g.label_min = p->transfer.label_min;
  g.label_max = p->transfer.label_count - 1;
  g.uniform_blocks = uniform_blocks;
  g.tf_log1m = tf_log1m;
  g.log_shadow_stop = p->march.early_termination >= 1.0f ? -INFINITY : log1p(-p->march.early_termination);
  g.blocks_x = blocks_x;
  g.blocks_y = blocks_y;
  return g;
}

/* Skipping, first per ray (model section 6): only samples within the box of the
 * non-transparent blocks (widened by the rounding margin) can contribute. The full steps
 * k in [*k_begin, *k_end) of `full` are marched and the last segment only if *take_last. */
static void vol_skip_box(const vc_grid* g, float3 q0, float3 dq, float t_in, float t_out, float j, ulong full,
                         ulong* k_begin, ulong* k_end, int* take_last) {
  *k_begin = 0;
  *k_end = full;
  *take_last = 1;
  if (!VC_HAS_SKIP(g->p)) return;
  const float step = g->p->march.step, inv_step = 1.0f / step;
  float c0, c1;
  if (vol_intersect_box_from(q0, dq, vload3(0, g->p->skip.lo), vload3(0, g->p->skip.hi), t_in, &c0, &c1)) {
    const float first = floor((c0 - t_in) * inv_step - j), last = floor((c1 - t_in) * inv_step - j) + 1.0f;
    *k_begin = first > 0.0f ? min((ulong)first, full) : 0;
    *k_end = last > 0.0f ? min((ulong)last + 1, full) : 0;
    const float t_last = t_in + (float)full * step;
    const float t_mid_last = t_last + j * fmin(step, t_out - t_last);
    *take_last = t_mid_last >= c0 && t_mid_last <= c1;
  } else {
    *k_end = 0;
    *take_last = 0;
  }
}

/* The state of a composite ray: C, T, the optical depth (Kahan-summed), the depth, the count */
typedef struct {
  float3 C;
  float T, tau, compensation, depth;
  uint samples;
} vc_march;

static vc_march vol_march_start(void) {
  vc_march m;
  m.C = (float3)(0.0f);
  m.T = 1.0f;
  m.tau = 0.0f;
  m.compensation = 0.0f;
  m.depth = INFINITY;
  m.samples = 0;
  return m;
}

#if VC_BRICK
/* Bricks (model section 15): whether this brick owns the sample at voxel coordinate q of the
 * whole grid, in the half-open box [lo, hi) per axis (the bricks' boxes tile space) */
static int vol_brick_owns(vc_params p, float3 q) {
  return all((q >= vload3(0, p->brick.lo)) & (q < vload3(0, p->brick.hi)));
}
#endif

/* The last segment of a composite ray, shorter than a step or a whole one (model section 4);
 * q0 the origin's voxel coordinate (of the whole grid in a brick: the sample is taken only
 * where the brick owns it, and read at its own coordinates) */
static void vol_last_segment(const vc_grid* g VC_IMG_PARAM, float3 q0, float3 dq, float3 origin, float3 dir, float t_in,
                             float t_out, float j, ulong k, vc_march* m) {
  const float step = g->p->march.step;
  const float t_k = t_in + (float)k * step;
  const float d = fmin(step, t_out - t_k);
  if (!(d > 0.0f)) return;
  const float t_mid = t_k + j * d;
  float3 q = q0 + t_mid * dq;
#if VC_BRICK
  if (!vol_brick_owns(g->p, q)) return;
  q -= vload3(0, g->p->brick.offset);
#endif
  ++m->samples;
  /* A last segment of a whole step reads the tables as the others do */
  const float4 rgba = vol_segment_rgba(g VC_IMG, q, origin + t_mid * dir, -dir, d, d >= step);
  if (rgba.w > 0.0f) {
    m->C += m->T * rgba.xyz;
    if (VC_IS_OPTICAL_DEPTH(g->p)) m->T = vc_exp(-(m->tau + (-vc_log1p(-rgba.w) - m->compensation)));
    else m->T = vol_transmit(m->T, rgba.w, &m->compensation);
    if (!(m->depth < INFINITY) && m->T <= 0.5f) m->depth = t_mid;
  }
}

/* The transmittance at which a march stops (model 6): 1 - early_termination, but below 1
 * even when that rounds to 1 (early_termination under 6e-8), so a ray stops after the first
 * segment that lowers T rather than before any (both renderers, issue 19) */
static float vol_stop_transmittance(float early_termination) {
  return fmin(1.0f - early_termination, 0x1.fffffep-1f);
}

/* Pre-integrated segments (model 5(c)): segment k from its front value (the previous back)
 * to its back value at t_in + (k + 1) step, t_out for the last; the depth is its start */
static void vol_march_preintegrated(const vc_grid* g VC_IMG_PARAM, float3 q0, float3 dq, float t_in, float t_out,
                                    ulong segments, vc_march* m) {
  const float step = g->p->march.step, t_stop = vol_stop_transmittance(g->p->march.early_termination);
  float front = vol_sample(g VC_IMG, q0 + t_in * dq);
  ++m->samples;
  for (ulong k = 0; k < segments; ++k) {
    const float t_k = t_in + (float)k * step;
    const float d = fmin(step, t_out - t_k);
    if (!(d > 0.0f)) continue;
    const float t_b = k + 1 < segments ? t_in + (float)(k + 1) * step : t_out;
    const float back = vol_sample(g VC_IMG, q0 + t_b * dq);
    ++m->samples;
    const float4 rgba = vol_preintegrated(g, front, back, d / step);
    front = back;
    if (!(rgba.w > 0.0f)) continue;
    vol_composite(g->p, rgba, &m->C, &m->T, &m->tau, &m->compensation);
    if (!(m->depth < INFINITY) && m->T <= 0.5f) m->depth = t_k;
    if (m->T <= t_stop) break;
  }
}

/* A composite ray over its chord [t_in, t_out] (model sections 4 to 6): segments
 * [t_k, t_k + d_k], full steps then the last one, shorter; each sampled at t_k + j d_k */
static vc_march vol_composite_ray(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_in, float t_out,
                                  float j, vc_march m) {
  vc_params p = g->p;
  /* A clipped chord's later interval (model 3) continues the march, unless it stopped */
  if (m.T <= vol_stop_transmittance(p->march.early_termination)) return m;
  const float3 q0 = vol_voxel_coord(g, origin);
#if VC_BRICK
  /* In a brick q0 is of the whole grid; the brick's own coordinates are q - q_first */
  const float3 q_first = vload3(0, p->brick.offset);
  const float3 q0b = q0 - q_first;
#else
  const float3 q0b = q0;
#endif
  const float3 dq = dir * g->inv_spacing;
  const float step = p->march.step;
  const ulong segments = (ulong)ceil((t_out - t_in) / step);
  if (VC_IS_PREINTEGRATED(p)) {
    vol_march_preintegrated(g VC_IMG, q0b, dq, t_in, t_out, segments, &m);
    return m;
  }
  const ulong full = segments > 0 ? segments - 1 : 0;
  const float3 V = -dir;
  const float t_stop = vol_stop_transmittance(p->march.early_termination);  /* stop once T <= 1 - early_termination */
  float watch = m.depth < INFINITY ? t_stop : fmax(0.5f, t_stop);
  ulong k, k_end;
  int take_last;
  vol_skip_box(g, q0b, dq, t_in, t_out, j, full, &k, &k_end, &take_last);
  ulong k_check = 0;  /* skipping along the ray: the next sample whose block is looked up */
  const float3 inv_dq = 1.0f / dq;
  const float inv_step = 1.0f / step;
  const float skip_margin = vol_skip_margin(g);
#if VC_BRICK
  /* Only the full steps near the brick's owned box (a step's margin each side): the others
   * belong to other bricks; each sample is then tested */
  float b0, b1;
  if (vol_intersect_box_from(q0, dq, vload3(0, p->brick.lo), vload3(0, p->brick.hi), t_in, &b0, &b1)) {
    const float first = floor((b0 - t_in) * inv_step - j) - 1.0f, last = floor((b1 - t_in) * inv_step - j) + 2.0f;
    if (first > 0.0f) k = max(k, min((ulong)first, full));
    k_end = last > 0.0f ? min(k_end, (ulong)last) : 0;
  } else {
    k_end = 0;
    take_last = 0;
  }
#endif
  for (; k < k_end; ++k) {
    const float t_mid = t_in + ((float)k + j) * step;
#if VC_BRICK
    const float3 q_whole = q0 + t_mid * dq;
    if (!vol_brick_owns(p, q_whole)) continue;
    const float3 q = q_whole - q_first;
#else
    const float3 q = q0 + t_mid * dq;
#endif
    if (VC_SKIP_IN_RAY(p) && k >= k_check) {
      int empty;
      const ulong last = vol_block_span(g, q0b, dq, inv_dq, q, t_in, j, inv_step, k, skip_margin, &empty);
      if (empty) {
        /* The loop's ++k moves past `last` (at most to k_end); the last segment is not skipped here */
        k = min(last, k_end - 1);
        continue;
      }
      k_check = last + 1;
    }
    ++m.samples;
    const float4 rgba = vol_segment_rgba(g VC_IMG, q, origin + t_mid * dir, V, step, 1);
    if (rgba.w > 0.0f) {
      vol_composite(p, rgba, &m.C, &m.T, &m.tau, &m.compensation);
      /* One comparison per sample watches for both the depth (1 - T >= 0.5, exact as
       * T <= 0.5) and early termination (T <= 1 - et); T only falls, so each fires once */
      if (m.T <= watch) {
        if (!(m.depth < INFINITY) && m.T <= 0.5f) m.depth = t_mid;
        if (m.T <= t_stop) break;
        watch = m.depth < INFINITY ? t_stop : fmax(0.5f, t_stop);
      }
    }
  }
  /* The last segment, unless the march stopped early (or it lies outside the skipping box) */
  if (k == k_end && k_end == full && take_last && segments > 0)
    vol_last_segment(g VC_IMG, q0, dq, origin, dir, t_in, t_out, j, k, &m);
  return m;
}

/* mip / minip over the chord ends and the midpoints; average by the midpoint rule (model 9) */
static float vol_project_interval(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_in, float t_out,
                                  float* depth, uint* samples) {
  const int mode = VC_MODE_OF(g->p);
  const float3 q0 = vol_voxel_coord(g, origin);
  const float3 dq = dir * g->inv_spacing;
  const float step = g->p->march.step;
  const ulong segments = (ulong)ceil((t_out - t_in) / step);
  const int is_mip = mode == VC_MODE_MIP;
  float best = 0.0f, sum = 0.0f;
  if (mode != VC_MODE_AVERAGE) {
    best = vol_sample(g VC_IMG, q0 + t_in * dq);
    *depth = t_in;
  }
  for (ulong k = 0; k < segments; ++k) {
    const float t_k = t_in + (float)k * step;
    const float d = fmin(step, t_out - t_k);
    if (!(d > 0.0f)) continue;
    const float t_mid = t_k + 0.5f * d;
    const float x = vol_sample(g VC_IMG, q0 + t_mid * dq);
    ++*samples;
    if (mode == VC_MODE_AVERAGE) {
      sum += x * d;
    } else if (is_mip ? x > best : x < best) {
      best = x;
      *depth = t_mid;
    }
  }
  if (mode == VC_MODE_AVERAGE) {
    best = sum / (t_out - t_in);
    *depth = 0.5f * (t_in + t_out);
  } else {
    const float x = vol_sample(g VC_IMG, q0 + t_out * dq);
    if (is_mip ? x > best : x < best) {
      best = x;
      *depth = t_out;
    }
  }
  return best;
}

/* The projection of the kept intervals (model 3): mip / minip the extreme of both (the first
 * on ties), average the length-weighted mean, its depth midway from the first entry to the
 * last exit; then classified */
static vc_march vol_projection_ray(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_in, float t_out,
                                   int pieces, float t2, float t3) {
  vc_march m = vol_march_start();
  float best = vol_project_interval(g VC_IMG, origin, dir, t_in, t_out, &m.depth, &m.samples);
  if (pieces > 1) {
    float depth;
    const float second = vol_project_interval(g VC_IMG, origin, dir, t2, t3, &depth, &m.samples);
    const int mode = VC_MODE_OF(g->p);
    if (mode == VC_MODE_AVERAGE) {
      const float l1 = t_out - t_in, l2 = t3 - t2;
      best = (best * l1 + second * l2) / (l1 + l2);
      m.depth = 0.5f * (t_in + t3);
    } else if (mode == VC_MODE_MIP ? second > best : second < best) {
      best = second;
      m.depth = depth;
    }
  }
  const float4 rgba = vol_classify(g, best);
  m.C = rgba.w * rgba.xyz;
  m.T = 1.0f - rgba.w;
  return m;
}

/* Premultiplied RGBA over the host's colour (model 10), a background composited under both;
 * the depth as t = s + t_A (infinity stays infinity), else the host's; the samples taken */
static void vol_write_pixel(const vc_grid* g, int px, int py, const vc_march* m, float t_a, __global float4* image,
                            __global float* depth_image, __global uint* sample_counts, __global const float* host_depth,
                            __global const float4* host_rgba) {
  const size_t pixel = (size_t)py * (size_t)g->p->camera.width + (size_t)px;
  float4 out = (float4)(m->C, 1.0f - m->T);
  float behind = m->T; /* what shows of the background: T, or T (1 - A_h) under a host colour */
  if (VC_HAS_HOST_COLOUR(g->p)) {
    const float4 h = host_rgba[pixel];
    behind = m->T * (1.0f - h.w);
    out = (float4)(m->C + m->T * h.xyz, 1.0f - behind);
  }
  if (VC_HAS_BACKGROUND(g->p)) out = (float4)(out.xyz + behind * g->background, 1.0f);
  float depth = m->depth + t_a;
  if (VC_HAS_HOST_DEPTH(g->p) && isinf(depth)) depth = host_depth[pixel];
  image[pixel] = out;
  depth_image[pixel] = depth;
  sample_counts[pixel] = m->samples;
}

/* One work-item per pixel of the tile at (tile_x0, tile_y0). */
__kernel void vc_raycast(VC_KERNEL_PARAMS) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;
  float3 origin, dir;
  float t_a;
  vol_camera_ray(p, px, py, &origin, &dir, &t_a);
  const vc_grid g = vol_make_grid(VC_GRID_ARGS);
  vc_march m = vol_march_start();
#if VC_BRICK
  /* A brick continues the march the bricks before it left (model 15; the host starts every
   * pixel's state as vol_march_start's) */
  __global float8* state = brick_state + ((size_t)py * (size_t)p->camera.width + (size_t)px);
  {
    const float8 s = *state;
    m.C = s.s012;
    m.T = s.s3;
    m.tau = s.s4;
    m.compensation = s.s5;
    m.depth = s.s6;
    m.samples = as_uint(s.s7);
  }
  /* The pass after the last brick writes every pixel from its state */
  if (p->brick.last) {
    vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
    return;
  }
#endif
  float t_in, t_out;
  const int mode = VC_MODE_OF(p);
  /* The host's surface ends the primary ray (model 10), in the ray's parameter */
  const float t_host =
      VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - t_a : INFINITY;
  if (mode == VC_MODE_ISOSURFACE) {
    m.C = vol_trace_isosurface(&g VC_IMG, origin, dir, -t_a, t_host, &m.depth, &m.samples);
    if (m.depth < INFINITY) m.T = 0.0f;
    else m.C = (float3)(0.0f);
  } else if (vol_intersect_box_from(origin, dir, g.box_lo, g.box_hi, -t_a, &t_in, &t_out)) {
    if (VC_HAS_HOST_DEPTH(p)) t_out = fmin(t_out, t_host);
    /* Clip planes and the crop box (model 3): up to two intervals of the chord */
    float t2 = 0.0f, t3 = 0.0f;
    int pieces = 0;
    if (t_out > t_in) pieces = VC_HAS_CLIP(p) ? vol_clip(p, origin, dir, &t_in, &t_out, &t2, &t3) : 1;
    if (mode == VC_MODE_COMPOSITE) {
      const float j = vol_sample_fraction(p, px, py);
      if (pieces > 0) m = vol_composite_ray(&g VC_IMG, origin, dir, t_in, t_out, j, m);
      if (pieces > 1) m = vol_composite_ray(&g VC_IMG, origin, dir, t2, t3, j, m);
    } else if (pieces > 0) {
      m = vol_projection_ray(&g VC_IMG, origin, dir, t_in, t_out, pieces, t2, t3);
    }
  }
#if VC_BRICK
  *state = (float8)(m.C, m.T, m.tau, m.compensation, m.depth, as_float(m.samples));
  return;
#endif
  vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
}

#if !VC_IMAGE  /* (built for buffers only: the host builds it with its own options) */
/* ---- Several volumes (model section 14): one ray over up to four boxes ----
 *
 * Each volume's voxels as float32 in one buffer; per volume v, vint[8 v ..]: nx, ny, nz, its
 * first voxel (low and high 32 bits), its first control point and their count, the first of
 * its 8^3 blocks' transparency flags in `empty`; vflt[16 v ..]: origin (3), 1 / spacing (3),
 * box lo (3), box hi (3), 1 / opacity unit, the gradient threshold, 0, 0, box-centred as every
 * position here. The union of the chords is cut at every box face; in each interval
 * the volumes whose chords cover it contribute to every sample: their optical depths add and
 * their colours mix by extinction, each volume's colour shaded by its own gradient. Composite,
 * post-classification, midpoint, no shadow rays. */
/* Volume v's value at voxel coordinate q (clamped to its grid), nearest or trilinear */
static float vol_volume_value(__global const float* voxels, __global const int* vi, float3 q_in, int nearest) {
  const float3 q_max = (float3)((float)(vi[0] - 1), (float)(vi[1] - 1), (float)(vi[2] - 1));
  const float3 q = clamp(q_in, (float3)(0.0f), q_max);
  const ulong nx = (ulong)vi[0], nxy = nx * (ulong)vi[1];
  __global const float* d = voxels + ((ulong)(uint)vi[3] | ((ulong)(uint)vi[4] << 32));
  if (nearest) {
    const float3 c = fmin(q + 0.5f, q_max);
    return d[(ulong)c.x + (ulong)c.y * nx + (ulong)c.z * nxy];
  }
  const float3 i0 = fmin(floor(q), fmax(q_max - 1.0f, (float3)(0.0f)));
  const float3 f = q - i0;
  const ulong i = (ulong)i0.x + (ulong)i0.y * nx + (ulong)i0.z * nxy;
  const ulong dx = q_max.x > 0.0f ? 1 : 0, dy = q_max.y > 0.0f ? nx : 0, dz = q_max.z > 0.0f ? nxy : 0;
  const float c00 = mix(d[i], d[i + dx], f.x), c10 = mix(d[i + dy], d[i + dy + dx], f.x);
  const float c01 = mix(d[i + dz], d[i + dz + dx], f.x), c11 = mix(d[i + dz + dy], d[i + dz + dy + dx], f.x);
  return mix(mix(c00, c10, f.y), mix(c01, c11, f.y), f.z);
}

/* Volume v's straight colour and opacity at the box-centred position pos, shaded (model 14) by
 * its own gradient, central differences of its trilinear field one voxel apart, faded by its
 * own threshold (model 7) */
static float4 vol_volume_sample(const vc_grid* g, __global const float* voxels, __global const int* vi,
                                __global const float* vf, __global const float* tf_values,
                                __global const float4* tf_colors, float3 pos, float3 V, int nearest) {
  const float3 q = (pos - vload3(0, vf)) * vload3(1, vf);
  float4 rgba = vol_classify_points_in(tf_values + vi[5], tf_colors + vi[5], vi[6], vol_volume_value(voxels, vi, q, nearest));
  if (!VC_HAS_SHADING(g->p) || !(rgba.w > 0.0f)) return rgba;
  const float3 grad = (float3)(vol_volume_value(voxels, vi, q + (float3)(1.0f, 0.0f, 0.0f), 0) -
                                   vol_volume_value(voxels, vi, q - (float3)(1.0f, 0.0f, 0.0f), 0),
                               vol_volume_value(voxels, vi, q + (float3)(0.0f, 1.0f, 0.0f), 0) -
                                   vol_volume_value(voxels, vi, q - (float3)(0.0f, 1.0f, 0.0f), 0),
                               vol_volume_value(voxels, vi, q + (float3)(0.0f, 0.0f, 1.0f), 0) -
                                   vol_volume_value(voxels, vi, q - (float3)(0.0f, 0.0f, 1.0f), 0)) *
                      0.5f * vload3(1, vf);
  const float w = fmin(1.0f, length(grad) / vf[13]);
  if (!(w > 0.0f)) return rgba;
  rgba.xyz = mix(rgba.xyz, vol_local_illumination(g VC_IMG, rgba.xyz, pos, vol_facing_normal(grad, V), V, 0.0f), w);
  return rgba;
}

/* Whether volume v's 8^3 block at pos is one the host found transparent (model 6: every sample
 * a segment can take there has opacity 0, so leaving it out changes nothing) */
static int vol_volume_empty(__global const int* vi, __global const float* vf, __global const uchar* empty, float3 pos) {
  const float3 q_max = (float3)((float)(vi[0] - 1), (float)(vi[1] - 1), (float)(vi[2] - 1));
  const int3 b = convert_int3(clamp((pos - vload3(0, vf)) * vload3(1, vf), (float3)(0.0f), q_max)) >> 3;
  const int bx = (vi[0] + 7) >> 3, by = (vi[1] + 7) >> 3;
  return empty[vi[7] + b.x + bx * (b.y + by * b.z)];
}

__kernel void vc_raycast_volumes(vc_params p, __global const float* voxels, __global const int* vint,
                                 __global const float* vflt, __global const float* tf_values,
                                 __global const float4* tf_colors, __global const float4* lights,
                                 __global const uchar* empty, int volume_count,
                                 __global float4* image,
                                 __global float* depth_image, __global uint* sample_counts,
                                 __global const float* host_depth, __global const float4* host_rgba, int tile_x0,
                                 int tile_y0, int tile_w, int tile_h) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;
  float3 origin, dir;
  float t_a;
  vol_camera_ray(p, px, py, &origin, &dir, &t_a);
  vc_grid g;
  g.p = p;
  g.lights = lights;
  g.background = VC_HAS_BACKGROUND(p) ? vload3(0, p->march.background) : (float3)(0.0f);
  vc_march m = vol_march_start();
  const float t_host =
      VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - t_a : INFINITY;
  /* Each volume's chord, and the cuts at their ends in order */
  float t_in[4], t_out[4], cuts[8];
  int n_cuts = 0, has = 0;
  for (int v = 0; v < volume_count; ++v) {
    float a, b;
    if (vol_intersect_box_from(origin, dir, vload3(2, vflt + 16 * v), vload3(3, vflt + 16 * v), -t_a, &a, &b)) {
      b = fmin(b, t_host);
      if (b > a) {
        t_in[v] = a, t_out[v] = b;
        has |= 1 << v;
        cuts[n_cuts++] = a;
        cuts[n_cuts++] = b;
      }
    }
  }
  for (int i = 1; i < n_cuts; ++i)
    for (int j = i; j > 0 && cuts[j - 1] > cuts[j]; --j) {
      const float t = cuts[j];
      cuts[j] = cuts[j - 1];
      cuts[j - 1] = t;
    }
  const float step = p->march.step, stop = vol_stop_transmittance(p->march.early_termination);
  const int nearest = p->grid.interpolation == VC_INTERPOLATION_NEAREST;
  int stopped = 0;
  for (int k = 0; k + 1 < n_cuts && !stopped; ++k) {
    const float c0 = cuts[k], c1 = cuts[k + 1];
    if (!(c1 > c0)) continue;
    int active = 0;
    for (int v = 0; v < volume_count; ++v)
      if (((has >> v) & 1) && t_in[v] <= c0 && t_out[v] >= c1) active |= 1 << v;
    if (!active) continue;
    const uint n = (uint)ceil((c1 - c0) / step);
    for (uint s = 0; s < n; ++s) {
      const float t_k = c0 + (float)s * step, d = fmin(step, c1 - t_k);
      if (!(d > 0.0f)) continue;
      const float t_mid = t_k + 0.5f * d;
      const float3 pos = origin + t_mid * dir;
      float extinction = 0.0f;
      float3 c = (float3)(0.0f), c_opaque = (float3)(0.0f);
      int opaque = 0;
      for (int v = 0; v < volume_count; ++v) {
        if (!((active >> v) & 1) || vol_volume_empty(vint + 8 * v, vflt + 16 * v, empty, pos)) continue;
        const float4 rgba = vol_volume_sample(&g, voxels, vint + 8 * v, vflt + 16 * v, tf_values, tf_colors, pos, -dir, nearest);
        if (rgba.w >= 1.0f) {
          ++opaque;
          c_opaque += rgba.xyz;
        } else if (rgba.w > 0.0f) {
          const float w = -vc_log1p(-rgba.w) * vflt[16 * v + 12];
          extinction += w;
          c += w * rgba.xyz;
        }
      }
      float4 seg = (float4)(0.0f);
      if (opaque > 0) seg = (float4)(c_opaque / (float)opaque, 1.0f);
      else if (extinction > 0.0f) {
        const float alpha = -vc_expm1(-extinction * d);
        seg = (float4)(c / extinction * alpha, alpha);
      }
      vol_composite(p, seg, &m.C, &m.T, &m.tau, &m.compensation);
      ++m.samples;
      if (isinf(m.depth) && 1.0f - m.T >= 0.5f) m.depth = t_mid;
      if (m.T <= stop) {
        stopped = 1;
        break;
      }
    }
  }
  vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
}
#endif

#if defined(VC_PACKETS) && VC_PACKETS
/* ---- Packets: 8 composite rays per work-item, marched in float8 lanes (CPU devices) ----
 *
 * The same model and the same arithmetic per lane as vol_composite_ray, for the composite
 * mode with post-classification from the host's tables (control points tabulated, model
 * 5(d), or labels), nearest or trilinear buffer sampling, product accumulation, 32-bit
 * voxel indices and short axes; skipping by the box and along each lane's ray.
 * The voxel, table and gradient reads are per lane (x86 hardware gathers measured slower);
 * the ray setup, the march, the block tests and shading without shadow rays are vector.
 * Shading with shadow rays or on-the-fly gradients, the last segment and the pixel's
 * output run per lane with the scalar functions. The host picks this kernel and runs it in
 * work-groups of 4x4 packets (docs/performance.md). */
#define VC_GATHER8(ptr, i)                                                                              \
  (float8)(vc_load(ptr, (i).s0), vc_load(ptr, (i).s1), vc_load(ptr, (i).s2), vc_load(ptr, (i).s3),      \
           vc_load(ptr, (i).s4), vc_load(ptr, (i).s5), vc_load(ptr, (i).s6), vc_load(ptr, (i).s7))

/* any() of a lane mask (lanes 0 or -1) as an OR tree in vector registers and one sign test:
 * PoCL expands any(int8) into a shuffle, an extract and a branch per lane pair */
static int vc_any8(int8 m) {
#if defined(__x86_64__) && defined(__AVX__)
  /* on x86 the sign bits in one move (vmovmskps), where the OR tree takes 7 instructions */
  return __builtin_ia32_movmskps256(as_float8(m)) != 0;
#else
  const int4 a = m.lo | m.hi;
  const int2 b = a.lo | a.hi;
  return (b.x | b.y) < 0;
#endif
}

/* x clamped to [0, hi] by compare and select: NaN goes to 0, and no NaN-propagating fmin or
 * fmax (PoCL expands those into compare, min and blend per call) */
static float8 vc_clamp8(float8 x, float hi) {
  x = select((float8)(0.0f), x, x > 0.0f);
  return select((float8)(hi), x, x < hi);
}

/* Voxels i and i + 1 of each lane, as two vectors: one two-voxel read per lane */
#if VC_DTYPE == VC_DTYPE_HALF
#define VC_PAIR(d, i) vload_half2(0, (d) + (i))
#define VC_PAIRS16 float16
#else
#define VC_PAIR(d, i) vload2(0, (d) + (i))
#define VC_PAIRS16 vc_voxel16
#endif
#if defined(__ENDIAN_LITTLE__) && (VC_DTYPE == VC_DTYPE_UINT16 || VC_DTYPE == VC_DTYPE_INT16)
/* 16-bit voxels: each lane's pair as one 32-bit word (little-endian: voxel i in the low
 * half), split by shifts; the even/odd shuffles of 16 shorts cost several times more */
#define VC_WORD(d, i) as_uint(vload2(0, (d) + (i)))
static void vol_gather_pairs8(__global const vc_voxel* d, uint8 i, float8* v0, float8* v1) {
  const uint8 w = (uint8)(VC_WORD(d, i.s0), VC_WORD(d, i.s1), VC_WORD(d, i.s2), VC_WORD(d, i.s3), VC_WORD(d, i.s4),
                          VC_WORD(d, i.s5), VC_WORD(d, i.s6), VC_WORD(d, i.s7));
#if VC_DTYPE == VC_DTYPE_UINT16
  *v0 = convert_float8(w & 0xFFFFu);
  *v1 = convert_float8(w >> 16);
#else
  *v0 = convert_float8(as_int8(w << 16) >> 16);
  *v1 = convert_float8(as_int8(w) >> 16);
#endif
}
#undef VC_WORD
#elif defined(__ENDIAN_LITTLE__) && VC_DTYPE == VC_DTYPE_UINT8
/* 8-bit voxels: each lane's pair as one 16-bit word, split likewise */
#define VC_WORD(d, i) as_ushort(vload2(0, (d) + (i)))
static void vol_gather_pairs8(__global const vc_voxel* d, uint8 i, float8* v0, float8* v1) {
  const uint8 w = convert_uint8((ushort8)(VC_WORD(d, i.s0), VC_WORD(d, i.s1), VC_WORD(d, i.s2), VC_WORD(d, i.s3),
                                          VC_WORD(d, i.s4), VC_WORD(d, i.s5), VC_WORD(d, i.s6), VC_WORD(d, i.s7)));
  *v0 = convert_float8(w & 0xFFu);
  *v1 = convert_float8(w >> 8);
}
#undef VC_WORD
#else
static void vol_gather_pairs8(__global const vc_voxel* d, uint8 i, float8* v0, float8* v1) {
  const VC_PAIRS16 pairs = (VC_PAIRS16)(VC_PAIR(d, i.s0), VC_PAIR(d, i.s1), VC_PAIR(d, i.s2), VC_PAIR(d, i.s3),
                                        VC_PAIR(d, i.s4), VC_PAIR(d, i.s5), VC_PAIR(d, i.s6), VC_PAIR(d, i.s7));
  *v0 = convert_float8(pairs.even);
  *v1 = convert_float8(pairs.odd);
}
#endif

/* vol_sample_trilinear, lane by lane */
static float8 vol_sample_trilinear8(const vc_grid* g, float8 qx, float8 qy, float8 qz) {
  /* vol_trilinear_cell: q clamped to [0, q_max] (so floor is the truncation), the cell below
   * the last voxel */
  qx = vc_clamp8(qx, g->q_max.x), qy = vc_clamp8(qy, g->q_max.y), qz = vc_clamp8(qz, g->q_max.z);
  /* (signed conversions, exact on [0, q_max]: the unsigned ones cost 5 instructions more a vector) */
  const int8 sx = min(convert_int8(qx), (int)g->cell_max.x), sy = min(convert_int8(qy), (int)g->cell_max.y),
             sz = min(convert_int8(qz), (int)g->cell_max.z);
  const float8 fx = qx - convert_float8(sx), fy = qy - convert_float8(sy), fz = qz - convert_float8(sz);
  const uint8 cx = as_uint8(sx), cy = as_uint8(sy), cz = as_uint8(sz);
  const uint nx = (uint)g->nx, nxy = (uint)g->nxy;
  /* Every axis has at least 2 voxels (a render refuses one), so the cell's far corner is
   * inside (c <= n - 2): x1 = x0 + 1, y1 = y0 + nx, z1 = z0 + nxy. Each lane reads the x
   * neighbours as one pair, at one index from 4 row pointers. */
  const uint8 i = cx + cy * nx + cz * nxy;
  __global const vc_voxel* d = g->data;
  float8 v000, v100, v010, v110, v001, v101, v011, v111;
  vol_gather_pairs8(d, i, &v000, &v100);
  vol_gather_pairs8(d + nx, i, &v010, &v110);
  vol_gather_pairs8(d + nxy, i, &v001, &v101);
  vol_gather_pairs8(d + nx + nxy, i, &v011, &v111);
  const float8 a = mix(mix(v000, v100, fx), mix(v010, v110, fx), fy);
  const float8 b = mix(mix(v001, v101, fx), mix(v011, v111, fx), fy);
  return mix(a, b, fz);
}

/* vol_sample_nearest, lane by lane */
static float8 vol_sample_nearest8(const vc_grid* g, float8 qx, float8 qy, float8 qz) {
  const float8 cx = vc_clamp8(vc_clamp8(qx, g->q_max.x) + 0.5f, g->q_max.x);
  const float8 cy = vc_clamp8(vc_clamp8(qy, g->q_max.y) + 0.5f, g->q_max.y);
  const float8 cz = vc_clamp8(vc_clamp8(qz, g->q_max.z) + 0.5f, g->q_max.z);
  return VC_GATHER8(g->data, as_uint8(convert_int8(cx)) + as_uint8(convert_int8(cy)) * (uint)g->nx +
                                 as_uint8(convert_int8(cz)) * (uint)g->nxy);
}

/* The nearest voxel's index of 8 samples on their chords, as vol_label_row_on_chord with short
 * axes: q + 0.5 > 0 there, the index bounded by the last voxel */
static uint8 vol_nearest_index8(const vc_grid* g, float8 qx, float8 qy, float8 qz) {
  return min(as_uint8(convert_int8(qx + 0.5f)) + as_uint8(convert_int8(qy + 0.5f)) * (uint)g->nx +
                 as_uint8(convert_int8(qz + 0.5f)) * (uint)g->nxy,
             (uint)g->last_voxel);
}

/* The label-table rows of 8 samples (vol_label_row_on_chord, lane by lane) */
static int8 vol_label_row8(const vc_grid* g, float8 qx, float8 qy, float8 qz) {
  return convert_int8(VC_GATHER8(g->data, vol_nearest_index8(g, qx, qy, qz))) - g->label_min;
}

/* By label (model 5(g)): the slots of the nearest voxels of 8 samples on their chords */
static int8 vol_label_slot8(const vc_grid* g, float8 qx, float8 qy, float8 qz) {
  const uint8 i = vol_nearest_index8(g, qx, qy, qz);
  __global const uchar* s = g->label_slots;
  return (int8)(s[i.s0], s[i.s1], s[i.s2], s[i.s3], s[i.s4], s[i.s5], s[i.s6], s[i.s7]);
}

/* An optimisation barrier on x86 with AVX: the register holds all of v, so LLVM does not
 * fold a transpose's shuffles into per-element builds (it split each 8-float load into
 * 64-bit pieces and built every output lane by lane); elsewhere nothing */
#if defined(__x86_64__) && defined(__AVX__)
#define VC_KEEP8(v) __asm__("" : "+x"(v))
#else
#define VC_KEEP8(v) ((void)0)
#endif

/* Rows i of a float4 table as 4 vectors of 8 lanes (r, g, b, a): lanes K and K + 4 share
 * one 8-float register, transposed by 8 shuffles, where inserting 32 scalars cost several
 * times more */
static void vol_rows8(__global const float4* t, int8 i, float8* r, float8* gg, float8* b, float8* a) {
  float8 m0 = (float8)(t[i.s0], t[i.s4]), m1 = (float8)(t[i.s1], t[i.s5]), m2 = (float8)(t[i.s2], t[i.s6]),
         m3 = (float8)(t[i.s3], t[i.s7]);
  VC_KEEP8(m0); VC_KEEP8(m1); VC_KEEP8(m2); VC_KEEP8(m3);
  float8 t0 = shuffle2(m0, m1, (uint8)(0, 8, 1, 9, 4, 12, 5, 13));    /* r0 r1 g0 g1 | r4 r5 g4 g5 */
  float8 t1 = shuffle2(m0, m1, (uint8)(2, 10, 3, 11, 6, 14, 7, 15));  /* b0 b1 a0 a1 | b4 b5 a4 a5 */
  float8 t2 = shuffle2(m2, m3, (uint8)(0, 8, 1, 9, 4, 12, 5, 13));
  float8 t3 = shuffle2(m2, m3, (uint8)(2, 10, 3, 11, 6, 14, 7, 15));
  VC_KEEP8(t0); VC_KEEP8(t1); VC_KEEP8(t2); VC_KEEP8(t3);
  const uint8 lo = (uint8)(0, 1, 8, 9, 4, 5, 12, 13), hi = (uint8)(2, 3, 10, 11, 6, 7, 14, 15);
  *r = shuffle2(t0, t2, lo), *gg = shuffle2(t0, t2, hi), *b = shuffle2(t1, t3, lo), *a = shuffle2(t1, t3, hi);
}

/* Rows i and i + 1 of a float4 table blended by f (vol_classify_table), as lanes: each lane
 * reads its two rows as one 8-float word, and an 8 x 8 transpose (24 shuffles) gives each
 * channel of both rows in 8 lanes */
static void vol_rows_blend8(__global const float4* t, int8 i, float8 f, float8* r, float8* gg, float8* b,
                            float8* a) {
  __global const float* base = (__global const float*)t;
  const uint8 o = as_uint8(i) * 4u;
  float8 a0 = vload8(0, base + o.s0), a1 = vload8(0, base + o.s1), a2 = vload8(0, base + o.s2),
         a3 = vload8(0, base + o.s3), a4 = vload8(0, base + o.s4), a5 = vload8(0, base + o.s5),
         a6 = vload8(0, base + o.s6), a7 = vload8(0, base + o.s7);
  VC_KEEP8(a0); VC_KEEP8(a1); VC_KEEP8(a2); VC_KEEP8(a3); VC_KEEP8(a4); VC_KEEP8(a5); VC_KEEP8(a6); VC_KEEP8(a7);
  const uint8 ul = (uint8)(0, 8, 1, 9, 4, 12, 5, 13), uh = (uint8)(2, 10, 3, 11, 6, 14, 7, 15);
  float8 t0 = shuffle2(a0, a1, ul), t1 = shuffle2(a0, a1, uh), t2 = shuffle2(a2, a3, ul),
         t3 = shuffle2(a2, a3, uh), t4 = shuffle2(a4, a5, ul), t5 = shuffle2(a4, a5, uh),
         t6 = shuffle2(a6, a7, ul), t7 = shuffle2(a6, a7, uh);
  VC_KEEP8(t0); VC_KEEP8(t1); VC_KEEP8(t2); VC_KEEP8(t3); VC_KEEP8(t4); VC_KEEP8(t5); VC_KEEP8(t6); VC_KEEP8(t7);
  const uint8 sl = (uint8)(0, 1, 8, 9, 4, 5, 12, 13), sh = (uint8)(2, 3, 10, 11, 6, 7, 14, 15);
  /* u0: channel 0 of lanes 0-3 | channel 4 of lanes 0-3, and so on */
  float8 u0 = shuffle2(t0, t2, sl), u1 = shuffle2(t0, t2, sh), u2 = shuffle2(t1, t3, sl),
         u3 = shuffle2(t1, t3, sh), u4 = shuffle2(t4, t6, sl), u5 = shuffle2(t4, t6, sh),
         u6 = shuffle2(t5, t7, sl), u7 = shuffle2(t5, t7, sh);
  VC_KEEP8(u0); VC_KEEP8(u1); VC_KEEP8(u2); VC_KEEP8(u3); VC_KEEP8(u4); VC_KEEP8(u5); VC_KEEP8(u6); VC_KEEP8(u7);
  const uint8 pl = (uint8)(0, 1, 2, 3, 8, 9, 10, 11), ph = (uint8)(4, 5, 6, 7, 12, 13, 14, 15);
  *r = mix(shuffle2(u0, u4, pl), shuffle2(u0, u4, ph), f);
  *gg = mix(shuffle2(u1, u5, pl), shuffle2(u1, u5, ph), f);
  *b = mix(shuffle2(u2, u6, pl), shuffle2(u2, u6, ph), f);
  *a = mix(shuffle2(u3, u7, pl), shuffle2(u3, u7, ph), f);
}

/* The full-step premultiplied RGBA of 8 samples (vol_segment_rgba's table paths, unshaded);
 * labels also give their rows (for the shaded colour) */
static void vol_full_step8(const vc_grid* g, int8 active, float8 qx, float8 qy, float8 qz, float8* r, float8* gg,
                           float8* b, float8* a, int8* rows) {
  if (VC_IS_LABELS(g->p)) {
    *rows = vol_label_row8(g, qx, qy, qz);
    vol_rows8(g->tf_full_step, *rows, r, gg, b, a);
    return;
  }
  const float8 x = VC_IS_TRILINEAR(g->p) ? vol_sample_trilinear8(g, qx, qy, qz) : vol_sample_nearest8(g, qx, qy, qz);
  /* vol_table_coordinate: clamp to [0, N - 1] with NaN to 0, the cell, the fraction */
  const int n = g->p->table.size;
  const float top = (float)(n - 1);
  float8 q = (x - g->p->table.lo) * g->p->table.scale;
  q = select((float8)(0.0f), q, q > 0.0f);
  q = select((float8)(top), q, q < top);
  const int8 cell = min(convert_int8(q), n - 2);
  /* By label: each lane's node in its slot's table (every table on one node grid) */
  const int8 i = VC_IS_BY_LABEL(g->p) ? cell + vol_label_slot8(g, qx, qy, qz) * n : cell;
  *rows = i;
  /* Lanes at the table's transparent ends are alpha 0 exactly: when every active lane is, no
   * row is read (most steps inside the non-transparent blocks of a scan, docs/performance.md) */
  if (!vc_any8(active & (q >= g->p->table.visible_lo) & (q < g->p->table.visible_hi))) {
    *r = *gg = *b = *a = (float8)(0.0f);
    return;
  }
  vol_rows_blend8(g->tf_full_step, i, q - convert_float8(cell), r, gg, b, a);
  *a = fmin(*a, 1.0f);
}

/* vol_shade for 8 lanes at once (no shadow rays; precomputed gradients): c' = (1 - w) c + w
 * L_out(c) with the gradient, fade, normal and local illumination of model 7 in vector
 * arithmetic; lanes in uniform blocks, with w = 0 or not in `take` keep c. The gradient
 * fetch is per lane. */
static void vol_shade8(const vc_grid* g, int8 take, float8 qx, float8 qy, float8 qz, float8 px, float8 py, float8 pz,
                       float8 vx, float8 vy, float8 vz, float8* cr, float8* cg, float8* cb) {
  vc_params p = g->p;
  /* vol_gradient_precomputed's cell (as vol_sample_trilinear8) and vol_shade's uniform-block
   * flag in vector lanes; the eight half4 differences are read and blended lane by lane */
  const float8 cqx = vc_clamp8(qx, g->q_max.x), cqy = vc_clamp8(qy, g->q_max.y), cqz = vc_clamp8(qz, g->q_max.z);
  const int8 sx = convert_int8(cqx), sy = convert_int8(cqy), sz = convert_int8(cqz);
  const uint8 tx = as_uint8(sx), ty = as_uint8(sy), tz = as_uint8(sz);
  const uint8 block = (tx >> VC_BLOCK_SHIFT) + (uint)g->blocks_x * ((ty >> VC_BLOCK_SHIFT) +
                                                                     (uint)g->blocks_y * (tz >> VC_BLOCK_SHIFT));
  const int8 scx = min(sx, (int)g->cell_max.x), scy = min(sy, (int)g->cell_max.y), scz = min(sz, (int)g->cell_max.z);
  const uint8 cx = as_uint8(scx), cy = as_uint8(scy), cz = as_uint8(scz);
  /* The cell's far corner is inside (c <= n - 2, as in vol_sample_trilinear8): its corners
   * are the cell index plus 0, 1, nx, nxy and their sums */
  const uint row = (uint)g->nx, slice = (uint)g->nxy;
  float fxs[VC_LANES], fys[VC_LANES], fzs[VC_LANES], gxs[VC_LANES], gys[VC_LANES], gzs[VC_LANES];
  uint cell[VC_LANES], bs[VC_LANES];
  vstore8(cqx - convert_float8(scx), 0, fxs), vstore8(cqy - convert_float8(scy), 0, fys);
  vstore8(cqz - convert_float8(scz), 0, fzs), vstore8(block, 0, bs);
  vstore8(cx + cy * row + cz * slice, 0, cell);
  const uint corner[8] = {0, 1, row, row + 1, slice, slice + 1, slice + row, slice + row + 1};
  /* Only the lanes taking a sample read, two at a time (one in each half of a float8, the
   * same arithmetic per component as one lane's float4): their indices are packed first
   * without a branch per lane (which lanes take one is data-dependent, and mispredicted
   * branches cost more than the reads); an odd count reads its last lane twice. Every other
   * lane's gradient is 0 and unused (`use` below). */
  __global const half* d = g->gradients;
  int uniform[VC_LANES];
  vstore8((float8)(0.0f), 0, gxs), vstore8((float8)(0.0f), 0, gys), vstore8((float8)(0.0f), 0, gzs);
  vstore8((int8)(0), 0, uniform);
  /* The taking lanes as bits, lowest first */
  const int8 bits = take & (int8)(1, 2, 4, 8, 16, 32, 64, 128);
  const int4 b4 = bits.lo | bits.hi;
  const int2 b2 = b4.lo | b4.hi;
  uint mask = (uint)(b2.x | b2.y);
#define VC_GRAD_PAIR(c) (float8)(vload_half4(cell[l0] + corner[c], d), vload_half4(cell[l1] + corner[c], d))
  /* gradient_unscale is a power of two, so grad * (unscale * inv_spacing) is
   * vol_gradient_precomputed's (grad * unscale) * inv_spacing to the bit */
  const float3 unscale = p->shade.gradient_unscale * g->inv_spacing;
  while (mask != 0u) {
    const int l0 = 31 - (int)clz(mask & (0u - mask));
    mask &= mask - 1u;
    const int l1 = mask != 0u ? 31 - (int)clz(mask & (0u - mask)) : l0;
    mask &= mask - 1u;
    const float8 v000 = VC_GRAD_PAIR(0), v100 = VC_GRAD_PAIR(1), v010 = VC_GRAD_PAIR(2), v110 = VC_GRAD_PAIR(3);
    const float8 v001 = VC_GRAD_PAIR(4), v101 = VC_GRAD_PAIR(5), v011 = VC_GRAD_PAIR(6), v111 = VC_GRAD_PAIR(7);
    const float8 fx = (float8)((float4)(fxs[l0]), (float4)(fxs[l1]));
    const float8 fy = (float8)((float4)(fys[l0]), (float4)(fys[l1]));
    const float8 fz = (float8)((float4)(fzs[l0]), (float4)(fzs[l1]));
    const float8 a = mix(mix(v000, v100, fx), mix(v010, v110, fx), fy);
    const float8 b = mix(mix(v001, v101, fx), mix(v011, v111, fx), fy);
    const float8 grad = mix(a, b, fz);
    const float3 g0 = grad.s012 * unscale, g1 = grad.s456 * unscale;
    gxs[l0] = g0.x, gys[l0] = g0.y, gzs[l0] = g0.z;
    gxs[l1] = g1.x, gys[l1] = g1.y, gzs[l1] = g1.z;
    uniform[l0] = g->uniform_blocks[bs[l0]];
    uniform[l1] = g->uniform_blocks[bs[l1]];
  }
#undef VC_GRAD_PAIR
  /* Lanes not taken, or in a uniform block (vol_shade: gradient 0 exactly), get 0 */
  const int8 use = take & (vload8(0, uniform) == 0);
  const float8 gx = select((float8)(0.0f), vload8(0, gxs), use), gy = select((float8)(0.0f), vload8(0, gys), use),
               gz = select((float8)(0.0f), vload8(0, gzs), use);
  const float8 len = sqrt(gx * gx + gy * gy + gz * gz);
  const float8 w = fmin(1.0f, len / p->shade.gradient_threshold);
  const int8 lit = take & (w > 0.0f);
  if (!vc_any8(lit)) return;
  /* N = -g / |g|, flipped to face V */
  const float8 inv = select((float8)(0.0f), 1.0f / len, lit);
  float8 nx = -gx * inv, ny = -gy * inv, nz = -gz * inv;
  const float8 flip = select((float8)(1.0f), (float8)(-1.0f), nx * vx + ny * vy + nz * vz < 0.0f);
  nx *= flip, ny *= flip, nz *= flip;
  const float3 ambient = p->material.ka * vload3(0, p->shade.ambient);
  float8 outr = ambient.x * *cr, outg = ambient.y * *cg, outb = ambient.z * *cb;
  for (int i = 0; i < p->shade.light_count; ++i) {
    const float4 geometry = g->lights[2 * i];
    const float3 intensity = g->lights[2 * i + 1].xyz;
    float8 lx, ly, lz, falloff;
    if (geometry.w == (float)VC_LIGHT_POINT) {
      const float8 tx = geometry.x - px, ty = geometry.y - py, tz = geometry.z - pz;
      const float8 d2 = tx * tx + ty * ty + tz * tz, distance = sqrt(d2);
      lx = tx / distance, ly = ty / distance, lz = tz / distance;
      falloff = 1.0f / (distance * distance);
    } else {
      lx = (float8)(geometry.x), ly = (float8)(geometry.y), lz = (float8)(geometry.z);
      falloff = (float8)(1.0f);
    }
    const float8 n_dot_l = nx * lx + ny * ly + nz * lz;
    const int8 on = lit & (n_dot_l > 0.0f);
    if (!vc_any8(on)) continue;
    float8 hx = lx + vx, hy = ly + vy, hz = lz + vz;
    const float8 h_inv = rsqrt(hx * hx + hy * hy + hz * hz);
    hx *= h_inv, hy *= h_inv, hz *= h_inv;
    const float8 n_dot_h = nx * hx + ny * hy + nz * hz;
    float8 spec;
    if (VC_IS_COOK_TORRANCE(p)) {
      const float8 n_dot_v = nx * vx + ny * vy + nz * vz, v_dot_h = vx * hx + vy * hy + vz * hz;
      const float m2 = p->material.roughness * p->material.roughness;
      const float8 one_minus = 1.0f - v_dot_h;
      const float8 F = p->material.f0 + (1.0f - p->material.f0) * (one_minus * one_minus * one_minus * one_minus * one_minus);
      const float8 cos2 = n_dot_h * n_dot_h;
      const float8 D = vc_exp((cos2 - 1.0f) / (cos2 * m2)) / (m2 * cos2 * cos2);
      const float8 G = fmin(1.0f, 2.0f * n_dot_h * fmin(n_dot_v, n_dot_l) / v_dot_h);
      spec = select((float8)(0.0f), p->material.ks * F * D * G / (M_PI_F * fmax(n_dot_v, 1e-4f)),
                    (n_dot_h > 0.0f) & (v_dot_h > 0.0f));
    } else {
      spec = p->material.ks * vol_specular_power8(fmax(n_dot_h, 0.0f), p->material.shininess);
    }
    const float8 kd_nl = p->material.kd * n_dot_l;
    outr = select(outr, outr + falloff * intensity.x * (kd_nl * *cr + spec), on);
    outg = select(outg, outg + falloff * intensity.y * (kd_nl * *cg + spec), on);
    outb = select(outb, outb + falloff * intensity.z * (kd_nl * *cb + spec), on);
  }
  *cr = select(*cr, mix(*cr, outr, w), lit);
  *cg = select(*cg, mix(*cg, outg, w), lit);
  *cb = select(*cb, mix(*cb, outb, w), lit);
}

/* vol_block_span for 8 lanes: each lane's sample at q (its ray q0 + t dq), its block's flag
 * in its octant's set (octant_base: the octant's offset; a gather of the flags), and the
 * last sample in the forward cube */
static int8 vol_block_span8(const vc_grid* g, float8 q0x, float8 q0y, float8 q0z, float8 dqx, float8 dqy, float8 dqz,
                            float8 qx, float8 qy, float8 qz, float8 t_in, float8 j, int8 k, float margin,
                            uint8 octant_base, int8* empty) {
  const int shift = g->p->skip.shift;
  const int8 bx = convert_int8(vc_clamp8(qx, g->q_max.x)) >> shift;
  const int8 by = convert_int8(vc_clamp8(qy, g->q_max.y)) >> shift;
  const int8 bz = convert_int8(vc_clamp8(qz, g->q_max.z)) >> shift;
  const uint8 i = octant_base + as_uint8(bx + g->p->skip.blocks_x * (by + g->p->skip.blocks_y * bz));
  __global const uchar* f = g->empty_blocks;
  const int8 d = (int8)(f[i.s0], f[i.s1], f[i.s2], f[i.s3], f[i.s4], f[i.s5], f[i.s6], f[i.s7]);
  *empty = (d > 0) & (d < VC_SKIP_RUN_BASE);
  const float side = (float)(1 << shift);
  const float8 reach = convert_float8(select(max(d - VC_SKIP_RUN_BASE, 0), d - 1, *empty)) * side;
  const float8 lox = convert_float8(bx) * side - reach, hix = convert_float8(bx) * side + side + reach;
  const float8 loy = convert_float8(by) * side - reach, hiy = convert_float8(by) * side + side + reach;
  const float8 loz = convert_float8(bz) * side - reach, hiz = convert_float8(bz) * side + side + reach;
  const float8 tx = select((select(lox + margin, hix - margin, dqx > 0.0f) - q0x) * (1.0f / dqx), (float8)(INFINITY), dqx == 0.0f);
  const float8 ty = select((select(loy + margin, hiy - margin, dqy > 0.0f) - q0y) * (1.0f / dqy), (float8)(INFINITY), dqy == 0.0f);
  const float8 tz = select((select(loz + margin, hiz - margin, dqz > 0.0f) - q0z) * (1.0f / dqz), (float8)(INFINITY), dqz == 0.0f);
  const float8 t_xy = select(ty, tx, tx < ty), t_exit = select(tz, t_xy, t_xy < tz);
  /* floor, as truncation: a negative or NaN x gives last <= 0 <= k, as floor did; x capped
   * at 2e9, past any ray's samples (a compare and a blend each, where the saturating
   * conversion took 12 instructions) */
  float8 x = (t_exit - t_in) * (1.0f / g->p->march.step) - j;
  x = select(x, (float8)(2.0e9f), x > 2.0e9f);
  const int8 last = select(convert_int8(x), (int8)(-1), isnan(x));
  return select(k, last, last > k);
}

/* Lane K of the ray arrays as a float3 */
#define VC_F3(x, y, z, K) ((float3)((x)[K], (y)[K], (z)[K]))

/* One packet's rays: each lane's ray, chord and sample range, as vol_composite_ray sets
 * them up */
typedef struct {
  float ox[VC_LANES], oy[VC_LANES], oz[VC_LANES], dx[VC_LANES], dy[VC_LANES], dz[VC_LANES];
  float q0x[VC_LANES], q0y[VC_LANES], q0z[VC_LANES], dqx[VC_LANES], dqy[VC_LANES], dqz[VC_LANES];
  float ta[VC_LANES], tin[VC_LANES], tout[VC_LANES], js[VC_LANES];
  int kb[VC_LANES], ke[VC_LANES], live[VC_LANES], last[VC_LANES];
  float t2[VC_LANES], t3[VC_LANES];  /* clipping (model 3): a cut-away chord's second interval */
  int pieces[VC_LANES];              /* the chord's intervals, 0 to 2 */
} vc_packet;

/* vol_intersect_box_from for 8 rays at once (o + t d, t >= t_min): the t interval in each
 * lane, empty (*t_out <= *t_in) where the ray misses */
static void vol_intersect_box8(float8 ox, float8 oy, float8 oz, float8 dx, float8 dy, float8 dz, float3 lo, float3 hi,
                               float8 t_min, float8* t_in, float8* t_out) {
  float8 t_near = t_min, t_far = (float8)(INFINITY);
  int8 outside = (int8)(0);
#define VC_SLAB(o, d, l, h)                                                                       {                                                                                                const int8 parallel = d == 0.0f;                                                               outside |= parallel & ((o < l) | (o > h));                                                     const float8 inv = 1.0f / d, ta = (l - o) * inv, tb = (h - o) * inv;                           const float8 near = select(select(tb, ta, ta < tb), (float8)(-INFINITY), parallel);            const float8 far = select(select(tb, ta, ta > tb), (float8)(INFINITY), parallel);              t_near = select(t_near, near, near > t_near);                                                  t_far = select(t_far, far, far < t_far);                                                     }
  VC_SLAB(ox, dx, lo.x, hi.x) VC_SLAB(oy, dy, lo.y, hi.y) VC_SLAB(oz, dz, lo.z, hi.z)
#undef VC_SLAB
  *t_in = t_near;
  *t_out = select(t_far, t_near, outside);  /* a miss: an empty interval */
}

/* vol_clip lane by lane (model 3), with its own arithmetic so the intervals are the one-ray
 * kernel's to the bit: the first interval in *t_in, *t_out (empty: t_out = t_in), a cut-away
 * chord's second in the packet's t2, t3 */
static void vol_packet_clip(vc_params p, float8 ox, float8 oy, float8 oz, float8 dx, float8 dy, float8 dz, float8* t_in,
                            float8* t_out, vc_packet* pk) {
  float a[VC_LANES], b[VC_LANES], o[3][VC_LANES], d[3][VC_LANES];
  vstore8(*t_in, 0, a), vstore8(*t_out, 0, b);
  vstore8(ox, 0, o[0]), vstore8(oy, 0, o[1]), vstore8(oz, 0, o[2]);
  vstore8(dx, 0, d[0]), vstore8(dy, 0, d[1]), vstore8(dz, 0, d[2]);
  for (int l = 0; l < VC_LANES; ++l) {
    pk->t2[l] = pk->t3[l] = 0.0f;
    pk->pieces[l] = 1;
    if (!(b[l] > a[l])) continue;
    pk->pieces[l] = vol_clip(p, (float3)(o[0][l], o[1][l], o[2][l]), (float3)(d[0][l], d[1][l], d[2][l]), &a[l], &b[l],
                             &pk->t2[l], &pk->t3[l]);
    if (pk->pieces[l] == 0) b[l] = a[l];
  }
  *t_in = vload8(0, a), *t_out = vload8(0, b);
}

/* The packet's 8 rays, in vector lanes as vol_composite_ray sets each up: vol_camera_ray,
 * the box chord, the samples and vol_skip_box's range of full steps */
static void vol_packet_rays(const vc_grid* g, int tile_x0, int tx0, int tile_w, int py, __global const float* host_depth,
                            vc_packet* pk) {
  vc_params p = g->p;
  const float step = p->march.step;
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  const int8 px = tile_x0 + tx0 + lane;
  /* vol_camera_ray */
  const float8 sx = (2.0f * (convert_float8(min(px, p->camera.width - 1)) + 0.5f) / (float)p->camera.width - 1.0f) * p->camera.aspect *
                    p->camera.half_height;
  const float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p->camera.height) * p->camera.half_height;
  const float3 anchor = vload3(0, p->camera.anchor), u = vload3(0, p->camera.u), v = vload3(0, p->camera.v),
               w = vload3(0, p->camera.w);
  const float D = p->camera.anchor_distance;
  const float8 offx = sx * u.x + sy * v.x, offy = sx * u.y + sy * v.y, offz = sx * u.z + sy * v.z;
  float8 ox, oy, oz, dx, dy, dz, t_a;
  if (VC_IS_PERSPECTIVE(p)) {
    ox = anchor.x + D * offx, oy = anchor.y + D * offy, oz = anchor.z + D * offz;
    /* vol_unit_length in vector lanes (its arithmetic, so the packets' rays are
     * vol_camera_ray's to the bit), and lane by lane where a lane's squared length is out of
     * its range */
    const float8 ex = offx - w.x, ey = offy - w.y, ez = offz - w.z;
    const float8 xx = ex * ex;
    const float8 yy = ey * ey;
    const float8 zz = ez * ez;
    const float8 xy = xx + yy;
    const float8 l2 = xy + zz;
    const float8 len = sqrt(l2), inv = 1.0f / len;
    dx = ex * inv, dy = ey * inv, dz = ez * inv, t_a = D * len;
    const int8 odd = ~((l2 >= FLT_MIN) & (l2 < INFINITY));
    if (vc_any8(odd)) {
      float qx[VC_LANES], qy[VC_LANES], qz[VC_LANES], ta[VC_LANES], ux[VC_LANES], uy[VC_LANES], uz[VC_LANES];
      vstore8(ex, 0, qx), vstore8(ey, 0, qy), vstore8(ez, 0, qz);
      vstore8(dx, 0, ux), vstore8(dy, 0, uy), vstore8(dz, 0, uz), vstore8(t_a, 0, ta);
      for (int l = 0; l < VC_LANES; ++l) {
        float n_len;
        const float3 n = vol_unit_length((float3)(qx[l], qy[l], qz[l]), &n_len);
        ux[l] = n.x, uy[l] = n.y, uz[l] = n.z, ta[l] = D * n_len;
      }
      dx = vload8(0, ux), dy = vload8(0, uy), dz = vload8(0, uz), t_a = vload8(0, ta);
    }
  } else {
    ox = anchor.x + offx, oy = anchor.y + offy, oz = anchor.z + offz;
    dx = (float8)(-w.x), dy = (float8)(-w.y), dz = (float8)(-w.z);
    t_a = (float8)(D);
  }
  /* The chord, the voxel-space ray and the sample fraction */
  float8 t_in, t_out;
  vol_intersect_box8(ox, oy, oz, dx, dy, dz, g->box_lo, g->box_hi, -t_a, &t_in, &t_out);
  if (VC_HAS_HOST_DEPTH(p)) {
    /* The host's surface ends each lane's ray (model 10), as in vc_raycast */
    float h[VC_LANES];
    for (int l = 0; l < VC_LANES; ++l)
      h[l] = host_depth[(size_t)py * (size_t)p->camera.width + (size_t)min(tile_x0 + tx0 + l, p->camera.width - 1)];
    const float8 t_host = vload8(0, h) - t_a;
    t_out = select(t_out, t_host, t_host < t_out);
  }
  if (VC_HAS_CLIP(p)) vol_packet_clip(p, ox, oy, oz, dx, dy, dz, &t_in, &t_out, pk);  /* pieces: read only then */
  const int8 live = (tx0 + lane < tile_w) & (t_out > t_in);
  const float8 q0x = (ox - g->grid_origin.x) * g->inv_spacing.x, q0y = (oy - g->grid_origin.y) * g->inv_spacing.y,
               q0z = (oz - g->grid_origin.z) * g->inv_spacing.z;
  const float8 dqx = dx * g->inv_spacing.x, dqy = dy * g->inv_spacing.y, dqz = dz * g->inv_spacing.z;
  float8 j;
  if (VC_QUADRATURE_OF(p) == VC_QUADRATURE_JITTERED) {
    /* vol_jitter */
    uint8 x = (convert_uint8(px) + (uint)p->camera.width * (uint)py) ^ (p->march.seed * 0x9E3779B9u);
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    j = convert_float8(x >> 8) * (1.0f / 16777216.0f);
  } else {
    j = (float8)(VC_QUADRATURE_OF(p) == VC_QUADRATURE_MIDPOINT ? 0.5f : 0.0f);
  }
  /* vol_skip_box: the full steps [k_begin, k_end) of `full`, and whether the last segment counts */
  const int8 segments = select((int8)(0), convert_int8(ceil((t_out - t_in) / step)), live);
  const int8 full = max(segments - 1, 0);
  int8 k_begin = (int8)(0), k_end = full, take_last = live & (segments > 0);
  if (VC_HAS_SKIP(p)) {
    float8 c0, c1;
    vol_intersect_box8(q0x, q0y, q0z, dqx, dqy, dqz, vload3(0, p->skip.lo), vload3(0, p->skip.hi), t_in, &c0, &c1);
    const int8 hit = c1 > c0;
    const float inv_step = 1.0f / step;
    const float8 first = floor((c0 - t_in) * inv_step - j), last = floor((c1 - t_in) * inv_step - j) + 1.0f;
    k_begin = select((int8)(0), min(convert_int8_sat(first), full), hit & (first > 0.0f));
    k_end = select((int8)(0), min(convert_int8_sat(last) + 1, full), hit & (last > 0.0f));
    const float8 t_last = t_in + convert_float8(full) * step;
    const float8 rest = t_out - t_last, t_mid_last = t_last + j * select(rest, (float8)(step), step < rest);
    take_last &= hit & (t_mid_last >= c0) & (t_mid_last <= c1);
  }
  k_end = select((int8)(0), k_end, live);
  vstore8(ox, 0, pk->ox), vstore8(oy, 0, pk->oy), vstore8(oz, 0, pk->oz);
  vstore8(dx, 0, pk->dx), vstore8(dy, 0, pk->dy), vstore8(dz, 0, pk->dz);
  vstore8(q0x, 0, pk->q0x), vstore8(q0y, 0, pk->q0y), vstore8(q0z, 0, pk->q0z);
  vstore8(dqx, 0, pk->dqx), vstore8(dqy, 0, pk->dqy), vstore8(dqz, 0, pk->dqz);
  vstore8(t_a, 0, pk->ta), vstore8(t_in, 0, pk->tin), vstore8(t_out, 0, pk->tout), vstore8(j, 0, pk->js);
  vstore8(k_begin, 0, pk->kb), vstore8(k_end, 0, pk->ke), vstore8(live, 0, pk->live), vstore8(take_last, 0, pk->last);
}

/* Skipping along the rays: lanes entering a block test it as vol_composite_ray does, all at
 * once; a transparent block (or cube) moves the lane past its last sample there (at most to
 * its end), where it is tested again. The other active lanes test, in the same vector test,
 * the block they enter next (at their sample kc, the test they would make on reaching it):
 * a non-transparent one moves their next test past it, so lanes out of step with each other
 * share tests; a transparent one is kept as a pending leap (its last sample, in kl) and taken
 * when they reach it, without testing it again: the test at kc gives the same answer whenever
 * it is made, and a lane reaches kc exactly, one step at a time. The samples taken are the
 * same. */
static void vol_packet_skip(const vc_grid* g, const vc_packet* pk, int8 k_end, float skip_margin, int8* k, int8* kc,
                            int8* kl, int8* active) {
  const float step = g->p->march.step;
  const float8 vq0x = vload8(0, pk->q0x), vq0y = vload8(0, pk->q0y), vq0z = vload8(0, pk->q0z);
  const float8 vdqx = vload8(0, pk->dqx), vdqy = vload8(0, pk->dqy), vdqz = vload8(0, pk->dqz);
  const float8 vtin = vload8(0, pk->tin), vj = vload8(0, pk->js);
  int8 need = *active & (*k >= *kc);
  if (!vc_any8(need)) return;
  /* The pending leaps of the lanes arriving at their block */
  const int8 leap = need & (*kl >= 0);
  if (vc_any8(leap)) {
    *k = select(*k, min(*kl, k_end - 1) + 1, leap);
    *kl = select(*kl, (int8)(-1), leap);
    *active = *active & (*k < k_end);
    need = need & *active;
    if (!vc_any8(need)) return;
  }
  /* Each lane's octant of directions (vol_block_span) */
  const uint8 octant_base = (as_uint8(vdqx < 0.0f) & 1u) | (as_uint8(vdqy < 0.0f) & 2u) | (as_uint8(vdqz < 0.0f) & 4u);
  const uint8 base = octant_base * (uint)g->p->skip.octant_blocks;
  while (vc_any8(need)) {
    const int8 ahead = *active & ~need & (*kc < k_end) & (*kl < 0);
    const int8 kt = select(*kc, *k, need);
    const float8 tm = vtin + (convert_float8(kt) + vj) * step;
    int8 empty;
    const int8 last = vol_block_span8(g, vq0x, vq0y, vq0z, vdqx, vdqy, vdqz, vq0x + tm * vdqx, vq0y + tm * vdqy,
                                      vq0z + tm * vdqz, vtin, vj, kt, skip_margin, base, &empty);
    const int8 jump = need & empty;
    *kc = select(*kc, last + 1, (need | ahead) & ~empty);
    *kl = select(*kl, last, ahead & empty);
    *k = select(*k, min(last, k_end - 1) + 1, jump);
    *active = *active & (*k < k_end);
    need = jump & *active;
  }
}

/* Shading of one step's samples: the straight colour (labels' row colour, or P / alpha)
 * shaded, times alpha; in vector lanes without shadow rays from precomputed gradients, lane
 * by lane otherwise */
static void vol_packet_shade(const vc_grid* g, const vc_packet* pk, int8 take, float8 t_mid, float8 qx, float8 qy,
                             float8 qz, int8 rows, float8 a, float8* r, float8* gg, float8* b) {
  vc_params p = g->p;
  if (!VC_HAS_SHADOWS(p) && VC_HAS_GRADIENTS(p)) {  /* in vector lanes */
    float8 sr, sg, sb;
    if (VC_IS_LABELS(p)) {
      float8 unused;
      vol_rows8(g->tf_colors, rows, &sr, &sg, &sb, &unused);
    } else {
      const float8 inv_a = select((float8)(0.0f), 1.0f / a, take);
      sr = *r * inv_a, sg = *gg * inv_a, sb = *b * inv_a;
    }
    const float8 ddx = vload8(0, pk->dx), ddy = vload8(0, pk->dy), ddz = vload8(0, pk->dz);
    vol_shade8(g, take, qx, qy, qz, vload8(0, pk->ox) + t_mid * ddx, vload8(0, pk->oy) + t_mid * ddy,
               vload8(0, pk->oz) + t_mid * ddz, -ddx, -ddy, -ddz, &sr, &sg, &sb);
    *r = sr * a, *gg = sg * a, *b = sb * a;
    return;
  }
  float tm[VC_LANES], pr[VC_LANES], pg[VC_LANES], pb[VC_LANES], pa[VC_LANES], qxs[VC_LANES], qys[VC_LANES],
      qzs[VC_LANES];
  int tk[VC_LANES], rw[VC_LANES];
  vstore8(t_mid, 0, tm), vstore8(*r, 0, pr), vstore8(*gg, 0, pg), vstore8(*b, 0, pb), vstore8(a, 0, pa);
  vstore8(qx, 0, qxs), vstore8(qy, 0, qys), vstore8(qz, 0, qzs), vstore8(take, 0, tk), vstore8(rows, 0, rw);
  for (int l = 0; l < VC_LANES; ++l) {
    if (!tk[l]) continue;
    const float3 dir = VC_F3(pk->dx, pk->dy, pk->dz, l);
    const float3 pos = VC_F3(pk->ox, pk->oy, pk->oz, l) + tm[l] * dir;
    const float3 c = VC_IS_LABELS(p) ? g->tf_colors[rw[l]].xyz : (float3)(pr[l], pg[l], pb[l]) / pa[l];
    const float3 shaded = vol_shade(g VC_IMG, c, VC_F3(qxs, qys, qzs, l), pos, -dir) * pa[l];
    pr[l] = shaded.x, pg[l] = shaded.y, pb[l] = shaded.z;
  }
  *r = vload8(0, pr), *gg = vload8(0, pg), *b = vload8(0, pb);
}

__kernel void vc_raycast_packets(VC_KERNEL_PARAMS) {
  const int tx0 = (int)get_global_id(0) * VC_LANES, ty = (int)get_global_id(1);
  if (tx0 >= tile_w || ty >= tile_h) return;
  const int py = tile_y0 + ty;
  const vc_grid g = vol_make_grid(VC_GRID_ARGS);
  const float step = p->march.step, t_stop = vol_stop_transmittance(p->march.early_termination);
  vc_packet pk;
  vol_packet_rays(&g, tile_x0, tx0, tile_w, py, host_depth, &pk);
  const float8 vq0x = vload8(0, pk.q0x), vq0y = vload8(0, pk.q0y), vq0z = vload8(0, pk.q0z);
  const float8 vdqx = vload8(0, pk.dqx), vdqy = vload8(0, pk.dqy), vdqz = vload8(0, pk.dqz);
  const float8 vtin = vload8(0, pk.tin), vj = vload8(0, pk.js);
  const int8 k_end = vload8(0, pk.ke);
  int8 k = vload8(0, pk.kb);
  int8 active = (k < k_end) & (vload8(0, pk.live) != 0);
  int8 kc = (int8)(0), kl = (int8)(-1);  /* skipping along the ray: each lane's next block test, its pending leap */
  const float skip_margin = vol_skip_margin(&g);
  float8 Cr = (float8)(0.0f), Cg = (float8)(0.0f), Cb = (float8)(0.0f), T = (float8)(1.0f), E = (float8)(0.0f);
  float8 depth = (float8)(INFINITY);
  int8 samples = (int8)(0), stopped = (int8)(0);

  /* The full steps, all lanes at once; a lane leaves at its end or its early termination */
  while (vc_any8(active)) {
    if (VC_SKIP_IN_RAY(p)) {
      vol_packet_skip(&g, &pk, k_end, skip_margin, &k, &kc, &kl, &active);
      if (!vc_any8(active)) break;
    }
    const float8 t_mid = vtin + (convert_float8(k) + vj) * step;
    const float8 qx = vq0x + t_mid * vdqx, qy = vq0y + t_mid * vdqy, qz = vq0z + t_mid * vdqz;
    float8 r, gg, b, a;
    int8 rows;
    vol_full_step8(&g, active, qx, qy, qz, &r, &gg, &b, &a, &rows);
    samples -= active;  /* active lanes are -1 */
    const int8 take = active & (a > 0.0f);
    if (VC_HAS_SHADING(p) && vc_any8(take)) vol_packet_shade(&g, &pk, take, t_mid, qx, qy, qz, rows, a, &r, &gg, &b);
    /* vol_composite (product), then the depth and early termination */
    Cr = select(Cr, Cr + T * r, take);
    Cg = select(Cg, Cg + T * gg, take);
    Cb = select(Cb, Cb + T * b, take);
    {  /* vol_transmit in lanes */
      const float8 y = T * a + E, t = T - y;
      E = select(E, (t - T) + y, take);
      T = select(T, t, take);
    }
    depth = select(depth, t_mid, take & isinf(depth) & (T <= 0.5f));
    const int8 stop = take & (T <= t_stop);
    /* Every lane's k moves on, so the next step's positions wait on no sample of this one
     * (a stopped or finished lane's k is not used again: a lane not stopped early ends at
     * k_end, and only those take the last segment) */
    k = k + 1;
    stopped |= stop;
    active = active & ~stop & (k < k_end);
  }

  /* Per lane: the last segment (unless stopped early), then the pixel */
  float cr[VC_LANES], cg[VC_LANES], cb[VC_LANES], ts[VC_LANES], es[VC_LANES], ds[VC_LANES];
  int ks[VC_LANES], ns[VC_LANES];
  vstore8(Cr, 0, cr), vstore8(Cg, 0, cg), vstore8(Cb, 0, cb), vstore8(T, 0, ts), vstore8(E, 0, es), vstore8(depth, 0, ds);
  vstore8(select(k_end, (int8)(-1), stopped), 0, ks), vstore8(samples, 0, ns);
  for (int l = 0; l < VC_LANES && tx0 + l < tile_w; ++l) {
    vc_march m = vol_march_start();
    m.C = (float3)(cr[l], cg[l], cb[l]);
    m.T = ts[l];
    m.compensation = es[l];
    m.depth = ds[l];
    m.samples = (uint)ns[l];
    if (pk.live[l] && ks[l] == pk.ke[l] && pk.last[l])
      vol_last_segment(&g VC_IMG, VC_F3(pk.q0x, pk.q0y, pk.q0z, l), VC_F3(pk.dqx, pk.dqy, pk.dqz, l),
                       VC_F3(pk.ox, pk.oy, pk.oz, l), VC_F3(pk.dx, pk.dy, pk.dz, l), pk.tin[l], pk.tout[l], pk.js[l],
                       (ulong)ks[l], &m);
    /* A cut-away chord's second interval (model 3), one ray: the march goes on from T */
    if (VC_HAS_CLIP(p) && pk.live[l] && pk.pieces[l] > 1)
      m = vol_composite_ray(&g VC_IMG, VC_F3(pk.ox, pk.oy, pk.oz, l), VC_F3(pk.dx, pk.dy, pk.dz, l), pk.t2[l], pk.t3[l],
                            pk.js[l], m);
    vol_write_pixel(&g, tile_x0 + tx0 + l, py, &m, pk.ta[l], image, depth_image, sample_counts, host_depth, host_rgba);
  }
}
#endif
