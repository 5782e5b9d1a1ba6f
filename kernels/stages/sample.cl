/* kernels/stages/sample.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Sources: sampling a volume at voxel coordinates, every interpolation (model section 4). */
/* ---- Sampling (model section 4), at voxel coordinates q = (p - origin) / spacing ---- */

/* Nearest: round(q) = floor(q + 0.5) of q clamped to [0, n - 1]; q + 0.5 >= 0, so the
 * conversion's truncation is the floor */
static float vol_voxel_nearest(const vc_grid* g, float3 q) {
  const float3 c = fmin(clamp(q, (float3)(0.0f), g->q_max) + 0.5f, g->q_max);
  return vc_load(g->data, (vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy);
}

static float vol_sample_nearest(const vc_grid* g, float3 q) { return vol_voxel_nearest(g, q); }

/* The label-table row of the nearest voxel for a sample on the chord (the composite march):
 * there q lies in [-e, n - 1 + e] with e the rounding of q, far below half a voxel, so
 * floor(q + 0.5) is already the model's round(clamp(q)) and no clamp is needed while every
 * axis is at most 2^22 voxels (-DVC_SHORT_AXES=1; rounding below 2^-2 voxel); the index is
 * still bounded by the last voxel so no input can read outside the volume. The table
 * spans the voxel type's whole range, so the row needs no clamp either. */
static int vol_label_row_on_chord(const vc_grid* g, float3 q) {
#if VC_DTYPE == VC_DTYPE_HALF
  return clamp((int)vol_voxel_nearest(g, q) - g->label_min, 0, g->label_max);  /* not reached: labels refuse half */
#else
#if defined(VC_SHORT_AXES) && VC_SHORT_AXES
  const uint3 c = convert_uint3(q + 0.5f);  /* q + 0.5 > 0 on the chord while axes are short */
  const vc_index i = min((vc_index)c.x + (vc_index)c.y * g->nx + (vc_index)c.z * g->nxy, g->last_voxel);
  return (int)g->data[i] - g->label_min;
#else
  /* An axis longer than 2^22 voxels: q's rounding may reach half a voxel, so clamp */
  return (int)vol_voxel_nearest(g, q) - g->label_min;
#endif
#endif
}

/* The trilinear cell of a clamped voxel coordinate q: its origin c0 = floor(q) (returned),
 * kept below the last voxel so the +1 neighbour exists (on an axis of one voxel q = 0 and
 * both neighbours are voxel 0), its far corner *c1 and the fraction *f within it */
static float3 vol_cell_corners(const vc_grid* g, float3 q, float3* f, float3* c1) {
  const float3 c0 = fmin(floor(q), g->cell_max);
  *f = q - c0;
  *c1 = fmin(c0 + 1.0f, g->q_max);
  return c0;
}

/* vol_cell_corners as the two indices per axis (y and z scaled by the row and slice) */
static void vol_trilinear_cell(const vc_grid* g, float3 q, float3* f, vc_index* x0, vc_index* y0, vc_index* z0,
                               vc_index* x1, vc_index* y1, vc_index* z1) {
  float3 c1;
  const float3 c0 = vol_cell_corners(g, q, f, &c1);
  *x0 = (vc_index)c0.x, *y0 = (vc_index)c0.y * g->nx, *z0 = (vc_index)c0.z * g->nxy;
  *x1 = (vc_index)c1.x, *y1 = (vc_index)c1.y * g->nx, *z1 = (vc_index)c1.z * g->nxy;
}

/* The trilinear blend of a cell's eight corner terms, along x, then y, then z (model 4, and
 * the classified corners of pre-classification, 5(e)): written once for every driver, the
 * terms scalar, float4 or a packet's lanes */
#define VC_TRILERP(v000, v100, v010, v110, v001, v101, v011, v111, fx, fy, fz) \
  VC_BLEND_YZ(mix(v000, v100, fx), mix(v010, v110, fx), mix(v001, v101, fx), mix(v011, v111, fx), fy, fz)
/* Its y and z blends of the four x blends (rows y0 z0, y1 z0, y0 z1, y1 z1) */
#define VC_BLEND_YZ(x00, x10, x01, x11, fy, fz) mix(mix(x00, x10, fy), mix(x01, x11, fy), fz)

#if VC_IMAGE
/* The voxel at integer voxel coordinate c read from the sampler image exactly (model 5(e)'s
 * voxels): the texel centred at c + 0.5, unfiltered (a brick's image at its own c: integers,
 * exact); a normalised integer format reads v / 255 or v / 65535 rounded, which times the
 * scale rounds back to the integer v; a float image reads the value itself */
static float vol_image_voxel(const vc_grid* g VC_IMG_PARAM, float3 c) {
  const float s = VC_IMAGE_SCALE(g);
  const float x = VC_READ_IMAGE_WITH(g, vc_texel, (float4)(c + 0.5f, 0.0f)).x;
  return s == 1.0f ? x : rint(x * s);
}
#endif

static float vol_sample_trilinear(const vc_grid* g VC_IMG_PARAM, float3 q_in) {
  const float3 q = clamp(q_in, (float3)(0.0f), g->q_max);
#if VC_IMAGE
  /* Hardware linear filtering: texel i's centre is at i + 0.5 */
#if VC_BRICK
  /* A brick's image: the coordinate rounded as the whole image's is (q + first + 0.5 is its
   * coordinate there, and the difference back is exact; model 15) */
  const float3 first = vload3(0, g->p->brick.offset), c = ((q + first) + 0.5f) - first;
#else
  const float3 c = q + 0.5f;
#endif
  return VC_READ_IMAGE(g, (float4)(c, 0.0f)).x * VC_IMAGE_SCALE(g);
#else
  float3 f;
  vc_index x0, y0, z0, x1, y1, z1;
  vol_trilinear_cell(g, q, &f, &x0, &y0, &z0, &x1, &y1, &z1);
  __global const vc_voxel* d = g->data;
  const float v000 = vc_load(d, x0 + y0 + z0), v100 = vc_load(d, x1 + y0 + z0);
  const float v010 = vc_load(d, x0 + y1 + z0), v110 = vc_load(d, x1 + y1 + z0);
  const float v001 = vc_load(d, x0 + y0 + z1), v101 = vc_load(d, x1 + y0 + z1);
  const float v011 = vc_load(d, x0 + y1 + z1), v111 = vc_load(d, x1 + y1 + z1);
  return VC_TRILERP(v000, v100, v010, v110, v001, v101, v011, v111, f.x, f.y, f.z);
#endif
}

/* Weights of the 4 neighbours -1, 0, 1, 2 at fraction f, and their derivatives: Catmull-Rom,
 * or the cubic B-spline (applied to the host's prefiltered coefficients) */
static float4 vol_cubic_weights(int bspline, float f, float4* dw) {
  const float f2 = f * f, f3 = f2 * f;
  if (bspline) {
    const float h = 1.0f - f;
    *dw = (float4)(-h * h, 3.0f * f2 - 4.0f * f, -3.0f * f2 + 2.0f * f + 1.0f, f2) * 0.5f;
    return (float4)(h * h * h, 3.0f * f3 - 6.0f * f2 + 4.0f, -3.0f * f3 + 3.0f * f2 + 3.0f * f + 1.0f, f3) *
           (1.0f / 6.0f);
  }
  *dw = (float4)(-3.0f * f2 + 4.0f * f - 1.0f, 9.0f * f2 - 10.0f * f, -9.0f * f2 + 8.0f * f + 1.0f, 3.0f * f2 - 2.0f * f) *
        0.5f;
  return (float4)(-f3 + 2.0f * f2 - f, 3.0f * f3 - 5.0f * f2 + 2.0f, -3.0f * f3 + 4.0f * f2 + f, f3 - f2) * 0.5f;
}

/* Index j on an axis of n voxels: clamped (Catmull-Rom) or mirrored about 0 and n - 1 with
 * period 2 (n - 1) (B-spline; 0 when n = 1) */
static int vol_cubic_index(int bspline, int j, int n) {
  if (!bspline) return clamp(j, 0, n - 1);
  if (n <= 1) return 0;
  const int period = 2 * (n - 1);
  j %= period;
  if (j < 0) j += period;
  return j > n - 1 ? period - j : j;
}

/* Tricubic filter over the 4x4x4 voxels around q; with `grad`, also its gradient in voxel
 * units (the analytic derivative of the same filter) */
static float vol_sample_cubic(const vc_grid* g, float3 q_in, float3* grad) {
  const float3 q = clamp(q_in, (float3)(0.0f), g->q_max);
  const float3 c = fmin(floor(q), g->q_max);
  const float3 f = q - c;
  const int bspline = VC_IS_BSPLINE(g->p);
  float4 dx, dy, dz;
  const float4 wx = vol_cubic_weights(bspline, f.x, &dx), wy = vol_cubic_weights(bspline, f.y, &dy),
               wz = vol_cubic_weights(bspline, f.z, &dz);
  const int3 n = convert_int3(g->q_max) + 1;
  const int3 base = convert_int3(c);
  vc_index xs[4], ys[4], zs[4];
  for (int k = 0; k < 4; ++k) {
    xs[k] = (vc_index)vol_cubic_index(bspline, base.x + k - 1, n.x);
    ys[k] = (vc_index)vol_cubic_index(bspline, base.y + k - 1, n.y) * g->nx;
    zs[k] = (vc_index)vol_cubic_index(bspline, base.z + k - 1, n.z) * g->nxy;
  }
  const float wxa[4] = {wx.x, wx.y, wx.z, wx.w}, wya[4] = {wy.x, wy.y, wy.z, wy.w}, wza[4] = {wz.x, wz.y, wz.z, wz.w};
  const float dxa[4] = {dx.x, dx.y, dx.z, dx.w}, dya[4] = {dy.x, dy.y, dy.z, dy.w}, dza[4] = {dz.x, dz.y, dz.z, dz.w};
  float sum = 0.0f;
  float3 gsum = (float3)(0.0f);
  for (int z = 0; z < 4; ++z) {
    float plane = 0.0f, plane_dx = 0.0f, plane_dy = 0.0f;
    for (int y = 0; y < 4; ++y) {
      __global const vc_voxel* row = g->data + zs[z] + ys[y];
      const float v0 = vc_load(row, xs[0]), v1 = vc_load(row, xs[1]), v2 = vc_load(row, xs[2]), v3 = vc_load(row, xs[3]);
      const float line = wxa[0] * v0 + wxa[1] * v1 + wxa[2] * v2 + wxa[3] * v3;
      plane += wya[y] * line;
      if (grad) {
        plane_dx += wya[y] * (dxa[0] * v0 + dxa[1] * v1 + dxa[2] * v2 + dxa[3] * v3);
        plane_dy += dya[y] * line;
      }
    }
    sum += wza[z] * plane;
    if (grad) gsum += (float3)(wza[z] * plane_dx, wza[z] * plane_dy, dza[z] * plane);
  }
  if (grad) *grad = gsum;
  return sum;
}

/* The value the render samples: labels always nearest, so they never blend */
static float vol_sample(const vc_grid* g VC_IMG_PARAM, float3 q) {
  if (VC_LABELS_AT(g)) return vol_sample_nearest(g, q);
  if (VC_IS_CUBIC(g->p)) return vol_sample_cubic(g, q, 0);
  return VC_IS_TRILINEAR(g->p) ? vol_sample_trilinear(g VC_IMG, q) : vol_sample_nearest(g, q);
}

static float3 vol_voxel_coord(const vc_grid* g, float3 world) { return (world - g->grid_origin) * g->inv_spacing; }

/* The per-pixel jitter: lowbias32 of (px + width py) ^ (seed * 0x9E3779B9), top 24 bits */
static float vol_jitter(uint px, uint py, uint width, uint seed) {
  uint x = (px + width * py) ^ (seed * 0x9E3779B9u);
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return (float)(x >> 8) * (1.0f / 16777216.0f);
}
