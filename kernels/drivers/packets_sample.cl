/* kernels/drivers/packets_sample.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). Driver: packets of VC_LANES rays (CPU devices), their sampling and classification in
 * vector lanes (shared/lanes.h). */
/* ---- Packets: VC_LANES composite rays per work-item (8 or 16, the device's float vector
 * width: docs/performance.md), marched in lanes of floatN (CPU devices) ----
 *
 * The same model and the same arithmetic per lane as vol_composite_ray, for the composite
 * mode with post-classification from the host's tables (control points tabulated, model
 * 5(d), or labels) or from the control points themselves, or pre-classification (model 5(e));
 * those two in packets_classify.cl. Nearest or trilinear buffer sampling, product
 * accumulation, 32-bit voxel indices and short axes; skipping by the box and along each lane's
 * ray. A packet is VC_LANES neighbouring pixels of a row; lanes past the tile's edge march no
 * ray and write nothing.
 * The voxel, table and gradient reads are per lane (x86 hardware gathers measured slower);
 * the ray setup, the march, the block tests and shading without shadow rays are vector.
 * Shading with shadow rays or on-the-fly gradients, the last segment and the pixel's
 * output run per lane with the scalar functions. The host picks this kernel and runs it in
 * work-groups of 4x4 packets (docs/performance.md). */
/* Element i of every lane of an index vector, read with vc_load */
#define VC_GATHER(ptr, i) VC_EACH_LANE(floatN, vc_load, ptr, i)

/* any() of 8 lanes' mask (lanes 0 or -1) as an OR tree in vector registers and one sign test:
 * PoCL expands any(int8) into a shuffle, an extract and a branch per lane pair */
static int vc_any8(int8 m) {
#if defined(__x86_64__) && defined(__AVX__)
  /* on x86 the sign bits in one move (vmovmskps), where the OR tree takes 7 instructions */
  return __builtin_ia32_movmskps256(as_float8(m)) != 0;
#else
  const int4 a = m.lo | m.hi;
  const int2 b = a.lo | a.hi;
  return (b.x | b.y) < 0;
#endif
}

/* any() of the lanes' mask: 16 lanes as their halves ORed (one instruction), then vc_any8 */
#if VC_LANES == 16
static int vc_anyN(intN m) { return vc_any8(m.lo | m.hi); }
#else
#define vc_anyN vc_any8
#endif

/* The lanes of a mask (0 or -1) as bits, lane l at bit l */
static uint vc_lane_bitsN(intN m) {
  const intN bits = m & VC_LANE_BIT;
#if VC_LANES == 16
  const int8 b8 = bits.lo | bits.hi;
#else
  const int8 b8 = bits;
#endif
  const int4 b4 = b8.lo | b8.hi;
  const int2 b2 = b4.lo | b4.hi;
  return (uint)(b2.x | b2.y);
}

/* x clamped to [0, hi] by compare and select: NaN goes to 0, and no NaN-propagating fmin or
 * fmax (PoCL expands those into compare, min and blend per call) */
static floatN vc_clampN(floatN x, float hi) {
  x = select((floatN)(0.0f), x, x > 0.0f);
  return select((floatN)(hi), x, x < hi);
}

/* Voxels i and i + 1 of each lane, as two vectors: one two-voxel read per lane */
#if VC_DTYPE == VC_DTYPE_HALF
#define VC_PAIR(d, i) vload_half2(0, (d) + (i))
#define VC_PAIRS16 float16
#else
#define VC_PAIR(d, i) vload2(0, (d) + (i))
#define VC_PAIRS16 vc_voxel16
#endif
#if defined(__ENDIAN_LITTLE__) && (VC_DTYPE == VC_DTYPE_UINT16 || VC_DTYPE == VC_DTYPE_INT16)
/* 16-bit voxels: each lane's pair as one 32-bit word (little-endian: voxel i in the low
 * half), split by shifts; the even/odd shuffles of 16 shorts cost several times more */
