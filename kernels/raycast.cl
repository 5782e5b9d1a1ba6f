/* volcast ray-cast kernel, OpenCL C 1.2: one work-item per pixel, docs/model.md.
 *
 * Written independently of the scalar oracle (engine/src/reference/); the helpers carry
 * the oracle's names with a vol_ prefix so the two can be read side by side. The host
 * specialises the program with build options:
 *   -DVC_DTYPE=VC_DTYPE_*       voxel type (always given)
 *   -DVC_SPECIALISED=1 with -DVC_PERSPECTIVE=0|1 -DVC_TRILINEAR=0|1 -DVC_LABELS=0|1
 *       -DVC_BACKGROUND=0|1     compile in only what the scene uses; without
 *                               VC_SPECIALISED the kernel reads these from the parameters.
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
#else
#error "VC_DTYPE must name a voxel type"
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
#define VC_IS_LABELS(p) (VC_LABELS)
#define VC_HAS_BACKGROUND(p) (VC_BACKGROUND)
#else
#define VC_IS_PERSPECTIVE(p) ((p)->projection == VC_PROJECTION_PERSPECTIVE)
#define VC_IS_TRILINEAR(p) ((p)->interpolation == VC_INTERPOLATION_TRILINEAR)
#define VC_IS_LABELS(p) ((p)->transfer_kind == VC_TRANSFER_LABELS)
#define VC_HAS_BACKGROUND(p) ((p)->has_background != 0)
#endif

typedef __constant const VcRenderParams* vc_params;

/* The volume's voxels and geometry, set up once per work-item */
typedef struct {
  __global const vc_voxel* data;
  vc_index nx, nxy;
  float3 q_max;     /* n - 1 per axis: the clamp of voxel coordinates */
  float3 cell_max;  /* max(n - 2, 0): the last cell origin trilinear may use */
} vc_grid;

/* Nearest at voxel coordinate q: round(q) = floor(q + 0.5) of q clamped to [0, n - 1];
 * q + 0.5 >= 0, so the conversion's truncation is the floor */
