/* kernels/drivers/packets_classify.cl (kernels/raycast.cl includes it, in order; embedded at
 * build time). Driver: packets of VC_LANES rays, their pre-classification (model 5(e)) in vector lanes. */
/* ---- vol_segment_rgba's pre-classified full step, a sample a lane ----
 *
 * Each lane's eight voxels of vol_pre_voxels' cell are classified as vol_classify does them
 * (control points by the same interval and blend, labels by their row), weighted where
 * pre-weighted, blended by VC_TRILERP's order as vol_pre_blend does, and the opacity is
 * corrected for the step by vol_segment_alpha's formula: the same arithmetic per lane as the
 * one-ray kernel. Two shortcuts give what the blend would: a lane whose eight voxels all lie at
 * a transparent end of the control points is opacity 0 (no corner classified), and a label
 * cell of one label takes its full step from the host's table, as vol_segment_rgba does. */

/* The control points' transparent ends: x <= e.s0 with x < e.s1 (at or below the point before
 * the first of nonzero opacity, and below that one) and x >= e.s2 (at or above the point after
 * the last of nonzero opacity) classify to opacity 0 exactly, clamped to a transparent end point
 * or blended between two; NaN where an end has no such values */
static float4 vol_points_clear_ends(const vc_grid* g) {
  __global const float* xs = g->tf_values;
  __global const float4* c = g->tf_colors;
  const int n = g->p->transfer.point_count;
  int first = 0, last = n - 1;
  while (first < n && !(c[first].w > 0.0f)) ++first;
  while (last >= 0 && !(c[last].w > 0.0f)) --last;
  if (first == n) return (float4)(INFINITY, INFINITY, -INFINITY, 0.0f);  /* every value is transparent */
  float4 e = (float4)(NAN);
  if (first > 0) e.s0 = xs[first - 1], e.s1 = xs[first];
  if (last < n - 1) e.s2 = xs[last + 1];
  return e;
}

/* vol_classify_points_in in lanes (the n points xs, c): the first point's RGBA at or below
 * it, the last's at or above it, and between them the blend over the interval x_{i-1} <= x < x_i that the scalar search
 * finds (NaN stays NaN, as the scalar blend makes it); the search ends once every lane has its
 * interval, and intervals that no lane's value lies in are passed over */
static void vol_classify_points_inN(__global const float* xs, __global const float4* c, int n, floatN x, floatN* r,
                                    floatN* gg, floatN* b, floatN* a) {
  const float4 c0 = c[0], cn = c[n - 1];
  const intN below = x <= xs[0], above = x >= xs[n - 1];
  *r = select(select((floatN)(NAN), (floatN)(cn.x), above), (floatN)(c0.x), below);
  *gg = select(select((floatN)(NAN), (floatN)(cn.y), above), (floatN)(c0.y), below);
  *b = select(select((floatN)(NAN), (floatN)(cn.z), above), (floatN)(c0.z), below);
  *a = select(select((floatN)(NAN), (floatN)(cn.w), above), (floatN)(c0.w), below);
  intN open = ~(below | above) & (x == x);
  for (int i = 1; i < n && vc_anyN(open); ++i) {
    const float x0 = xs[i - 1], x1 = xs[i];
    const intN in = open & (x >= x0) & (x < x1);
    if (!vc_anyN(in)) continue;
    open &= ~in;
    const float4 lo = c[i - 1], hi = c[i];
    const floatN f = (x - x0) / (x1 - x0);
    *r = select(*r, mix((floatN)(lo.x), (floatN)(hi.x), f), in);
    *gg = select(*gg, mix((floatN)(lo.y), (floatN)(hi.y), f), in);
    *b = select(*b, mix((floatN)(lo.z), (floatN)(hi.z), f), in);
    *a = select(*a, mix((floatN)(lo.w), (floatN)(hi.w), f), in);
  }
}

/* vol_classify_pointsN over the frame's control points */
static void vol_classify_pointsN(const vc_grid* g, floatN x, floatN* r, floatN* gg, floatN* b, floatN* a) {
  vol_classify_points_inN(g->tf_values, g->tf_colors, g->p->transfer.point_count, x, r, gg, b, a);
}

