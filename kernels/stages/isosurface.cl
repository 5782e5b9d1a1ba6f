/* kernels/stages/isosurface.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). Output: the isosurface and its Whitted recursion (model section 9). */
/* ---- Isosurfaces (model section 9) ---- */

/* First crossing of iso_value on [t_start, min(box exit, t_max)], sampled every step, then
 * bisected iso_refinements times and linearly interpolated in the final bracket */
static int vol_find_iso_interval(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t0, float t1, float* t_hit,
                                 uint* samples);

#if defined(VC_VOLUMES) && VC_VOLUMES
/* Several volumes (model 14, drivers/volumes.cl): the nearest crossing of any volume's surface
 * and which volume's; a volume as the one volume of a vc_grid */
static int vol_volumes_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max,
                                float* t_hit, uint* samples, int* which);
static vc_grid vol_volume_view(const vc_grid* g, int v);
static float4 vol_volume_value_at(const vc_grid* g, const vc_grid* view, int v, float x, float3 q);
#endif

static int vol_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max, float* t_hit, uint* samples) {
#if defined(VC_VOLUMES) && VC_VOLUMES
  return vol_volumes_find_iso(g VC_IMG, o, d, t_start, t_max, t_hit, samples, 0);
#endif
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

/* A crossing's bracket [a, b] (f(a) = fa, f(b) = fb on either side of iso) bisected
 * iso_refinements times, then interpolated linearly (model 9); the samples at voxel coordinate
 * q0 + t dq - first (`first` a brick's first voxel, 0 for the whole volume) */
static float vol_iso_refine(const vc_grid* g VC_IMG_PARAM, float3 q0, float3 dq, float3 first, float iso, float a, float fa,
                            float b, float fb) {
  for (int r = 0; r < g->p->march.iso_refinements; ++r) {
    const float mid = 0.5f * (a + b), fm = vol_sample(g VC_IMG, q0 + mid * dq - first);
    if ((fm >= iso) == (fa >= iso)) {
      a = mid;
      fa = fm;
    } else {
      b = mid;
      fb = fm;
    }
  }
  return fa == fb ? a : clamp(a + (b - a) * (iso - fa) / (fb - fa), a, b);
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
      *t_hit = vol_iso_refine(g VC_IMG, q0, dq, (float3)(0.0f), iso, t_prev, f_prev, t_j, f_j);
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

/* A surface's colour at a hit at voxel coordinate q (model 9): the control points' colour at
 * iso_value, by label (model 5(g)) those of the label at the hit; the whole march's and a
 * brick's (drivers/bricks.cl) */
static float3 vol_iso_colour(const vc_grid* g, float3 q) {
  return vol_classify_value_at(g, g->p->march.iso_value, q).xyz;
}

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
  float3 c = vol_classify_points(g, p->march.iso_value).xyz;
  while (top > 0) {
    const vc_ray r = stack[--top];
    float t;
    /* The primary ray ends at the host's surface (model 10); the Whitted rays do not see it */
    const float t_max = r.depth == 0 ? t_host : INFINITY;
    uint* counted = r.depth == 0 ? samples : 0;
#if defined(VC_VOLUMES) && VC_VOLUMES
    /* Several volumes (model 14): the nearest surface of any, its volume's gradient and colour */
    int which = 0;
    const int hit = vol_volumes_find_iso(g VC_IMG, r.o, r.d, r.t_start, t_max, &t, counted, &which);
    const vc_grid view = vol_volume_view(g, which);
    const vc_grid* surface = &view;
#else
    const int hit = vol_find_iso(g VC_IMG, r.o, r.d, r.t_start, t_max, &t, counted);
    const vc_grid* surface = g;
#endif
    if (!hit) {
      if (r.depth > 0) colour += r.weight * g->background;
      continue;
    }
    if (r.depth == 0) *depth_out = t;
    const float3 pos = r.o + t * r.d, V = -r.d;
    const float3 q = vol_voxel_coord(surface, pos);
    const float3 grad = vol_gradient(surface VC_IMG, q);
#if defined(VC_VOLUMES) && VC_VOLUMES
    c = vol_volume_value_at(g, surface, which, p->march.iso_value, q).xyz;  /* (its volume's, by label at q) */
#else
    if (VC_IS_BY_LABEL(p)) c = vol_iso_colour(surface, q);
#endif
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
