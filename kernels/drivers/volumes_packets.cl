/* kernels/drivers/volumes_packets.cl (kernels/raycast.cl includes it, in order, under
 * -DVC_VOLUMES=1 -DVC_PACKETS=1; embedded at build time). Driver: several volumes along VC_LANES rays
 * per work-item (vc_raycast_volumes_packets, model 14), the composite march of
 * drivers/volumes_modes.cl's vol_volumes_composite in vector lanes (shared/lanes.h).
 *
 * Each lane is its own ray with its own cuts (vol_volumes_cut, per lane): it walks its
 * intervals (those some volume covers) and their segments of `step` from each interval's start,
 * as the one-ray march does; the lanes step together, each at its own segment. A step samples
 * every volume in the lanes whose interval it covers: the block flags, the samples (trilinear or
 * nearest from the buffer, a label map nearest) and the classification (control points or label
 * rows) in vector lanes, and what has no vector form here (2D boxes, by label, cubic filters,
 * shading) lane by lane with the one-ray kernel's stage code; the volumes mix by extinction and
 * the segment composites in lanes. A lane in transparent blocks of every volume jumps as the
 * one-ray march jumps (vol_volumes_jump), lane by lane. The same samples as the one-ray kernel,
 * the same arithmetic but for the vector log1p / expm1 (within 1 ulp). */

/* One lane's walk over its cuts: the next cut to look at, its interval [c0, c1], the volumes
 * over it, its segments of `step` and the first and the end of those it takes
 * (vol_volumes_span); 0 when no interval is left */
static int vol_lane_interval(const vc_grid* g, const vc_volume_cuts* c, float3 o, float3 d, float j, int* next,
                             float* c0, float* c1, int* set, int* n, int* first, int* end) {
  for (int k = *next; k + 1 < c->n_cuts; ++k) {
    const float a = c->cuts[k], b = c->cuts[k + 1];
    if (!(b > a)) continue;
    const int s = vol_volumes_over(c, g->volume_count, a, b);
    if (!s) continue;
    const uint segments = (uint)ceil((b - a) / g->p->march.step);
    uint f, e;
    vol_volumes_span(g, s, o, d, a, b, j, segments, &f, &e);
    if (f >= e) continue;
    *next = k + 1;
    *c0 = a, *c1 = b, *set = s, *n = (int)segments, *first = (int)f, *end = (int)e;
    return 1;
  }
  *next = c->n_cuts;
  return 0;
}

/* Whether volume v's view samples and classifies in vector lanes: a label map (nearest, its
 * rows), or control points sampled trilinear or nearest from the buffer */
static int vol_volume_in_lanes(const vc_grid* g, int v) {
#if defined(VC_IMAGE) && VC_IMAGE
  return 0;  /* (the image sampler is read lane by lane: the host does not pick packets for it) */
#else
  const int kind = g->volume_ints[VC_VOLUME_INTS * v + 8];
  return (kind == VC_TRANSFER_LABELS) | ((kind == VC_TRANSFER_POINTS) & (VC_IS_CUBIC(g->p) == 0));
#endif
}

/* Volume v's straight colour and opacity at the voxel coordinates q of its view in the lanes
 * of `lanes`: in vector lanes (vol_volume_in_lanes) or lane by lane (vol_volume_classified);
 * shaded (model 14) lane by lane where the opacity is not 0 */
