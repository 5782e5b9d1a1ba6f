/* kernels/drivers/volumes.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Several volumes along one ray (model section 14): each volume's view, the cuts, a segment
 * over several volumes and the transmittance through them; drivers/volumes_modes.cl marches
 * them (vc_raycast_volumes). */
/* ---- Several volumes (model section 14): one ray over up to four boxes ----
 *
 * Each volume's voxels in one buffer (float32, or half under storage half) or, under the image
 * sampler (-DVC_IMAGE=1), in the kernel's image v (VC_READ_IMAGE, times vflt[16 v + 15]); its
 * precomputed gradients (where asked) in another buffer at the same voxel index, 4 halves a
 * voxel; per volume v,
 * vint[VC_VOLUME_INTS v ..]: nx, ny, nz, its first voxel (low and high 32 bits), its first colour in
 * tf_colors and how many (control points, boxes or label rows), the first of its 8^3 blocks'
 * transparency flags in `empty`, its function's kind (VC_TRANSFER_POINTS, _LABELS, _BOXES or,
 * the first volume only, _BY_LABEL: its label slots in label_slots on its grid, each slot's
 * first point, from its own, and count in slot_points), its first float in tf_values (a
 * point's value, or a box's four bounds), its label map's
 * first label and its last row (value - first label, clamped to [0, last]), and the first and
 * the last of its blocks that are not transparent per axis (x, y, z, then x, y, z; the first
 * past the last where every block is); vflt[16 v ..]:
 * origin (3), 1 / spacing (3), box lo (3), box hi (3), 1 / opacity unit, the gradient
 * threshold, its gradients' 1 / (2 s) (0 on the fly), its image's read scale (0 for buffers),
 * box-centred as every position here.
 * The union of the chords is cut at every box face; in each interval the volumes whose chords
 * cover it contribute to every sample: their optical depths add and their colours mix by
 * extinction, each volume's colour shaded by its own gradient. The clip planes and the crop
 * box cut every volume's chord (model 3's vol_clip); shadow and ambient occlusion rays march
 * through every volume the same way (vol_volumes_transmittance, which stages/shade.cl's
 * vol_shadow_transmittance calls). Each volume is sampled through its view
 * (vol_volume_view) with the single volume's filters (a label map's nearest) and classified by
 * its own function; post-classification. */
/* Volume v as the one volume of a vc_grid: its voxels, their geometry, its box, its function
 * (its colours' count is vint[VC_VOLUME_INTS v + 6]) and its precomputed gradients, so the single volume's
 * samplers (stages/sample.cl: nearest, trilinear, Catmull-Rom, B-spline on its own
 * coefficients), gradient (stages/shade.cl: on the fly or its own precomputed, with its own
 * 1 / (2 s)) and projection (stages/march.cl) read it as they read one volume */
static vc_grid vol_volume_view(const vc_grid* g, int v) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  __global const float* vf = g->volume_floats + 16 * v;
  vc_grid view = *g;
  const ulong first = (ulong)(uint)vi[3] | ((ulong)(uint)vi[4] << 32);
  view.data = g->volume_voxels + first;
  view.gradients = g->volume_gradients + 4 * first;
  view.gradient_unscale = vf[14];
  view.image_index = v;
  view.image_scale = vf[15];
  view.nx = (vc_index)vi[0];
  view.nxy = view.nx * (vc_index)vi[1];
  view.last_voxel = view.nxy * (vc_index)vi[2] - 1;
  view.q_max = (float3)((float)(vi[0] - 1), (float)(vi[1] - 1), (float)(vi[2] - 1));
  view.cell_max = fmax(view.q_max - 1.0f, (float3)(0.0f));
  view.grid_origin = vload3(0, vf);
  view.inv_spacing = vload3(1, vf);
  view.box_lo = vload3(2, vf);
  view.box_hi = vload3(3, vf);
  view.inv_unit = vf[12];
  view.tf_values = g->tf_values + vi[9];
  view.tf_colors = g->tf_colors + vi[5];
  view.view_labels = vi[8] == VC_TRANSFER_LABELS;
  view.label_min = vi[10];
  view.label_max = vi[11];
  return view;
}

