/* kernels/drivers/bricks.cl (kernels/raycast.cl includes it with -DVC_BRICK=1, before
 * drivers/one_ray.cl; embedded at build time).
 * A brick's pass (model 15): every pixel's march state read, the samples the brick owns
 * taken, the state written back; the pass after the last brick writes the pixels from it. */

/* A pixel's state between bricks, float8 (bricks.h, kBrickStateFloats): composite C, T, the
 * optical depth, its compensation, the depth, the count; a projection (model 9) its extreme
 * (mip / minip) or its first interval's sum of f d (average) in s0, the second interval's
 * sum in s1, the depth (the extreme's first t; infinite before any sample) and the count */
typedef struct {
  vc_march m;
  float best, sum0, sum1;
} vc_brick_state;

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
  return b;
}

static float8 vol_brick_store(vc_params p, const vc_brick_state* b) {
  const vc_march* m = &b->m;
  if (VC_MODE_OF(p) == VC_MODE_COMPOSITE)
    return (float8)(m->C, m->T, m->tau, m->compensation, m->depth, as_float(m->samples));
  const float first = VC_MODE_OF(p) == VC_MODE_AVERAGE ? b->sum0 : b->best;
  return (float8)(first, b->sum1, 0.0f, 1.0f, 0.0f, 0.0f, m->depth, as_float(m->samples));
}

/* The brick's samples of the primary ray over its kept intervals, continuing the state */
static void vol_brick_march(const vc_grid* g VC_IMG_PARAM, int px, int py, float3 origin, float3 dir, float t_a,
                            float t_host, vc_brick_state* b) {
  float t_in, t_out, t2, t3;
  const int pieces = vol_primary_intervals(g, origin, dir, t_a, t_host, &t_in, &t_out, &t2, &t3);
  if (pieces == 0) return;
  if (VC_MODE_OF(g->p) == VC_MODE_COMPOSITE) {
    const float j = vol_sample_fraction(g->p, px, py);
    b->m = vol_composite_ray(g VC_IMG, origin, dir, t_in, t_out, j, b->m);
    if (pieces > 1) b->m = vol_composite_ray(g VC_IMG, origin, dir, t2, t3, j, b->m);
  } else {
    vol_project_interval(g VC_IMG, origin, dir, t_in, t_out, &b->best, &b->m.depth, &b->sum0, &b->m.samples);
    if (pieces > 1) vol_project_interval(g VC_IMG, origin, dir, t2, t3, &b->best, &b->m.depth, &b->sum1, &b->m.samples);
  }
}

/* The pass after the last brick: a projection's pixel from its state (the intervals found
 * again, for the average's lengths), a composite's as it stands */
static vc_march vol_brick_result(const vc_grid* g, float3 origin, float3 dir, float t_a, float t_host,
                                 const vc_brick_state* b) {
  if (VC_MODE_OF(g->p) == VC_MODE_COMPOSITE) return b->m;
  float t_in, t_out, t2, t3;
  const int pieces = vol_primary_intervals(g, origin, dir, t_a, t_host, &t_in, &t_out, &t2, &t3);
  vc_march m = vol_march_start();
  m.depth = b->m.depth;
  m.samples = b->m.samples;
  vol_projection_pixel(g, b->best, b->sum0, b->sum1, t_in, t_out, pieces, t2, t3, &m);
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
