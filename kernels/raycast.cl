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
 *       tabulated, model 5(d))
 *   -DVC_NATIVE_MATH=1          native_ exp/powr (and expm1, log1p from native exp/log) in
 *                               the opacity, shadow and shading code
 *   -DVC_INDEX32=1              voxel indices fit 32 bits (fewer than 2^32 voxels);
 *                               otherwise they are 64-bit, for volumes of any size. */
#include "shared/raycast_params.h"

#if VC_DTYPE == VC_DTYPE_UINT8
typedef uchar vc_voxel;
#elif VC_DTYPE == VC_DTYPE_UINT16
typedef ushort vc_voxel;
#elif VC_DTYPE == VC_DTYPE_INT16
typedef short vc_voxel;
#elif VC_DTYPE == VC_DTYPE_FLOAT32
typedef float vc_voxel;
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
#define VC_IS_PREINTEGRATED(p) (VC_PREINTEGRATED)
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
#else
#define VC_IS_PERSPECTIVE(p) ((p)->projection == VC_PROJECTION_PERSPECTIVE)
#define VC_IS_TRILINEAR(p) ((p)->interpolation == VC_INTERPOLATION_TRILINEAR)
#define VC_IS_CUBIC(p) ((p)->interpolation == VC_INTERPOLATION_CATMULL_ROM || (p)->interpolation == VC_INTERPOLATION_BSPLINE)
#define VC_IS_BSPLINE(p) ((p)->interpolation == VC_INTERPOLATION_BSPLINE)
#define VC_IS_LABELS(p) ((p)->transfer_kind == VC_TRANSFER_LABELS)
#define VC_IS_PREINTEGRATED(p) ((p)->preintegrated != 0)
#define VC_HAS_SKIP(p) ((p)->skip_shift >= 0)
#define VC_SKIP_IN_RAY(p) ((p)->skip_in_ray != 0)
#define VC_HAS_BACKGROUND(p) ((p)->has_background != 0)
#define VC_MODE_OF(p) ((p)->mode)
#define VC_HAS_SHADING(p) ((p)->shading != 0)
#define VC_HAS_SHADOWS(p) ((p)->shadows != 0)
#define VC_IS_COOK_TORRANCE(p) ((p)->specular_model == VC_MODEL_COOK_TORRANCE)
#define VC_HAS_REFLECT(p) ((p)->ks > 0.0f)
#define VC_HAS_REFRACT(p) ((p)->kt > 0.0f)
#define VC_QUADRATURE_OF(p) ((p)->quadrature)
#define VC_IS_OPTICAL_DEPTH(p) ((p)->optical_depth != 0)
#define VC_IS_TABLE(p) ((p)->table_size > 0)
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
} vc_grid;

/* The side of a uniform-block cell in voxels (a power of two) */
#define VC_BLOCK_SHIFT 3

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