/* Volume v's straight colour and opacity of value x by its control points or its label map
 * (model 5(b): the row of the integer x; a label not listed has a transparent row) */
static float4 vol_volume_value(const vc_grid* g, const vc_grid* view, int v, float x) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  if (vi[8] == VC_TRANSFER_LABELS) return view->tf_colors[clamp((int)x - view->label_min, 0, view->label_max)];
  return vol_classify_points_in(view->tf_values, view->tf_colors, vi[6], x);
}

/* Volume v's straight colour and opacity of value x at voxel coordinate q of its view: by label
 * (model 5(g), the first volume) the control points of the slot of its label volume's nearest
 * voxel to q, else vol_volume_value */
static float4 vol_volume_value_at(const vc_grid* g, const vc_grid* view, int v, float x, float3 q) {
  if (g->volume_ints[VC_VOLUME_INTS * v + 8] != VC_TRANSFER_BY_LABEL) return vol_volume_value(g, view, v, x);
  const int slot = vol_label_slot(view, q), first = view->slot_points[2 * slot];
  return vol_classify_points_in(view->tf_values + first, view->tf_colors + first, view->slot_points[2 * slot + 1], x);
}

/* Volume v's 2D boxes (model 5(f)) at value x and gradient magnitude m: the boxes holding
 * (x, m) in list order, opacities as independent media, colours weighted by opacity, as one
 * volume's (stages/shade.cl's vol_classify_boxes, over the view's own boxes) */
static float4 vol_volume_boxes(const vc_grid* view, int n, float x, float m) {
  float transmit = 1.0f, weight = 0.0f;
  float3 c = (float3)(0.0f);
  for (int i = 0; i < n; ++i) {
    const float4 b = vload4(i, view->tf_values);
    if (x >= b.x && x <= b.y && m >= b.z && m <= b.w) {
      const float4 rgba = view->tf_colors[i];
      transmit *= 1.0f - rgba.w;
      weight += rgba.w;
      c += rgba.w * rgba.xyz;
    }
  }
  if (!(weight > 0.0f)) return (float4)(0.0f);
  return (float4)(c * (1.0f / weight), 1.0f - transmit);
}

/* Volume v's straight colour and opacity at voxel coordinate q of its view, unshaded (shadow
 * rays; apart from vol_volume_sample, which shadow rays would otherwise call back into): its
 * value classified, or its 2D boxes at its value and its own gradient's magnitude */
static float4 vol_volume_classified(const vc_grid* g VC_IMG_PARAM, const vc_grid* view, int v, float3 q) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  if (vi[8] == VC_TRANSFER_BOXES)
    return vol_volume_boxes(view, vi[6], vol_sample(view VC_IMG, q), length(vol_gradient(view VC_IMG, q)));
  return vol_volume_value_at(g, view, v, vol_sample(view VC_IMG, q), q);
}

/* Volume v's straight colour c at voxel coordinate q of its view (box-centred position pos),
 * shaded (model 14) by its own gradient, its filter's (vol_gradient: central differences of
 * its trilinear field one voxel apart, or a tricubic filter's analytic one), faded by its own
 * threshold (model 7), lit with the shadows and occlusion of every volume; vol_volume_sample:
 * its straight colour and opacity at pos, so shaded */
static float3 vol_volume_shaded(const vc_grid* g VC_IMG_PARAM, const vc_grid* view, int v, float3 c, float3 q, float3 pos,
                                float3 V) {
  const float3 grad = vol_gradient(view VC_IMG, q);
  const float w = fmin(1.0f, length(grad) / g->volume_floats[16 * v + 13]);
  if (!(w > 0.0f)) return c;
  return mix(c, vol_local_illumination(g VC_IMG, c, pos, vol_facing_normal(grad, V), V, 0.0f), w);
}