/* vol_label_index for a voxel value a lane */
static intN vol_label_rowsN(const vc_grid* g, floatN x) {
  return clamp(convert_intN(x) - g->label_min, 0, g->label_max);
}

/* One corner voxel of every lane classified (vol_classify), its colour weighted by its opacity
 * where pre-weighted (vol_pre_blend's VC_PRE_VOXEL) */
static void vol_pre_cornerN(const vc_grid* g, floatN x, floatN* r, floatN* gg, floatN* b, floatN* a) {
  if (VC_IS_LABELS(g->p) || VC_HAS_VALUE_ROWS(g->p)) vol_rowsN(vol_value_rows(g), vol_label_rowsN(g, x), r, gg, b, a);
  else vol_classify_pointsN(g, x, r, gg, b, a);
  if (VC_PRECLASSIFIED_OF(g->p) == VC_PRECLASSIFIED_WEIGHTED) *r *= *a, *gg *= *a, *b *= *a;
}

/* Pre-weighted: the blended opacity-weighted colour over the blended opacity (0 where that is 0) */
static void vol_pre_unweightN(const vc_grid* g, floatN a, floatN* r, floatN* gg, floatN* b) {
  if (VC_PRECLASSIFIED_OF(g->p) != VC_PRECLASSIFIED_WEIGHTED) return;
  const intN seen = a > 0.0f;
  *r = select((floatN)(0.0f), *r / a, seen), *gg = select((floatN)(0.0f), *gg / a, seen);
  *b = select((floatN)(0.0f), *b / a, seen);
}

/* vol_pre_blend in lanes, the straight colour and opacity: the corners classified in x pairs
 * as they are blended along x (so 8 channels are live, not 32), then VC_BLEND_YZ */
static void vol_pre_blendN(const vc_grid* g, const floatN* c, floatN fx, floatN fy, floatN fz, floatN* r, floatN* gg,
                           floatN* b, floatN* a) {
  floatN xr[4], xg[4], xb[4], xa[4];
  for (int k = 0; k < 4; ++k) {
    floatN r0, g0, b0, a0, r1, g1, b1, a1;
    vol_pre_cornerN(g, c[2 * k], &r0, &g0, &b0, &a0);
    vol_pre_cornerN(g, c[2 * k + 1], &r1, &g1, &b1, &a1);
    xr[k] = mix(r0, r1, fx), xg[k] = mix(g0, g1, fx), xb[k] = mix(b0, b1, fx), xa[k] = mix(a0, a1, fx);
  }
  *r = VC_BLEND_YZ(xr[0], xr[1], xr[2], xr[3], fy, fz);
  *gg = VC_BLEND_YZ(xg[0], xg[1], xg[2], xg[3], fy, fz);
  *b = VC_BLEND_YZ(xb[0], xb[1], xb[2], xb[3], fy, fz);
  *a = VC_BLEND_YZ(xa[0], xa[1], xa[2], xa[3], fy, fz);
  vol_pre_unweightN(g, *a, r, gg, b);
}

/* log1p(x) for -1 < x <= 0 in lanes: musl's log1pf (after FreeBSD's) without its branches,
 * within 1 ulp; 1 + x >= sqrt(2) / 2 takes x itself, else 1 + x reduced to [sqrt(2) / 2,
 * sqrt(2)) with the rounding of 1 + x as a correction term. (OpenCL's log1p and expm1 on
 * float8 are 8 scalar calls on PoCL's CPU devices: most of a pre-classified step's time) */
static floatN vc_log1p_negN(floatN x) {
  const floatN u = 1.0f + x;
  uintN iu = as_uintN(u) + (0x3f800000u - 0x3f3504f3u);
  const intN near = x >= -0x1.2bec32p-2f;
  const floatN k = select(convert_floatN(as_intN(iu >> 23) - 0x7f), (floatN)(0.0f), near);
  const floatN c = select((x - (u - 1.0f)) / u, (floatN)(0.0f), near);
  iu = (iu & 0x007fffffu) + 0x3f3504f3u;
  const floatN f = select(as_floatN(iu) - 1.0f, x, near);
  const floatN s = f / (2.0f + f), z = s * s, w = z * z;
  const floatN R = z * (0xaaaaaa.0p-24f + w * 0x91e9ee.0p-25f) + w * (0xccce13.0p-25f + w * 0xf89e26.0p-26f);
  const floatN hfsq = 0.5f * f * f;
  return s * (hfsq + R) + (k * 0x1.2fefa2p-17f + c) - hfsq + f + k * 0x1.62e3p-1f;
}

