/* kernels/drivers/packets_march.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). Driver: packets of 8 rays, their skipping, rays and march (vc_raycast_packets). */
/* vol_block_span for 8 lanes: each lane's sample at q (its ray q0 + t dq), its block's flag
 * in its octant's set (octant_base: the octant's offset; a gather of the flags), and the
 * last sample in the forward cube */
static int8 vol_block_span8(const vc_grid* g, float8 q0x, float8 q0y, float8 q0z, float8 dqx, float8 dqy, float8 dqz,
                            float8 qx, float8 qy, float8 qz, float8 t_in, float8 j, int8 k, float margin,
                            uint8 octant_base, int8* empty) {
  const int shift = g->p->skip.shift;
  const int8 bx = convert_int8(vc_clamp8(qx, g->q_max.x)) >> shift;
  const int8 by = convert_int8(vc_clamp8(qy, g->q_max.y)) >> shift;
  const int8 bz = convert_int8(vc_clamp8(qz, g->q_max.z)) >> shift;
  const uint8 i = octant_base + as_uint8(bx + g->p->skip.blocks_x * (by + g->p->skip.blocks_y * bz));
  __global const uchar* f = g->empty_blocks;
  const int8 d = (int8)(f[i.s0], f[i.s1], f[i.s2], f[i.s3], f[i.s4], f[i.s5], f[i.s6], f[i.s7]);
  *empty = (d > 0) & (d < VC_SKIP_RUN_BASE);
  const float side = (float)(1 << shift);
  const float8 reach = convert_float8(select(max(d - VC_SKIP_RUN_BASE, 0), d - 1, *empty)) * side;
  const float8 lox = convert_float8(bx) * side - reach, hix = convert_float8(bx) * side + side + reach;
  const float8 loy = convert_float8(by) * side - reach, hiy = convert_float8(by) * side + side + reach;
  const float8 loz = convert_float8(bz) * side - reach, hiz = convert_float8(bz) * side + side + reach;
  const float8 tx = select((select(lox + margin, hix - margin, dqx > 0.0f) - q0x) * (1.0f / dqx), (float8)(INFINITY), dqx == 0.0f);
  const float8 ty = select((select(loy + margin, hiy - margin, dqy > 0.0f) - q0y) * (1.0f / dqy), (float8)(INFINITY), dqy == 0.0f);
  const float8 tz = select((select(loz + margin, hiz - margin, dqz > 0.0f) - q0z) * (1.0f / dqz), (float8)(INFINITY), dqz == 0.0f);
  const float8 t_xy = select(ty, tx, tx < ty), t_exit = select(tz, t_xy, t_xy < tz);
  /* floor, as truncation: a negative or NaN x gives last <= 0 <= k, as floor did; x capped
   * at 2e9, past any ray's samples (a compare and a blend each, where the saturating
   * conversion took 12 instructions) */
  float8 x = (t_exit - t_in) * (1.0f / g->p->march.step) - j;
  x = select(x, (float8)(2.0e9f), x > 2.0e9f);
  const int8 last = select(convert_int8(x), (int8)(-1), isnan(x));
  return select(k, last, last > k);
}

/* Lane K of the ray arrays as a float3 */
#define VC_F3(x, y, z, K) ((float3)((x)[K], (y)[K], (z)[K]))

/* One packet's rays: each lane's ray, chord and sample range, as vol_composite_ray sets
 * them up */
typedef struct {
  float ox[VC_LANES], oy[VC_LANES], oz[VC_LANES], dx[VC_LANES], dy[VC_LANES], dz[VC_LANES];
  float q0x[VC_LANES], q0y[VC_LANES], q0z[VC_LANES], dqx[VC_LANES], dqy[VC_LANES], dqz[VC_LANES];
  float ta[VC_LANES], tin[VC_LANES], tout[VC_LANES], js[VC_LANES];
  int kb[VC_LANES], ke[VC_LANES], live[VC_LANES], last[VC_LANES];
  float t2[VC_LANES], t3[VC_LANES];  /* clipping (model 3): a cut-away chord's second interval */
  int pieces[VC_LANES];              /* the chord's intervals, 0 to 2 */
} vc_packet;

