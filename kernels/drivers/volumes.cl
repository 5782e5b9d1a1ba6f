/* kernels/drivers/volumes.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Driver: several volumes along one ray (vc_raycast_volumes, model section 14). */
/* ---- Several volumes (model section 14): one ray over up to four boxes ----
 *
 * Each volume's voxels as float32 in one buffer; per volume v, vint[8 v ..]: nx, ny, nz, its
 * first voxel (low and high 32 bits), its first control point and their count, the first of
 * its 8^3 blocks' transparency flags in `empty`; vflt[16 v ..]: origin (3), 1 / spacing (3),
 * box lo (3), box hi (3), 1 / opacity unit, the gradient threshold, 0, 0, box-centred as every
 * position here. The union of the chords is cut at every box face; in each interval
 * the volumes whose chords cover it contribute to every sample: their optical depths add and
 * their colours mix by extinction, each volume's colour shaded by its own gradient. Composite,
 * post-classification, midpoint, no shadow rays. */
/* Volume v's value at voxel coordinate q (clamped to its grid), nearest or trilinear */
static float vol_volume_value(__global const float* voxels, __global const int* vi, float3 q_in, int nearest) {
  const float3 q_max = (float3)((float)(vi[0] - 1), (float)(vi[1] - 1), (float)(vi[2] - 1));
  const float3 q = clamp(q_in, (float3)(0.0f), q_max);
  const ulong nx = (ulong)vi[0], nxy = nx * (ulong)vi[1];
  __global const float* d = voxels + ((ulong)(uint)vi[3] | ((ulong)(uint)vi[4] << 32));
  if (nearest) {
    const float3 c = fmin(q + 0.5f, q_max);
    return d[(ulong)c.x + (ulong)c.y * nx + (ulong)c.z * nxy];
  }
  const float3 i0 = fmin(floor(q), fmax(q_max - 1.0f, (float3)(0.0f)));
  const float3 f = q - i0;
  const ulong i = (ulong)i0.x + (ulong)i0.y * nx + (ulong)i0.z * nxy;
  const ulong dx = q_max.x > 0.0f ? 1 : 0, dy = q_max.y > 0.0f ? nx : 0, dz = q_max.z > 0.0f ? nxy : 0;
  const float c00 = mix(d[i], d[i + dx], f.x), c10 = mix(d[i + dy], d[i + dy + dx], f.x);
  const float c01 = mix(d[i + dz], d[i + dz + dx], f.x), c11 = mix(d[i + dz + dy], d[i + dz + dy + dx], f.x);
  return mix(mix(c00, c10, f.y), mix(c01, c11, f.y), f.z);
}

/* Volume v's straight colour and opacity at the box-centred position pos, shaded (model 14) by
 * its own gradient, central differences of its trilinear field one voxel apart, faded by its
 * own threshold (model 7) */
static float4 vol_volume_sample(const vc_grid* g, __global const float* voxels, __global const int* vi,
                                __global const float* vf, __global const float* tf_values,
                                __global const float4* tf_colors, float3 pos, float3 V, int nearest) {
  const float3 q = (pos - vload3(0, vf)) * vload3(1, vf);
  float4 rgba = vol_classify_points_in(tf_values + vi[5], tf_colors + vi[5], vi[6], vol_volume_value(voxels, vi, q, nearest));
  if (!VC_HAS_SHADING(g->p) || !(rgba.w > 0.0f)) return rgba;
  const float3 grad = (float3)(vol_volume_value(voxels, vi, q + (float3)(1.0f, 0.0f, 0.0f), 0) -
                                   vol_volume_value(voxels, vi, q - (float3)(1.0f, 0.0f, 0.0f), 0),
                               vol_volume_value(voxels, vi, q + (float3)(0.0f, 1.0f, 0.0f), 0) -
                                   vol_volume_value(voxels, vi, q - (float3)(0.0f, 1.0f, 0.0f), 0),
                               vol_volume_value(voxels, vi, q + (float3)(0.0f, 0.0f, 1.0f), 0) -
                                   vol_volume_value(voxels, vi, q - (float3)(0.0f, 0.0f, 1.0f), 0)) *
                      0.5f * vload3(1, vf);
  const float w = fmin(1.0f, length(grad) / vf[13]);
  if (!(w > 0.0f)) return rgba;
  rgba.xyz = mix(rgba.xyz, vol_local_illumination(g VC_IMG, rgba.xyz, pos, vol_facing_normal(grad, V), V, 0.0f), w);
  return rgba;
}

/* Whether volume v's 8^3 block at pos is one the host found transparent (model 6: every sample
 * a segment can take there has opacity 0, so leaving it out changes nothing) */
