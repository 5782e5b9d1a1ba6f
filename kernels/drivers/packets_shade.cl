/* kernels/drivers/packets_shade.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). Driver: packets of VC_LANES rays, their shading in vector lanes. */
/* vol_gradient_precomputed in lanes: the gradient of each lane in `take` that is not in a
 * uniform block (vol_shade: gradient 0 exactly there), 0 in every other lane */
static void vol_gradientN(const vc_grid* g, intN take, floatN qx, floatN qy, floatN qz, floatN* gx_out, floatN* gy_out,
                          floatN* gz_out) {
  vc_params p = g->p;
  /* vol_gradient_precomputed's cell (as vol_sample_trilinearN) and vol_shade's uniform-block
   * flag in vector lanes; the eight half4 differences are read and blended lane by lane */
  const floatN cqx = vc_clampN(qx, g->q_max.x), cqy = vc_clampN(qy, g->q_max.y), cqz = vc_clampN(qz, g->q_max.z);
  const intN sx = convert_intN(cqx), sy = convert_intN(cqy), sz = convert_intN(cqz);
  const uintN tx = as_uintN(sx), ty = as_uintN(sy), tz = as_uintN(sz);
  const uintN block = (tx >> VC_BLOCK_SHIFT) + (uint)g->blocks_x * ((ty >> VC_BLOCK_SHIFT) +
                                                                     (uint)g->blocks_y * (tz >> VC_BLOCK_SHIFT));
  const intN scx = min(sx, (int)g->cell_max.x), scy = min(sy, (int)g->cell_max.y), scz = min(sz, (int)g->cell_max.z);
  const uintN cx = as_uintN(scx), cy = as_uintN(scy), cz = as_uintN(scz);
  /* The cell's far corner is inside (c <= n - 2, as in vol_sample_trilinearN): its corners
   * are the cell index plus 0, 1, nx, nxy and their sums */
  const uint row = (uint)g->nx, slice = (uint)g->nxy;
  float fxs[VC_LANES], fys[VC_LANES], fzs[VC_LANES], gxs[VC_LANES], gys[VC_LANES], gzs[VC_LANES];
  uint cell[VC_LANES], bs[VC_LANES];
  vstoreN(cqx - convert_floatN(scx), 0, fxs), vstoreN(cqy - convert_floatN(scy), 0, fys);
  vstoreN(cqz - convert_floatN(scz), 0, fzs), vstoreN(block, 0, bs);
  vstoreN(cx + cy * row + cz * slice, 0, cell);
  const uint corner[8] = {0, 1, row, row + 1, slice, slice + 1, slice + row, slice + row + 1};
  /* Only the lanes taking a sample read, two at a time (one in each half of a float8, the
   * same arithmetic per component as one lane's float4): their indices are packed first
   * without a branch per lane (which lanes take one is data-dependent, and mispredicted
   * branches cost more than the reads); an odd count reads its last lane twice. Every other
   * lane's gradient is 0 and unused (`use` below). */
  __global const half* d = g->gradients;
  int uniform[VC_LANES];
  vstoreN((floatN)(0.0f), 0, gxs), vstoreN((floatN)(0.0f), 0, gys), vstoreN((floatN)(0.0f), 0, gzs);
  vstoreN((intN)(0), 0, uniform);
  /* The taking lanes as bits, lowest first */
  uint mask = vc_lane_bitsN(take);
#define VC_GRAD_PAIR(c) (float8)(vload_half4(cell[l0] + corner[c], d), vload_half4(cell[l1] + corner[c], d))
  /* gradient_unscale is a power of two, so grad * (unscale * inv_spacing) is
   * vol_gradient_precomputed's (grad * unscale) * inv_spacing to the bit */
  const float3 unscale = p->shade.gradient_unscale * g->inv_spacing;
  while (mask != 0u) {
    const int l0 = 31 - (int)clz(mask & (0u - mask));
    mask &= mask - 1u;
    const int l1 = mask != 0u ? 31 - (int)clz(mask & (0u - mask)) : l0;
    mask &= mask - 1u;
    const float8 v000 = VC_GRAD_PAIR(0), v100 = VC_GRAD_PAIR(1), v010 = VC_GRAD_PAIR(2), v110 = VC_GRAD_PAIR(3);
    const float8 v001 = VC_GRAD_PAIR(4), v101 = VC_GRAD_PAIR(5), v011 = VC_GRAD_PAIR(6), v111 = VC_GRAD_PAIR(7);
    const float8 fx = (float8)((float4)(fxs[l0]), (float4)(fxs[l1]));
    const float8 fy = (float8)((float4)(fys[l0]), (float4)(fys[l1]));
    const float8 fz = (float8)((float4)(fzs[l0]), (float4)(fzs[l1]));
    const float8 a = mix(mix(v000, v100, fx), mix(v010, v110, fx), fy);
    const float8 b = mix(mix(v001, v101, fx), mix(v011, v111, fx), fy);
    const float8 grad = mix(a, b, fz);
    const float3 g0 = grad.s012 * unscale, g1 = grad.s456 * unscale;
    gxs[l0] = g0.x, gys[l0] = g0.y, gzs[l0] = g0.z;
    gxs[l1] = g1.x, gys[l1] = g1.y, gzs[l1] = g1.z;
    uniform[l0] = g->uniform_blocks[bs[l0]];
    uniform[l1] = g->uniform_blocks[bs[l1]];
  }
#undef VC_GRAD_PAIR
  /* Lanes not taken, or in a uniform block (vol_shade: gradient 0 exactly), get 0 */
  const intN use = take & (vloadN(0, uniform) == 0);
  *gx_out = select((floatN)(0.0f), vloadN(0, gxs), use);
  *gy_out = select((floatN)(0.0f), vloadN(0, gys), use);
  *gz_out = select((floatN)(0.0f), vloadN(0, gzs), use);
}