/* expm1(x) for x <= 0 in lanes: musl's expm1f without its branches, within 1 ulp; x =
 * k ln2 + r, |r| <= ln2 / 2, and -1 below -27 ln2 */
static floatN vc_expm1_negN(floatN x) {
  const floatN k = select((floatN)(0.0f), trunc(0x1.715476p+0f * x - 0.5f), x < -0x1.62e43p-2f);
  const floatN hi = x - k * 0x1.62e3p-1f, lo = k * 0x1.2fefa2p-17f;
  const floatN r = hi - lo, c = (hi - r) - lo;
  const floatN hfx = 0.5f * r, hxs = r * hfx;
  const floatN r1 = 1.0f + hxs * (-0x888868.0p-28f + hxs * 0xcf3010.0p-33f);
  const floatN t = 3.0f - r1 * hfx;
  const floatN e0 = hxs * ((r1 - t) / (6.0f - r * t));
  const floatN e = (r * (e0 - c) - c) - hxs;
  const floatN two_k = as_floatN((convert_intN(k) + 0x7f) << 23);  /* 2^k, k >= -27 where taken */
  floatN y = select((r - e + 1.0f) * two_k - 1.0f, 0.5f * (r - e) - 0.5f, k == -1.0f);
  y = select(y, r - (r * e0 - hxs), k == 0.0f);
  return select(y, (floatN)(-1.0f), x <= -0x1.2b7088p+4f);
}

/* vol_segment_alpha in lanes: alpha = -expm1(d_over_unit log1p(-a)), 1 for a >= 1, by
 * the vector forms above (a NaN stays NaN); a itself where d is the opacity unit (the exact
 * value, which the forms give to rounding); the native math's own forms where
 * render.kernel_math is native */
static floatN vol_segment_alphaN(floatN a, float d_over_unit) {
  if (d_over_unit == 1.0f) return select(a, (floatN)(1.0f), a >= 1.0f);
#if defined(VC_NATIVE_MATH) && VC_NATIVE_MATH
  const floatN alpha = -vc_expm1(d_over_unit * vc_log1p(-a));
#else
  const floatN alpha = -vc_expm1_negN(d_over_unit * vc_log1p_negN(-a));
#endif
  return select(alpha, (floatN)(1.0f), a >= 1.0f);
}

/* The lanes' straight colour and opacity c, a as vol_segment_rgba finishes a full step (d =
 * step): a = 0 gives nothing, else alpha by vol_segment_alphaN and, unshaded, the
 * colour premultiplied (shaded, the straight colour to shade); into the lanes of *r .. *a */
static void vol_step_outN(const vc_grid* g, intN lanes, floatN cr, floatN cg, floatN cb, floatN ca, floatN* r,
                          floatN* gg, floatN* b, floatN* a) {
  const floatN alpha = vol_segment_alphaN(ca, g->p->march.step * g->inv_unit);
  if (!VC_HAS_SHADING(g->p)) cr *= alpha, cg *= alpha, cb *= alpha;
  const intN seen = lanes & (ca > 0.0f);
  *r = select(*r, cr, seen), *gg = select(*gg, cg, seen), *b = select(*b, cb, seen), *a = select(*a, alpha, seen);
}

/* The lanes in `mask` (bit l: lane l) blended one by one with the one-ray kernel's stage code
 * (vol_pre_blend), the straight colour and opacity into *r .. *a (0 in the other lanes), for
 * vol_step_outN: where few lanes of a step blend, cheaper than every lane of the vector blend
 * (eight table rows per voxel and the transposes) */