static float4 vol_volume_sample(const vc_grid* g VC_IMG_PARAM, int v, float3 pos, float3 V) {
  const vc_grid view = vol_volume_view(g, v);
  const float3 q = vol_voxel_coord(&view, pos);
  float4 rgba = vol_volume_classified(g VC_IMG, &view, v, q);
  if (!VC_HAS_SHADING(g->p) || !(rgba.w > 0.0f)) return rgba;
  rgba.xyz = vol_volume_shaded(g VC_IMG, &view, v, rgba.xyz, q, pos, V);
  return rgba;
}

/* Whether volume v's 8^3 block at pos is one the host found transparent (model 6: every sample
 * a segment can take there has opacity 0, so leaving it out changes nothing) */
/* Volume v's 8^3 block holding its voxel coordinate q (clamped to its voxels) */
static int3 vol_volume_block(const vc_grid* g, int v, float3 q) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  const float3 q_max = (float3)((float)(vi[0] - 1), (float)(vi[1] - 1), (float)(vi[2] - 1));
  return convert_int3(clamp(q, (float3)(0.0f), q_max)) >> 3;
}

static int vol_volume_empty(const vc_grid* g, int v, float3 pos) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  __global const float* vf = g->volume_floats + 16 * v;
  const int3 b = vol_volume_block(g, v, (pos - vload3(0, vf)) * vload3(1, vf));
  const int bx = (vi[0] + 7) >> 3, by = (vi[1] + 7) >> 3;
  return g->volume_empty[vi[7] + b.x + bx * (b.y + by * b.z)];
}

/* The empty-space jump of the several volumes' march (models 6 and 14): where every volume in
 * `set` is, at o + t d, in a block the host found transparent (the caller's sample found them
 * so: vol_volume_empty), the t (less a margin for the rounding of positions) before which the
 * ray stays in each of those blocks: every sample before it is transparent in every volume, so
 * leaving it out changes nothing.
 * A block spans voxel coordinates [8 b, 8 b + 8) of its volume, the first and the last to the
 * box's ends (positions are clamped to the voxels before their block is found). */
static float vol_volumes_clear_until(const vc_grid* g, int set, float3 o, float3 d, float t) {
  float t_clear = INFINITY;
  for (int v = 0; v < g->volume_count; ++v) {
    if (!((set >> v) & 1)) continue;
    __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
    __global const float* vf = g->volume_floats + 16 * v;
    const float3 q = (o + t * d - vload3(0, vf)) * vload3(1, vf), dq = d * vload3(1, vf);
    const int3 b = vol_volume_block(g, v, q), last = (int3)(vi[0] - 1, vi[1] - 1, vi[2] - 1) >> 3;
    const float3 lo = convert_float3(b << 3), hi = convert_float3((b + 1) << 3);
    const float lo_a[3] = {b.x == 0 ? -INFINITY : lo.x, b.y == 0 ? -INFINITY : lo.y, b.z == 0 ? -INFINITY : lo.z};
    const float hi_a[3] = {b.x == last.x ? INFINITY : hi.x, b.y == last.y ? INFINITY : hi.y, b.z == last.z ? INFINITY : hi.z};
    const float q_a[3] = {q.x, q.y, q.z}, dq_a[3] = {dq.x, dq.y, dq.z};
    float exit = INFINITY, fastest = 0.0f;
    for (int a = 0; a < 3; ++a) {
      fastest = fmax(fastest, fabs(dq_a[a]));
      if (dq_a[a] > 0.0f) exit = fmin(exit, (hi_a[a] - q_a[a]) / dq_a[a]);
      else if (dq_a[a] < 0.0f) exit = fmin(exit, (lo_a[a] - q_a[a]) / dq_a[a]);
    }
    /* (1e-3 voxels and the rounding of far coordinates, in t) */
    const float margin = (1e-3f + 1e-6f * fmax(fabs(q.x), fmax(fabs(q.y), fabs(q.z)))) / fmax(fastest, 1e-30f);
    t_clear = fmin(t_clear, t + exit - margin);
  }
  return t_clear;
}

