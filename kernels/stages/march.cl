/* kernels/stages/march.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Rays and marches: camera rays, the march of a chord with every output mode, the pixel (model
 * sections 2, 4, 6, 10 and 11). */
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
#define VC_VOLUME_PARAM VC_IMG_KERNEL_PARAM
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
 * to its back value at t_in + (k + 1) step, t_out for the last; the depth is its start;
 * shaded, the straight colour C / alpha shaded at the midpoint t_k + d / 2 (as post shades
 * its sample there) and multiplied by alpha again. q0 is the whole grid's: in a brick (model
 * 15) a segment belongs to the brick owning its back sample, which samples the front again
 * where the brick in front took it (within a voxel of the back where the step is at most the
 * spacing: inside the ghosts, and the midpoint's gradient stencil with it) */
static void vol_march_preintegrated(const vc_grid* g VC_IMG_PARAM, float3 q0, float3 dq, float3 origin, float3 dir,
                                    float t_in, float t_out, ulong segments, vc_march* m) {
  const float step = g->p->march.step, t_stop = vol_stop_transmittance(g->p->march.early_termination);
#if VC_BRICK
  const float3 first = vload3(0, g->p->brick.offset);
  int have_front = 0;
  float front = 0.0f;
#else
  const float3 first = (float3)(0.0f);
  float front = vol_sample(g VC_IMG, q0 + t_in * dq);
  ++m->samples;
#endif
  for (ulong k = 0; k < segments; ++k) {
    const float t_k = t_in + (float)k * step;
    const float d = fmin(step, t_out - t_k);
    if (!(d > 0.0f)) continue;
    const float t_b = k + 1 < segments ? t_in + (float)(k + 1) * step : t_out;
    const float3 q_b = q0 + t_b * dq;
#if VC_BRICK
    if (!vol_brick_owns(g->p, q_b)) {
      have_front = 0;
      continue;
    }
    /* (t_k is where the whole march took the front: the previous back, or t_in) */
    if (!have_front) {
      front = vol_sample(g VC_IMG, q0 + t_k * dq - first);
      ++m->samples;
    }
    have_front = 1;
#endif
    const float back = vol_sample(g VC_IMG, q_b - first);
    ++m->samples;
    float4 rgba = vol_preintegrated(g, front, back, d / step);
    front = back;
    if (!(rgba.w > 0.0f)) continue;
    if (VC_HAS_SHADING(g->p)) {
      const float t_mid = t_k + 0.5f * d;
      rgba.xyz = vol_shade(g VC_IMG, rgba.xyz / rgba.w, q0 + t_mid * dq - first, origin + t_mid * dir, -dir) * rgba.w;
    }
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
    vol_march_preintegrated(g VC_IMG, q0, dq, origin, dir, t_in, t_out, segments, &m);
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

/* A primary ray's kept intervals of the chord (model 3 and 10): the box, ended at the host's
 * surface t_host, cut by the clip planes and the crop box; the count (0 to 2) */
static int vol_primary_intervals(const vc_grid* g, float3 origin, float3 dir, float t_a, float t_host, float* t_in,
                                 float* t_out, float* t2, float* t3) {
  *t2 = 0.0f;
  *t3 = 0.0f;
  if (!vol_intersect_box_from(origin, dir, g->box_lo, g->box_hi, -t_a, t_in, t_out)) return 0;
  if (VC_HAS_HOST_DEPTH(g->p)) *t_out = fmin(*t_out, t_host);
  if (!(*t_out > *t_in)) return 0;
  return VC_HAS_CLIP(g->p) ? vol_clip(g->p, origin, dir, t_in, t_out, t2, t3) : 1;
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
