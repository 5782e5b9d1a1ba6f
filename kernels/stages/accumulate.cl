/* kernels/stages/accumulate.cl (kernels/raycast.cl includes it, in order; embedded at build
 * time). A segment's classified and shaded colour, the empty-space skipping test, and front-to-
 * back accumulation (model sections 5, 6). */
/* Premultiplied colour and opacity of the segment of length d at voxel coordinate q (world
 * position pos): classified, opacity-corrected and shaded. Labels and tabulated control
 * points take a full step's opacity (and, unshaded, its premultiplied colour) straight from
 * the host's table: no search over the points, no expm1/log1p. */
static float4 vol_segment_rgba(const vc_grid* g VC_IMG_PARAM, float3 q, float3 pos, float3 V, float d, int full_step) {
  if (VC_PRECLASSIFIED_OF(g->p)) {
    float3 f;
    const float8 u = vol_pre_voxels(g VC_IMG, q, &f);
    if ((VC_IS_LABELS(g->p) || VC_HAS_VALUE_ROWS(g->p)) && full_step && vol_pre_uniform(u)) {
      /* One label (value) in the whole cell: its full step from the host's table, as post does */
      const int row = vol_label_index(g, u.s0);
      const float4 full = g->tf_full_step[row];
      if (!(full.w > 0.0f)) return (float4)(0.0f);
      if (!VC_HAS_SHADING(g->p)) return full;
      return (float4)(vol_shade(g VC_IMG, vol_value_rows(g)[row].xyz, q, pos, V) * full.w, full.w);
    }
    float4 rgba = vol_pre_blend(g, u, f);
    if (!(rgba.w > 0.0f)) return (float4)(0.0f);
    rgba.w = vol_segment_alpha(rgba.w, d * g->inv_unit);
    if (VC_HAS_SHADING(g->p)) rgba.xyz = vol_shade(g VC_IMG, rgba.xyz, q, pos, V);
    return (float4)(rgba.xyz * rgba.w, rgba.w);
  }
  if (VC_IS_LABELS(g->p) && full_step) {
    const int row = vol_label_row_on_chord(g, q);
    const float4 full = g->tf_full_step[row];
    if (!VC_HAS_SHADING(g->p)) return full;
    /* Shaded: the table's full-step opacity, the straight colour shaded */
    if (!(full.w > 0.0f)) return (float4)(0.0f);
    return (float4)(vol_shade(g VC_IMG, g->tf_colors[row].xyz, q, pos, V) * full.w, full.w);
  }
  if (VC_IS_TABLE(g->p) && full_step) {
    const float4 full = vol_classify_table(g, vol_table_base(g, q), vol_sample(g VC_IMG, q));
    if (!(full.w > 0.0f)) return (float4)(0.0f);
    if (!VC_HAS_SHADING(g->p)) return full;
    /* Shaded: the straight colour is the premultiplied one over the opacity */
    return (float4)(vol_shade(g VC_IMG, full.xyz / full.w, q, pos, V) * full.w, full.w);
  }
  float4 rgba = VC_IS_BOXES(g->p) || VC_IS_BY_LABEL(g->p) ? vol_classify_at(g VC_IMG, q) : vol_classify(g, vol_sample(g VC_IMG, q));
  if (!(rgba.w > 0.0f)) return (float4)(0.0f);
  rgba.w = vol_segment_alpha(rgba.w, d * g->inv_unit);
  if (VC_HAS_SHADING(g->p)) rgba.xyz = vol_shade(g VC_IMG, rgba.xyz, q, pos, V);
  return (float4)(rgba.xyz * rgba.w, rgba.w);
}

/* Empty-space skipping (model section 6): the block of the sample at q, whether the host
 * found it transparent for this transfer function (every value a sample there can take has
 * opacity 0; the flag of the ray's octant of directions is the side R of the block's forward
 * cube, the blocks ahead of it along the ray's signs, that are transparent too; a
 * non-transparent block's flag VC_SKIP_RUN_BASE + R - 1 its forward cube that is not), and
 * the index of the last sample k' >= k that surely lies in that forward cube, which the ray
 * leaves through a far face: its position t_in + (k' + j) step is before the ray's exit from that box shrunk
 * by `margin`, larger than the rounding of q (whose operands are up to the longest axis in
 * size). Samples k .. k' of a transparent cube contribute exactly nothing, so skipping them
 * changes no bit of the image; in any other block they are all taken without looking at
 * the flags again. */
static ulong vol_block_span(const vc_grid* g, float3 q0, float3 dq, float3 inv_dq, float3 q, float t_in, float j,
                            float inv_step, ulong k, float margin, int* empty) {
  const int shift = g->p->skip.shift;
  const int3 b = convert_int3(clamp(q, (float3)(0.0f), g->q_max)) >> shift;
  /* The flags of the ray's octant of directions: its forward cube from b */
  const uint octant = (uint)(dq.x < 0.0f) | ((uint)(dq.y < 0.0f) << 1) | ((uint)(dq.z < 0.0f) << 2);
  const int d = g->empty_blocks[octant * (uint)g->p->skip.octant_blocks +
                                (uint)(b.x + g->p->skip.blocks_x * (b.y + g->p->skip.blocks_y * b.z))];
  *empty = d > 0 && d < VC_SKIP_RUN_BASE;
  const float side = (float)(1 << shift), reach = (float)(*empty ? d - 1 : max(d - VC_SKIP_RUN_BASE, 0)) * side;
  const float3 lo = convert_float3(b) * side - reach, hi = convert_float3(b) * side + side + reach;
  const float3 bound = select(lo + margin, hi - margin, dq > 0.0f);
  const float3 t_axis = select((bound - q0) * inv_dq, (float3)(INFINITY), dq == 0.0f);
  const float t_exit = fmin(t_axis.x, fmin(t_axis.y, t_axis.z));
  const float last = floor((t_exit - t_in) * inv_step - j);
  return last > (float)k ? (ulong)last : k;
}

/* The product accumulation's step T(1 - alpha) (model section 6), compensated: T -= T alpha
 * with the part of each decrement that rounding dropped kept in e and taken with the next
 * one (Kahan), so the float product does not drift over many segments (T *= 1 - alpha rounds
 * 1 - alpha the same way at every segment of a homogeneous medium: 2.4e-4 off after 150,000).
 * |e| <= 2^-25, so alpha = 1 leaves T within 2^-25 of 0 (1 - T rounds to 1), and the march
 * stops there */
static float vol_transmit(float T, float alpha, float* e) {
  const float y = T * alpha + *e;
  const float t = T - y;
  *e = (t - T) + y;
  return t;
}

/* Front-to-back compositing of one segment's premultiplied RGBA (model section 6):
 * C += T c, then T -= T alpha compensated (vol_transmit), or with optical-depth accumulation
 * the Kahan-summed tau += -log(1 - alpha) and T = exp(-tau); `compensation` is the running
 * compensation of whichever is accumulated */
static void vol_composite(vc_params p, float4 rgba, float3* C, float* T, float* tau, float* compensation) {
  *C += *T * rgba.xyz;
  if (VC_IS_OPTICAL_DEPTH(p)) {
    const float y = -vc_log1p(-rgba.w) - *compensation;
    const float sum = *tau + y;
    *compensation = (sum - *tau) - y;
    *tau = sum;
    *T = vc_exp(-*tau);
  } else {
    *T = vol_transmit(*T, rgba.w, compensation);
  }
}
