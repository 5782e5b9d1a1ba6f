/* kernels/stages/intervals.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). Intervals: the ray's box, clip planes and the crop box (model section 3). */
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