static float vol_sample_trilinear(const vc_grid* g VC_IMG_PARAM, float3 q_in) {
  const float3 q = clamp(q_in, (float3)(0.0f), g->q_max);
#if VC_IMAGE
  /* Hardware linear filtering: texel i's centre is at i + 0.5 */
  return read_imagef(img, vc_linear, (float4)(q + 0.5f, 0.0f)).x * g->p->image_scale;
#else
  /* Cell origin: floor(q), kept below the last voxel so the +1 neighbour exists; on an
   * axis of one voxel q = 0 and both neighbours are voxel 0 */
  const float3 c0 = fmin(floor(q), g->cell_max);
  const float3 f = q - c0;
  const float3 c1 = fmin(c0 + 1.0f, g->q_max);
  const vc_index x0 = (vc_index)c0.x, y0 = (vc_index)c0.y * g->nx, z0 = (vc_index)c0.z * g->nxy;
  const vc_index x1 = (vc_index)c1.x, y1 = (vc_index)c1.y * g->nx, z1 = (vc_index)c1.z * g->nxy;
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
static float4 vol_classify_points(const vc_grid* g, float x) {
  __global const float* xs = g->tf_values;
  __global const float4* rgba = g->tf_colors;
  const int n = g->p->point_count;
  if (x <= xs[0]) return rgba[0];
  if (x >= xs[n - 1]) return rgba[n - 1];
  int i = 1;
  while (x >= xs[i]) ++i;
  return mix(rgba[i - 1], rgba[i], (x - xs[i - 1]) / (xs[i] - xs[i - 1]));
}

/* Tabulated control points (model 5(d)): node coordinate q = (x - x_lo) scale clamped to
 * [0, N - 1] (NaN to 0), its cell i <= N - 2 and the fraction within it */
static float vol_table_coordinate(const vc_grid* g, float x, int* i) {
  const int n = g->p->table_size;
  const float top = (float)(n - 1);
  float q = (x - g->p->table_lo) * g->p->table_scale;
  q = q > 0.0f ? q : 0.0f;
  q = q < top ? q : top;
  *i = min((int)q, n - 2);
  return q - (float)*i;
}

/* Premultiplied colour and full-step opacity of value x, linear between the nodes */
static float4 vol_classify_table(const vc_grid* g, float x) {
  int i;
  const float f = vol_table_coordinate(g, x, &i);
  float4 rgba = mix(g->tf_full_step[i], g->tf_full_step[i + 1], f);
  rgba.w = fmin(rgba.w, 1.0f);
  return rgba;
}

/* log(1 - a) of value x, linear between the nodes (an opaque node holds -1e30) */
static float vol_table_log1m(const vc_grid* g, float x) {
  int i;
  const float f = vol_table_coordinate(g, x, &i);
  return mix(g->tf_log1m[i], g->tf_log1m[i + 1], f);
}

/* Label map: the table row of an integer voxel value */
static int vol_label_index(const vc_grid* g, float x) { return clamp((int)x - g->label_min, 0, g->label_max); }

/* Straight colour and opacity of a value */
static float4 vol_classify(const vc_grid* g, float x) {
  if (VC_IS_LABELS(g->p)) return g->tf_colors[vol_label_index(g, x)];
  return vol_classify_points(g, x);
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
  const int n = g->p->preint_size;
  const float top = (float)(n - 1);
  float u = (front - g->p->preint_lo) * g->p->preint_scale, v = (back - g->p->preint_lo) * g->p->preint_scale;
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

/* ---- Shading (model sections 7 and 8) ---- */

/* The gradient in world units: the analytic gradient of a tricubic filter, else central
 * differences of the trilinear field one voxel apart (labels: always the latter) */
static float3 vol_gradient(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_IS_CUBIC(g->p)) {
    if (!VC_IS_LABELS(g->p)) {
      float3 grad;
      vol_sample_cubic(g, q, &grad);
      return grad * g->inv_spacing;
    }
  }
  const float gx = vol_sample_trilinear(g VC_IMG, q + (float3)(1.0f, 0.0f, 0.0f)) -
                   vol_sample_trilinear(g VC_IMG, q - (float3)(1.0f, 0.0f, 0.0f));
  const float gy = vol_sample_trilinear(g VC_IMG, q + (float3)(0.0f, 1.0f, 0.0f)) -
                   vol_sample_trilinear(g VC_IMG, q - (float3)(0.0f, 1.0f, 0.0f));
  const float gz = vol_sample_trilinear(g VC_IMG, q + (float3)(0.0f, 0.0f, 1.0f)) -
                   vol_sample_trilinear(g VC_IMG, q - (float3)(0.0f, 0.0f, 1.0f));
  return (float3)(gx, gy, gz) * 0.5f * g->inv_spacing;
}

/* Volumetric shadow: the transmittance of midpoint segments from p towards the light,
 * prod (1 - a_k)^(d_k / unit), accumulated as its logarithm sum (d_k / unit) log(1 - a_k):
 * labels read log(1 - a) from the host's table, so no transcendental per sample; the early
 * exit 1 - S >= et becomes sum <= log(1 - et) */
static float vol_shadow_transmittance(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float light_distance) {
  float t0, t1;
  if (!vol_intersect_box(p, L, g->box_lo, g->box_hi, &t0, &t1)) return 1.0f;
  t1 = fmin(t1, light_distance);
  if (!(t1 > t0)) return 1.0f;
  const float step = g->p->shadow_step;
  const float stop = g->log_shadow_stop * g->p->opacity_unit_distance;  /* in units of d log(1 - a) */
  const float3 q0 = vol_voxel_coord(g, p), dq = L * g->inv_spacing;
  const ulong segments = (ulong)ceil((t1 - t0) / step);
  float sum = 0.0f;  /* sum of d log(1 - a) */
  for (ulong k = 0; k < segments; ++k) {
    const float t_k = t0 + (float)k * step;
    const float d = fmin(step, t1 - t_k);
    if (!(d > 0.0f)) continue;
    const float3 q = q0 + (t_k + 0.5f * d) * dq;
    float log1m;
    if (VC_IS_LABELS(g->p)) {
      log1m = g->tf_log1m[vol_label_index(g, vol_sample_nearest(g, q))];
    } else if (VC_IS_TABLE(g->p)) {
      log1m = vol_table_log1m(g, vol_sample(g VC_IMG, q));
    } else {
      const float a = vol_classify_points(g, vol_sample(g VC_IMG, q)).w;
      log1m = a >= 1.0f ? -INFINITY : vc_log1p(-a);
    }
    if (log1m < 0.0f) {
      if (log1m == -INFINITY) return 0.0f;  /* an opaque segment */
      sum += d * log1m;
      if (sum <= stop) break;
    }
  }
  return vc_exp(sum * g->inv_unit);
}

static int vol_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max, float* t_hit, uint* samples);