static void vol_pre_lanes(const vc_grid* g, uint mask, const floatN* c, floatN fx, floatN fy, floatN fz, floatN* r,
                          floatN* gg, floatN* b, floatN* a) {
  float v[8][VC_LANES], f[3][VC_LANES], out[4][VC_LANES];
  for (int k = 0; k < 8; ++k) vstoreN(c[k], 0, v[k]);
  vstoreN(fx, 0, f[0]), vstoreN(fy, 0, f[1]), vstoreN(fz, 0, f[2]);
  for (int l = 0; l < VC_LANES; ++l) out[0][l] = out[1][l] = out[2][l] = out[3][l] = 0.0f;
  while (mask != 0u) {
    const int l = 31 - (int)clz(mask & (0u - mask));
    mask &= mask - 1u;
    const float8 u = (float8)(v[0][l], v[1][l], v[2][l], v[3][l], v[4][l], v[5][l], v[6][l], v[7][l]);
    const float4 rgba = vol_pre_blend(g, u, (float3)(f[0][l], f[1][l], f[2][l]));
    out[0][l] = rgba.x, out[1][l] = rgba.y, out[2][l] = rgba.z, out[3][l] = rgba.w;
  }
  *r = vloadN(0, out[0]), *gg = vloadN(0, out[1]), *b = vloadN(0, out[2]), *a = vloadN(0, out[3]);
}

#define VC_LANE_MIN(x, y) select(y, x, (x) < (y))
#define VC_LANE_MAX(x, y) select(y, x, (x) > (y))

/* Lanes whose cell blends more than one value go lane by lane when at most this many do */
#define VC_PRE_LANE_BY_LANE 3

/* Each lane's last cell of one value between control points and that value's full step
 * (vol_step_outN): a ray through a region of one value (a label map through control points)
 * classifies it and corrects its opacity once, not at every step; x NaN at first */
typedef struct {
  floatN x, r, g, b, a;
} vc_pre_memo;

/* vol_cellN for pre-classification: the fractions, c[0] and which lanes' cells hold one value;
 * c[1] .. c[7] where some lane's cell holds more (where none does, they are not converted).
 * Integer voxels are compared as the words vol_gather_pairsN reads, a lane's x pair in one. */
#if defined(__ENDIAN_LITTLE__) && (VC_DTYPE == VC_DTYPE_UINT8 || VC_DTYPE == VC_DTYPE_UINT16 || VC_DTYPE == VC_DTYPE_INT16)
#if VC_DTYPE == VC_DTYPE_UINT8
#define VC_PRE_WORD(d, i) as_ushort(vload2(0, (d) + (i)))
#define VC_PRE_WORDS(d, i) convert_uintN(VC_EACH_LANE(ushortN, VC_PRE_WORD, d, i))
#define VC_PRE_LOW(w) convert_floatN((w) & 0xFFu)
#define VC_PRE_HIGH(w) convert_floatN((w) >> 8)
#define VC_PRE_HALVES_EQUAL(w) (((w) & 0xFFu) == ((w) >> 8))
#else
#define VC_PRE_WORD(d, i) as_uint(vload2(0, (d) + (i)))
#define VC_PRE_WORDS(d, i) VC_EACH_LANE(uintN, VC_PRE_WORD, d, i)
#if VC_DTYPE == VC_DTYPE_UINT16
#define VC_PRE_LOW(w) convert_floatN((w) & 0xFFFFu)
#define VC_PRE_HIGH(w) convert_floatN((w) >> 16)
#else
#define VC_PRE_LOW(w) convert_floatN(as_intN((w) << 16) >> 16)
#define VC_PRE_HIGH(w) convert_floatN(as_intN(w) >> 16)
#endif
#define VC_PRE_HALVES_EQUAL(w) (((w) & 0xFFFFu) == ((w) >> 16))
#endif
static intN vol_pre_cellN(const vc_grid* g, intN active, floatN qx, floatN qy, floatN qz, floatN* c, floatN* fx,
                          floatN* fy, floatN* fz) {
  /* vol_cellN's cell and fractions */
  qx = vc_clampN(qx, g->q_max.x), qy = vc_clampN(qy, g->q_max.y), qz = vc_clampN(qz, g->q_max.z);
  const intN sx = min(convert_intN(qx), (int)g->cell_max.x), sy = min(convert_intN(qy), (int)g->cell_max.y),
             sz = min(convert_intN(qz), (int)g->cell_max.z);
  *fx = qx - convert_floatN(sx), *fy = qy - convert_floatN(sy), *fz = qz - convert_floatN(sz);
  const uint nx = (uint)g->nx, nxy = (uint)g->nxy;
  const uintN i = as_uintN(sx) + as_uintN(sy) * nx + as_uintN(sz) * nxy;
  __global const vc_voxel* d = g->data;
  const uintN w0 = VC_PRE_WORDS(d, i), w1 = VC_PRE_WORDS(d + nx, i), w2 = VC_PRE_WORDS(d + nxy, i),
              w3 = VC_PRE_WORDS(d + nx + nxy, i);
  const intN uniform = (w0 == w1) & (w0 == w2) & (w0 == w3) & VC_PRE_HALVES_EQUAL(w0);
  c[0] = VC_PRE_LOW(w0);
  if (vc_anyN(active & ~uniform)) {
    c[1] = VC_PRE_HIGH(w0), c[2] = VC_PRE_LOW(w1), c[3] = VC_PRE_HIGH(w1);
    c[4] = VC_PRE_LOW(w2), c[5] = VC_PRE_HIGH(w2), c[6] = VC_PRE_LOW(w3), c[7] = VC_PRE_HIGH(w3);
  }
  return uniform;
}
#else
static intN vol_pre_cellN(const vc_grid* g, intN active, floatN qx, floatN qy, floatN qz, floatN* c, floatN* fx,
                          floatN* fy, floatN* fz) {
  vol_cellN(g, qx, qy, qz, c, fx, fy, fz);
  return (c[0] == c[1]) & (c[0] == c[2]) & (c[0] == c[3]) & (c[0] == c[4]) & (c[0] == c[5]) & (c[0] == c[6]) &
         (c[0] == c[7]);
}
#endif