static void vol_volume_lanes(const vc_grid* g VC_IMG_PARAM, const vc_grid* view, int v, intN lanes, floatN qx, floatN qy,
                             floatN qz, const float* px, const float* py, const float* pz, const float* V, floatN* r,
                             floatN* gg, floatN* b, floatN* a) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  if (vol_volume_in_lanes(g, v)) {
    if (vi[8] == VC_TRANSFER_LABELS) {
      const floatN x = vol_sample_nearestN(view, qx, qy, qz);
      vol_rowsN(view->tf_colors, clamp(convert_intN(x) - view->label_min, 0, view->label_max), r, gg, b, a);
    } else {
      const floatN x = VC_IS_TRILINEAR(g->p) ? vol_sample_trilinearN(view, qx, qy, qz) : vol_sample_nearestN(view, qx, qy, qz);
      vol_classify_points_inN(view->tf_values, view->tf_colors, vi[6], x, r, gg, b, a);
    }
    if (!VC_HAS_SHADING(g->p)) return;
  }
  const int in_lanes = vol_volume_in_lanes(g, v);
  float cr[VC_LANES], cg[VC_LANES], cb[VC_LANES], ca[VC_LANES], xs[VC_LANES], ys[VC_LANES], zs[VC_LANES];
  int on[VC_LANES];
  vstoreN(*r, 0, cr), vstoreN(*gg, 0, cg), vstoreN(*b, 0, cb), vstoreN(*a, 0, ca);
  vstoreN(qx, 0, xs), vstoreN(qy, 0, ys), vstoreN(qz, 0, zs), vstoreN(lanes, 0, on);
  for (int l = 0; l < VC_LANES; ++l) {
    if (!on[l]) continue;
    const float3 q = (float3)(xs[l], ys[l], zs[l]);
    float4 rgba = in_lanes ? (float4)(cr[l], cg[l], cb[l], ca[l]) : vol_volume_classified(g VC_IMG, view, v, q);
    if (VC_HAS_SHADING(g->p) && rgba.w > 0.0f)
      rgba.xyz = vol_volume_shaded(g VC_IMG, view, v, rgba.xyz, q, (float3)(px[l], py[l], pz[l]),
                                   (float3)(V[l], V[VC_LANES + l], V[2 * VC_LANES + l]));
    cr[l] = rgba.x, cg[l] = rgba.y, cb[l] = rgba.z, ca[l] = rgba.w;
  }
  *r = vloadN(0, cr), *gg = vloadN(0, cg), *b = vloadN(0, cb), *a = vloadN(0, ca);
}

/* vol_volumes_segment in lanes: each lane's segment of length d at (px, py, pz) over the
 * volumes of its set, premultiplied; *empty the lanes where every one of those volumes' block
 * is transparent (model 6) */
static void vol_volumes_segmentN(const vc_grid* g VC_IMG_PARAM, const vc_grid* views, intN lanes, intN set, floatN px,
                                 floatN py, floatN pz, const float* V, floatN d, floatN* r, floatN* gg, floatN* b,
                                 floatN* a, intN* empty) {
  floatN extinction = (floatN)(0.0f), cr = (floatN)(0.0f), cg = (floatN)(0.0f), cb = (floatN)(0.0f);
  floatN opaque = (floatN)(0.0f), orr = (floatN)(0.0f), og = (floatN)(0.0f), ob = (floatN)(0.0f);
  float xs[VC_LANES], ys[VC_LANES], zs[VC_LANES];
  vstoreN(px, 0, xs), vstoreN(py, 0, ys), vstoreN(pz, 0, zs);
  *empty = lanes;
  for (int v = 0; v < g->volume_count; ++v) {
    intN on = lanes & (((set >> v) & 1) != 0);
    if (!vc_anyN(on)) continue;
    const vc_grid* view = views + v;
    __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
    const floatN qx = (px - view->grid_origin.x) * view->inv_spacing.x, qy = (py - view->grid_origin.y) * view->inv_spacing.y,
                 qz = (pz - view->grid_origin.z) * view->inv_spacing.z;
    /* The lanes' blocks (vol_volume_empty) */
    const intN bx = convert_intN(vc_clampN(qx, view->q_max.x)) >> 3, by = convert_intN(vc_clampN(qy, view->q_max.y)) >> 3,
               bz = convert_intN(vc_clampN(qz, view->q_max.z)) >> 3;
    const int nbx = (vi[0] + 7) >> 3, nby = (vi[1] + 7) >> 3;
    const uintN i = as_uintN(vi[7] + bx + nbx * (by + nby * bz));
    __global const uchar* f = g->volume_empty;
    const intN clear = VC_EACH_LANE(intN, VC_AT, f, i) != 0;
    on &= ~clear;
    *empty &= ~on;
    if (!vc_anyN(on)) continue;
    floatN sr = (floatN)(0.0f), sg = (floatN)(0.0f), sb = (floatN)(0.0f), sa = (floatN)(0.0f);
    vol_volume_lanes(g VC_IMG, view, v, on, qx, qy, qz, xs, ys, zs, V, &sr, &sg, &sb, &sa);
    sa = select((floatN)(0.0f), sa, on);
    const intN full = sa >= 1.0f, part = (sa > 0.0f) & ~full;
    opaque += select((floatN)(0.0f), (floatN)(1.0f), full);
    orr += select((floatN)(0.0f), sr, full), og += select((floatN)(0.0f), sg, full), ob += select((floatN)(0.0f), sb, full);
    const floatN w = select((floatN)(0.0f), -vc_log1p_negN(-sa) * view->inv_unit, part);
    extinction += w;
    cr += w * sr, cg += w * sg, cb += w * sb;
  }
  const intN some = extinction > 0.0f, full = opaque > 0.0f;
  const floatN alpha = select((floatN)(0.0f), -vc_expm1_negN(-extinction * d), some);
  const floatN e = select((floatN)(1.0f), extinction, some), n = select((floatN)(1.0f), opaque, full);
  *r = select(cr / e * alpha, orr / n, full);
  *gg = select(cg / e * alpha, og / n, full);
  *b = select(cb / e * alpha, ob / n, full);
  *a = select(alpha, (floatN)(1.0f), full);
}