/* vol_intersect_box_from for 8 rays at once (o + t d, t >= t_min): the t interval in each
 * lane, empty (*t_out <= *t_in) where the ray misses */
static void vol_intersect_box8(float8 ox, float8 oy, float8 oz, float8 dx, float8 dy, float8 dz, float3 lo, float3 hi,
                               float8 t_min, float8* t_in, float8* t_out) {
  float8 t_near = t_min, t_far = (float8)(INFINITY);
  int8 outside = (int8)(0);
#define VC_SLAB(o, d, l, h)                                                                       {                                                                                                const int8 parallel = d == 0.0f;                                                               outside |= parallel & ((o < l) | (o > h));                                                     const float8 inv = 1.0f / d, ta = (l - o) * inv, tb = (h - o) * inv;                           const float8 near = select(select(tb, ta, ta < tb), (float8)(-INFINITY), parallel);            const float8 far = select(select(tb, ta, ta > tb), (float8)(INFINITY), parallel);              t_near = select(t_near, near, near > t_near);                                                  t_far = select(t_far, far, far < t_far);                                                     }
  VC_SLAB(ox, dx, lo.x, hi.x) VC_SLAB(oy, dy, lo.y, hi.y) VC_SLAB(oz, dz, lo.z, hi.z)
#undef VC_SLAB
  *t_in = t_near;
  *t_out = select(t_far, t_near, outside);  /* a miss: an empty interval */
}

/* vol_clip lane by lane (model 3), with its own arithmetic so the intervals are the one-ray
 * kernel's to the bit: the first interval in *t_in, *t_out (empty: t_out = t_in), a cut-away
 * chord's second in the packet's t2, t3 */
static void vol_packet_clip(vc_params p, float8 ox, float8 oy, float8 oz, float8 dx, float8 dy, float8 dz, float8* t_in,
                            float8* t_out, vc_packet* pk) {
  float a[VC_LANES], b[VC_LANES], o[3][VC_LANES], d[3][VC_LANES];
  vstore8(*t_in, 0, a), vstore8(*t_out, 0, b);
  vstore8(ox, 0, o[0]), vstore8(oy, 0, o[1]), vstore8(oz, 0, o[2]);
  vstore8(dx, 0, d[0]), vstore8(dy, 0, d[1]), vstore8(dz, 0, d[2]);
  for (int l = 0; l < VC_LANES; ++l) {
    pk->t2[l] = pk->t3[l] = 0.0f;
    pk->pieces[l] = 1;
    if (!(b[l] > a[l])) continue;
    pk->pieces[l] = vol_clip(p, (float3)(o[0][l], o[1][l], o[2][l]), (float3)(d[0][l], d[1][l], d[2][l]), &a[l], &b[l],
                             &pk->t2[l], &pk->t3[l]);
    if (pk->pieces[l] == 0) b[l] = a[l];
  }
  *t_in = vload8(0, a), *t_out = vload8(0, b);
}

/* The packet's 8 rays, in vector lanes as vol_composite_ray sets each up: vol_camera_ray,
 * the box chord, the samples and vol_skip_box's range of full steps */
