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
  /* The host's surface ends the primary ray (model 10), in the ray's parameter */
  const float t_host =
      VC_HAS_HOST_DEPTH(p) ? host_depth[(size_t)py * (size_t)p->camera.width + (size_t)px] - t_a : INFINITY;
#if VC_BRICK
  /* A brick continues the march the bricks before it left (model 15; the host starts every
   * pixel's state as vol_march_start's); the pass after the last writes every pixel */
  vol_brick_pixel(&g VC_IMG, px, py, origin, dir, t_a, t_host,
                  brick_state + ((size_t)py * (size_t)p->camera.width + (size_t)px), image, depth_image, sample_counts,
                  host_depth, host_rgba);
#else
  vc_march m = vol_march_start();
  const int mode = VC_MODE_OF(p);
  if (mode == VC_MODE_ISOSURFACE) {
    m.C = vol_trace_isosurface(&g VC_IMG, origin, dir, -t_a, t_host, &m.depth, &m.samples);
    if (m.depth < INFINITY) m.T = 0.0f;
    else m.C = (float3)(0.0f);
  } else {
    /* Clip planes and the crop box (model 3): up to two intervals of the chord */
    float t_in, t_out, t2, t3;
    const int pieces = vol_primary_intervals(&g, origin, dir, t_a, t_host, &t_in, &t_out, &t2, &t3);
    if (mode == VC_MODE_COMPOSITE) {
      const float j = vol_sample_fraction(p, px, py);
      if (pieces > 0) m = vol_composite_ray(&g VC_IMG, origin, dir, t_in, t_out, j, m);
      if (pieces > 1) m = vol_composite_ray(&g VC_IMG, origin, dir, t2, t3, j, m);
    } else if (pieces > 0) {
      m = vol_projection_ray(&g VC_IMG, origin, dir, t_in, t_out, pieces, t2, t3);
    }
  }
  vol_write_pixel(&g, px, py, &m, t_a, image, depth_image, sample_counts, host_depth, host_rgba);
#endif
}