/* The lanes of `m` (0 or -1) whose walk moves to its next interval: each lane's c0, c1, set,
 * n, its first segment s and its end from its cuts; a lane with none left leaves `active` */
static void vol_lanes_next(const vc_grid* g, const vc_volume_cuts* cuts, const float* o, const float* dir, const float* js,
                           int* next, intN m, floatN* c0, floatN* c1, intN* set, intN* n, intN* s, intN* end, intN* active) {
  float a[VC_LANES], b[VC_LANES];
  int on[VC_LANES], st[VC_LANES], ns[VC_LANES], ss[VC_LANES], es[VC_LANES], live[VC_LANES];
  vstoreN(*c0, 0, a), vstoreN(*c1, 0, b), vstoreN(m, 0, on), vstoreN(*set, 0, st), vstoreN(*n, 0, ns);
  vstoreN(*s, 0, ss), vstoreN(*end, 0, es), vstoreN(*active, 0, live);
  for (int l = 0; l < VC_LANES; ++l) {
    if (!on[l]) continue;
    const float3 ol = (float3)(o[l], o[VC_LANES + l], o[2 * VC_LANES + l]);
    const float3 dl = (float3)(dir[l], dir[VC_LANES + l], dir[2 * VC_LANES + l]);
    live[l] = vol_lane_interval(g, cuts + l, ol, dl, js[l], next + l, a + l, b + l, st + l, ns + l, ss + l, es + l) ? -1 : 0;
  }
  *c0 = vloadN(0, a), *c1 = vloadN(0, b), *set = vloadN(0, st), *n = vloadN(0, ns), *s = vloadN(0, ss);
  *end = vloadN(0, es), *active = vloadN(0, live);
}

/* The lanes of `m` in transparent blocks of every volume of their set (models 6 and 14): each
 * moves to the last full segment whose sample lies before those blocks' end, as
 * vol_volumes_composite jumps: vol_volumes_clear_until and vol_volumes_jump in vector lanes,
 * with their arithmetic */