static void vol_packet_rays(const vc_grid* g, int tile_x0, int tx0, int tile_w, int py, __global const float* host_depth,
                            vc_packet* pk) {
  vc_params p = g->p;
  const float step = p->march.step;
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  const int8 px = tile_x0 + tx0 + lane;
  /* vol_camera_ray */
  const float8 sx = (2.0f * (convert_float8(min(px, p->camera.width - 1)) + 0.5f) / (float)p->camera.width - 1.0f) * p->camera.aspect *
                    p->camera.half_height;
  const float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p->camera.height) * p->camera.half_height;
  const float3 anchor = vload3(0, p->camera.anchor), u = vload3(0, p->camera.u), v = vload3(0, p->camera.v),
               w = vload3(0, p->camera.w);
  const float D = p->camera.anchor_distance;
  const float8 offx = sx * u.x + sy * v.x, offy = sx * u.y + sy * v.y, offz = sx * u.z + sy * v.z;
  float8 ox, oy, oz, dx, dy, dz, t_a;
  if (VC_IS_PERSPECTIVE(p)) {
    ox = anchor.x + D * offx, oy = anchor.y + D * offy, oz = anchor.z + D * offz;
    /* vol_unit_length in vector lanes (its arithmetic, so the packets' rays are
     * vol_camera_ray's to the bit), and lane by lane where a lane's squared length is out of
     * its range */
    const float8 ex = offx - w.x, ey = offy - w.y, ez = offz - w.z;
    const float8 xx = ex * ex;
    const float8 yy = ey * ey;
    const float8 zz = ez * ez;
    const float8 xy = xx + yy;
    const float8 l2 = xy + zz;
    const float8 len = sqrt(l2), inv = 1.0f / len;
    dx = ex * inv, dy = ey * inv, dz = ez * inv, t_a = D * len;
    const int8 odd = ~((l2 >= FLT_MIN) & (l2 < INFINITY));
    if (vc_any8(odd)) {
      float qx[VC_LANES], qy[VC_LANES], qz[VC_LANES], ta[VC_LANES], ux[VC_LANES], uy[VC_LANES], uz[VC_LANES];
      vstore8(ex, 0, qx), vstore8(ey, 0, qy), vstore8(ez, 0, qz);
      vstore8(dx, 0, ux), vstore8(dy, 0, uy), vstore8(dz, 0, uz), vstore8(t_a, 0, ta);
      for (int l = 0; l < VC_LANES; ++l) {
        float n_len;
        const float3 n = vol_unit_length((float3)(qx[l], qy[l], qz[l]), &n_len);
        ux[l] = n.x, uy[l] = n.y, uz[l] = n.z, ta[l] = D * n_len;
      }
      dx = vload8(0, ux), dy = vload8(0, uy), dz = vload8(0, uz), t_a = vload8(0, ta);
    }
  } else {
    ox = anchor.x + offx, oy = anchor.y + offy, oz = anchor.z + offz;
    dx = (float8)(-w.x), dy = (float8)(-w.y), dz = (float8)(-w.z);
    t_a = (float8)(D);
  }
  /* The chord, the voxel-space ray and the sample fraction */
  float8 t_in, t_out;
  vol_intersect_box8(ox, oy, oz, dx, dy, dz, g->box_lo, g->box_hi, -t_a, &t_in, &t_out);
  if (VC_HAS_HOST_DEPTH(p)) {
    /* The host's surface ends each lane's ray (model 10), as in vc_raycast */
    float h[VC_LANES];
    for (int l = 0; l < VC_LANES; ++l)
      h[l] = host_depth[(size_t)py * (size_t)p->camera.width + (size_t)min(tile_x0 + tx0 + l, p->camera.width - 1)];
    const float8 t_host = vload8(0, h) - t_a;
    t_out = select(t_out, t_host, t_host < t_out);
  }
  if (VC_HAS_CLIP(p)) vol_packet_clip(p, ox, oy, oz, dx, dy, dz, &t_in, &t_out, pk);  /* pieces: read only then */
  const int8 live = (tx0 + lane < tile_w) & (t_out > t_in);
  const float8 q0x = (ox - g->grid_origin.x) * g->inv_spacing.x, q0y = (oy - g->grid_origin.y) * g->inv_spacing.y,
               q0z = (oz - g->grid_origin.z) * g->inv_spacing.z;
  const float8 dqx = dx * g->inv_spacing.x, dqy = dy * g->inv_spacing.y, dqz = dz * g->inv_spacing.z;
  float8 j;
  if (VC_QUADRATURE_OF(p) == VC_QUADRATURE_JITTERED) {
    /* vol_jitter */
    uint8 x = (convert_uint8(px) + (uint)p->camera.width * (uint)py) ^ (p->march.seed * 0x9E3779B9u);
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    j = convert_float8(x >> 8) * (1.0f / 16777216.0f);
  } else {
    j = (float8)(VC_QUADRATURE_OF(p) == VC_QUADRATURE_MIDPOINT ? 0.5f : 0.0f);
  }
  /* vol_skip_box: the full steps [k_begin, k_end) of `full`, and whether the last segment counts */
  const int8 segments = select((int8)(0), convert_int8(ceil((t_out - t_in) / step)), live);
  const int8 full = max(segments - 1, 0);
  int8 k_begin = (int8)(0), k_end = full, take_last = live & (segments > 0);
  if (VC_HAS_SKIP(p)) {
    float8 c0, c1;
    vol_intersect_box8(q0x, q0y, q0z, dqx, dqy, dqz, vload3(0, p->skip.lo), vload3(0, p->skip.hi), t_in, &c0, &c1);
    const int8 hit = c1 > c0;
    const float inv_step = 1.0f / step;
    const float8 first = floor((c0 - t_in) * inv_step - j), last = floor((c1 - t_in) * inv_step - j) + 1.0f;
    k_begin = select((int8)(0), min(convert_int8_sat(first), full), hit & (first > 0.0f));
    k_end = select((int8)(0), min(convert_int8_sat(last) + 1, full), hit & (last > 0.0f));
    const float8 t_last = t_in + convert_float8(full) * step;
    const float8 rest = t_out - t_last, t_mid_last = t_last + j * select(rest, (float8)(step), step < rest);
    take_last &= hit & (t_mid_last >= c0) & (t_mid_last <= c1);
  }
  k_end = select((int8)(0), k_end, live);
  vstore8(ox, 0, pk->ox), vstore8(oy, 0, pk->oy), vstore8(oz, 0, pk->oz);
  vstore8(dx, 0, pk->dx), vstore8(dy, 0, pk->dy), vstore8(dz, 0, pk->dz);
  vstore8(q0x, 0, pk->q0x), vstore8(q0y, 0, pk->q0y), vstore8(q0z, 0, pk->q0z);
  vstore8(dqx, 0, pk->dqx), vstore8(dqy, 0, pk->dqy), vstore8(dqz, 0, pk->dqz);
  vstore8(t_a, 0, pk->ta), vstore8(t_in, 0, pk->tin), vstore8(t_out, 0, pk->tout), vstore8(j, 0, pk->js);
  vstore8(k_begin, 0, pk->kb), vstore8(k_end, 0, pk->ke), vstore8(live, 0, pk->live), vstore8(take_last, 0, pk->last);
}

