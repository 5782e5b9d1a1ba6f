/* kernels/drivers/volumes_packets.cl (kernels/raycast.cl includes it, in order, under
 * -DVC_VOLUMES=1 -DVC_PACKETS=1; embedded at build time). Driver: several volumes along 8 rays
 * per work-item (vc_raycast_volumes_packets, model 14), the composite march of
 * drivers/volumes_modes.cl's vol_volumes_composite in float8 lanes.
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
static void vol_volume_lanes(const vc_grid* g VC_IMG_PARAM, const vc_grid* view, int v, int8 lanes, float8 qx, float8 qy,
                             float8 qz, const float* px, const float* py, const float* pz, const float* V, float8* r,
                             float8* gg, float8* b, float8* a) {
  __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
  if (vol_volume_in_lanes(g, v)) {
    if (vi[8] == VC_TRANSFER_LABELS) {
      const float8 x = vol_sample_nearest8(view, qx, qy, qz);
      vol_rows8(view->tf_colors, clamp(convert_int8(x) - view->label_min, 0, view->label_max), r, gg, b, a);
    } else {
      const float8 x = VC_IS_TRILINEAR(g->p) ? vol_sample_trilinear8(view, qx, qy, qz) : vol_sample_nearest8(view, qx, qy, qz);
      vol_classify_points_in8(view->tf_values, view->tf_colors, vi[6], x, r, gg, b, a);
    }
    if (!VC_HAS_SHADING(g->p)) return;
  }
  const int in_lanes = vol_volume_in_lanes(g, v);
  float cr[VC_LANES], cg[VC_LANES], cb[VC_LANES], ca[VC_LANES], xs[VC_LANES], ys[VC_LANES], zs[VC_LANES];
  int on[VC_LANES];
  vstore8(*r, 0, cr), vstore8(*gg, 0, cg), vstore8(*b, 0, cb), vstore8(*a, 0, ca);
  vstore8(qx, 0, xs), vstore8(qy, 0, ys), vstore8(qz, 0, zs), vstore8(lanes, 0, on);
  for (int l = 0; l < VC_LANES; ++l) {
    if (!on[l]) continue;
    const float3 q = (float3)(xs[l], ys[l], zs[l]);
    float4 rgba = in_lanes ? (float4)(cr[l], cg[l], cb[l], ca[l]) : vol_volume_classified(g VC_IMG, view, v, q);
    if (VC_HAS_SHADING(g->p) && rgba.w > 0.0f)
      rgba.xyz = vol_volume_shaded(g VC_IMG, view, v, rgba.xyz, q, (float3)(px[l], py[l], pz[l]),
                                   (float3)(V[l], V[VC_LANES + l], V[2 * VC_LANES + l]));
    cr[l] = rgba.x, cg[l] = rgba.y, cb[l] = rgba.z, ca[l] = rgba.w;
  }
  *r = vload8(0, cr), *gg = vload8(0, cg), *b = vload8(0, cb), *a = vload8(0, ca);
}

/* vol_volumes_segment for 8 lanes: each lane's segment of length d at (px, py, pz) over the
 * volumes of its set, premultiplied; *empty the lanes where every one of those volumes' block
 * is transparent (model 6) */