static intN vol_lanes_jump(const vc_grid* g, const vc_grid* views, intN m, intN s, intN set, intN n, floatN c0, floatN j,
                           floatN t, floatN ox, floatN oy, floatN oz, floatN dx, floatN dy, floatN dz) {
  floatN t_clear = (floatN)(INFINITY);
  for (int v = 0; v < g->volume_count; ++v) {
    const intN on = m & (((set >> v) & 1) != 0);
    if (!vc_anyN(on)) continue;
    const vc_grid* view = views + v;
    __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
    const float3 o0 = view->grid_origin, inv = view->inv_spacing;
    const floatN qx = (ox + t * dx - o0.x) * inv.x, qy = (oy + t * dy - o0.y) * inv.y, qz = (oz + t * dz - o0.z) * inv.z;
    const floatN dqx = dx * inv.x, dqy = dy * inv.y, dqz = dz * inv.z;
    floatN exit = (floatN)(INFINITY), fastest = (floatN)(0.0f);
#define VC_AXIS(q, dq, qmax, n)                                                                                  \
  {                                                                                                              \
    const intN b = convert_intN(vc_clampN(q, qmax)) >> 3;                                                        \
    const floatN lo = select(convert_floatN(b << 3), (floatN)(-INFINITY), b == 0);                               \
    const floatN hi = select(convert_floatN((b + 1) << 3), (floatN)(INFINITY), b == (((n) - 1) >> 3));            \
    fastest = fmax(fastest, fabs(dq));                                                                           \
    exit = select(exit, fmin(exit, (hi - q) / dq), dq > 0.0f);                                                   \
    exit = select(exit, fmin(exit, (lo - q) / dq), dq < 0.0f);                                                   \
  }
    VC_AXIS(qx, dqx, view->q_max.x, vi[0]) VC_AXIS(qy, dqy, view->q_max.y, vi[1]) VC_AXIS(qz, dqz, view->q_max.z, vi[2])
#undef VC_AXIS
    /* (1e-3 voxels and the rounding of far coordinates, in t) */
    const floatN margin = (1e-3f + 1e-6f * fmax(fabs(qx), fmax(fabs(qy), fabs(qz)))) / fmax(fastest, (floatN)(1e-30f));
    t_clear = select(t_clear, fmin(t_clear, t + exit - margin), on);
  }
  const floatN k = floor((t_clear - c0) / g->p->march.step - j);
  const intN last = convert_intN(fmin(k, convert_floatN(n - 2)));
  return select(s, last, m & (t_clear > c0) & (k >= 0.0f) & (last > s));
}

/* VC_LANES pixels of a row of the tile, their rays over every volume (model 14) composited in
 * vector lanes; the projections and the isosurface are vc_raycast_volumes' */