/* Skipping along the rays: lanes entering a block test it as vol_composite_ray does, all at
 * once; a transparent block (or cube) moves the lane past its last sample there (at most to
 * its end), where it is tested again. The other active lanes test, in the same vector test,
 * the block they enter next (at their sample kc, the test they would make on reaching it):
 * a non-transparent one moves their next test past it, so lanes out of step with each other
 * share tests; a transparent one is kept as a pending leap (its last sample, in kl) and taken
 * when they reach it, without testing it again: the test at kc gives the same answer whenever
 * it is made, and a lane reaches kc exactly, one step at a time. The samples taken are the
 * same. */
static void vol_packet_skip(const vc_grid* g, const vc_packet* pk, int8 k_end, float skip_margin, int8* k, int8* kc,
                            int8* kl, int8* active) {
  const float step = g->p->march.step;
  const float8 vq0x = vload8(0, pk->q0x), vq0y = vload8(0, pk->q0y), vq0z = vload8(0, pk->q0z);
  const float8 vdqx = vload8(0, pk->dqx), vdqy = vload8(0, pk->dqy), vdqz = vload8(0, pk->dqz);
  const float8 vtin = vload8(0, pk->tin), vj = vload8(0, pk->js);
  int8 need = *active & (*k >= *kc);
  if (!vc_any8(need)) return;
  /* The pending leaps of the lanes arriving at their block */
  const int8 leap = need & (*kl >= 0);
  if (vc_any8(leap)) {
    *k = select(*k, min(*kl, k_end - 1) + 1, leap);
    *kl = select(*kl, (int8)(-1), leap);
    *active = *active & (*k < k_end);
    need = need & *active;
    if (!vc_any8(need)) return;
  }
  /* Each lane's octant of directions (vol_block_span) */
  const uint8 octant_base = (as_uint8(vdqx < 0.0f) & 1u) | (as_uint8(vdqy < 0.0f) & 2u) | (as_uint8(vdqz < 0.0f) & 4u);
  const uint8 base = octant_base * (uint)g->p->skip.octant_blocks;
  while (vc_any8(need)) {
    const int8 ahead = *active & ~need & (*kc < k_end) & (*kl < 0);
    const int8 kt = select(*kc, *k, need);
    const float8 tm = vtin + (convert_float8(kt) + vj) * step;
    int8 empty;
    const int8 last = vol_block_span8(g, vq0x, vq0y, vq0z, vdqx, vdqy, vdqz, vq0x + tm * vdqx, vq0y + tm * vdqy,
                                      vq0z + tm * vdqz, vtin, vj, kt, skip_margin, base, &empty);
    const int8 jump = need & empty;
    *kc = select(*kc, last + 1, (need | ahead) & ~empty);
    *kl = select(*kl, last, ahead & empty);
    *k = select(*k, min(last, k_end - 1) + 1, jump);
    *active = *active & (*k < k_end);
    need = jump & *active;
  }
}

