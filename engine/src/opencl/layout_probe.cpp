// The host/device layout comparison of kernels/shared/raycast_params.h.
#include "opencl/layout_probe.h"

#include <cstddef>

#include "../../../kernels/shared/raycast_params.h"
#include "opencl/device.h"
#include "opencl/program_cache.h"

namespace volcast::ocl {
extern const char* const kKernel_layout_probe;

std::vector<std::uint32_t> host_params_layout() {
  std::vector<std::uint32_t> out{std::uint32_t(sizeof(VcRenderParams))};
#define VC_HOST_OFFSET(member) out.push_back(std::uint32_t(offsetof(VcRenderParams, member)));
  VC_RENDER_PARAMS_MEMBERS(VC_HOST_OFFSET)
#undef VC_HOST_OFFSET
  return out;
}

std::vector<std::uint32_t> device_params_layout(int index) {
  const auto device = device_context(index);
  const std::size_t n = host_params_layout().size();
  std::vector<std::uint32_t> out(n, 0xffffffffu);
  try {
    const BuiltProgram built = get_program(*device, "kernels/layout_probe.cl", kKernel_layout_probe, "-cl-std=CL1.2");
    cl::Kernel kernel(built.program, "vc_layout_probe");
    cl::Buffer buffer(device->context, CL_MEM_WRITE_ONLY, n * sizeof(std::uint32_t));
    kernel.setArg(0, buffer);
    device->queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(1), cl::NullRange);
    device->queue.enqueueReadBuffer(buffer, CL_TRUE, 0, n * sizeof(std::uint32_t), out.data());
  } catch (const cl::Error& e) {
    rethrow(e, device->info.label());
  }
  return out;
}

}  // namespace volcast::ocl
