/* kernels/drivers/volumes_modes.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Driver: several volumes along one ray (vc_raycast_volumes, model section 14), composited over
 * the cuts of drivers/volumes.cl, projected volume by volume, or the nearest of their
 * isosurfaces (stages/isosurface.cl's recursion, which finds surfaces through
 * vol_volumes_find_iso). */

/* The composite march over the cuts (model 14): each interval in segments of step from its
 * start, sampled at t_k + j d_k (the pixel's quadrature, model 4), the volumes over it mixed
 * by extinction */
static void vol_volumes_composite(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, const vc_volume_cuts* c, float j,
                                  vc_march* m) {
  vc_params p = g->p;
  const float step = p->march.step, stop = vol_stop_transmittance(p->march.early_termination);
  for (int k = 0; k + 1 < c->n_cuts; ++k) {
    const float c0 = c->cuts[k], c1 = c->cuts[k + 1];
    if (!(c1 > c0)) continue;
    const int set = vol_volumes_over(c, g->volume_count, c0, c1);
    if (!set) continue;
    const uint n = (uint)ceil((c1 - c0) / step);
    /* (the segments before and after every volume's blocks that are not transparent left out) */
    uint first, end;
    vol_volumes_span(g, set, origin, dir, c0, c1, j, n, &first, &end);
    for (uint s = first; s < end; ++s) {
      const float t_k = c0 + (float)s * step, d = fmin(step, c1 - t_k);
      if (!(d > 0.0f)) continue;
      const float t_sample = t_k + j * d;
      int empty;
      const float4 seg = vol_volumes_segment(g VC_IMG, set, origin + t_sample * dir, -dir, d, &empty);
      vol_composite(p, seg, &m->C, &m->T, &m->tau, &m->compensation);
      ++m->samples;
      if (isinf(m->depth) && 1.0f - m->T >= 0.5f) m->depth = t_sample;
      if (m->T <= stop) return;
      /* A sample in transparent blocks of every volume (models 6 and 14): the full segments
       * whose samples lie before those blocks' end left out, exactly (each would add nothing) */
      if (empty && p->skip.volumes_jump && s + 1 < n) {
        const uint last = vol_volumes_jump(vol_volumes_clear_until(g, set, origin, dir, t_sample), c0, j, step, n);
        if (last != VC_NO_JUMP && last > s) s = last;
      }
    }
  }
}

/* The projections of several volumes (models 9 and 14): each volume's own mip, minip or
 * average over its own pieces (vol_project_pieces on its view), classified by its own control
 * points, label map or, by label, the function of the label at its depth's point; the pixel
 * the most opaque of them (the first on ties), its depth that volume's, its samples every
 * volume's */
static vc_march vol_volumes_projection(const vc_grid* g VC_IMG_PARAM, float3 origin, float3 dir, const vc_volume_cuts* c) {
  vc_march m = vol_march_start();
  float best = -1.0f;
  for (int v = 0; v < g->volume_count; ++v) {
    if (c->count[v] == 0) continue;
    const vc_grid view = vol_volume_view(g, v);
    const float* piece = c->piece + 4 * v;
    float depth = INFINITY;
    const float x = vol_project_pieces(&view VC_IMG, origin, dir, piece[0], piece[1], c->count[v], piece[2], piece[3], &depth,
                                       &m.samples);
    /* (by label, the function of the label at its depth's point: model 5(g)) */
    const float4 rgba = vol_volume_value_at(g, &view, v, x, vol_voxel_coord(&view, origin + depth * dir));
    if (rgba.w > best) {
      best = rgba.w;
      m.C = rgba.w * rgba.xyz;
      m.T = 1.0f - rgba.w;
      m.depth = depth;
    }
  }
  return m;
}

/* The arguments of the several volumes' kernels (vc_raycast_volumes, and the packets'
 * vc_raycast_volumes_packets of drivers/volumes_packets.cl), one list the host binds in order
 * (engine/src/opencl/several_volumes.cpp) */
#define VC_VOLUMES_KERNEL_PARAMS                                                                                 \
  vc_params p, __global const vc_voxel *voxels, __global const int *vint, __global const float *vflt,          \
      __global const float *tf_values, __global const float4 *tf_colors, __global const float4 *lights,         \
      __global const uchar *empty, int volume_count, __global const half *gradients,                           \
      __global const uchar *label_slots, __global const int *slot_points VC_IMG_PARAM, __global float4 *image,  \
      __global float *depth_image, __global uint *sample_counts, __global const float *host_depth,             \
      __global const float4 *host_rgba, int tile_x0, int tile_y0, int tile_w, int tile_h
#define VC_VOLUMES_GRID_ARGS \
  p, voxels, vint, vflt, tf_values, tf_colors, lights, empty, volume_count, gradients, label_slots, slot_points

/* Everything a ray over several volumes needs, set up once per work-item (each volume's own in
 * its view, vol_volume_view) */
static vc_grid vol_volumes_grid(vc_params p, __global const vc_voxel* voxels, __global const int* vint,
                                __global const float* vflt, __global const float* tf_values,
                                __global const float4* tf_colors, __global const float4* lights,
                                __global const uchar* empty, int volume_count, __global const half* gradients,
                                __global const uchar* label_slots, __global const int* slot_points) {
  vc_grid g;
  g.p = p;
  g.lights = lights;
  g.background = VC_HAS_BACKGROUND(p) ? vload3(0, p->march.background) : (float3)(0.0f);
  g.tf_values = tf_values;
  g.tf_colors = tf_colors;
  g.log_shadow_stop = p->march.early_termination >= 1.0f ? -INFINITY : log1p(-p->march.early_termination);
  g.volume_voxels = voxels;
  g.volume_ints = vint;
  g.volume_floats = vflt;
  g.volume_empty = empty;
  g.volume_count = volume_count;
  g.volume_gradients = gradients;
  g.label_slots = label_slots;
  g.slot_points = slot_points;
  return g;
}

/* (the sampler image: a volume's each, in VC_IMG_PARAM) */
__kernel void vc_raycast_volumes(VC_VOLUMES_KERNEL_PARAMS) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;
  float3 origin, dir;
  float t_a;
  vol_camera_ray(p, px, py, &origin, &dir, &t_a);
  const vc_grid g = vol_volumes_grid(VC_VOLUMES_GRID_ARGS);
  const float t_host =
      VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - t_a : INFINITY;
  /* Each volume's chord, clipped, and the cuts at the pieces' ends in order */
  vc_volume_cuts c;
  vol_volumes_cut(&g, origin, dir, -t_a, t_host, &c);
  vc_march m;
  if (VC_MODE_OF(p) == VC_MODE_ISOSURFACE) {
    /* The nearest of the volumes' surfaces, with the Whitted recursion through them all */
    m = vol_march_start();
    m.C = vol_trace_isosurface(&g VC_IMG, origin, dir, -t_a, t_host, &m.depth, &m.samples);
    if (m.depth < INFINITY) m.T = 0.0f;
    else m.C = (float3)(0.0f);
  } else if (VC_MODE_OF(p) == VC_MODE_COMPOSITE) {
    m = vol_march_start();
    vol_volumes_composite(&g VC_IMG, origin, dir, &c, vol_sample_fraction(p, px, py), &m);
  } else {
    m = vol_volumes_projection(&g VC_IMG, origin, dir, &c);
  }
  vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
}