/* A ray's pieces and cuts (model 14): volume v's pieces [piece[4 v], piece[4 v + 1]] and, when
 * count[v] is 2, [piece[4 v + 2], piece[4 v + 3]]; every piece end in cuts, in order */
typedef struct {
  float piece[4 * VC_MAX_VOLUMES];
  int count[VC_MAX_VOLUMES];
  float cuts[4 * VC_MAX_VOLUMES];
  int n_cuts;
} vc_volume_cuts;

/* The pieces of o + t d over [t_min, t_max]: each box's chord, ended at t_max, cut by the clip
 * planes and the crop box (vol_clip, model 3) into at most two pieces, which are world-space
 * cuts, the same for every volume; the piece ends sorted into the cuts */
static void vol_volumes_cut(const vc_grid* g, float3 o, float3 d, float t_min, float t_max, vc_volume_cuts* c) {
  c->n_cuts = 0;
  for (int v = 0; v < g->volume_count; ++v) {
    __global const float* vf = g->volume_floats + 16 * v;
    float t0, t1, t2 = 0.0f, t3 = 0.0f;
    c->count[v] = 0;
    if (!vol_intersect_box_from(o, d, vload3(2, vf), vload3(3, vf), t_min, &t0, &t1)) continue;
    t1 = fmin(t1, t_max);
    if (!(t1 > t0)) continue;
    const int n = VC_HAS_CLIP(g->p) ? vol_clip(g->p, o, d, &t0, &t1, &t2, &t3) : 1;
    c->count[v] = n;
    c->piece[4 * v] = t0;
    c->piece[4 * v + 1] = t1;
    c->piece[4 * v + 2] = t2;
    c->piece[4 * v + 3] = t3;
    for (int j = 0; j < 2 * n; ++j) c->cuts[c->n_cuts++] = c->piece[4 * v + j];
  }
  for (int i = 1; i < c->n_cuts; ++i)
    for (int j = i; j > 0 && c->cuts[j - 1] > c->cuts[j]; --j) {
      const float t = c->cuts[j];
      c->cuts[j] = c->cuts[j - 1];
      c->cuts[j - 1] = t;
    }
}

/* The last full segment of an interval from c0 in segments of `step` (n of them, the last
 * possibly shorter) whose sample t_k + j step lies before t_clear, or VC_NO_JUMP */
#define VC_NO_JUMP 0xffffffffu
static uint vol_volumes_jump(float t_clear, float c0, float j, float step, uint n) {
  if (!(t_clear > c0)) return VC_NO_JUMP;
  const float k = floor((t_clear - c0) / step - j);
  if (!(k >= 0.0f)) return VC_NO_JUMP;
  return (uint)fmin(k, (float)(n - 2));
}

/* The segments [*first, *end) of an interval [c0, c1] of o + t d (n segments of `step` from
 * c0, sampled at fraction j of each) whose samples may fall in a block that some volume of
 * `set` does not find transparent: those inside the box of each one's blocks that are not
 * (vint's last six), widened by 1e-3 voxels and the rounding of its coordinates. Every sample
 * outside is transparent in every volume of the set (model 6), so leaving it out changes
 * nothing; none where no volume has such a block */
