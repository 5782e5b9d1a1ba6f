/* kernels/stages/shade.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Shade: gradients, shadow rays, ambient occlusion, local illumination (models 7 and 8). */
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
static floatN vol_specular_powerN(floatN x, float e) VC_WHOLE_POWER(floatN)
#undef VC_WHOLE_POWER

/* A light's terms of model 7 at a sample with normal N (facing V), view V and unit direction
 * L towards the light, N.L > 0: the diffuse weight kd N.L and the specular term, Cook-Torrance
 * (ks F D G / (pi max(N.V, 1e-4)): Schlick F, Beckmann D, Cook-Torrance G; 0 unless N.H > 0
 * and V.H > 0) or Blinn-Phong (ks max(N.H, 0)^shininess), H the unit half vector of L and V.
 * Written once for one ray (T float, vol_light_terms: vol_local_illumination) and for packets'
 * vector lanes (T floatN, vol_light_termsN: packets_shade.cl's vol_shadeN); POWER is
 * vol_specular_power of T */
#define VC_LIGHT_TERMS(T, POWER)                                                                                  \
  {                                                                                                               \
    T hx = lx + vx, hy = ly + vy, hz = lz + vz;                                                                   \
    const T h_inv = rsqrt(hx * hx + hy * hy + hz * hz);                                                           \
    hx *= h_inv, hy *= h_inv, hz *= h_inv;                                                                        \
    const T n_dot_h = nx * hx + ny * hy + nz * hz;                                                                \
    *diffuse = p->material.kd * n_dot_l;                                                                          \
    if (VC_IS_COOK_TORRANCE(p)) {                                                                                 \
      const T n_dot_v = nx * vx + ny * vy + nz * vz, v_dot_h = vx * hx + vy * hy + vz * hz;                       \
      const float m2 = p->material.roughness * p->material.roughness;                                            \
      const T one_minus = 1.0f - v_dot_h;                                                                         \
      const T F = p->material.f0 + (1.0f - p->material.f0) * (one_minus * one_minus * one_minus * one_minus * one_minus); \
      const T cos2 = n_dot_h * n_dot_h;                                                                           \
      const T D = vc_exp((cos2 - 1.0f) / (cos2 * m2)) / (m2 * cos2 * cos2);                                       \
      const T G = fmin(1.0f, 2.0f * n_dot_h * fmin(n_dot_v, n_dot_l) / v_dot_h);                                  \
      *spec = select((T)(0.0f), p->material.ks * F * D * G / (M_PI_F * fmax(n_dot_v, 1e-4f)),                     \
                     (n_dot_h > 0.0f) & (v_dot_h > 0.0f));                                                        \
    } else {                                                                                                      \
      *spec = p->material.ks * POWER(fmax(n_dot_h, 0.0f), p->material.shininess);                                 \
    }                                                                                                             \
  }
static void vol_light_terms(vc_params p, float nx, float ny, float nz, float vx, float vy, float vz, float lx, float ly,
                            float lz, float n_dot_l, float* diffuse, float* spec) VC_LIGHT_TERMS(float, vol_specular_power)
static void vol_light_termsN(vc_params p, floatN nx, floatN ny, floatN nz, floatN vx, floatN vy, floatN vz, floatN lx,
                             floatN ly, floatN lz, floatN n_dot_l, floatN* diffuse,
                             floatN* spec) VC_LIGHT_TERMS(floatN, vol_specular_powerN)
#undef VC_LIGHT_TERMS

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
  return mix(a, b, f.z).xyz * VC_GRADIENT_UNSCALE(g) * g->inv_spacing;
}

/* The gradient in world units: the analytic gradient of a tricubic filter, else central
 * differences of the trilinear field one voxel apart (labels: always the latter), on the fly
 * or precomputed */
static float3 vol_gradient(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_HAS_GRADIENTS(g->p)) return vol_gradient_precomputed(g, q);
  if (VC_IS_CUBIC(g->p)) {
    if (!VC_LABELS_AT(g)) {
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

/* A 2D transfer function (model 5(f)): the scene's boxes (vol_classify_boxes_in) */
static float4 vol_classify_boxes(const vc_grid* g, float x, float m) {
  return vol_classify_boxes_in(g->tf_values, g->tf_colors, g->p->transfer.point_count, x, m);
}

/* By label (model 5(g)): the function of the slot of the label volume's nearest voxel (slot 0:
 * the labels not listed) at the sample's value: control points, 2D boxes with the gradient's
 * magnitude as the scene's own boxes read it, or a label map at the nearest voxel's value */
static float4 vol_classify_by_label(const vc_grid* g VC_IMG_PARAM, float3 q) {
  const int slot = vol_label_slot(g, q);
  const int kind = vol_slot_kind(g, slot);
  if (kind == VC_TRANSFER_LABELS) return vol_classify_slot_at(g, slot, vol_label_map_value(g, q), 0.0f);
  const float x = vol_sample(g VC_IMG, q);
  if (kind == VC_TRANSFER_BOXES) return vol_classify_slot_at(g, slot, x, length(vol_gradient(g VC_IMG, q)));
  return vol_classify_slot_at(g, slot, x, 0.0f);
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
      const float8 u = vol_pre_voxels(g VC_IMG, q, &f);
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
 * clipped ray (model 3) marches what the clip keeps, interval after interval; with
 * several volumes, drivers/volumes.cl's march through them all */
#if defined(VC_VOLUMES) && VC_VOLUMES
static float vol_volumes_transmittance(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float distance);
#endif

static float vol_shadow_transmittance(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float light_distance) {
#if defined(VC_VOLUMES) && VC_VOLUMES
  /* Several volumes (model 14): through every volume, their optical depths added */
  return vol_volumes_transmittance(g VC_IMG, p, L, light_distance);
#else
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
#endif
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
    float diffuse, spec;
    vol_light_terms(p, N.x, N.y, N.z, V.x, V.y, V.z, L.x, L.y, L.z, n_dot_l, &diffuse, &spec);
    out += (S * falloff) * intensity * (diffuse * c + spec);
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
