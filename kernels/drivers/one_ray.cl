/* kernels/drivers/one_ray.cl (kernels/raycast.cl includes it, in order; embedded at build time).
 * Driver: one ray per work-item (vc_raycast), the driver GPUs run. */
/* One work-item per pixel of the tile at (tile_x0, tile_y0). */
__kernel void vc_raycast(VC_KERNEL_PARAMS) {
  const int tx = (int)get_global_id(0), ty = (int)get_global_id(1);
  if (tx >= tile_w || ty >= tile_h) return;
  const int px = tile_x0 + tx, py = tile_y0 + ty;
  float3 origin, dir;
  float t_a;
  vol_camera_ray(p, px, py, &origin, &dir, &t_a);
  const vc_grid g = vol_make_grid(VC_GRID_ARGS);
  vc_march m = vol_march_start();
#if VC_BRICK
  /* A brick continues the march the bricks before it left (model 15; the host starts every
   * pixel's state as vol_march_start's) */
  __global float8* state = brick_state + ((size_t)py * (size_t)p->camera.width + (size_t)px);
  {
    const float8 s = *state;
    m.C = s.s012;
    m.T = s.s3;
    m.tau = s.s4;
    m.compensation = s.s5;
    m.depth = s.s6;
    m.samples = as_uint(s.s7);
  }
  /* The pass after the last brick writes every pixel from its state */
  if (p->brick.last) {
    vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
    return;
  }
#endif
  float t_in, t_out;
  const int mode = VC_MODE_OF(p);
  /* The host's surface ends the primary ray (model 10), in the ray's parameter */
  const float t_host =
      VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - t_a : INFINITY;
  if (mode == VC_MODE_ISOSURFACE) {
    m.C = vol_trace_isosurface(&g VC_IMG, origin, dir, -t_a, t_host, &m.depth, &m.samples);
    if (m.depth < INFINITY) m.T = 0.0f;
    else m.C = (float3)(0.0f);
  } else if (vol_intersect_box_from(origin, dir, g.box_lo, g.box_hi, -t_a, &t_in, &t_out)) {
    if (VC_HAS_HOST_DEPTH(p)) t_out = fmin(t_out, t_host);
    /* Clip planes and the crop box (model 3): up to two intervals of the chord */
    float t2 = 0.0f, t3 = 0.0f;
    int pieces = 0;
    if (t_out > t_in) pieces = VC_HAS_CLIP(p) ? vol_clip(p, origin, dir, &t_in, &t_out, &t2, &t3) : 1;
    if (mode == VC_MODE_COMPOSITE) {
      const float j = vol_sample_fraction(p, px, py);
      if (pieces > 0) m = vol_composite_ray(&g VC_IMG, origin, dir, t_in, t_out, j, m);
      if (pieces > 1) m = vol_composite_ray(&g VC_IMG, origin, dir, t2, t3, j, m);
    } else if (pieces > 0) {
      m = vol_projection_ray(&g VC_IMG, origin, dir, t_in, t_out, pieces, t2, t3);
    }
  }
#if VC_BRICK
  *state = (float8)(m.C, m.T, m.tau, m.compensation, m.depth, as_float(m.samples));
  return;
#endif
  vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
}