/* vol_shade for every lane at once (no shadow rays; precomputed gradients): c' = (1 - w) c + w
 * L_out(c) with the gradient, fade, normal and local illumination of model 7 in vector
 * arithmetic (a light's terms one ray's, vol_light_termsN); lanes in uniform blocks, with w =
 * 0 or not in `take` keep c. The gradient fetch is per lane. */
static void vol_shadeN(const vc_grid* g, intN take, floatN qx, floatN qy, floatN qz, floatN px, floatN py, floatN pz,
                       floatN vx, floatN vy, floatN vz, floatN* cr, floatN* cg, floatN* cb) {
  vc_params p = g->p;
  floatN gx, gy, gz;
  vol_gradientN(g, take, qx, qy, qz, &gx, &gy, &gz);
  const floatN len = sqrt(gx * gx + gy * gy + gz * gz);
  const floatN w = fmin(1.0f, len / p->shade.gradient_threshold);
  const intN lit = take & (w > 0.0f);
  if (!vc_anyN(lit)) return;
  /* N = -g / |g|, flipped to face V */
  const floatN inv = select((floatN)(0.0f), 1.0f / len, lit);
  floatN nx = -gx * inv, ny = -gy * inv, nz = -gz * inv;
  const floatN flip = select((floatN)(1.0f), (floatN)(-1.0f), nx * vx + ny * vy + nz * vz < 0.0f);
  nx *= flip, ny *= flip, nz *= flip;
  const float3 ambient = p->material.ka * vload3(0, p->shade.ambient);
  floatN outr = ambient.x * *cr, outg = ambient.y * *cg, outb = ambient.z * *cb;
  for (int i = 0; i < p->shade.light_count; ++i) {
    const float4 geometry = g->lights[2 * i];
    const float3 intensity = g->lights[2 * i + 1].xyz;
    floatN lx, ly, lz, falloff;
    if (geometry.w == (float)VC_LIGHT_POINT) {
      const floatN tx = geometry.x - px, ty = geometry.y - py, tz = geometry.z - pz;
      const floatN d2 = tx * tx + ty * ty + tz * tz, distance = sqrt(d2);
      lx = tx / distance, ly = ty / distance, lz = tz / distance;
      falloff = 1.0f / (distance * distance);
    } else {
      lx = (floatN)(geometry.x), ly = (floatN)(geometry.y), lz = (floatN)(geometry.z);
      falloff = (floatN)(1.0f);
    }
    const floatN n_dot_l = nx * lx + ny * ly + nz * lz;
    const intN on = lit & (n_dot_l > 0.0f);
    if (!vc_anyN(on)) continue;
    floatN kd_nl, spec;
    vol_light_termsN(p, nx, ny, nz, vx, vy, vz, lx, ly, lz, n_dot_l, &kd_nl, &spec);
    outr = select(outr, outr + falloff * intensity.x * (kd_nl * *cr + spec), on);
    outg = select(outg, outg + falloff * intensity.y * (kd_nl * *cg + spec), on);
    outb = select(outb, outb + falloff * intensity.z * (kd_nl * *cb + spec), on);
  }
  *cr = select(*cr, mix(*cr, outr, w), lit);
  *cg = select(*cg, mix(*cg, outg, w), lit);
  *cb = select(*cb, mix(*cb, outb, w), lit);
}
