/* kernels/stages/project.cl (kernels/raycast.cl includes it after march.cl; embedded at build
 * time). The output stage's projections (model section 9): mip, minip and average over a ray's
 * kept intervals, their pixel, and the unclassified projection several volumes take of each
 * volume (model 14); by label, the slot of the point a projection's depth reports (5(g)). */

/* Whether sample x at t replaces the extreme (best, at depth) of a mip / minip: the first
 * sample, a strictly greater (smaller) one, or an equal one nearer (the first sample holding
 * the extreme wins, model 10, in whatever order bricks and ranks meet, model 15) */
static int vol_projection_better(int is_mip, float x, float t, float best, float depth) {
  return !(depth < INFINITY) || (is_mip ? x > best : x < best) || (x == best && t < depth);
}

/* A projection's sample at the chord's parameter t: the voxel coordinate, or in a brick
 * (model 15) whether it owns the sample and the brick's own coordinate */
static int vol_projection_q(const vc_grid* g, float3 q0, float3 dq, float t, float3* q) {
  *q = q0 + t * dq;
#if VC_BRICK
  if (!vol_brick_owns(g->p, *q)) return 0;
  *q -= vload3(0, g->p->brick.offset);
#endif
  return 1;
}

/* mip / minip: sample x at t and voxel coordinate q becomes the extreme (by label, model 5(g),
 * with the slot of q's label, which classifies it) */
static void vol_project_take(const vc_grid* g, float x, float t, float3 q, float* best, float* depth, int* slot) {
  *best = x;
  *depth = t;
  if (VC_IS_BY_LABEL(g->p)) *slot = vol_label_slot(g, q);
}

/* mip / minip over the chord end t_end: the extreme so far replaced where better */
static void vol_project_end(const vc_grid* g VC_IMG_PARAM, float3 q0, float3 dq, float t_end, int is_mip, float* best,
                            float* depth, int* slot) {
  float3 q;
  if (!vol_projection_q(g, q0, dq, t_end, &q)) return;
  const float x = vol_sample_by_label(g VC_IMG, q);
  if (vol_projection_better(is_mip, x, t_end, *best, *depth)) vol_project_take(g, x, t_end, q, best, depth, slot);
}

/* One interval [t_in, t_out] of a projection (model 9), continuing its state: mip / minip the
 * extreme over the chord ends and the midpoints and the t of its first sample (*depth infinite
 * before any; by label the slot there, *slot), average the sum of f(m_k) d_k (*sum); in a brick
 * only the samples it owns */
static void vol_project_interval(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_in, float t_out,
                                 float* best, float* depth, int* slot, float* sum, uint* samples) {
  const int mode = VC_MODE_OF(g->p);
  const float3 q0 = vol_voxel_coord(g, origin);
  const float3 dq = dir * g->inv_spacing;
  const float step = g->p->march.step;
  const ulong segments = (ulong)ceil((t_out - t_in) / step);
  const int is_mip = mode == VC_MODE_MIP, average = mode == VC_MODE_AVERAGE;
  if (!average) vol_project_end(g VC_IMG, q0, dq, t_in, is_mip, best, depth, slot);
  for (ulong k = 0; k < segments; ++k) {
    const float t_k = t_in + (float)k * step;
    const float d = fmin(step, t_out - t_k);
    if (!(d > 0.0f)) continue;
    const float t_mid = t_k + 0.5f * d;
    float3 q;
    if (!vol_projection_q(g, q0, dq, t_mid, &q)) continue;
    const float x = vol_sample_by_label(g VC_IMG, q);  /* (by label, a label map's nearest voxel) */
    ++*samples;
    if (average) {
      *sum += x * d;
    } else if (vol_projection_better(is_mip, x, t_mid, *best, *depth)) {
      vol_project_take(g, x, t_mid, q, best, depth, slot);
    }
  }
  if (!average) vol_project_end(g VC_IMG, q0, dq, t_out, is_mip, best, depth, slot);
}

/* The average's depth (model 10): midway from the first entry to the last exit */
static float vol_average_depth(float t_in, float t_out, int pieces, float t3) {
  return 0.5f * (t_in + (pieces > 1 ? t3 : t_out));
}