static void vol_volumes_segment8(const vc_grid* g VC_IMG_PARAM, const vc_grid* views, int8 lanes, int8 set, float8 px,
                                 float8 py, float8 pz, const float* V, float8 d, float8* r, float8* gg, float8* b,
                                 float8* a, int8* empty) {
  float8 extinction = (float8)(0.0f), cr = (float8)(0.0f), cg = (float8)(0.0f), cb = (float8)(0.0f);
  float8 opaque = (float8)(0.0f), orr = (float8)(0.0f), og = (float8)(0.0f), ob = (float8)(0.0f);
  float xs[VC_LANES], ys[VC_LANES], zs[VC_LANES];
  vstore8(px, 0, xs), vstore8(py, 0, ys), vstore8(pz, 0, zs);
  *empty = lanes;
  for (int v = 0; v < g->volume_count; ++v) {
    int8 on = lanes & (((set >> v) & 1) != 0);
    if (!vc_any8(on)) continue;
    const vc_grid* view = views + v;
    __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
    const float8 qx = (px - view->grid_origin.x) * view->inv_spacing.x, qy = (py - view->grid_origin.y) * view->inv_spacing.y,
                 qz = (pz - view->grid_origin.z) * view->inv_spacing.z;
    /* The lanes' blocks (vol_volume_empty) */
    const int8 bx = convert_int8(vc_clamp8(qx, view->q_max.x)) >> 3, by = convert_int8(vc_clamp8(qy, view->q_max.y)) >> 3,
               bz = convert_int8(vc_clamp8(qz, view->q_max.z)) >> 3;
    const int nbx = (vi[0] + 7) >> 3, nby = (vi[1] + 7) >> 3;
    const uint8 i = as_uint8(vi[7] + bx + nbx * (by + nby * bz));
    __global const uchar* f = g->volume_empty;
    const int8 clear = (int8)(f[i.s0], f[i.s1], f[i.s2], f[i.s3], f[i.s4], f[i.s5], f[i.s6], f[i.s7]) != 0;
    on &= ~clear;
    *empty &= ~on;
    if (!vc_any8(on)) continue;
    float8 sr = (float8)(0.0f), sg = (float8)(0.0f), sb = (float8)(0.0f), sa = (float8)(0.0f);
    vol_volume_lanes(g VC_IMG, view, v, on, qx, qy, qz, xs, ys, zs, V, &sr, &sg, &sb, &sa);
    sa = select((float8)(0.0f), sa, on);
    const int8 full = sa >= 1.0f, part = (sa > 0.0f) & ~full;
    opaque += select((float8)(0.0f), (float8)(1.0f), full);
    orr += select((float8)(0.0f), sr, full), og += select((float8)(0.0f), sg, full), ob += select((float8)(0.0f), sb, full);
    const float8 w = select((float8)(0.0f), -vc_log1p_neg8(-sa) * view->inv_unit, part);
    extinction += w;
    cr += w * sr, cg += w * sg, cb += w * sb;
  }
  const int8 some = extinction > 0.0f, full = opaque > 0.0f;
  const float8 alpha = select((float8)(0.0f), -vc_expm1_neg8(-extinction * d), some);
  const float8 e = select((float8)(1.0f), extinction, some), n = select((float8)(1.0f), opaque, full);
  *r = select(cr / e * alpha, orr / n, full);
  *gg = select(cg / e * alpha, og / n, full);
  *b = select(cb / e * alpha, ob / n, full);
  *a = select(alpha, (float8)(1.0f), full);
}

/* The lanes of `m` (0 or -1) whose walk moves to its next interval: each lane's c0, c1, set,
 * n, its first segment s and its end from its cuts; a lane with none left leaves `active` */
static void vol_lanes_next(const vc_grid* g, const vc_volume_cuts* cuts, const float* o, const float* dir, const float* js,
                           int* next, int8 m, float8* c0, float8* c1, int8* set, int8* n, int8* s, int8* end, int8* active) {
  float a[VC_LANES], b[VC_LANES];
  int on[VC_LANES], st[VC_LANES], ns[VC_LANES], ss[VC_LANES], es[VC_LANES], live[VC_LANES];
  vstore8(*c0, 0, a), vstore8(*c1, 0, b), vstore8(m, 0, on), vstore8(*set, 0, st), vstore8(*n, 0, ns);
  vstore8(*s, 0, ss), vstore8(*end, 0, es), vstore8(*active, 0, live);
  for (int l = 0; l < VC_LANES; ++l) {
    if (!on[l]) continue;
    const float3 ol = (float3)(o[l], o[VC_LANES + l], o[2 * VC_LANES + l]);
    const float3 dl = (float3)(dir[l], dir[VC_LANES + l], dir[2 * VC_LANES + l]);
    live[l] = vol_lane_interval(g, cuts + l, ol, dl, js[l], next + l, a + l, b + l, st + l, ns + l, ss + l, es + l) ? -1 : 0;
  }
  *c0 = vload8(0, a), *c1 = vload8(0, b), *set = vload8(0, st), *n = vload8(0, ns), *s = vload8(0, ss);
  *end = vload8(0, es), *active = vload8(0, live);
}

/* The lanes of `m` in transparent blocks of every volume of their set (models 6 and 14): each
 * moves to the last full segment whose sample lies before those blocks' end, as
 * vol_volumes_composite jumps: vol_volumes_clear_until and vol_volumes_jump in vector lanes,
 * with their arithmetic */
