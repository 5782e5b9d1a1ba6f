/* kernels/drivers/bricks.cl (kernels/raycast.cl includes it with -DVC_BRICK=1, before
 * drivers/one_ray.cl; embedded at build time).
 * A brick's pass (model 15): every pixel's march state read, the samples the brick owns
 * taken, the state written back; the pass after the last brick writes the pixels from it. */

/* A pixel's state between bricks, float8 (bricks.h, kBrickStateFloats): composite C, T, the
 * optical depth, its compensation, the depth, the count (an isosurface: its hit's colour, T 0
 * and depth, or the start state before a hit); a projection (model 9) its extreme (mip /
 * minip) or its first interval's sum of f d (average) in s0, the second interval's sum in s1,
 * by label (model 5(g)) the slot that classifies it in s2 (the extreme's, the average's
 * midpoint's where a brick owns it; 0 before), the depth (the extreme's first t; infinite
 * before any sample) and the count */
typedef struct {
  vc_march m;
  float best, sum0, sum1;
  int slot;
} vc_brick_state;

/* Whether the state is the composite march's (composite, isosurface) rather than a
 * projection's (`|`, not `||`: a specialised mode is a constant, which clang warns of) */
static int vol_brick_carries_march(vc_params p) {
  const int mode = VC_MODE_OF(p);
  return (mode == VC_MODE_COMPOSITE) | (mode == VC_MODE_ISOSURFACE);
}

static vc_brick_state vol_brick_load(float8 s) {
  vc_brick_state b;
  b.m.C = s.s012;
  b.m.T = s.s3;
  b.m.tau = s.s4;
  b.m.compensation = s.s5;
  b.m.depth = s.s6;
  b.m.samples = as_uint(s.s7);
  b.best = s.s0;
  b.sum0 = s.s0;
  b.sum1 = s.s1;
  b.slot = (int)s.s2;
  return b;
}

static float8 vol_brick_store(vc_params p, const vc_brick_state* b) {
  const vc_march* m = &b->m;
  if (vol_brick_carries_march(p))
    return (float8)(m->C, m->T, m->tau, m->compensation, m->depth, as_float(m->samples));
  const float first = VC_MODE_OF(p) == VC_MODE_AVERAGE ? b->sum0 : b->best;
  return (float8)(first, b->sum1, (float)b->slot, 1.0f, 0.0f, 0.0f, m->depth, as_float(m->samples));
}

/* ---- Isosurfaces through bricks (model 15): the primary ray only (no shadow rays, no
 * Whitted rays: the host refuses them) ---- */

/* The first crossing among one interval's brackets [t_{j-1}, t_j] whose end t_j the brick owns,
 * sampled, bisected and interpolated as vol_find_iso_interval does: t_{j-1}, the bisections and
 * the hit lie within a step of t_j, inside the ghosts where a step moves at most a voxel along
 * each axis (the host checks it); the count: the owned ends and the samples the brick adds */
static int vol_brick_iso_interval(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t0, float t1, float* t_hit,
                                  uint* samples) {
  const float iso = g->p->march.iso_value, step = g->p->march.step;
  const float3 q0 = vol_voxel_coord(g, o), dq = d * g->inv_spacing, first = vload3(0, g->p->brick.offset);
  const ulong n = (ulong)ceil((t1 - t0) / step);
  int have_prev = 0;
  float t_prev = t0, f_prev = 0.0f;
  for (ulong j = 1; j <= n; ++j) {
    const float t_j = fmin(t0 + (float)j * step, t1);
    const float3 q_j = q0 + t_j * dq;
    if (!vol_brick_owns(g->p, q_j)) {
      have_prev = 0;
      continue;
    }
    if (!have_prev) {
      /* The bracket's start, at the t the whole march samples it (j - 1 = 0: t0 itself) */
      t_prev = fmin(t0 + (float)(j - 1) * step, t1);
      f_prev = vol_sample(g VC_IMG, q0 + t_prev * dq - first);
      ++*samples;
    }
    const float f_j = vol_sample(g VC_IMG, q_j - first);
    ++*samples;
    have_prev = 1;
    if ((f_j >= iso) != (f_prev >= iso)) {
      *t_hit = vol_iso_refine(g VC_IMG, q0, dq, first, iso, t_prev, f_prev, t_j, f_j);
      return 1;
    }
    t_prev = t_j;
    f_prev = f_j;
  }
  return 0;
}

/* The brick's part of the primary ray's isosurface (as vol_find_iso over the kept intervals,
 * then vol_trace_isosurface's local colour at a hit): a pixel a brick in front has hit keeps
 * its hit, the nearest one */