static int vol_volume_empty(__global const int* vi, __global const float* vf, __global const uchar* empty, float3 pos) {
  const float3 q_max = (float3)((float)(vi[0] - 1), (float)(vi[1] - 1), (float)(vi[2] - 1));
  const int3 b = convert_int3(clamp((pos - vload3(0, vf)) * vload3(1, vf), (float3)(0.0f), q_max)) >> 3;
  const int bx = (vi[0] + 7) >> 3, by = (vi[1] + 7) >> 3;
  return empty[vi[7] + b.x + bx * (b.y + by * b.z)];
}

__kernel void vc_raycast_volumes(vc_params p, __global const float* voxels, __global const int* vint,
                                 __global const float* vflt, __global const float* tf_values,
                                 __global const float4* tf_colors, __global const float4* lights,
                                 __global const uchar* empty, int volume_count,
                                 __global float4* image,
                                 __global float* depth_image, __global uint* sample_counts,
                                 __global const float* host_depth, __global const float4* host_rgba, int tile_x0,
                                 int tile_y0, int tile_w, int tile_h) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;
  float3 origin, dir;
  float t_a;
  vol_camera_ray(p, px, py, &origin, &dir, &t_a);
  vc_grid g;
  g.p = p;
  g.lights = lights;
  g.background = VC_HAS_BACKGROUND(p) ? vload3(0, p->march.background) : (float3)(0.0f);
  vc_march m = vol_march_start();
  const float t_host =
      VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - t_a : INFINITY;
  /* Each volume's chord, and the cuts at their ends in order */
  float t_in[4], t_out[4], cuts[8];
  int n_cuts = 0, has = 0;
  for (int v = 0; v < volume_count; ++v) {
    float a, b;
    if (vol_intersect_box_from(origin, dir, vload3(2, vflt + 16 * v), vload3(3, vflt + 16 * v), -t_a, &a, &b)) {
      b = fmin(b, t_host);
      if (b > a) {
        t_in[v] = a, t_out[v] = b;
        has |= 1 << v;
        cuts[n_cuts++] = a;
        cuts[n_cuts++] = b;
      }
    }
  }
  for (int i = 1; i < n_cuts; ++i)
    for (int j = i; j > 0 && cuts[j - 1] > cuts[j]; --j) {
      const float t = cuts[j];
      cuts[j] = cuts[j - 1];
      cuts[j - 1] = t;
    }
  const float step = p->march.step, stop = vol_stop_transmittance(p->march.early_termination);
  const int nearest = p->grid.interpolation == VC_INTERPOLATION_NEAREST;
  int stopped = 0;
  for (int k = 0; k + 1 < n_cuts && !stopped; ++k) {
    const float c0 = cuts[k], c1 = cuts[k + 1];
    if (!(c1 > c0)) continue;
    int active = 0;
    for (int v = 0; v < volume_count; ++v)
      if (((has >> v) & 1) && t_in[v] <= c0 && t_out[v] >= c1) active |= 1 << v;
    if (!active) continue;
    const uint n = (uint)ceil((c1 - c0) / step);
    for (uint s = 0; s < n; ++s) {
      const float t_k = c0 + (float)s * step, d = fmin(step, c1 - t_k);
      if (!(d > 0.0f)) continue;
      const float t_mid = t_k + 0.5f * d;
      const float3 pos = origin + t_mid * dir;
      float extinction = 0.0f;
      float3 c = (float3)(0.0f), c_opaque = (float3)(0.0f);
      int opaque = 0;
      for (int v = 0; v < volume_count; ++v) {
        if (!((active >> v) & 1) || vol_volume_empty(vint + 8 * v, vflt + 16 * v, empty, pos)) continue;
        const float4 rgba = vol_volume_sample(&g, voxels, vint + 8 * v, vflt + 16 * v, tf_values, tf_colors, pos, -dir, nearest);
        if (rgba.w >= 1.0f) {
          ++opaque;
          c_opaque += rgba.xyz;
        } else if (rgba.w > 0.0f) {
          const float w = -vc_log1p(-rgba.w) * vflt[16 * v + 12];
          extinction += w;
          c += w * rgba.xyz;
        }
      }
      float4 seg = (float4)(0.0f);
      if (opaque > 0) seg = (float4)(c_opaque / (float)opaque, 1.0f);
      else if (extinction > 0.0f) {
        const float alpha = -vc_expm1(-extinction * d);
        seg = (float4)(c / extinction * alpha, alpha);
      }
      vol_composite(p, seg, &m.C, &m.T, &m.tau, &m.compensation);
      ++m.samples;
      if (isinf(m.depth) && 1.0f - m.T >= 0.5f) m.depth = t_mid;
      if (m.T <= stop) {
        stopped = 1;
        break;
      }
    }
  }
  vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
}
