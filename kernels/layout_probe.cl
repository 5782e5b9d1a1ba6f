/* Reports sizeof(VcRenderParams) and the offset of each member as this device's compiler
 * lays it out, so the host can compare with its own layout (tests/test_opencl.cpp). */
#include "shared/raycast_params.h"

#define VC_OFFSET_OF(member) (uint)((size_t) & ((const VcRenderParams*)0)->member)
#define VC_WRITE_OFFSET(member) out[n++] = VC_OFFSET_OF(member);

__kernel void vc_layout_probe(__global uint* out) {
  if (get_global_id(0) != 0) return;
  uint n = 0;
  out[n++] = (uint)sizeof(VcRenderParams);
  VC_RENDER_PARAMS_MEMBERS(VC_WRITE_OFFSET)
}