#define VC_WORD(d, i) as_uint(vload2(0, (d) + (i)))
static void vol_gather_pairsN(__global const vc_voxel* d, uintN i, floatN* v0, floatN* v1) {
  const uintN w = VC_EACH_LANE(uintN, VC_WORD, d, i);
#if VC_DTYPE == VC_DTYPE_UINT16
  *v0 = convert_floatN(w & 0xFFFFu);
  *v1 = convert_floatN(w >> 16);
#else
  *v0 = convert_floatN(as_intN(w << 16) >> 16);
  *v1 = convert_floatN(as_intN(w) >> 16);
#endif
}
#undef VC_WORD
#elif defined(__ENDIAN_LITTLE__) && VC_DTYPE == VC_DTYPE_UINT8
/* 8-bit voxels: each lane's pair as one 16-bit word, split likewise */
#define VC_WORD(d, i) as_ushort(vload2(0, (d) + (i)))
static void vol_gather_pairsN(__global const vc_voxel* d, uintN i, floatN* v0, floatN* v1) {
  const uintN w = convert_uintN(VC_EACH_LANE(ushortN, VC_WORD, d, i));
  *v0 = convert_floatN(w & 0xFFu);
  *v1 = convert_floatN(w >> 8);
}
#undef VC_WORD
#else
/* Other voxels: 8 lanes' pairs in one vector of 16, split by its even and odd components (16
 * lanes as two halves of 8: OpenCL has no vector of 32) */
static void vol_gather_pairs8(__global const vc_voxel* d, uint8 i, float8* v0, float8* v1) {
  const VC_PAIRS16 pairs = (VC_PAIRS16)(VC_PAIR(d, i.s0), VC_PAIR(d, i.s1), VC_PAIR(d, i.s2), VC_PAIR(d, i.s3),
                                        VC_PAIR(d, i.s4), VC_PAIR(d, i.s5), VC_PAIR(d, i.s6), VC_PAIR(d, i.s7));
  *v0 = convert_float8(pairs.even);
  *v1 = convert_float8(pairs.odd);
}
static void vol_gather_pairsN(__global const vc_voxel* d, uintN i, floatN* v0, floatN* v1) {
#if VC_LANES == 16
  float8 a0, a1, b0, b1;
  vol_gather_pairs8(d, i.lo, &a0, &a1);
  vol_gather_pairs8(d, i.hi, &b0, &b1);
  *v0 = (float16)(a0, b0), *v1 = (float16)(a1, b1);
#else
  vol_gather_pairs8(d, i, v0, v1);
#endif
}
#endif

/* vol_trilinear_cell in lanes: each lane's eight voxels c[0..7] in vol_pre_voxels' order
 * (000, 100, 010, 110, 001, 101, 011, 111) and its fractions */
static void vol_cellN(const vc_grid* g, floatN qx, floatN qy, floatN qz, floatN* c, floatN* fx, floatN* fy,
                      floatN* fz) {
  /* vol_trilinear_cell: q clamped to [0, q_max] (so floor is the truncation), the cell below
   * the last voxel */
  qx = vc_clampN(qx, g->q_max.x), qy = vc_clampN(qy, g->q_max.y), qz = vc_clampN(qz, g->q_max.z);
  /* (signed conversions, exact on [0, q_max]: the unsigned ones cost 5 instructions more a vector) */
  const intN sx = min(convert_intN(qx), (int)g->cell_max.x), sy = min(convert_intN(qy), (int)g->cell_max.y),
             sz = min(convert_intN(qz), (int)g->cell_max.z);
  *fx = qx - convert_floatN(sx), *fy = qy - convert_floatN(sy), *fz = qz - convert_floatN(sz);
  const uintN cx = as_uintN(sx), cy = as_uintN(sy), cz = as_uintN(sz);
  const uint nx = (uint)g->nx, nxy = (uint)g->nxy;
  /* Every axis has at least 2 voxels (a render refuses one), so the cell's far corner is
   * inside (c <= n - 2): x1 = x0 + 1, y1 = y0 + nx, z1 = z0 + nxy. Each lane reads the x
   * neighbours as one pair, at one index from 4 row pointers. */
  const uintN i = cx + cy * nx + cz * nxy;
  __global const vc_voxel* d = g->data;
  vol_gather_pairsN(d, i, &c[0], &c[1]);
  vol_gather_pairsN(d + nx, i, &c[2], &c[3]);
  vol_gather_pairsN(d + nxy, i, &c[4], &c[5]);
  vol_gather_pairsN(d + nx + nxy, i, &c[6], &c[7]);
}