/* The full step (d = step) of the lanes' pre-classified samples: premultiplied RGBA unshaded; shaded,
 * the straight colour to shade and the opacity. Lanes not active, or of opacity 0, give 0.
 * A cell of one value classifies that value once, exactly what its blend gives (the blends of
 * equal terms are exact): for labels the full-step row, as vol_segment_rgba takes it */
static void vol_pre_stepN(const vc_grid* g, intN active, floatN qx, floatN qy, floatN qz, float4 clear,
                          vc_pre_memo* memo, floatN* r, floatN* gg, floatN* b, floatN* a) {
  floatN c[8], fx, fy, fz;
  const intN uniform = vol_pre_cellN(g, active, qx, qy, qz, c, &fx, &fy, &fz);
  *r = *gg = *b = *a = (floatN)(0.0f);
  intN one = active & uniform, lanes = active & ~uniform;  /* the lanes to classify */
  if (!VC_IS_LABELS(g->p)) {
    /* Control points: every voxel of the cell at one transparent end gives nothing. (min and
     * max by compare and select, as vc_clampN; a NaN voxel makes either answer 0, as its
     * blend is NaN) */
    one &= ~(((c[0] <= clear.s0) & (c[0] < clear.s1)) | (c[0] >= clear.s2));
    if (vc_anyN(lanes)) {
      const floatN lo = VC_LANE_MIN(VC_LANE_MIN(VC_LANE_MIN(c[0], c[1]), VC_LANE_MIN(c[2], c[3])), VC_LANE_MIN(VC_LANE_MIN(c[4], c[5]), VC_LANE_MIN(c[6], c[7])));
      const floatN hi = VC_LANE_MAX(VC_LANE_MAX(VC_LANE_MAX(c[0], c[1]), VC_LANE_MAX(c[2], c[3])), VC_LANE_MAX(VC_LANE_MAX(c[4], c[5]), VC_LANE_MAX(c[6], c[7])));
      lanes &= ~(((hi <= clear.s0) & (hi < clear.s1)) | (lo >= clear.s2));
    }
  }
  if (VC_IS_LABELS(g->p) || VC_HAS_VALUE_ROWS(g->p)) {
    /* One label (value): its full step from the host's table (the straight colour to shade
     * from the rows) */
    if (vc_anyN(one)) {
      const intN rows = vol_label_rowsN(g, c[0]);
      floatN fr, fg, fb, fa;
      vol_rowsN(g->tf_full_step, rows, &fr, &fg, &fb, &fa);
      if (VC_HAS_SHADING(g->p)) {
        floatN unused;
        vol_rowsN(vol_value_rows(g), rows, &fr, &fg, &fb, &unused);
      }
      *r = select(*r, fr, one), *gg = select(*gg, fg, one), *b = select(*b, fb, one), *a = select(*a, fa, one);
    }
  } else if (vc_anyN(one)) {
    /* One value: classified once, and again only where it differs from the lane's last one */
    const intN fresh = one & (c[0] != memo->x);
    if (vc_anyN(fresh)) {
      floatN cr, cg, cb, ca, fr = (floatN)(0.0f), fg = fr, fb = fr, fa = fr;
      vol_pre_cornerN(g, c[0], &cr, &cg, &cb, &ca);
      vol_pre_unweightN(g, ca, &cr, &cg, &cb);
      vol_step_outN(g, fresh, cr, cg, cb, ca, &fr, &fg, &fb, &fa);
      memo->x = select(memo->x, c[0], fresh);
      memo->r = select(memo->r, fr, fresh), memo->g = select(memo->g, fg, fresh);
      memo->b = select(memo->b, fb, fresh), memo->a = select(memo->a, fa, fresh);
    }
    *r = select(*r, memo->r, one), *gg = select(*gg, memo->g, one), *b = select(*b, memo->b, one);
    *a = select(*a, memo->a, one);
  }
  if ((VC_IS_LABELS(g->p) || VC_HAS_VALUE_ROWS(g->p)) && vc_anyN(lanes)) {
    /* A cell of two values, c[0]'s and v's (at a label's boundary): its blend is (1 - w) times
     * c[0]'s class plus w times v's, w the summed weight of v's voxels (VC_TRILERP of their
     * indicators, so the same sum rounded otherwise): two rows a lane, not eight */
    floatN v = c[7], in[8];
    for (int k = 6; k >= 1; --k) v = select(v, c[k], c[k] != c[0]);
    intN two = lanes;
    for (int k = 0; k < 8; ++k) {
      two &= (c[k] == c[0]) | (c[k] == v);
      in[k] = select((floatN)(0.0f), (floatN)(1.0f), c[k] == v);
    }
    if (vc_anyN(two)) {
      const floatN w = VC_TRILERP(in[0], in[1], in[2], in[3], in[4], in[5], in[6], in[7], fx, fy, fz);
      floatN r0, g0, b0, a0, r1, g1, b1, a1;
      vol_pre_cornerN(g, c[0], &r0, &g0, &b0, &a0);
      vol_pre_cornerN(g, v, &r1, &g1, &b1, &a1);
      floatN br = mix(r0, r1, w), bg = mix(g0, g1, w), bb = mix(b0, b1, w), ba = mix(a0, a1, w);
      vol_pre_unweightN(g, ba, &br, &bg, &bb);
      vol_step_outN(g, two, br, bg, bb, ba, r, gg, b, a);
      lanes &= ~two;
    }
  }
  if (!vc_anyN(lanes)) return;
  const uint mask = vc_lane_bitsN(lanes);
  floatN br, bg, bb, ba;
  if (popcount(mask) <= VC_PRE_LANE_BY_LANE) vol_pre_lanes(g, mask, c, fx, fy, fz, &br, &bg, &bb, &ba);
  else vol_pre_blendN(g, c, fx, fy, fz, &br, &bg, &bb, &ba);
  vol_step_outN(g, lanes, br, bg, bb, ba, r, gg, b, a);
}

/* The full step of the lanes' samples from the control points themselves, without the table (model 5(a):
 * pre-classification with nearest sampling, which is post-classification, or
 * render.transfer_table 0), as vol_segment_rgba's last path: the sample classified, then
 * vol_step_outN; lanes at a transparent end classify nothing */
static void vol_points_stepN(const vc_grid* g, intN active, floatN qx, floatN qy, floatN qz, float4 clear, floatN* r,
                             floatN* gg, floatN* b, floatN* a) {
  const floatN x = VC_IS_TRILINEAR(g->p) ? vol_sample_trilinearN(g, qx, qy, qz) : vol_sample_nearestN(g, qx, qy, qz);
  const intN lanes = active & ~(((x <= clear.s0) & (x < clear.s1)) | (x >= clear.s2));
  *r = *gg = *b = *a = (floatN)(0.0f);
  if (!vc_anyN(lanes)) return;
  floatN cr, cg, cb, ca;
  vol_classify_pointsN(g, x, &cr, &cg, &cb, &ca);
  vol_step_outN(g, lanes, cr, cg, cb, ca, r, gg, b, a);
}
