/* kernels/stages/classify.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Classify: transfer functions, labels, 2D boxes, pre-classification (model section 5). */
/* ---- Classification (model section 5) ---- */

/* Piecewise-linear control points: clamp outside, linear between x_{i-1} <= x < x_i */
static float4 vol_classify_points_in(__global const float* xs, __global const float4* rgba, int n, float x) {
  if (x <= xs[0]) return rgba[0];
  if (x >= xs[n - 1]) return rgba[n - 1];
  int i = 1;
  while (x >= xs[i]) ++i;
  return mix(rgba[i - 1], rgba[i], (x - xs[i - 1]) / (xs[i] - xs[i - 1]));
}

static float4 vol_classify_points(const vc_grid* g, float x) {
  return vol_classify_points_in(g->tf_values, g->tf_colors, g->p->transfer.point_count, x);
}

/* Tabulated control points (model 5(d)): node coordinate q = (x - x_lo) scale clamped to
 * [0, N - 1] (NaN to 0), its cell i <= N - 2 and the fraction within it */
static float vol_table_coordinate(const vc_grid* g, float x, int* i) {
  const int n = g->p->table.size;
  const float top = (float)(n - 1);
  float q = (x - g->p->table.lo) * g->p->table.scale;
  q = q > 0.0f ? q : 0.0f;
  q = q < top ? q : top;
  *i = min((int)q, n - 2);
  return q - (float)*i;
}