/* vol_sample_trilinear, lane by lane */
static floatN vol_sample_trilinearN(const vc_grid* g, floatN qx, floatN qy, floatN qz) {
  floatN c[8], fx, fy, fz;
  vol_cellN(g, qx, qy, qz, c, &fx, &fy, &fz);
  return VC_TRILERP(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], fx, fy, fz);
}

/* vol_sample_nearest, lane by lane */
static floatN vol_sample_nearestN(const vc_grid* g, floatN qx, floatN qy, floatN qz) {
  const floatN cx = vc_clampN(vc_clampN(qx, g->q_max.x) + 0.5f, g->q_max.x);
  const floatN cy = vc_clampN(vc_clampN(qy, g->q_max.y) + 0.5f, g->q_max.y);
  const floatN cz = vc_clampN(vc_clampN(qz, g->q_max.z) + 0.5f, g->q_max.z);
  return VC_GATHER(g->data, as_uintN(convert_intN(cx)) + as_uintN(convert_intN(cy)) * (uint)g->nx +
                                 as_uintN(convert_intN(cz)) * (uint)g->nxy);
}

/* The nearest voxel's index of the lanes' samples on their chords, as vol_label_row_on_chord with short
 * axes: q + 0.5 > 0 there, the index bounded by the last voxel */
static uintN vol_nearest_indexN(const vc_grid* g, floatN qx, floatN qy, floatN qz) {
  return min(as_uintN(convert_intN(qx + 0.5f)) + as_uintN(convert_intN(qy + 0.5f)) * (uint)g->nx +
                 as_uintN(convert_intN(qz + 0.5f)) * (uint)g->nxy,
             (uint)g->last_voxel);
}

/* The label-table rows of the lanes' samples (vol_label_row_on_chord, lane by lane) */
static intN vol_label_rowN(const vc_grid* g, floatN qx, floatN qy, floatN qz) {
  return convert_intN(VC_GATHER(g->data, vol_nearest_indexN(g, qx, qy, qz))) - g->label_min;
}

/* By label (model 5(g)): the slots of the nearest voxels of the lanes' samples on their chords */
static intN vol_label_slotN(const vc_grid* g, floatN qx, floatN qy, floatN qz) {
  const uintN i = vol_nearest_indexN(g, qx, qy, qz);
  __global const uchar* s = g->label_slots;
  return VC_EACH_LANE(intN, VC_AT, s, i);
}

/* An optimisation barrier on x86 with AVX: the register holds all of v, so LLVM does not
 * fold a transpose's shuffles into per-element builds (it split each 8-float load into
 * 64-bit pieces and built every output lane by lane); elsewhere nothing */
#if defined(__x86_64__) && defined(__AVX__)
#define VC_KEEP8(v) __asm__("" : "+x"(v))
#else
#define VC_KEEP8(v) ((void)0)
#endif

/* Rows i of a float4 table as 4 vectors of 8 lanes (r, g, b, a; vol_rowsN takes every 8
 * lanes so): lanes K and K + 4 share one 8-float register, transposed by 8 shuffles, where
 * inserting 32 scalars cost several times more */