static void vol_brick_isosurface(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_a, float t_host,
                                 vc_march* m) {
  if (m->depth < INFINITY) return;
  float t0, t1, t2 = 0.0f, t3 = 0.0f, t;
  if (!vol_intersect_box_from(origin, dir, g->box_lo, g->box_hi, -t_a, &t0, &t1)) return;
  t1 = fmin(t1, t_host);
  if (!(t1 > t0)) return;
  const int pieces = VC_HAS_CLIP(g->p) ? vol_clip(g->p, origin, dir, &t0, &t1, &t2, &t3) : 1;
  int hit = 0;
  if (pieces > 0) hit = vol_brick_iso_interval(g VC_IMG, origin, dir, t0, t1, &t, &m->samples);
  if (pieces > 1 && !hit) hit = vol_brick_iso_interval(g VC_IMG, origin, dir, t2, t3, &t, &m->samples);
  if (!hit) return;
  const float3 pos = origin + t * dir, V = -dir, q = vol_voxel_coord(g, pos) - vload3(0, g->p->brick.offset);
  const float3 grad = vol_gradient(g VC_IMG, q);
  const float3 N = length(grad) > 0.0f ? vol_facing_normal(grad, V) : V;
  const float beta = g->p->material.transmitted_highlight
                         ? (dot(grad, dir) > 0.0f ? g->p->material.ior : 1.0f / g->p->material.ior)
                         : 0.0f;
  m->C = vol_local_illumination(g VC_IMG, vol_iso_colour(g, q), pos, N, V, beta);
  m->T = 0.0f;
  m->depth = t;
}

/* The brick's samples of the primary ray over its kept intervals, continuing the state */
static void vol_brick_march(const vc_grid* g VC_IMG_PARAM, int px, int py, float3 origin, float3 dir, float t_a,
                            float t_host, vc_brick_state* b) {
  if (VC_MODE_OF(g->p) == VC_MODE_ISOSURFACE) {
    vol_brick_isosurface(g VC_IMG, origin, dir, t_a, t_host, &b->m);
    return;
  }
  float t_in, t_out, t2, t3;
  const int pieces = vol_primary_intervals(g, origin, dir, t_a, t_host, &t_in, &t_out, &t2, &t3);
  if (pieces == 0) return;
  if (VC_MODE_OF(g->p) == VC_MODE_COMPOSITE) {
    const float j = vol_sample_fraction(g->p, px, py);
    b->m = vol_composite_ray(g VC_IMG, origin, dir, t_in, t_out, j, b->m);
    if (pieces > 1) b->m = vol_composite_ray(g VC_IMG, origin, dir, t2, t3, j, b->m);
  } else {
    vol_project_interval(g VC_IMG, origin, dir, t_in, t_out, &b->best, &b->m.depth, &b->slot, &b->sum0, &b->m.samples);
    if (pieces > 1)
      vol_project_interval(g VC_IMG, origin, dir, t2, t3, &b->best, &b->m.depth, &b->slot, &b->sum1, &b->m.samples);
    vol_average_slot(g, origin, dir, t_in, t_out, pieces, t3, &b->slot);
  }
}

/* The pass after the last brick: a projection's pixel from its state (the intervals found
 * again, for the average's lengths), a composite's or an isosurface's as it stands */
static vc_march vol_brick_result(const vc_grid* g, float3 origin, float3 dir, float t_a, float t_host,
                                 const vc_brick_state* b) {
  if (vol_brick_carries_march(g->p)) return b->m;
  float t_in, t_out, t2, t3;
  const int pieces = vol_primary_intervals(g, origin, dir, t_a, t_host, &t_in, &t_out, &t2, &t3);
  vc_march m = vol_march_start();
  m.depth = b->m.depth;
  m.samples = b->m.samples;
  vol_projection_pixel(g, b->best, b->slot, b->sum0, b->sum1, t_in, t_out, pieces, t2, t3, &m);
  return m;
}

/* One pixel's pass of one brick, or the pass after the last */
static void vol_brick_pixel(const vc_grid* g VC_IMG_PARAM, int px, int py, float3 origin, float3 dir, float t_a,
                            float t_host, __global float8* state, __global float4* image, __global float* depth_image,
                            __global uint* sample_counts, __global const float* host_depth,
                            __global const float4* host_rgba) {
  vc_brick_state b = vol_brick_load(*state);
  if (g->p->brick.last) {
    const vc_march m = vol_brick_result(g, origin, dir, t_a, t_host, &b);
    vol_write_pixel(g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
    return;
  }
  vol_brick_march(g VC_IMG, px, py, origin, dir, t_a, t_host, &b);
  *state = vol_brick_store(g->p, &b);
}