static void vol_volumes_span(const vc_grid* g, int set, float3 o, float3 d, float c0, float c1, float j, uint n,
                             uint* first, uint* end) {
  float t0 = INFINITY, t1 = -INFINITY;
  for (int v = 0; v < g->volume_count; ++v) {
    __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
    if (!((set >> v) & 1) || vi[12] > vi[15]) continue;
    __global const float* vf = g->volume_floats + 16 * v;
    const float3 q0 = (o - vload3(0, vf)) * vload3(1, vf), dq = d * vload3(1, vf);
    const float3 qa = q0 + c0 * dq, qb = q0 + c1 * dq;
    const float size = fmax(fmax(fmax(fabs(qa.x), fabs(qb.x)), fmax(fabs(qa.y), fabs(qb.y))), fmax(fabs(qa.z), fabs(qb.z)));
    const float q_a[3] = {q0.x, q0.y, q0.z}, dq_a[3] = {dq.x, dq.y, dq.z};
    float ta = -INFINITY, tb = INFINITY, fastest = 0.0f;
    for (int a = 0; a < 3; ++a) {
      const int last = (vi[a] - 1) >> 3;
      const float lo = vi[12 + a] == 0 ? -INFINITY : (float)(vi[12 + a] << 3);
      const float hi = vi[15 + a] == last ? INFINITY : (float)((vi[15 + a] + 1) << 3);
      fastest = fmax(fastest, fabs(dq_a[a]));
      if (dq_a[a] == 0.0f) {
        if (q_a[a] < lo - 1e-3f || q_a[a] > hi + 1e-3f) ta = INFINITY;
        continue;
      }
      const float u = (lo - q_a[a]) / dq_a[a], w = (hi - q_a[a]) / dq_a[a];
      ta = fmax(ta, fmin(u, w));
      tb = fmin(tb, fmax(u, w));
    }
    if (!(tb >= ta)) continue;
    const float margin = (1e-3f + 1e-6f * size) / fmax(fastest, 1e-30f);
    t0 = fmin(t0, ta - margin);
    t1 = fmax(t1, tb + margin);
  }
  *first = *end = 0;
  if (!(t1 >= t0)) return;
  const float step = g->p->march.step, a = floor((t0 - c0) / step - j), b = floor((t1 - c0) / step - j) + 2.0f;
  *first = a > 0.0f ? (uint)fmin(a, (float)n) : 0u;
  *end = b < (float)n ? (b > 0.0f ? (uint)b : 0u) : n;
}

/* The volumes with a piece over [c0, c1] (bit v: volume v) */
static int vol_volumes_over(const vc_volume_cuts* c, int volume_count, float c0, float c1) {
  int set = 0;
  for (int v = 0; v < volume_count; ++v)
    for (int j = 0; j < c->count[v]; ++j)
      if (c->piece[4 * v + 2 * j] <= c0 && c->piece[4 * v + 2 * j + 1] >= c1) set |= 1 << v;
  return set;
}

/* One segment of length d at pos over the volumes in `set` (model 14): w_i = -log(1 - a_i) / u_i
 * added, colours weighted by w_i; where some a_i = 1, alpha = 1 and the mean of those volumes'
 * colours. Premultiplied colour and alpha */
static float4 vol_volumes_segment(const vc_grid* g VC_IMG_PARAM, int set, float3 pos, float3 V, float d, int* empty) {
  float extinction = 0.0f;
  float3 c = (float3)(0.0f), c_opaque = (float3)(0.0f);
  int opaque = 0;
  *empty = 1;
  for (int v = 0; v < g->volume_count; ++v) {
    if (!((set >> v) & 1) || vol_volume_empty(g, v, pos)) continue;
    *empty = 0;
    const float4 rgba = vol_volume_sample(g VC_IMG, v, pos, V);
    if (rgba.w >= 1.0f) {
      ++opaque;
      c_opaque += rgba.xyz;
    } else if (rgba.w > 0.0f) {
      const float w = -vc_log1p(-rgba.w) * g->volume_floats[16 * v + 12];
      extinction += w;
      c += w * rgba.xyz;
    }
  }
  if (opaque > 0) return (float4)(c_opaque / (float)opaque, 1.0f);
  if (!(extinction > 0.0f)) return (float4)(0.0f);
  const float alpha = -vc_expm1(-extinction * d);
  return (float4)(c / extinction * alpha, alpha);
}