/* The shadow factor of light i seen from p: volumetric (composite) or binary (isosurface) */
static float vol_shadow(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float light_distance) {
  if (!VC_HAS_SHADOWS(g->p)) return 1.0f;
  if (VC_MODE_OF(g->p) == VC_MODE_ISOSURFACE) {
    float t;
    return vol_find_iso(g VC_IMG, p, L, g->p->epsilon, light_distance, &t, 0) ? 0.0f : 1.0f;
  }
  return vol_shadow_transmittance(g VC_IMG, p, L, light_distance);
}

/* ka Ia c + sum S I (kd c (N.L) + spec) / d^2 over lights with N.L > 0; N faces V */
static float3 vol_local_illumination(const vc_grid* g VC_IMG_PARAM, float3 c, float3 pos, float3 N, float3 V) {
  vc_params p = g->p;
  float3 out = p->ka * vload3(0, p->ambient) * c;
  for (int i = 0; i < p->light_count; ++i) {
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
        const float m2 = p->roughness * p->roughness;
        const float one_minus = 1.0f - v_dot_h;
        const float F = p->f0 + (1.0f - p->f0) * (one_minus * one_minus * one_minus * one_minus * one_minus);
        const float cos2 = n_dot_h * n_dot_h;
        const float D = vc_exp((cos2 - 1.0f) / (cos2 * m2)) / (m2 * cos2 * cos2);
        const float G = fmin(1.0f, 2.0f * n_dot_h * fmin(n_dot_v, n_dot_l) / v_dot_h);
        spec = p->ks * F * D * G / (M_PI_F * fmax(n_dot_v, 1e-4f));
      }
    } else {
      spec = p->ks * vc_powr(fmax(n_dot_h, 0.0f), p->shininess);
    }
    out += (S * falloff) * intensity * (p->kd * n_dot_l * c + spec);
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
  const float w = fmin(1.0f, length(grad) / g->p->gradient_threshold);
  if (!(w > 0.0f)) return c;
  return mix(c, vol_local_illumination(g VC_IMG, c, pos, vol_facing_normal(grad, V), V), w);
}

/* ---- Isosurfaces (model section 9) ---- */

/* First crossing of iso_value on [t_start, min(box exit, t_max)], sampled every step, then
 * bisected iso_refinements times and linearly interpolated in the final bracket */