/* Shading of one step's samples: the straight colour (given, pre-classified; labels' row
 * colour; or P / alpha) shaded, times alpha; in vector lanes without shadow rays from
 * precomputed gradients, lane by lane otherwise */
static void vol_packet_shade(const vc_grid* g, const vc_packet* pk, int8 take, float8 t_mid, float8 qx, float8 qy,
                             float8 qz, int8 rows, float8 a, float8* r, float8* gg, float8* b) {
  vc_params p = g->p;
  /* (pre-classified, or classified from the control points themselves: vol_pre_step8, vol_points_step8) */
  const int pre = VC_PRECLASSIFIED_OF(p) != VC_PRECLASSIFIED_OFF, labels = VC_IS_LABELS(p) != 0;
  const int straight = pre | ((labels == 0) & (VC_IS_TABLE(p) == 0));  /* (0 or 1, bitwise: specialised, constants) */
  if (!VC_HAS_SHADOWS(p) && VC_HAS_GRADIENTS(p)) {  /* in vector lanes */
    float8 sr, sg, sb;
    if (straight) {
      sr = *r, sg = *gg, sb = *b;
    } else if (VC_IS_LABELS(p)) {
      float8 unused;
      vol_rows8(g->tf_colors, rows, &sr, &sg, &sb, &unused);
    } else {
      const float8 inv_a = select((float8)(0.0f), 1.0f / a, take);
      sr = *r * inv_a, sg = *gg * inv_a, sb = *b * inv_a;
    }
    const float8 ddx = vload8(0, pk->dx), ddy = vload8(0, pk->dy), ddz = vload8(0, pk->dz);
    vol_shade8(g, take, qx, qy, qz, vload8(0, pk->ox) + t_mid * ddx, vload8(0, pk->oy) + t_mid * ddy,
               vload8(0, pk->oz) + t_mid * ddz, -ddx, -ddy, -ddz, &sr, &sg, &sb);
    *r = sr * a, *gg = sg * a, *b = sb * a;
    return;
  }
  float tm[VC_LANES], pr[VC_LANES], pg[VC_LANES], pb[VC_LANES], pa[VC_LANES], qxs[VC_LANES], qys[VC_LANES],
      qzs[VC_LANES];
  int tk[VC_LANES], rw[VC_LANES];
  vstore8(t_mid, 0, tm), vstore8(*r, 0, pr), vstore8(*gg, 0, pg), vstore8(*b, 0, pb), vstore8(a, 0, pa);
  vstore8(qx, 0, qxs), vstore8(qy, 0, qys), vstore8(qz, 0, qzs), vstore8(take, 0, tk), vstore8(rows, 0, rw);
  for (int l = 0; l < VC_LANES; ++l) {
    if (!tk[l]) continue;
    const float3 dir = VC_F3(pk->dx, pk->dy, pk->dz, l);
    const float3 pos = VC_F3(pk->ox, pk->oy, pk->oz, l) + tm[l] * dir;
    const float3 c = straight              ? (float3)(pr[l], pg[l], pb[l])
                     : VC_IS_LABELS(p) ? g->tf_colors[rw[l]].xyz
                                       : (float3)(pr[l], pg[l], pb[l]) / pa[l];
    const float3 shaded = vol_shade(g VC_IMG, c, VC_F3(qxs, qys, qzs, l), pos, -dir) * pa[l];
    pr[l] = shaded.x, pg[l] = shaded.y, pb[l] = shaded.z;
  }
  *r = vload8(0, pr), *gg = vload8(0, pg), *b = vload8(0, pb);
}