static void vol_rows8(__global const float4* t, int8 i, float8* r, float8* gg, float8* b, float8* a) {
  float8 m0 = (float8)(t[i.s0], t[i.s4]), m1 = (float8)(t[i.s1], t[i.s5]), m2 = (float8)(t[i.s2], t[i.s6]),
         m3 = (float8)(t[i.s3], t[i.s7]);
  VC_KEEP8(m0); VC_KEEP8(m1); VC_KEEP8(m2); VC_KEEP8(m3);
  float8 t0 = shuffle2(m0, m1, (uint8)(0, 8, 1, 9, 4, 12, 5, 13));    /* r0 r1 g0 g1 | r4 r5 g4 g5 */
  float8 t1 = shuffle2(m0, m1, (uint8)(2, 10, 3, 11, 6, 14, 7, 15));  /* b0 b1 a0 a1 | b4 b5 a4 a5 */
  float8 t2 = shuffle2(m2, m3, (uint8)(0, 8, 1, 9, 4, 12, 5, 13));
  float8 t3 = shuffle2(m2, m3, (uint8)(2, 10, 3, 11, 6, 14, 7, 15));
  VC_KEEP8(t0); VC_KEEP8(t1); VC_KEEP8(t2); VC_KEEP8(t3);
  const uint8 lo = (uint8)(0, 1, 8, 9, 4, 5, 12, 13), hi = (uint8)(2, 3, 10, 11, 6, 7, 14, 15);
  *r = shuffle2(t0, t2, lo), *gg = shuffle2(t0, t2, hi), *b = shuffle2(t1, t3, lo), *a = shuffle2(t1, t3, hi);
}

/* Rows i and i + 1 of a float4 table blended by f (vol_classify_table), as lanes: each lane
 * reads its two rows as one 8-float word, and an 8 x 8 transpose (24 shuffles) gives each
 * channel of both rows in 8 lanes (vol_rows_blendN takes every 8 lanes so) */
static void vol_rows_blend8(__global const float4* t, int8 i, float8 f, float8* r, float8* gg, float8* b,
                            float8* a) {
  __global const float* base = (__global const float*)t;
  const uint8 o = as_uint8(i) * 4u;
  float8 a0 = vload8(0, base + o.s0), a1 = vload8(0, base + o.s1), a2 = vload8(0, base + o.s2),
         a3 = vload8(0, base + o.s3), a4 = vload8(0, base + o.s4), a5 = vload8(0, base + o.s5),
         a6 = vload8(0, base + o.s6), a7 = vload8(0, base + o.s7);
  VC_KEEP8(a0); VC_KEEP8(a1); VC_KEEP8(a2); VC_KEEP8(a3); VC_KEEP8(a4); VC_KEEP8(a5); VC_KEEP8(a6); VC_KEEP8(a7);
  const uint8 ul = (uint8)(0, 8, 1, 9, 4, 12, 5, 13), uh = (uint8)(2, 10, 3, 11, 6, 14, 7, 15);
  float8 t0 = shuffle2(a0, a1, ul), t1 = shuffle2(a0, a1, uh), t2 = shuffle2(a2, a3, ul),
         t3 = shuffle2(a2, a3, uh), t4 = shuffle2(a4, a5, ul), t5 = shuffle2(a4, a5, uh),
         t6 = shuffle2(a6, a7, ul), t7 = shuffle2(a6, a7, uh);
  VC_KEEP8(t0); VC_KEEP8(t1); VC_KEEP8(t2); VC_KEEP8(t3); VC_KEEP8(t4); VC_KEEP8(t5); VC_KEEP8(t6); VC_KEEP8(t7);
  const uint8 sl = (uint8)(0, 1, 8, 9, 4, 5, 12, 13), sh = (uint8)(2, 3, 10, 11, 6, 7, 14, 15);
  /* u0: channel 0 of lanes 0-3 | channel 4 of lanes 0-3, and so on */
  float8 u0 = shuffle2(t0, t2, sl), u1 = shuffle2(t0, t2, sh), u2 = shuffle2(t1, t3, sl),
         u3 = shuffle2(t1, t3, sh), u4 = shuffle2(t4, t6, sl), u5 = shuffle2(t4, t6, sh),
         u6 = shuffle2(t5, t7, sl), u7 = shuffle2(t5, t7, sh);
  VC_KEEP8(u0); VC_KEEP8(u1); VC_KEEP8(u2); VC_KEEP8(u3); VC_KEEP8(u4); VC_KEEP8(u5); VC_KEEP8(u6); VC_KEEP8(u7);
  const uint8 pl = (uint8)(0, 1, 2, 3, 8, 9, 10, 11), ph = (uint8)(4, 5, 6, 7, 12, 13, 14, 15);
  *r = mix(shuffle2(u0, u4, pl), shuffle2(u0, u4, ph), f);
  *gg = mix(shuffle2(u1, u5, pl), shuffle2(u1, u5, ph), f);
  *b = mix(shuffle2(u2, u6, pl), shuffle2(u2, u6, ph), f);
  *a = mix(shuffle2(u3, u7, pl), shuffle2(u3, u7, ph), f);
}