static vc_voxel vol_voxel_nearest(const vc_grid* g, float3 q) {
  const float3 c = fmin(clamp(q, (float3)(0.0f), g->q_max) + 0.5f, g->q_max);
  return g->data[(vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy];
}

static float vol_sample_nearest(const vc_grid* g, float3 q) { return (float)vol_voxel_nearest(g, q); }

/* Trilinear at voxel coordinate q, clamped to [0, n - 1] */
static float vol_sample_trilinear(const vc_grid* g, float3 q_in) {
  const float3 q = clamp(q_in, (float3)(0.0f), g->q_max);
  /* Cell origin: floor(q), kept below the last voxel so the +1 neighbour exists; on an
   * axis of one voxel q = 0 and both neighbours are voxel 0 */
  const float3 c0 = fmin(floor(q), g->cell_max);
  const float3 f = q - c0;
  const float3 c1 = fmin(c0 + 1.0f, g->q_max);
  const vc_index x0 = (vc_index)c0.x, y0 = (vc_index)c0.y * g->nx, z0 = (vc_index)c0.z * g->nxy;
  const vc_index x1 = (vc_index)c1.x, y1 = (vc_index)c1.y * g->nx, z1 = (vc_index)c1.z * g->nxy;
  __global const vc_voxel* d = g->data;
  const float v000 = d[x0 + y0 + z0], v100 = d[x1 + y0 + z0];
  const float v010 = d[x0 + y1 + z0], v110 = d[x1 + y1 + z0];
  const float v001 = d[x0 + y0 + z1], v101 = d[x1 + y0 + z1];
  const float v011 = d[x0 + y1 + z1], v111 = d[x1 + y1 + z1];
  const float a = mix(mix(v000, v100, f.x), mix(v010, v110, f.x), f.y);
  const float b = mix(mix(v001, v101, f.x), mix(v011, v111, f.x), f.y);
  return mix(a, b, f.z);
}

/* Piecewise-linear control points: clamp outside, linear between x_{i-1} <= x < x_i */
static float4 vol_classify_points(vc_params p, __global const float* xs, __global const float4* rgba, float x) {
  const int n = p->point_count;
  if (x <= xs[0]) return rgba[0];
  if (x >= xs[n - 1]) return rgba[n - 1];
  int i = 1;
  while (x >= xs[i]) ++i;
  return mix(rgba[i - 1], rgba[i], (x - xs[i - 1]) / (xs[i] - xs[i - 1]));
}

/* Label map: the table row of an integer voxel value (taken with nearest sampling) */
static int vol_label_index(vc_params p, vc_voxel x) { return clamp((int)x - p->label_min, 0, p->label_count - 1); }

/* The straight (not premultiplied) colour and opacity at voxel coordinate q; labels are
 * always sampled nearest so they never blend */
static float4 vol_classify_at(vc_params p, const vc_grid* g, float3 q, __global const float* xs,
                              __global const float4* colors) {
  if (VC_IS_LABELS(p)) return colors[vol_label_index(p, vol_voxel_nearest(g, q))];
  const float x = VC_IS_TRILINEAR(p) ? vol_sample_trilinear(g, q) : vol_sample_nearest(g, q);
  return vol_classify_points(p, xs, colors, x);
}

/* alpha = 1 - (1 - a)^(d / unit) in the expm1/log1p form; a = 1 is opaque */
static float vol_segment_alpha(float a, float d_over_unit) {
  return a >= 1.0f ? 1.0f : -expm1(d_over_unit * log1p(-a));
}

/* Robust slab test: axes with a zero direction component are tested by containment */
static int vol_intersect_box(float3 o, float3 d, float3 lo, float3 hi, float* t_in, float* t_out) {
  const int3 parallel = (d == (float3)(0.0f));
  if (any(parallel & ((o < lo) | (o > hi)))) return 0;
  const float3 inv = 1.0f / d;
  const float3 ta = (lo - o) * inv, tb = (hi - o) * inv;
  const float3 t_near = select(fmin(ta, tb), (float3)(-INFINITY), parallel);
  const float3 t_far = select(fmax(ta, tb), (float3)(INFINITY), parallel);
  *t_in = fmax(0.0f, fmax(t_near.x, fmax(t_near.y, t_near.z)));
  *t_out = fmin(t_far.x, fmin(t_far.y, t_far.z));
  return *t_out > *t_in;
}

/* One work-item per pixel of the tile at (tile_x0, tile_y0).
 * tf_values: control point values (points). tf_colors: control point or label RGBA.
 * tf_full_step: labels only, per label (r a', g a', b a', a') with a' the opacity of one
 * full step: the table the host computes once so full segments need no expm1/log1p. */
__kernel void vc_raycast(vc_params p, __global const vc_voxel* volume, __global const float* tf_values,
                         __global const float4* tf_colors, __global const float4* tf_full_step,
                         __global float4* image, __global uint* sample_counts, int tile_x0, int tile_y0,
                         int tile_w, int tile_h) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;

  /* Camera ray through the pixel centre; row 0 is the top */
  const float sx = (2.0f * ((float)px + 0.5f) / (float)p->width - 1.0f) * p->aspect * p->half_height;
  const float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p->height) * p->half_height;
  const float3 eye = vload3(0, p->eye), u = vload3(0, p->cam_u), v = vload3(0, p->cam_v), w = vload3(0, p->cam_w);
  float3 origin, dir;
  if (VC_IS_PERSPECTIVE(p)) {
    origin = eye;
    dir = normalize(sx * u + sy * v - w);
  } else {
    origin = eye + sx * u + sy * v;
    dir = -w;
  }

  float3 C = (float3)(0.0f);
  float T = 1.0f;
  uint samples = 0;
  float t_in, t_out;
  if (vol_intersect_box(origin, dir, vload3(0, p->box_lo), vload3(0, p->box_hi), &t_in, &t_out)) {
    vc_grid g;
    g.data = volume;
    g.nx = p->dims[0];
    g.nxy = p->dims[0] * p->dims[1];
    g.q_max = (float3)((float)(p->dims[0] - 1), (float)(p->dims[1] - 1), (float)(p->dims[2] - 1));
    g.cell_max = fmax(g.q_max - 1.0f, (float3)(0.0f));
    /* March in voxel coordinates: q(t) = q0 + t dq with q = (p - grid_origin) / spacing */
    const float3 inv_spacing = 1.0f / vload3(0, p->grid_spacing);
    const float3 q0 = (origin - vload3(0, p->grid_origin)) * inv_spacing;
    const float3 dq = dir * inv_spacing;
    const float step = p->step, inv_unit = 1.0f / p->opacity_unit_distance, et = p->early_termination;
    /* Midpoint segments [t_k, t_k + d_k]: full steps, then the last one, shorter */
    const ulong segments = (ulong)ceil((t_out - t_in) / step);
    const ulong full = segments > 0 ? segments - 1 : 0;
    ulong k = 0;
    for (; k < full; ++k) {
      const float3 q = q0 + (t_in + ((float)k + 0.5f) * step) * dq;
      ++samples;
      float4 rgba;
      if (VC_IS_LABELS(p)) {
        /* Premultiplied colour and opacity of a full step straight from the table */
        rgba = tf_full_step[vol_label_index(p, vol_voxel_nearest(&g, q))];
      } else {
        rgba = vol_classify_at(p, &g, q, tf_values, tf_colors);
        rgba.w = rgba.w > 0.0f ? vol_segment_alpha(rgba.w, step * inv_unit) : 0.0f;
        rgba.xyz *= rgba.w;
      }
      if (rgba.w > 0.0f) {
        C += T * rgba.xyz;
        T *= 1.0f - rgba.w;
        if (1.0f - T >= et) break;
      }
    }
    /* The last segment, unless the march stopped early */
    if (k == full && segments > 0) {
      const float t_k = t_in + (float)k * step;
      const float d = fmin(step, t_out - t_k);
      if (d > 0.0f) {
        const float3 q = q0 + (t_k + 0.5f * d) * dq;
        ++samples;
        const float4 rgba = vol_classify_at(p, &g, q, tf_values, tf_colors);
        if (rgba.w > 0.0f) {
          const float alpha = vol_segment_alpha(rgba.w, d * inv_unit);
          C += (T * alpha) * rgba.xyz;
          T *= 1.0f - alpha;
        }
      }
    }
  }

  /* Premultiplied RGBA; a background is composited under the volume */
  float4 out = (float4)(C, 1.0f - T);
  if (VC_HAS_BACKGROUND(p)) out = (float4)(C + T * vload3(0, p->background), 1.0f);
  const size_t pixel = (size_t)py * (size_t)p->width + (size_t)px;
  image[pixel] = out;
  sample_counts[pixel] = samples;
}
