/* kernels/drivers/packets_march.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). Driver: packets of VC_LANES rays, their skipping, rays and march (vc_raycast_packets). */
/* vol_block_span in lanes: each lane's sample at q (its ray q0 + t dq), its block's flag
 * in its octant's set (octant_base: the octant's offset; a gather of the flags), and the
 * last sample in the forward cube */
static intN vol_block_spanN(const vc_grid* g, floatN q0x, floatN q0y, floatN q0z, floatN dqx, floatN dqy, floatN dqz,
                            floatN qx, floatN qy, floatN qz, floatN t_in, floatN j, intN k, float margin,
                            uintN octant_base, intN* empty) {
  const int shift = g->p->skip.shift;
  const intN bx = convert_intN(vc_clampN(qx, g->q_max.x)) >> shift;
  const intN by = convert_intN(vc_clampN(qy, g->q_max.y)) >> shift;
  const intN bz = convert_intN(vc_clampN(qz, g->q_max.z)) >> shift;
  const uintN i = octant_base + as_uintN(bx + g->p->skip.blocks_x * (by + g->p->skip.blocks_y * bz));
  __global const uchar* f = g->empty_blocks;
  const intN d = VC_EACH_LANE(intN, VC_AT, f, i);
  *empty = (d > 0) & (d < VC_SKIP_RUN_BASE);
  const float side = (float)(1 << shift);
  const floatN reach = convert_floatN(select(max(d - VC_SKIP_RUN_BASE, 0), d - 1, *empty)) * side;
  const floatN lox = convert_floatN(bx) * side - reach, hix = convert_floatN(bx) * side + side + reach;
  const floatN loy = convert_floatN(by) * side - reach, hiy = convert_floatN(by) * side + side + reach;
  const floatN loz = convert_floatN(bz) * side - reach, hiz = convert_floatN(bz) * side + side + reach;
  const floatN tx = select((select(lox + margin, hix - margin, dqx > 0.0f) - q0x) * (1.0f / dqx), (floatN)(INFINITY), dqx == 0.0f);
  const floatN ty = select((select(loy + margin, hiy - margin, dqy > 0.0f) - q0y) * (1.0f / dqy), (floatN)(INFINITY), dqy == 0.0f);
  const floatN tz = select((select(loz + margin, hiz - margin, dqz > 0.0f) - q0z) * (1.0f / dqz), (floatN)(INFINITY), dqz == 0.0f);
  const floatN t_xy = select(ty, tx, tx < ty), t_exit = select(tz, t_xy, t_xy < tz);
  /* floor, as truncation: a negative or NaN x gives last <= 0 <= k, as floor did; x capped
   * at 2e9, past any ray's samples (a compare and a blend each, where the saturating
   * conversion took 12 instructions) */
  floatN x = (t_exit - t_in) * (1.0f / g->p->march.step) - j;
  x = select(x, (floatN)(2.0e9f), x > 2.0e9f);
  const intN last = select(convert_intN(x), (intN)(-1), isnan(x));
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

/* vol_intersect_box_from for the lanes' rays at once (o + t d, t >= t_min): the t interval in each
 * lane, empty (*t_out <= *t_in) where the ray misses */
static void vol_intersect_boxN(floatN ox, floatN oy, floatN oz, floatN dx, floatN dy, floatN dz, float3 lo, float3 hi,
                               floatN t_min, floatN* t_in, floatN* t_out) {
  floatN t_near = t_min, t_far = (floatN)(INFINITY);
  intN outside = (intN)(0);
#define VC_SLAB(o, d, l, h)                                                                       {                                                                                                const intN parallel = d == 0.0f;                                                               outside |= parallel & ((o < l) | (o > h));                                                     const floatN inv = 1.0f / d, ta = (l - o) * inv, tb = (h - o) * inv;                           const floatN near = select(select(tb, ta, ta < tb), (floatN)(-INFINITY), parallel);            const floatN far = select(select(tb, ta, ta > tb), (floatN)(INFINITY), parallel);              t_near = select(t_near, near, near > t_near);                                                  t_far = select(t_far, far, far < t_far);                                                     }
  VC_SLAB(ox, dx, lo.x, hi.x) VC_SLAB(oy, dy, lo.y, hi.y) VC_SLAB(oz, dz, lo.z, hi.z)
#undef VC_SLAB
  *t_in = t_near;
  *t_out = select(t_far, t_near, outside);  /* a miss: an empty interval */
}

/* vol_clip lane by lane (model 3), with its own arithmetic so the intervals are the one-ray
 * kernel's to the bit: the first interval in *t_in, *t_out (empty: t_out = t_in), a cut-away
 * chord's second in the packet's t2, t3 */
static void vol_packet_clip(vc_params p, floatN ox, floatN oy, floatN oz, floatN dx, floatN dy, floatN dz, floatN* t_in,
                            floatN* t_out, vc_packet* pk) {
  float a[VC_LANES], b[VC_LANES], o[3][VC_LANES], d[3][VC_LANES];
  vstoreN(*t_in, 0, a), vstoreN(*t_out, 0, b);
  vstoreN(ox, 0, o[0]), vstoreN(oy, 0, o[1]), vstoreN(oz, 0, o[2]);
  vstoreN(dx, 0, d[0]), vstoreN(dy, 0, d[1]), vstoreN(dz, 0, d[2]);
  for (int l = 0; l < VC_LANES; ++l) {
    pk->t2[l] = pk->t3[l] = 0.0f;
    pk->pieces[l] = 1;
    if (!(b[l] > a[l])) continue;
    pk->pieces[l] = vol_clip(p, (float3)(o[0][l], o[1][l], o[2][l]), (float3)(d[0][l], d[1][l], d[2][l]), &a[l], &b[l],
                             &pk->t2[l], &pk->t3[l]);
    if (pk->pieces[l] == 0) b[l] = a[l];
  }
  *t_in = vloadN(0, a), *t_out = vloadN(0, b);
}

/* The packet's rays, VC_LANES neighbouring pixels of row py in vector lanes as vol_composite_ray sets each up: vol_camera_ray,
 * the box chord, the samples and vol_skip_box's range of full steps */
static void vol_packet_rays(const vc_grid* g, int tile_x0, int tx0, int tile_w, int py, __global const float* host_depth,
                            vc_packet* pk) {
  vc_params p = g->p;
  const float step = p->march.step;
  const intN lane = VC_LANE_INDEX;
  const intN px = tile_x0 + tx0 + lane;
  /* vol_camera_ray */
  const floatN sx = (2.0f * (convert_floatN(min(px, p->camera.width - 1)) + 0.5f) / (float)p->camera.width - 1.0f) * p->camera.aspect *
                    p->camera.half_height;
  const float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p->camera.height) * p->camera.half_height;
  const float3 anchor = vload3(0, p->camera.anchor), u = vload3(0, p->camera.u), v = vload3(0, p->camera.v),
               w = vload3(0, p->camera.w);
  const float D = p->camera.anchor_distance;
  const floatN offx = sx * u.x + sy * v.x, offy = sx * u.y + sy * v.y, offz = sx * u.z + sy * v.z;
  floatN ox, oy, oz, dx, dy, dz, t_a;
  if (VC_IS_PERSPECTIVE(p)) {
    ox = anchor.x + D * offx, oy = anchor.y + D * offy, oz = anchor.z + D * offz;
    /* vol_unit_length in vector lanes (its arithmetic, so the packets' rays are
     * vol_camera_ray's to the bit), and lane by lane where a lane's squared length is out of
     * its range */
    const floatN ex = offx - w.x, ey = offy - w.y, ez = offz - w.z;
    const floatN xx = ex * ex;
    const floatN yy = ey * ey;
    const floatN zz = ez * ez;
    const floatN xy = xx + yy;
    const floatN l2 = xy + zz;
    const floatN len = sqrt(l2), inv = 1.0f / len;
    dx = ex * inv, dy = ey * inv, dz = ez * inv, t_a = D * len;
    const intN odd = ~((l2 >= FLT_MIN) & (l2 < INFINITY));
    if (vc_anyN(odd)) {
      float qx[VC_LANES], qy[VC_LANES], qz[VC_LANES], ta[VC_LANES], ux[VC_LANES], uy[VC_LANES], uz[VC_LANES];
      vstoreN(ex, 0, qx), vstoreN(ey, 0, qy), vstoreN(ez, 0, qz);
      vstoreN(dx, 0, ux), vstoreN(dy, 0, uy), vstoreN(dz, 0, uz), vstoreN(t_a, 0, ta);
      for (int l = 0; l < VC_LANES; ++l) {
        float n_len;
        const float3 n = vol_unit_length((float3)(qx[l], qy[l], qz[l]), &n_len);
        ux[l] = n.x, uy[l] = n.y, uz[l] = n.z, ta[l] = D * n_len;
      }
      dx = vloadN(0, ux), dy = vloadN(0, uy), dz = vloadN(0, uz), t_a = vloadN(0, ta);
    }
  } else {
    ox = anchor.x + offx, oy = anchor.y + offy, oz = anchor.z + offz;
    dx = (floatN)(-w.x), dy = (floatN)(-w.y), dz = (floatN)(-w.z);
    t_a = (floatN)(D);
  }
  /* The chord, the voxel-space ray and the sample fraction */
  floatN t_in, t_out;
  vol_intersect_boxN(ox, oy, oz, dx, dy, dz, g->box_lo, g->box_hi, -t_a, &t_in, &t_out);
  if (VC_HAS_HOST_DEPTH(p)) {
    /* The host's surface ends each lane's ray (model 10), as in vc_raycast */
    float h[VC_LANES];
    for (int l = 0; l < VC_LANES; ++l)
      h[l] = host_depth[(size_t)py * (size_t)p->camera.width + (size_t)min(tile_x0 + tx0 + l, p->camera.width - 1)];
    const floatN t_host = vloadN(0, h) - t_a;
    t_out = select(t_out, t_host, t_host < t_out);
  }
  if (VC_HAS_CLIP(p)) vol_packet_clip(p, ox, oy, oz, dx, dy, dz, &t_in, &t_out, pk);  /* pieces: read only then */
  const intN live = (tx0 + lane < tile_w) & (t_out > t_in);
  const floatN q0x = (ox - g->grid_origin.x) * g->inv_spacing.x, q0y = (oy - g->grid_origin.y) * g->inv_spacing.y,
               q0z = (oz - g->grid_origin.z) * g->inv_spacing.z;
  const floatN dqx = dx * g->inv_spacing.x, dqy = dy * g->inv_spacing.y, dqz = dz * g->inv_spacing.z;
  floatN j;
  if (VC_QUADRATURE_OF(p) == VC_QUADRATURE_JITTERED) {
    /* vol_jitter */
    uintN x = (convert_uintN(px) + (uint)p->camera.width * (uint)py) ^ (p->march.seed * 0x9E3779B9u);
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    j = convert_floatN(x >> 8) * (1.0f / 16777216.0f);
  } else {
    j = (floatN)(VC_QUADRATURE_OF(p) == VC_QUADRATURE_MIDPOINT ? 0.5f : 0.0f);
  }
  /* vol_skip_box: the full steps [k_begin, k_end) of `full`, and whether the last segment counts */
  const intN segments = select((intN)(0), convert_intN(ceil((t_out - t_in) / step)), live);
  const intN full = max(segments - 1, 0);
  intN k_begin = (intN)(0), k_end = full, take_last = live & (segments > 0);
  if (VC_HAS_SKIP(p)) {
    floatN c0, c1;
    vol_intersect_boxN(q0x, q0y, q0z, dqx, dqy, dqz, vload3(0, p->skip.lo), vload3(0, p->skip.hi), t_in, &c0, &c1);
    const intN hit = c1 > c0;
    const float inv_step = 1.0f / step;
    const floatN first = floor((c0 - t_in) * inv_step - j), last = floor((c1 - t_in) * inv_step - j) + 1.0f;
    k_begin = select((intN)(0), min(convert_intN_sat(first), full), hit & (first > 0.0f));
    k_end = select((intN)(0), min(convert_intN_sat(last) + 1, full), hit & (last > 0.0f));
    const floatN t_last = t_in + convert_floatN(full) * step;
    const floatN rest = t_out - t_last, t_mid_last = t_last + j * select(rest, (floatN)(step), step < rest);
    take_last &= hit & (t_mid_last >= c0) & (t_mid_last <= c1);
  }
  k_end = select((intN)(0), k_end, live);
  vstoreN(ox, 0, pk->ox), vstoreN(oy, 0, pk->oy), vstoreN(oz, 0, pk->oz);
  vstoreN(dx, 0, pk->dx), vstoreN(dy, 0, pk->dy), vstoreN(dz, 0, pk->dz);
  vstoreN(q0x, 0, pk->q0x), vstoreN(q0y, 0, pk->q0y), vstoreN(q0z, 0, pk->q0z);
  vstoreN(dqx, 0, pk->dqx), vstoreN(dqy, 0, pk->dqy), vstoreN(dqz, 0, pk->dqz);
  vstoreN(t_a, 0, pk->ta), vstoreN(t_in, 0, pk->tin), vstoreN(t_out, 0, pk->tout), vstoreN(j, 0, pk->js);
  vstoreN(k_begin, 0, pk->kb), vstoreN(k_end, 0, pk->ke), vstoreN(live, 0, pk->live), vstoreN(take_last, 0, pk->last);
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
static void vol_packet_skip(const vc_grid* g, const vc_packet* pk, intN k_end, float skip_margin, intN* k, intN* kc,
                            intN* kl, intN* active) {
  const float step = g->p->march.step;
  const floatN vq0x = vloadN(0, pk->q0x), vq0y = vloadN(0, pk->q0y), vq0z = vloadN(0, pk->q0z);
  const floatN vdqx = vloadN(0, pk->dqx), vdqy = vloadN(0, pk->dqy), vdqz = vloadN(0, pk->dqz);
  const floatN vtin = vloadN(0, pk->tin), vj = vloadN(0, pk->js);
  intN need = *active & (*k >= *kc);
  if (!vc_anyN(need)) return;
  /* The pending leaps of the lanes arriving at their block */
  const intN leap = need & (*kl >= 0);
  if (vc_anyN(leap)) {
    *k = select(*k, min(*kl, k_end - 1) + 1, leap);
    *kl = select(*kl, (intN)(-1), leap);
    *active = *active & (*k < k_end);
    need = need & *active;
    if (!vc_anyN(need)) return;
  }
  /* Each lane's octant of directions (vol_block_span) */
  const uintN octant_base = (as_uintN(vdqx < 0.0f) & 1u) | (as_uintN(vdqy < 0.0f) & 2u) | (as_uintN(vdqz < 0.0f) & 4u);
  const uintN base = octant_base * (uint)g->p->skip.octant_blocks;
  while (vc_anyN(need)) {
    const intN ahead = *active & ~need & (*kc < k_end) & (*kl < 0);
    const intN kt = select(*kc, *k, need);
    const floatN tm = vtin + (convert_floatN(kt) + vj) * step;
    intN empty;
    const intN last = vol_block_spanN(g, vq0x, vq0y, vq0z, vdqx, vdqy, vdqz, vq0x + tm * vdqx, vq0y + tm * vdqy,
                                      vq0z + tm * vdqz, vtin, vj, kt, skip_margin, base, &empty);
    const intN jump = need & empty;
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
static void vol_packet_shade(const vc_grid* g, const vc_packet* pk, intN take, floatN t_mid, floatN qx, floatN qy,
                             floatN qz, intN rows, floatN a, floatN* r, floatN* gg, floatN* b) {
  vc_params p = g->p;
  /* (pre-classified, or classified from the control points themselves: vol_pre_stepN, vol_points_stepN) */
  const int pre = VC_PRECLASSIFIED_OF(p) != VC_PRECLASSIFIED_OFF, labels = VC_IS_LABELS(p) != 0;
  const int straight = pre | ((labels == 0) & (VC_IS_TABLE(p) == 0));  /* (0 or 1, bitwise: specialised, constants) */
  if (!VC_HAS_SHADOWS(p) && VC_HAS_GRADIENTS(p)) {  /* in vector lanes */
    floatN sr, sg, sb;
    if (straight) {
      sr = *r, sg = *gg, sb = *b;
    } else if (VC_IS_LABELS(p)) {
      floatN unused;
      vol_rowsN(g->tf_colors, rows, &sr, &sg, &sb, &unused);
    } else {
      const floatN inv_a = select((floatN)(0.0f), 1.0f / a, take);
      sr = *r * inv_a, sg = *gg * inv_a, sb = *b * inv_a;
    }
    const floatN ddx = vloadN(0, pk->dx), ddy = vloadN(0, pk->dy), ddz = vloadN(0, pk->dz);
    vol_shadeN(g, take, qx, qy, qz, vloadN(0, pk->ox) + t_mid * ddx, vloadN(0, pk->oy) + t_mid * ddy,
               vloadN(0, pk->oz) + t_mid * ddz, -ddx, -ddy, -ddz, &sr, &sg, &sb);
    *r = sr * a, *gg = sg * a, *b = sb * a;
    return;
  }
  float tm[VC_LANES], pr[VC_LANES], pg[VC_LANES], pb[VC_LANES], pa[VC_LANES], qxs[VC_LANES], qys[VC_LANES],
      qzs[VC_LANES];
  int tk[VC_LANES], rw[VC_LANES];
  vstoreN(t_mid, 0, tm), vstoreN(*r, 0, pr), vstoreN(*gg, 0, pg), vstoreN(*b, 0, pb), vstoreN(a, 0, pa);
  vstoreN(qx, 0, qxs), vstoreN(qy, 0, qys), vstoreN(qz, 0, qzs), vstoreN(take, 0, tk), vstoreN(rows, 0, rw);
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
  *r = vloadN(0, pr), *gg = vloadN(0, pg), *b = vloadN(0, pb);
}

__kernel void vc_raycast_packets(VC_KERNEL_PARAMS) {
  const int tx0 = (int)get_global_id(0) * VC_LANES, ty = (int)get_global_id(1);
  if (tx0 >= tile_w || ty >= tile_h) return;
  const int py = tile_y0 + ty;
  const vc_grid g = vol_make_grid(VC_GRID_ARGS);
  const float step = p->march.step, t_stop = vol_stop_transmittance(p->march.early_termination);
  vc_packet pk;
  vol_packet_rays(&g, tile_x0, tx0, tile_w, py, host_depth, &pk);
  const floatN vq0x = vloadN(0, pk.q0x), vq0y = vloadN(0, pk.q0y), vq0z = vloadN(0, pk.q0z);
  const floatN vdqx = vloadN(0, pk.dqx), vdqy = vloadN(0, pk.dqy), vdqz = vloadN(0, pk.dqz);
  const floatN vtin = vloadN(0, pk.tin), vj = vloadN(0, pk.js);
  const intN k_end = vloadN(0, pk.ke);
  intN k = vloadN(0, pk.kb);
  intN active = (k < k_end) & (vloadN(0, pk.live) != 0);
  intN kc = (intN)(0), kl = (intN)(-1);  /* skipping along the ray: each lane's next block test, its pending leap */
  const float skip_margin = vol_skip_margin(&g);
  /* Control points classified here (pre-classified, or without the table): the values that
   * need no classifying */
  const int pre = VC_PRECLASSIFIED_OF(p) != VC_PRECLASSIFIED_OFF, labels = VC_IS_LABELS(p) != 0;
  const int points = (labels == 0) & (pre | (VC_IS_TABLE(p) == 0));  /* (0 or 1, bitwise: specialised, constants) */
  const float4 clear = points ? vol_points_clear_ends(&g) : (float4)(NAN);
  vc_pre_memo memo = {(floatN)(NAN), (floatN)(0.0f), (floatN)(0.0f), (floatN)(0.0f), (floatN)(0.0f)};
  floatN Cr = (floatN)(0.0f), Cg = (floatN)(0.0f), Cb = (floatN)(0.0f), T = (floatN)(1.0f), E = (floatN)(0.0f);
  floatN depth = (floatN)(INFINITY);
  intN samples = (intN)(0), stopped = (intN)(0);

  /* The full steps, all lanes at once; a lane leaves at its end or its early termination */
  while (vc_anyN(active)) {
    if (VC_SKIP_IN_RAY(p)) {
      vol_packet_skip(&g, &pk, k_end, skip_margin, &k, &kc, &kl, &active);
      if (!vc_anyN(active)) break;
    }
    const floatN t_mid = vtin + (convert_floatN(k) + vj) * step;
    const floatN qx = vq0x + t_mid * vdqx, qy = vq0y + t_mid * vdqy, qz = vq0z + t_mid * vdqz;
    floatN r, gg, b, a;
    intN rows = (intN)(0);
    if (pre) vol_pre_stepN(&g, active, qx, qy, qz, clear, &memo, &r, &gg, &b, &a);
    else if (points) vol_points_stepN(&g, active, qx, qy, qz, clear, &r, &gg, &b, &a);
    else vol_full_stepN(&g, active, qx, qy, qz, &r, &gg, &b, &a, &rows);
    samples -= active;  /* active lanes are -1 */
    const intN take = active & (a > 0.0f);
    if (VC_HAS_SHADING(p) && vc_anyN(take)) vol_packet_shade(&g, &pk, take, t_mid, qx, qy, qz, rows, a, &r, &gg, &b);
    /* vol_composite (product), then the depth and early termination */
    Cr = select(Cr, Cr + T * r, take);
    Cg = select(Cg, Cg + T * gg, take);
    Cb = select(Cb, Cb + T * b, take);
    {  /* vol_transmit in lanes */
      const floatN y = T * a + E, t = T - y;
      E = select(E, (t - T) + y, take);
      T = select(T, t, take);
    }
    depth = select(depth, t_mid, take & isinf(depth) & (T <= 0.5f));
    const intN stop = take & (T <= t_stop);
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
  vstoreN(Cr, 0, cr), vstoreN(Cg, 0, cg), vstoreN(Cb, 0, cb), vstoreN(T, 0, ts), vstoreN(E, 0, es), vstoreN(depth, 0, ds);
  vstoreN(select(k_end, (intN)(-1), stopped), 0, ks), vstoreN(samples, 0, ns);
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