/* vol_rows8 and vol_rows_blend8 over the lanes: 16 lanes as two halves of 8 (the 8 x 8
 * transposes of 8-float words) */
static void vol_rowsN(__global const float4* t, intN i, floatN* r, floatN* gg, floatN* b, floatN* a) {
#if VC_LANES == 16
  float8 r0, g0, b0, a0, r1, g1, b1, a1;
  vol_rows8(t, i.lo, &r0, &g0, &b0, &a0);
  vol_rows8(t, i.hi, &r1, &g1, &b1, &a1);
  *r = (float16)(r0, r1), *gg = (float16)(g0, g1), *b = (float16)(b0, b1), *a = (float16)(a0, a1);
#else
  vol_rows8(t, i, r, gg, b, a);
#endif
}
static void vol_rows_blendN(__global const float4* t, intN i, floatN f, floatN* r, floatN* gg, floatN* b, floatN* a) {
#if VC_LANES == 16
  float8 r0, g0, b0, a0, r1, g1, b1, a1;
  vol_rows_blend8(t, i.lo, f.lo, &r0, &g0, &b0, &a0);
  vol_rows_blend8(t, i.hi, f.hi, &r1, &g1, &b1, &a1);
  *r = (float16)(r0, r1), *gg = (float16)(g0, g1), *b = (float16)(b0, b1), *a = (float16)(a0, a1);
#else
  vol_rows_blend8(t, i, f, r, gg, b, a);
#endif
}

/* The full-step premultiplied RGBA of the lanes' samples (vol_segment_rgba's table paths, unshaded);
 * labels also give their rows (for the shaded colour) */
static void vol_full_stepN(const vc_grid* g, intN active, floatN qx, floatN qy, floatN qz, floatN* r, floatN* gg,
                           floatN* b, floatN* a, intN* rows) {
  if (VC_IS_LABELS(g->p)) {
    *rows = vol_label_rowN(g, qx, qy, qz);
    vol_rowsN(g->tf_full_step, *rows, r, gg, b, a);
    return;
  }
  const floatN x = VC_IS_TRILINEAR(g->p) ? vol_sample_trilinearN(g, qx, qy, qz) : vol_sample_nearestN(g, qx, qy, qz);
  /* vol_table_coordinate: clamp to [0, N - 1] with NaN to 0, the cell, the fraction */
  const int n = g->p->table.size;
  const float top = (float)(n - 1);
  floatN q = (x - g->p->table.lo) * g->p->table.scale;
  q = select((floatN)(0.0f), q, q > 0.0f);
  q = select((floatN)(top), q, q < top);
  const intN cell = min(convert_intN(q), n - 2);
  *rows = cell;
  /* Lanes at the table's transparent ends are alpha 0 exactly: when every active lane is, no
   * row is read (most steps inside the non-transparent blocks of a scan, docs/performance.md),
   * nor by label a slot (the ends are every slot's table's) */
  if (!vc_anyN(active & (q >= g->p->table.visible_lo) & (q < g->p->table.visible_hi))) {
    *r = *gg = *b = *a = (floatN)(0.0f);
    return;
  }
  /* By label: each lane's node in its slot's table (every table on one node grid) */
  const intN i = VC_IS_BY_LABEL(g->p) ? cell + vol_label_slotN(g, qx, qy, qz) * n : cell;
  *rows = i;
  vol_rows_blendN(g->tf_full_step, i, q - convert_floatN(cell), r, gg, b, a);
  *a = fmin(*a, 1.0f);
}