static int vol_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max, float* t_hit, uint* samples) {
  float t0, t1;
  if (!vol_intersect_box_from(o, d, g->box_lo, g->box_hi, t_start, &t0, &t1)) return 0;
  t1 = fmin(t1, t_max);
  if (!(t1 > t0)) return 0;
  const float iso = g->p->iso_value, step = g->p->step;
  const float3 q0 = vol_voxel_coord(g, o), dq = d * g->inv_spacing;
  float t_prev = t0, f_prev = vol_sample(g VC_IMG, q0 + t0 * dq);
  const ulong n = (ulong)ceil((t1 - t0) / step);
  uint count = 1;
  int found = 0;
  for (ulong j = 1; j <= n; ++j) {
    const float t_j = fmin(t0 + (float)j * step, t1);
    const float f_j = vol_sample(g VC_IMG, q0 + t_j * dq);
    ++count;
    if ((f_j >= iso) != (f_prev >= iso)) {
      float a = t_prev, fa = f_prev, b = t_j, fb = f_j;
      for (int r = 0; r < g->p->iso_refinements; ++r) {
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

static float3 vol_trace_isosurface(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_min, float* depth_out,
                                   uint* samples) {
  vc_params p = g->p;
  vc_ray stack[VC_MAX_DEPTH_LIMIT + 1];
  int top = 0;
  stack[top++] = vc_make_ray(origin, dir, 1.0f, t_min, 0);
  float3 colour = (float3)(0.0f);
  const float3 c = vol_classify_points(g, p->iso_value).xyz;
  while (top > 0) {
    const vc_ray r = stack[--top];
    float t;
    if (!vol_find_iso(g VC_IMG, r.o, r.d, r.t_start, INFINITY, &t, r.depth == 0 ? samples : 0)) {
      if (r.depth > 0) colour += r.weight * g->background;
      continue;
    }
    if (r.depth == 0) *depth_out = t;
    const float3 pos = r.o + t * r.d, V = -r.d;
    const float3 grad = vol_gradient(g VC_IMG, vol_voxel_coord(g, pos));
    const float3 N = length(grad) > 0.0f ? vol_facing_normal(grad, V) : V;
    colour += r.weight * vol_local_illumination(g VC_IMG, c, pos, N, V);
    if (r.depth + 1 > p->max_depth) continue;
    if (VC_HAS_REFLECT(p) && p->ks > 0.0f)
      stack[top++] = vc_make_ray(pos, r.d - 2.0f * dot(r.d, N) * N, r.weight * p->ks, p->epsilon, r.depth + 1);
    if (VC_HAS_REFRACT(p) && p->kt > 0.0f) {
      /* Snell: eta = 1 / ior entering f > iso (the field grows along the ray), ior leaving */
      const float eta = dot(grad, r.d) > 0.0f ? 1.0f / p->ior : p->ior;
      const float c1 = -dot(r.d, N);
      const float k = 1.0f - eta * eta * (1.0f - c1 * c1);
      if (k >= 0.0f)
        stack[top++] = vc_make_ray(pos, normalize(eta * r.d + (eta * c1 - vc_sqrt(k)) * N), r.weight * p->kt, p->epsilon,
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
  if (VC_IS_LABELS(g->p) && full_step) {
    const int row = vol_label_row_on_chord(g, q);
    const float4 full = g->tf_full_step[row];
    if (!VC_HAS_SHADING(g->p)) return full;
    /* Shaded: the table's full-step opacity, the straight colour shaded */
    if (!(full.w > 0.0f)) return (float4)(0.0f);
    return (float4)(vol_shade(g VC_IMG, g->tf_colors[row].xyz, q, pos, V) * full.w, full.w);
  }
  if (VC_IS_TABLE(g->p) && full_step) {
    const float4 full = vol_classify_table(g, vol_sample(g VC_IMG, q));
    if (!(full.w > 0.0f)) return (float4)(0.0f);
    if (!VC_HAS_SHADING(g->p)) return full;
    /* Shaded: the straight colour is the premultiplied one over the opacity */
    return (float4)(vol_shade(g VC_IMG, full.xyz / full.w, q, pos, V) * full.w, full.w);
  }
  float4 rgba = vol_classify(g, vol_sample(g VC_IMG, q));
  if (!(rgba.w > 0.0f)) return (float4)(0.0f);
  rgba.w = vol_segment_alpha(rgba.w, d * g->inv_unit);
  if (VC_HAS_SHADING(g->p)) rgba.xyz = vol_shade(g VC_IMG, rgba.xyz, q, pos, V);
  return (float4)(rgba.xyz * rgba.w, rgba.w);
}

/* Empty-space skipping (model section 6): the block of the sample at q, whether the host
 * found it transparent for this transfer function (every value a sample there can take has
 * opacity 0), and the index of the last sample k' >= k that surely lies in it: its position
 * t_in + (k' + j) step is before the ray's exit from the block shrunk by `margin`, larger
 * than the rounding of q (whose operands are up to the longest axis in size). Samples k .. k' of a transparent block contribute exactly nothing,
 * so skipping them changes no bit of the image; in any other block they are all taken
 * without looking at the flags again. */
static ulong vol_block_span(const vc_grid* g, float3 q0, float3 dq, float3 inv_dq, float3 q, float t_in, float j,
                            float inv_step, ulong k, float margin, int* empty) {
  const int shift = g->p->skip_shift;
  const int3 b = convert_int3(clamp(q, (float3)(0.0f), g->q_max)) >> shift;
  *empty = g->empty_blocks[b.x + g->p->skip_blocks_x * (b.y + g->p->skip_blocks_y * b.z)];
  const float side = (float)(1 << shift);
  const float3 lo = convert_float3(b) * side, hi = lo + side;
  const float3 bound = select(lo + margin, hi - margin, dq > 0.0f);
  const float3 t_axis = select((bound - q0) * inv_dq, (float3)(INFINITY), dq == 0.0f);
  const float t_exit = fmin(t_axis.x, fmin(t_axis.y, t_axis.z));
  const float last = floor((t_exit - t_in) * inv_step - j);
  return last > (float)k ? (ulong)last : k;
}

/* Front-to-back compositing of one segment's premultiplied RGBA (model section 6):
 * C += T c, then T *= 1 - alpha, or with optical-depth accumulation the Kahan-summed
 * tau += -log(1 - alpha) and T = exp(-tau) */
static void vol_composite(vc_params p, float4 rgba, float3* C, float* T, float* tau, float* compensation) {
  *C += *T * rgba.xyz;
  if (VC_IS_OPTICAL_DEPTH(p)) {
    const float y = -vc_log1p(-rgba.w) - *compensation;
    const float sum = *tau + y;
    *compensation = (sum - *tau) - y;
    *tau = sum;
    *T = vc_exp(-*tau);
  } else {
    *T *= 1.0f - rgba.w;
  }
}

/* One work-item per pixel of the tile at (tile_x0, tile_y0). */
#if VC_IMAGE
#define VC_VOLUME_PARAM read_only image3d_t img
#else
#define VC_VOLUME_PARAM __global const vc_voxel* volume
#endif
__kernel void vc_raycast(vc_params p, VC_VOLUME_PARAM, __global const float4* preint,
                         __global const uchar* empty_blocks, __global const float* tf_values,
                         __global const float4* tf_colors, __global const float4* tf_full_step,
                         __global const float* tf_log1m, __global const float4* lights,
                         __global const uchar* uniform_blocks, int blocks_x,
                         int blocks_y, __global float4* image, __global float* depth_image,
                         __global uint* sample_counts, int tile_x0, int tile_y0, int tile_w, int tile_h) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;

  /* Camera ray through the pixel centre (row 0 is the top), anchored where it crosses the
   * plane through the box centre: origin A, parameter s = t - t_A, the eye at s = -t_A */
  const float sx = (2.0f * ((float)px + 0.5f) / (float)p->width - 1.0f) * p->aspect * p->half_height;
  const float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p->height) * p->half_height;
  const float3 anchor = vload3(0, p->anchor), u = vload3(0, p->cam_u), v = vload3(0, p->cam_v),
               w = vload3(0, p->cam_w);
  const float D = p->anchor_distance;
  const float3 offset = sx * u + sy * v;
  float3 origin, dir;
  float t_a;
  if (VC_IS_PERSPECTIVE(p)) {
    origin = anchor + D * offset;
    dir = normalize(offset - w);
    t_a = D * length(offset - w);
  } else {
    origin = anchor + offset;
    dir = -w;
    t_a = D;
  }

  vc_grid g;
  g.p = p;
#if VC_IMAGE
  g.data = 0;
#else
  g.data = volume;
#endif
  g.preint = preint;
  g.empty_blocks = empty_blocks;
  g.tf_values = tf_values;
  g.tf_colors = tf_colors;
  g.tf_full_step = tf_full_step;
  g.lights = lights;
  g.nx = (vc_index)p->dims[0];
  g.nxy = (vc_index)(p->dims[0] * p->dims[1]);
  g.last_voxel = (vc_index)(p->dims[0] * p->dims[1] * p->dims[2] - 1);
  g.q_max = (float3)((float)(p->dims[0] - 1), (float)(p->dims[1] - 1), (float)(p->dims[2] - 1));
  g.cell_max = fmax(g.q_max - 1.0f, (float3)(0.0f));
  g.grid_origin = vload3(0, p->grid_origin);
  g.inv_spacing = 1.0f / vload3(0, p->grid_spacing);
  g.box_lo = vload3(0, p->box_lo);
  g.box_hi = vload3(0, p->box_hi);
  g.background = VC_HAS_BACKGROUND(p) ? vload3(0, p->background) : (float3)(0.0f);
  g.inv_unit = 1.0f / p->opacity_unit_distance;
  g.label_min = p->label_min;
  g.label_max = p->label_count - 1;
  g.uniform_blocks = uniform_blocks;
  g.tf_log1m = tf_log1m;
  g.log_shadow_stop = p->early_termination >= 1.0f ? -INFINITY : log1p(-p->early_termination);
  g.blocks_x = blocks_x;
  g.blocks_y = blocks_y;

  float3 C = (float3)(0.0f);
  float T = 1.0f;
  float depth = INFINITY;
  uint samples = 0;
  float t_in, t_out;
  const int mode = VC_MODE_OF(p);
  if (mode == VC_MODE_ISOSURFACE) {
    C = vol_trace_isosurface(&g VC_IMG, origin, dir, -t_a, &depth, &samples);
    if (depth < INFINITY) T = 0.0f;
    else C = (float3)(0.0f);
  } else if (vol_intersect_box_from(origin, dir, g.box_lo, g.box_hi, -t_a, &t_in, &t_out)) {
    /* March in voxel coordinates: q(t) = q0 + t dq */
    const float3 q0 = vol_voxel_coord(&g, origin);
    const float3 dq = dir * g.inv_spacing;
    const float step = p->step, et = p->early_termination;
    const ulong segments = (ulong)ceil((t_out - t_in) / step);
    if (mode == VC_MODE_COMPOSITE) {
      /* Segments [t_k, t_k + d_k]: full steps, then the last one, shorter; each sampled at
       * t_k + j d_k (j = 1/2 midpoint, 0 left, or the pixel's jitter) */
      const ulong full = segments > 0 ? segments - 1 : 0;
      const float3 V = -dir;
      const float t_stop = 1.0f - et;  /* stop once T <= 1 - early_termination */
      float watch = fmax(0.5f, t_stop);
      const int quadrature = VC_QUADRATURE_OF(p);
      const float j = quadrature == VC_QUADRATURE_MIDPOINT ? 0.5f
                      : quadrature == VC_QUADRATURE_LEFT   ? 0.0f
                                                           : vol_jitter((uint)px, (uint)py, (uint)p->width, p->seed);
      float tau = 0.0f, compensation = 0.0f;  /* optical depth, Kahan-summed */
      ulong k = 0;
      if (VC_IS_PREINTEGRATED(p)) {
        /* Segment k from its front value (the previous back) to its back value at
         * t_in + (k + 1) step, t_out for the last; the depth is the segment's start */
        float front = vol_sample(&g VC_IMG, q0 + t_in * dq);
        ++samples;
        for (k = 0; k < segments; ++k) {
          const float t_k = t_in + (float)k * step;
          const float d = fmin(step, t_out - t_k);
          if (!(d > 0.0f)) continue;
          const float t_b = k + 1 < segments ? t_in + (float)(k + 1) * step : t_out;
          const float back = vol_sample(&g VC_IMG, q0 + t_b * dq);
          ++samples;
          const float4 rgba = vol_preintegrated(&g, front, back, d / step);
          front = back;
          if (!(rgba.w > 0.0f)) continue;
          vol_composite(p, rgba, &C, &T, &tau, &compensation);
          if (!(depth < INFINITY) && T <= 0.5f) depth = t_k;
          if (T <= t_stop) break;
        }
        k = segments;  /* past `full`: the last-segment code below is skipped */
      }
      ulong k_check = 0;  /* skipping: the next sample whose block is looked up */
      const float3 inv_dq = 1.0f / dq;
      const float inv_step = 1.0f / step;
      const float skip_margin = 1e-3f + 1e-6f * fmax(g.q_max.x, fmax(g.q_max.y, g.q_max.z));
      /* Skipping, first per ray: only samples within the box of the non-transparent blocks
       * (widened by the rounding margin) can contribute; the chord's samples outside it are
       * never taken. k_end and take_last bound the march to it. */
      ulong k_end = full;
      int take_last = 1;
      if (VC_HAS_SKIP(p)) {
        float c0, c1;
        if (vol_intersect_box_from(q0, dq, vload3(0, p->skip_lo), vload3(0, p->skip_hi), t_in, &c0, &c1)) {
          const float first = floor((c0 - t_in) * inv_step - j), last = floor((c1 - t_in) * inv_step - j) + 1.0f;
          k = first > 0.0f ? min((ulong)first, full) : 0;
          k_end = last > 0.0f ? min((ulong)last + 1, full) : 0;
          const float t_last = t_in + (float)full * step;
          const float t_mid_last = t_last + j * fmin(step, t_out - t_last);
          take_last = t_mid_last >= c0 && t_mid_last <= c1;
        } else {
          k_end = 0;
          take_last = 0;
        }
      }
      for (; k < k_end; ++k) {
        const float t_mid = t_in + ((float)k + j) * step;
        if (VC_SKIP_IN_RAY(p) && k >= k_check) {
          int empty;
          const ulong last = vol_block_span(&g, q0, dq, inv_dq, q0 + t_mid * dq, t_in, j, inv_step, k, skip_margin, &empty);
          if (empty) {
            /* The loop's ++k moves past `last` (at most to k_end); the last segment is not skipped here */
            k = min(last, k_end - 1);
            continue;
          }
          k_check = last + 1;
        }
        ++samples;
        const float4 rgba = vol_segment_rgba(&g VC_IMG, q0 + t_mid * dq, origin + t_mid * dir, V, step, 1);
        if (rgba.w > 0.0f) {
          vol_composite(p, rgba, &C, &T, &tau, &compensation);
          /* One comparison per sample watches for both the depth (1 - T >= 0.5, exact as
           * T <= 0.5) and early termination (T <= 1 - et); T only falls, so each fires once */
          if (T <= watch) {
            if (!(depth < INFINITY) && T <= 0.5f) depth = t_mid;
            if (T <= t_stop) break;
            watch = depth < INFINITY ? t_stop : fmax(0.5f, t_stop);
          }
        }
      }
      /* The last segment, unless the march stopped early (or it lies outside the skipping box) */
      if (k == k_end && take_last && segments > 0) {
        const float t_k = t_in + (float)k * step;
        const float d = fmin(step, t_out - t_k);
        if (d > 0.0f) {
          const float t_mid = t_k + j * d;
          ++samples;
          /* A last segment of a whole step reads the tables as the others do */
          const float4 rgba = vol_segment_rgba(&g VC_IMG, q0 + t_mid * dq, origin + t_mid * dir, V, d, d >= step);
          if (rgba.w > 0.0f) {
            C += T * rgba.xyz;
            if (VC_IS_OPTICAL_DEPTH(p)) T = vc_exp(-(tau + (-vc_log1p(-rgba.w) - compensation)));
            else T *= 1.0f - rgba.w;
            if (!(depth < INFINITY) && T <= 0.5f) depth = t_mid;
          }
        }
      }
    } else {
      /* mip / minip over the chord ends and the midpoints; average by the midpoint rule */
      const int is_mip = mode == VC_MODE_MIP;
      float best = 0.0f, sum = 0.0f;
      if (mode != VC_MODE_AVERAGE) {
        best = vol_sample(&g VC_IMG, q0 + t_in * dq);
        depth = t_in;
      }
      for (ulong k = 0; k < segments; ++k) {
        const float t_k = t_in + (float)k * step;
        const float d = fmin(step, t_out - t_k);
        if (!(d > 0.0f)) continue;
        const float t_mid = t_k + 0.5f * d;
        const float x = vol_sample(&g VC_IMG, q0 + t_mid * dq);
        ++samples;
        if (mode == VC_MODE_AVERAGE) {
          sum += x * d;
        } else if (is_mip ? x > best : x < best) {
          best = x;
          depth = t_mid;
        }
      }
      if (mode == VC_MODE_AVERAGE) {
        best = sum / (t_out - t_in);
        depth = 0.5f * (t_in + t_out);
      } else {
        const float x = vol_sample(&g VC_IMG, q0 + t_out * dq);
        if (is_mip ? x > best : x < best) {
          best = x;
          depth = t_out;
        }
      }
      const float4 rgba = vol_classify(&g, best);
      C = rgba.w * rgba.xyz;
      T = 1.0f - rgba.w;
    }
  }

  /* Premultiplied RGBA; a background is composited under the volume */
  float4 out = (float4)(C, 1.0f - T);
  if (VC_HAS_BACKGROUND(p)) out = (float4)(C + T * g.background, 1.0f);
  const size_t pixel = (size_t)py * (size_t)p->width + (size_t)px;
  image[pixel] = out;
  depth_image[pixel] = depth + t_a;  /* t = s + t_A (infinity stays infinity) */
  sample_counts[pixel] = samples;
}
