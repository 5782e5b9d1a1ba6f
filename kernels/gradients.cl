// Precomputed shading gradients (docs/model.md section 7) made on the device from the voxels
// it samples: per voxel the halves of s D_x, s D_y, s D_z and 0, D_a = v[i + e_a] - v[i - e_a]
// with indices clamped to the volume, each rounded to nearest even (vstore_half_rte), the
// bits the host's build_gradient_volume makes (gradient_volume.h).
//
// Build options: -DVC_VOXEL=uchar|ushort|short|float, or -DVC_VOXEL_HALF=1 for storage half
// (halves read with vload_half). One work-item a voxel, global size (nx, ny, nz).
#ifdef VC_VOXEL_HALF
#define VC_VOXEL_ARG __global const half*
#define VC_LOAD(p, i) vload_half((i), (p))
#else
#define VC_VOXEL_ARG __global const VC_VOXEL*
#define VC_LOAD(p, i) ((float)(p)[(i)])
#endif

__kernel void vc_gradients(VC_VOXEL_ARG v, __global half* out, uint nx, uint ny, uint nz, float scale) {
  const uint i = (uint)get_global_id(0), j = (uint)get_global_id(1), k = (uint)get_global_id(2);
  if (i >= nx || j >= ny || k >= nz) return;
  const ulong row = (ulong)nx * ((ulong)j + (ulong)ny * (ulong)k);
  const ulong plane = (ulong)nx * (ulong)ny;
  const ulong at = row + i;
  const uint x0 = i > 0 ? i - 1 : 0, x1 = min(i + 1, nx - 1);
  const ulong y0 = j > 0 ? at - nx : at, y1 = j + 1 < ny ? at + nx : at;
  const ulong z0 = k > 0 ? at - plane : at, z1 = k + 1 < nz ? at + plane : at;
  // (integer voxels differ exactly in float; float voxels round once, as the host's double
  // difference then rounded to float does)
  const float dx = VC_LOAD(v, row + x1) - VC_LOAD(v, row + x0);
  const float dy = VC_LOAD(v, y1) - VC_LOAD(v, y0);
  const float dz = VC_LOAD(v, z1) - VC_LOAD(v, z0);
  vstore_half4_rte((float4)(dx * scale, dy * scale, dz * scale, 0.0f), at, out);
}