/* By label (model 5(g)): the slot of the label volume's nearest voxel to q */
static int vol_label_slot(const vc_grid* g, float3 q) {
  const float3 c = fmin(clamp(q, (float3)(0.0f), g->q_max) + 0.5f, g->q_max);
  return g->label_slots[(vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy];
}

/* The first node of the table that classifies the sample at q: 0, or by label its slot's */
static int vol_table_base(const vc_grid* g, float3 q) {
  return VC_IS_BY_LABEL(g->p) ? vol_label_slot(g, q) * g->p->table.size : 0;
}

/* Premultiplied colour and full-step opacity of value x, linear between the nodes of the table
 * at node `base` (0; by label, the slot's table) */
static float4 vol_classify_table(const vc_grid* g, int base, float x) {
  int i;
  const float f = vol_table_coordinate(g, x, &i);
  i += base;
  float4 rgba = mix(g->tf_full_step[i], g->tf_full_step[i + 1], f);
  rgba.w = fmin(rgba.w, 1.0f);
  return rgba;
}

/* log(1 - a) of value x, linear between the nodes (an opaque node holds -1e30) */
static float vol_table_log1m(const vc_grid* g, int base, float x) {
  int i;
  const float f = vol_table_coordinate(g, x, &i);
  i += base;
  return mix(g->tf_log1m[i], g->tf_log1m[i + 1], f);
}

/* Label map: the table row of an integer voxel value (value rows: the same) */
static int vol_label_index(const vc_grid* g, float x) { return clamp((int)x - g->label_min, 0, g->label_max); }

/* The straight colour and opacity by integer voxel value from label_min on: a label map's
 * colours, or, pre-classifying an integer volume through control points (model 5(e)), the
 * host's classification of every value of the volume's range, after the points' colours */
static __global const float4* vol_value_rows(const vc_grid* g) {
  return VC_IS_LABELS(g->p) ? g->tf_colors : g->tf_colors + g->p->transfer.point_count;
}

/* Straight colour and opacity of a value (under VC_HAS_VALUE_ROWS, of a voxel's value) */
static float4 vol_classify(const vc_grid* g, float x) {
  if (VC_IS_LABELS(g->p) || VC_HAS_VALUE_ROWS(g->p)) return vol_value_rows(g)[vol_label_index(g, x)];
  return vol_classify_points(g, x);
}

/* A 2D transfer function (model 5(f)): the n boxes holding value x and gradient magnitude m,
 * in list order, opacities as independent media, colours weighted by opacity; straight
 * colour and opacity (transparent outside every box). `bounds` holds each box's value and
 * gradient bounds, `rgba` its colour. */
static float4 vol_classify_boxes_in(__global const float* bounds, __global const float4* rgba, int n, float x, float m) {
  float transmit = 1.0f, weight = 0.0f;
  float3 c = (float3)(0.0f);
  for (int i = 0; i < n; ++i) {
    const float4 b = vload4(i, bounds);
    if (x >= b.x && x <= b.y && m >= b.z && m <= b.w) {
      const float4 box = rgba[i];
      transmit *= 1.0f - box.w;
      weight += box.w;
      c += box.w * box.xyz;
    }
  }
  if (!(weight > 0.0f)) return (float4)(0.0f);
  return (float4)(c * (1.0f / weight), 1.0f - transmit);
}

/* By label (model 5(g)): the kind of slot `slot`'s function, VC_TRANSFER_POINTS, _BOXES or
 * _LABELS (slot_points holds, per slot, its first value (a label map: its smallest label), its
 * first colour, its count (a label map: its rows, smallest to largest label) and its kind) */
static int vol_slot_kind(const vc_grid* g, int slot) { return g->slot_points[4 * slot + 3]; }
static int vol_slot_is_boxes(const vc_grid* g, int slot) { return vol_slot_kind(g, slot) == VC_TRANSFER_BOXES; }

/* Straight colour and opacity of value x, gradient magnitude m, by slot `slot`'s control points,
 * 2D boxes or label map (x an integer: vol_label_map_value's; a label not listed transparent) */
static float4 vol_classify_slot_at(const vc_grid* g, int slot, float x, float m) {
  __global const int* e = g->slot_points + 4 * slot;
  if (e[3] == VC_TRANSFER_BOXES) return vol_classify_boxes_in(g->tf_values + e[0], g->tf_colors + e[1], e[2], x, m);
  if (e[3] == VC_TRANSFER_LABELS) {
    const int row = (int)x - e[0];
    return row >= 0 && row < e[2] ? g->tf_colors[e[1] + row] : (float4)(0.0f);
  }
  return vol_classify_points_in(g->tf_values + e[0], g->tf_colors + e[1], e[2], x);
}

/* By label: the value a label map classifies at q, the intensity's nearest voxel; with the
 * B-spline, whose voxels are its coefficients, its interpolant at that voxel, which is the
 * voxel's value, rounded to the integer it is (the oracle's ByLabel::label_map_value) */
static float vol_label_map_value(const vc_grid* g, float3 q) {
  if (VC_IS_BSPLINE(g->p)) {
    const float3 c = floor(fmin(clamp(q, (float3)(0.0f), g->q_max) + 0.5f, g->q_max));
    return floor(vol_sample_cubic(g, c, 0) + 0.5f);
  }
  return vol_sample_nearest(g, q);
}

/* The sample at q as the function of its label reads it: by label a label map's
 * vol_label_map_value, else vol_sample (the projections' samples, model 5(g)) */
static float vol_sample_by_label(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_IS_BY_LABEL(g->p) && vol_slot_kind(g, vol_label_slot(g, q)) == VC_TRANSFER_LABELS) return vol_label_map_value(g, q);
  return vol_sample(g VC_IMG, q);
}

/* Straight colour and opacity of value x by the function of slot `slot` (by label, model 5(g);
 * slot 0: the labels not listed), else vol_classify. (A slot's 2D boxes at gradient 0 here: the
 * compatibility table keeps boxes out of the modes that classify one value; composite samples
 * take theirs with the gradient in vol_classify_by_label.) */
static float4 vol_classify_slot(const vc_grid* g, int slot, float x) {
  if (!VC_IS_BY_LABEL(g->p)) return vol_classify(g, x);
  return vol_classify_slot_at(g, slot, x, 0.0f);
}

/* Straight colour and opacity of value x at voxel coordinate q: by label (model 5(g)) the
 * function of the label volume's nearest voxel to q, else vol_classify. Every classification
 * by label goes through vol_classify_slot: a composite sample's, a projection's value by the
 * label at its depth's point, an isosurface's colour at its hit */