/* The extinction sum_i w_i at pos over the volumes in `set` (model 14), INFINITY where some
 * a_i = 1 */
static float vol_volumes_extinction(const vc_grid* g VC_IMG_PARAM, int set, float3 pos, int* empty) {
  float extinction = 0.0f;
  *empty = 1;
  for (int v = 0; v < g->volume_count; ++v) {
    if (!((set >> v) & 1) || vol_volume_empty(g, v, pos)) continue;
    *empty = 0;
    const vc_grid view = vol_volume_view(g, v);
    const float a = vol_volume_classified(g VC_IMG, &view, v, vol_voxel_coord(&view, pos)).w;
    if (a >= 1.0f) return INFINITY;
    if (a > 0.0f) extinction -= vc_log1p(-a) * g->volume_floats[16 * v + 12];
  }
  return extinction;
}

/* The transmittance of [0, distance] from p along L through every volume (models 8 and 14):
 * each interval of the cuts in midpoint segments of shadow_step from its start, log S =
 * -sum d sum_i w_i; the early exit S <= 1 - et as log S <= log(1 - et) */
static float vol_volumes_transmittance(const vc_grid* g VC_IMG_PARAM, float3 p, float3 L, float distance) {
  vc_volume_cuts c;
  vol_volumes_cut(g, p, L, 0.0f, distance, &c);
  const float step = g->p->shade.shadow_step;
  float log_s = 0.0f;
  for (int k = 0; k + 1 < c.n_cuts; ++k) {
    const float c0 = c.cuts[k], c1 = c.cuts[k + 1];
    if (!(c1 > c0)) continue;
    const int set = vol_volumes_over(&c, g->volume_count, c0, c1);
    if (!set) continue;
    const uint n = (uint)ceil((c1 - c0) / step);
    for (uint s = 0; s < n; ++s) {
      const float t_k = c0 + (float)s * step, d = fmin(step, c1 - t_k);
      if (!(d > 0.0f)) continue;
      int empty;
      const float e = vol_volumes_extinction(g VC_IMG, set, p + (t_k + 0.5f * d) * L, &empty);
      if (e == INFINITY) return 0.0f;
      log_s -= d * e;
      if (log_s <= g->log_shadow_stop) return vc_exp(log_s);
      /* In transparent blocks of every volume: the full segments before their end left out */
      if (empty && g->p->skip.volumes_jump && s + 1 < n) {
        const uint last = vol_volumes_jump(vol_volumes_clear_until(g, set, p, L, t_k + 0.5f * d), c0, 0.5f, step, n);
        if (last != VC_NO_JUMP && last > s) s = last;
      }
    }
  }
  return vc_exp(log_s);
}

/* The nearest crossing of iso_value along o + t d over [t_start, t_max] of any volume (models 9
 * and 14): each volume's pieces (vol_volumes_cut from t_start) searched in order as one
 * volume's are (vol_find_iso_interval on its view); the smallest t (the first volume on ties)
 * and, where `which` is given, its volume */
static int vol_volumes_find_iso(const vc_grid* g VC_IMG_PARAM, float3 o, float3 d, float t_start, float t_max,
                                float* t_hit, uint* samples, int* which) {
  vc_volume_cuts c;
  vol_volumes_cut(g, o, d, t_start, t_max, &c);
  int found = 0;
  for (int v = 0; v < g->volume_count; ++v) {
    const vc_grid view = vol_volume_view(g, v);
    for (int j = 0; j < c.count[v]; ++j) {
      float t;
      if (vol_find_iso_interval(&view VC_IMG, o, d, c.piece[4 * v + 2 * j], c.piece[4 * v + 2 * j + 1], &t, samples)) {
        if (!found || t < *t_hit) {
          *t_hit = t;
          if (which) *which = v;
          found = 1;
        }
        break;
      }
    }
  }
  return found;
}