static int8 vol_lanes_jump(const vc_grid* g, const vc_grid* views, int8 m, int8 s, int8 set, int8 n, float8 c0, float8 j,
                           float8 t, float8 ox, float8 oy, float8 oz, float8 dx, float8 dy, float8 dz) {
  float8 t_clear = (float8)(INFINITY);
  for (int v = 0; v < g->volume_count; ++v) {
    const int8 on = m & (((set >> v) & 1) != 0);
    if (!vc_any8(on)) continue;
    const vc_grid* view = views + v;
    __global const int* vi = g->volume_ints + VC_VOLUME_INTS * v;
    const float3 o0 = view->grid_origin, inv = view->inv_spacing;
    const float8 qx = (ox + t * dx - o0.x) * inv.x, qy = (oy + t * dy - o0.y) * inv.y, qz = (oz + t * dz - o0.z) * inv.z;
    const float8 dqx = dx * inv.x, dqy = dy * inv.y, dqz = dz * inv.z;
    float8 exit = (float8)(INFINITY), fastest = (float8)(0.0f);
#define VC_AXIS(q, dq, qmax, n)                                                                                  \
  {                                                                                                              \
    const int8 b = convert_int8(vc_clamp8(q, qmax)) >> 3;                                                        \
    const float8 lo = select(convert_float8(b << 3), (float8)(-INFINITY), b == 0);                               \
    const float8 hi = select(convert_float8((b + 1) << 3), (float8)(INFINITY), b == (((n) - 1) >> 3));            \
    fastest = fmax(fastest, fabs(dq));                                                                           \
    exit = select(exit, fmin(exit, (hi - q) / dq), dq > 0.0f);                                                   \
    exit = select(exit, fmin(exit, (lo - q) / dq), dq < 0.0f);                                                   \
  }
    VC_AXIS(qx, dqx, view->q_max.x, vi[0]) VC_AXIS(qy, dqy, view->q_max.y, vi[1]) VC_AXIS(qz, dqz, view->q_max.z, vi[2])
#undef VC_AXIS
    /* (1e-3 voxels and the rounding of far coordinates, in t) */
    const float8 margin = (1e-3f + 1e-6f * fmax(fabs(qx), fmax(fabs(qy), fabs(qz)))) / fmax(fastest, (float8)(1e-30f));
    t_clear = select(t_clear, fmin(t_clear, t + exit - margin), on);
  }
  const float8 k = floor((t_clear - c0) / g->p->march.step - j);
  const int8 last = convert_int8(fmin(k, convert_float8(n - 2)));
  return select(s, last, m & (t_clear > c0) & (k >= 0.0f) & (last > s));
}

/* Eight pixels of a row of the tile, their rays over every volume (model 14) composited in
 * float8 lanes; the projections and the isosurface are vc_raycast_volumes' */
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
  const float8 ox = vload8(0, o), oy = vload8(1, o), oz = vload8(2, o);
  const float8 dx = vload8(0, dir), dy = vload8(1, dir), dz = vload8(2, dir), j = vload8(0, js);
  const float step = p->march.step, stop = vol_stop_transmittance(p->march.early_termination);
  float8 c0 = (float8)(0.0f), c1 = (float8)(0.0f);
  int8 set = (int8)(0), n = (int8)(0), s = (int8)(0), end = (int8)(0), active = (int8)(0);
  vol_lanes_next(&g, cuts, o, dir, js, next, (int8)(-1), &c0, &c1, &set, &n, &s, &end, &active);
  float8 Cr = (float8)(0.0f), Cg = (float8)(0.0f), Cb = (float8)(0.0f), T = (float8)(1.0f), E = (float8)(0.0f);
  float8 depth = (float8)(INFINITY);
  int8 samples = (int8)(0);
  while (vc_any8(active)) {
    /* Each lane's segment s of its interval, sampled at t_k + j d (model 4) */
    const float8 t_k = c0 + convert_float8(s) * step, d = fmin((float8)(step), c1 - t_k);
    const int8 on = active & (d > 0.0f);
    const float8 t_sample = t_k + j * d;
    float8 r, gg, b, a;
    int8 empty;
    vol_volumes_segment8(&g VC_IMG, views, on, set, ox + t_sample * dx, oy + t_sample * dy, oz + t_sample * dz, V, d, &r,
                         &gg, &b, &a, &empty);
    /* vol_composite (product, compensated: vol_transmit in lanes) */
    Cr = select(Cr, Cr + T * r, on), Cg = select(Cg, Cg + T * gg, on), Cb = select(Cb, Cb + T * b, on);
    {
      const float8 y = T * a + E, t = T - y;
      E = select(E, (t - T) + y, on);
      T = select(T, t, on);
    }
    samples -= on;
    depth = select(depth, t_sample, on & isinf(depth) & (1.0f - T >= 0.5f));
    const int8 stopped = on & (T <= stop);
    active &= ~stopped;
    const int8 jump = on & empty & ~stopped & (s + 1 < n);
    if (p->skip.volumes_jump && vc_any8(jump)) s = vol_lanes_jump(&g, views, jump, s, set, n, c0, j, t_sample, ox, oy, oz, dx, dy, dz);
    s += 1;
    const int8 done = active & (s >= end);
    if (vc_any8(done)) vol_lanes_next(&g, cuts, o, dir, js, next, done, &c0, &c1, &set, &n, &s, &end, &active);
  }
  float cr[VC_LANES], cg[VC_LANES], cb[VC_LANES], ts[VC_LANES], es[VC_LANES], ds[VC_LANES];
  int ns[VC_LANES];
  vstore8(Cr, 0, cr), vstore8(Cg, 0, cg), vstore8(Cb, 0, cb), vstore8(T, 0, ts), vstore8(E, 0, es);
  vstore8(depth, 0, ds), vstore8(samples, 0, ns);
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