static float4 vol_classify_value_at(const vc_grid* g, float x, float3 q) {
  return vol_classify_slot(g, VC_IS_BY_LABEL(g->p) ? vol_label_slot(g, q) : 0, x);
}

/* Pre-classification (model 5(e)): the eight voxels of q's trilinear cell, as a float8 in
 * the order 000, 100, 010, 110, 001, 101, 011, 111 (x fastest), and the fractions *f; under
 * the image sampler read from the image texel by texel, exactly (the buffer's values) */
static float8 vol_pre_voxels(const vc_grid* g VC_IMG_PARAM, float3 q_in, float3* f) {
#if VC_IMAGE
  float3 c1;
  const float3 c0 = vol_cell_corners(g, clamp(q_in, (float3)(0.0f), g->q_max), f, &c1);
#define VC_CORNER(x, y, z) vol_image_voxel(g VC_IMG, (float3)(x, y, z))
  return (float8)(VC_CORNER(c0.x, c0.y, c0.z), VC_CORNER(c1.x, c0.y, c0.z), VC_CORNER(c0.x, c1.y, c0.z),
                  VC_CORNER(c1.x, c1.y, c0.z), VC_CORNER(c0.x, c0.y, c1.z), VC_CORNER(c1.x, c0.y, c1.z),
                  VC_CORNER(c0.x, c1.y, c1.z), VC_CORNER(c1.x, c1.y, c1.z));
#undef VC_CORNER
#else
  vc_index x0, y0, z0, x1, y1, z1;
  vol_trilinear_cell(g, clamp(q_in, (float3)(0.0f), g->q_max), f, &x0, &y0, &z0, &x1, &y1, &z1);
  __global const vc_voxel* d = g->data;
  return (float8)(vc_load(d, x0 + y0 + z0), vc_load(d, x1 + y0 + z0), vc_load(d, x0 + y1 + z0),
                  vc_load(d, x1 + y1 + z0), vc_load(d, x0 + y0 + z1), vc_load(d, x1 + y0 + z1),
                  vc_load(d, x0 + y1 + z1), vc_load(d, x1 + y1 + z1));
#endif
}

/* Whether the cell's eight voxels hold one value: its classification is then the sample's
 * (the blends of equal terms are exact), for labels the full-step table row */
static int vol_pre_uniform(float8 u) { return all(u == (float8)(u.s0)); }

/* The straight colour and opacity: the blend along x, then y, then z of the eight voxels
 * classified (pre), or of their opacity-weighted colours and opacities, the colour then
 * divided by the opacity (pre-weighted) */
static float4 vol_pre_blend(const vc_grid* g, float8 u, float3 f) {
  const int weighted = VC_PRECLASSIFIED_OF(g->p) == VC_PRECLASSIFIED_WEIGHTED;
#define VC_PRE_VOXEL(name, value)        \
  float4 name = vol_classify(g, value);  \
  if (weighted) name.xyz *= name.w;
  VC_PRE_VOXEL(v000, u.s0) VC_PRE_VOXEL(v100, u.s1) VC_PRE_VOXEL(v010, u.s2) VC_PRE_VOXEL(v110, u.s3)
  VC_PRE_VOXEL(v001, u.s4) VC_PRE_VOXEL(v101, u.s5) VC_PRE_VOXEL(v011, u.s6) VC_PRE_VOXEL(v111, u.s7)
#undef VC_PRE_VOXEL
  float4 rgba = VC_TRILERP(v000, v100, v010, v110, v001, v101, v011, v111, f.x, f.y, f.z);
  if (weighted) rgba.xyz = rgba.w > 0.0f ? rgba.xyz / rgba.w : (float3)(0.0f);
  return rgba;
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
  const int n = g->p->preint.size;
  const float top = (float)(n - 1);
  float u = (front - g->p->preint.lo) * g->p->preint.scale, v = (back - g->p->preint.lo) * g->p->preint.scale;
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