__kernel void vc_raycast_packets(VC_KERNEL_PARAMS) {
  const int tx0 = (int)get_global_id(0) * VC_LANES, ty = (int)get_global_id(1);
  if (tx0 >= tile_w || ty >= tile_h) return;
  const int py = tile_y0 + ty;
  const vc_grid g = vol_make_grid(VC_GRID_ARGS);
  const float step = p->march.step, t_stop = vol_stop_transmittance(p->march.early_termination);
  vc_packet pk;
  vol_packet_rays(&g, tile_x0, tx0, tile_w, py, host_depth, &pk);
  const float8 vq0x = vload8(0, pk.q0x), vq0y = vload8(0, pk.q0y), vq0z = vload8(0, pk.q0z);
  const float8 vdqx = vload8(0, pk.dqx), vdqy = vload8(0, pk.dqy), vdqz = vload8(0, pk.dqz);
  const float8 vtin = vload8(0, pk.tin), vj = vload8(0, pk.js);
  const int8 k_end = vload8(0, pk.ke);
  int8 k = vload8(0, pk.kb);
  int8 active = (k < k_end) & (vload8(0, pk.live) != 0);
  int8 kc = (int8)(0), kl = (int8)(-1);  /* skipping along the ray: each lane's next block test, its pending leap */
  const float skip_margin = vol_skip_margin(&g);
  /* Control points classified here (pre-classified, or without the table): the values that
   * need no classifying */
  const int pre = VC_PRECLASSIFIED_OF(p) != VC_PRECLASSIFIED_OFF, labels = VC_IS_LABELS(p) != 0;
  const int points = (labels == 0) & (pre | (VC_IS_TABLE(p) == 0));  /* (0 or 1, bitwise: specialised, constants) */
  const float4 clear = points ? vol_points_clear_ends(&g) : (float4)(NAN);
  vc_pre_memo memo = {(float8)(NAN), (float8)(0.0f), (float8)(0.0f), (float8)(0.0f), (float8)(0.0f)};
  float8 Cr = (float8)(0.0f), Cg = (float8)(0.0f), Cb = (float8)(0.0f), T = (float8)(1.0f), E = (float8)(0.0f);
  float8 depth = (float8)(INFINITY);
  int8 samples = (int8)(0), stopped = (int8)(0);

  /* The full steps, all lanes at once; a lane leaves at its end or its early termination */
  while (vc_any8(active)) {
    if (VC_SKIP_IN_RAY(p)) {
      vol_packet_skip(&g, &pk, k_end, skip_margin, &k, &kc, &kl, &active);
      if (!vc_any8(active)) break;
    }
    const float8 t_mid = vtin + (convert_float8(k) + vj) * step;
    const float8 qx = vq0x + t_mid * vdqx, qy = vq0y + t_mid * vdqy, qz = vq0z + t_mid * vdqz;
    float8 r, gg, b, a;
    int8 rows = (int8)(0);
    if (pre) vol_pre_step8(&g, active, qx, qy, qz, clear, &memo, &r, &gg, &b, &a);
    else if (points) vol_points_step8(&g, active, qx, qy, qz, clear, &r, &gg, &b, &a);
    else vol_full_step8(&g, active, qx, qy, qz, &r, &gg, &b, &a, &rows);
    samples -= active;  /* active lanes are -1 */
    const int8 take = active & (a > 0.0f);
    if (VC_HAS_SHADING(p) && vc_any8(take)) vol_packet_shade(&g, &pk, take, t_mid, qx, qy, qz, rows, a, &r, &gg, &b);
    /* vol_composite (product), then the depth and early termination */
    Cr = select(Cr, Cr + T * r, take);
    Cg = select(Cg, Cg + T * gg, take);
    Cb = select(Cb, Cb + T * b, take);
    {  /* vol_transmit in lanes */
      const float8 y = T * a + E, t = T - y;
      E = select(E, (t - T) + y, take);
      T = select(T, t, take);
    }
    depth = select(depth, t_mid, take & isinf(depth) & (T <= 0.5f));
    const int8 stop = take & (T <= t_stop);
    /* Every lane's k moves on, so the next step's positions wait on no sample of this one
     * (a stopped or finished lane's k is not used again: a lane not stopped early ends at
     * k_end, and only those take the last segment) */
    k = k + 1;
    stopped |= stop;
    active = active & ~stop & (k < k_end);
  }

  /* Per lane: the last segment (unless stopped early), then the pixel */
  float cr[VC_LANES], cg[VC_LANES], cb[VC_LANES], ts[VC_LANES], es[VC_LANES], ds[VC_LANES];
  int ks[VC_LANES], ns[VC_LANES];
  vstore8(Cr, 0, cr), vstore8(Cg, 0, cg), vstore8(Cb, 0, cb), vstore8(T, 0, ts), vstore8(E, 0, es), vstore8(depth, 0, ds);
  vstore8(select(k_end, (int8)(-1), stopped), 0, ks), vstore8(samples, 0, ns);
  for (int l = 0; l < VC_LANES && tx0 + l < tile_w; ++l) {
    vc_march m = vol_march_start();
    m.C = (float3)(cr[l], cg[l], cb[l]);
    m.T = ts[l];
    m.compensation = es[l];
    m.depth = ds[l];
    m.samples = (uint)ns[l];
    if (pk.live[l] && ks[l] == pk.ke[l] && pk.last[l])
      vol_last_segment(&g VC_IMG, VC_F3(pk.q0x, pk.q0y, pk.q0z, l), VC_F3(pk.dqx, pk.dqy, pk.dqz, l),
                       VC_F3(pk.ox, pk.oy, pk.oz, l), VC_F3(pk.dx, pk.dy, pk.dz, l), pk.tin[l], pk.tout[l], pk.js[l],
                       (ulong)ks[l], &m);
    /* A cut-away chord's second interval (model 3), one ray: the march goes on from T */
    if (VC_HAS_CLIP(p) && pk.live[l] && pk.pieces[l] > 1)
      m = vol_composite_ray(&g VC_IMG, VC_F3(pk.ox, pk.oy, pk.oz, l), VC_F3(pk.dx, pk.dy, pk.dz, l), pk.t2[l], pk.t3[l],
                            pk.js[l], m);
    vol_write_pixel(&g, tile_x0 + tx0 + l, py, &m, pk.ta[l], image, depth_image, sample_counts, host_depth, host_rgba);
  }
}