/* By label (model 5(g)): an average's slot, the label's at its depth's point, where the brick
 * owns that point (model 15; whole, always) */
static void vol_average_slot(const vc_grid* g, float3 origin, float3 dir, float t_in, float t_out, int pieces, float t3,
                             int* slot) {
  if (!VC_IS_BY_LABEL(g->p)) return;
  if (VC_MODE_OF(g->p) != VC_MODE_AVERAGE) return;  /* (a specialised mode is a constant: no &&) */
  float3 q;
  if (pieces > 0 &&
      vol_projection_q(g, vol_voxel_coord(g, origin), dir * g->inv_spacing, vol_average_depth(t_in, t_out, pieces, t3), &q))
    *slot = vol_label_slot(g, q);
}

/* The pixel of a projection from its state over the kept intervals (model 3 and 9): mip /
 * minip the extreme (none: nothing), average each interval's sum over its length, two
 * intervals' means weighted by their lengths, the depth midway from the first entry to the last
 * exit; then classified (by label by the function of `slot`, model 5(g)) */
static void vol_projection_pixel(const vc_grid* g, float best, int slot, float sum0, float sum1, float t_in, float t_out,
                                 int pieces, float t2, float t3, vc_march* m) {
  if (VC_MODE_OF(g->p) == VC_MODE_AVERAGE) {
    if (pieces == 0) return;
    best = sum0 / (t_out - t_in);
    if (pieces > 1) {
      const float second = sum1 / (t3 - t2);
      const float l1 = t_out - t_in, l2 = t3 - t2;
      best = (best * l1 + second * l2) / (l1 + l2);
    }
    m->depth = vol_average_depth(t_in, t_out, pieces, t3);
  } else if (!(m->depth < INFINITY)) {
    return;
  }
  const float4 rgba = vol_classify_slot(g, slot, best);
  m->C = rgba.w * rgba.xyz;
  m->T = 1.0f - rgba.w;
}

/* The projection of the kept intervals (model 3): mip / minip the extreme of both (the first
 * on ties), average the length-weighted mean */
static vc_march vol_projection_ray(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_in, float t_out,
                                   int pieces, float t2, float t3) {
  vc_march m = vol_march_start();
  float best = 0.0f, sum0 = 0.0f, sum1 = 0.0f;
  int slot = 0;
  vol_project_interval(g VC_IMG, origin, dir, t_in, t_out, &best, &m.depth, &slot, &sum0, &m.samples);
  if (pieces > 1) vol_project_interval(g VC_IMG, origin, dir, t2, t3, &best, &m.depth, &slot, &sum1, &m.samples);
  vol_average_slot(g, origin, dir, t_in, t_out, pieces, t3, &slot);
  vol_projection_pixel(g, best, slot, sum0, sum1, t_in, t_out, pieces, t2, t3, &m);
  return m;
}

/* The same projection unclassified, what several volumes take of each volume (model 14): mip /
 * minip the extreme of both pieces (the nearer on ties), average the length-weighted mean, its
 * depth midway from the first entry to the last exit; `depth` starts at infinity */
static float vol_project_pieces(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, float t_in, float t_out,
                                int pieces, float t2, float t3, float* depth, uint* samples) {
  float best = 0.0f, sum0 = 0.0f, sum1 = 0.0f;
  int slot = 0;  /* (several volumes take no functions by label) */
  vol_project_interval(g VC_IMG, origin, dir, t_in, t_out, &best, depth, &slot, &sum0, samples);
  if (pieces > 1) vol_project_interval(g VC_IMG, origin, dir, t2, t3, &best, depth, &slot, &sum1, samples);
  if (VC_MODE_OF(g->p) != VC_MODE_AVERAGE) return best;
  const float l1 = t_out - t_in;
  *depth = 0.5f * (t_in + (pieces > 1 ? t3 : t_out));
  if (pieces < 2) return sum0 / l1;
  const float l2 = t3 - t2;
  return (sum0 / l1 * l1 + sum1 / l2 * l2) / (l1 + l2);
}