__kernel void vc_raycast_volumes_packets(VC_VOLUMES_KERNEL_PARAMS) {
  const int tx0 = (int)get_global_id(0) * VC_LANES, ty = (int)get_global_id(1);
  if (tx0 >= tile_w || ty >= tile_h) return;
  const int py = tile_y0 + ty;
  const vc_grid g = vol_volumes_grid(VC_VOLUMES_GRID_ARGS);
  vc_grid views[VC_MAX_VOLUMES];
  for (int v = 0; v < volume_count; ++v) views[v] = vol_volume_view(&g, v);
  /* Each lane's ray, its cuts and its first interval */
  vc_volume_cuts cuts[VC_LANES];
  float o[3 * VC_LANES], dir[3 * VC_LANES], V[3 * VC_LANES], ta[VC_LANES], js[VC_LANES];
  int next[VC_LANES];
  for (int l = 0; l < VC_LANES; ++l) {
    const int px = tile_x0 + min(tx0 + l, tile_w - 1);
    float3 origin, d;
    vol_camera_ray(p, px, py, &origin, &d, ta + l);
    const float t_host =
        VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - ta[l] : INFINITY;
    vol_volumes_cut(&g, origin, d, -ta[l], t_host, cuts + l);
    if (tx0 + l >= tile_w) cuts[l].n_cuts = 0;
    o[l] = origin.x, o[VC_LANES + l] = origin.y, o[2 * VC_LANES + l] = origin.z;
    dir[l] = d.x, dir[VC_LANES + l] = d.y, dir[2 * VC_LANES + l] = d.z;
    V[l] = -d.x, V[VC_LANES + l] = -d.y, V[2 * VC_LANES + l] = -d.z;
    js[l] = vol_sample_fraction(p, px, py);
    next[l] = 0;
  }
  const floatN ox = vloadN(0, o), oy = vloadN(1, o), oz = vloadN(2, o);
  const floatN dx = vloadN(0, dir), dy = vloadN(1, dir), dz = vloadN(2, dir), j = vloadN(0, js);
  const float step = p->march.step, stop = vol_stop_transmittance(p->march.early_termination);
  floatN c0 = (floatN)(0.0f), c1 = (floatN)(0.0f);
  intN set = (intN)(0), n = (intN)(0), s = (intN)(0), end = (intN)(0), active = (intN)(0);
  vol_lanes_next(&g, cuts, o, dir, js, next, (intN)(-1), &c0, &c1, &set, &n, &s, &end, &active);
  floatN Cr = (floatN)(0.0f), Cg = (floatN)(0.0f), Cb = (floatN)(0.0f), T = (floatN)(1.0f), E = (floatN)(0.0f);
  floatN depth = (floatN)(INFINITY);
  intN samples = (intN)(0);
  while (vc_anyN(active)) {
    /* Each lane's segment s of its interval, sampled at t_k + j d (model 4) */
    const floatN t_k = c0 + convert_floatN(s) * step, d = fmin((floatN)(step), c1 - t_k);
    const intN on = active & (d > 0.0f);
    const floatN t_sample = t_k + j * d;
    floatN r, gg, b, a;
    intN empty;
    vol_volumes_segmentN(&g VC_IMG, views, on, set, ox + t_sample * dx, oy + t_sample * dy, oz + t_sample * dz, V, d, &r,
                         &gg, &b, &a, &empty);
    /* vol_composite (product, compensated: vol_transmit in lanes) */
    Cr = select(Cr, Cr + T * r, on), Cg = select(Cg, Cg + T * gg, on), Cb = select(Cb, Cb + T * b, on);
    {
      const floatN y = T * a + E, t = T - y;
      E = select(E, (t - T) + y, on);
      T = select(T, t, on);
    }
    samples -= on;
    depth = select(depth, t_sample, on & isinf(depth) & (1.0f - T >= 0.5f));
    const intN stopped = on & (T <= stop);
    active &= ~stopped;
    const intN jump = on & empty & ~stopped & (s + 1 < n);
    if (p->skip.volumes_jump && vc_anyN(jump)) s = vol_lanes_jump(&g, views, jump, s, set, n, c0, j, t_sample, ox, oy, oz, dx, dy, dz);
    s += 1;
    const intN done = active & (s >= end);
    if (vc_anyN(done)) vol_lanes_next(&g, cuts, o, dir, js, next, done, &c0, &c1, &set, &n, &s, &end, &active);
  }
  float cr[VC_LANES], cg[VC_LANES], cb[VC_LANES], ts[VC_LANES], es[VC_LANES], ds[VC_LANES];
  int ns[VC_LANES];
  vstoreN(Cr, 0, cr), vstoreN(Cg, 0, cg), vstoreN(Cb, 0, cb), vstoreN(T, 0, ts), vstoreN(E, 0, es);
  vstoreN(depth, 0, ds), vstoreN(samples, 0, ns);
  for (int l = 0; l < VC_LANES && tx0 + l < tile_w; ++l) {
    vc_march m = vol_march_start();
    m.C = (float3)(cr[l], cg[l], cb[l]);
    m.T = ts[l];
    m.compensation = es[l];
    m.depth = ds[l];
    m.samples = (uint)ns[l];
    vol_write_pixel(&g, tile_x0 + tx0 + l, py, &m, ta[l], image, depth_image, sample_counts, host_depth, host_rgba);
  }
}
