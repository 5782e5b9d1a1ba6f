// Precomputed gradients made on the device (device_gradients.h).
#include "opencl/device_gradients.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "opencl/kernel_params.h"
#include "opencl/program_cache.h"

namespace volcast::ocl {

extern const char* const kKernel_gradients;

namespace {
std::atomic<std::uint64_t> made{0};
}  // namespace

std::uint64_t device_gradient_volumes_made() { return made; }

std::optional<cl::Buffer> device_gradients(const DeviceContext& device, const cl::Buffer& voxels, int dtype,
                                           const Dims& dims, double scale, cl::Buffer spare) {
  // (the kernel scales in float: exact for a power of two within float's normal range)
  if (!(scale >= double(std::numeric_limits<float>::min()) && scale <= double(std::numeric_limits<float>::max())))
    return std::nullopt;
  for (const std::uint64_t n : dims)
    if (n == 0 || n > std::numeric_limits<cl_uint>::max()) return std::nullopt;
  const char* voxel = dtype == VC_DTYPE_UINT8 ? "uchar" : dtype == VC_DTYPE_UINT16 ? "ushort"
                      : dtype == VC_DTYPE_INT16 ? "short" : dtype == VC_DTYPE_FLOAT32 ? "float" : nullptr;
  if (!voxel && dtype != VC_DTYPE_HALF) return std::nullopt;
  const std::string options = std::string("-cl-std=CL1.2 ") + (voxel ? std::string("-DVC_VOXEL=") + voxel : "-DVC_VOXEL_HALF=1");
  const BuiltProgram built = get_program(device, "kernels/gradients.cl", kKernel_gradients, options);
  const std::size_t bytes = std::size_t(dims[0] * dims[1] * dims[2] * 8);
  cl::Buffer out = spare() && spare.getInfo<CL_MEM_SIZE>() == bytes ? std::move(spare)
                                                                      : cl::Buffer(device.context, CL_MEM_READ_WRITE, bytes);
  cl::Kernel kernel(built.program, "vc_gradients");
  kernel.setArg(0, voxels);
  kernel.setArg(1, out);
  kernel.setArg(2, cl_uint(dims[0]));
  kernel.setArg(3, cl_uint(dims[1]));
  kernel.setArg(4, cl_uint(dims[2]));
  kernel.setArg(5, cl_float(scale));
  // (waited on by its event, as every dispatch is: the queue is shared by the renderers of
  // this device, on any threads)
  cl::Event done;
  device.queue.enqueueNDRangeKernel(kernel, cl::NullRange,
                                    cl::NDRange(std::size_t(dims[0]), std::size_t(dims[1]), std::size_t(dims[2])), cl::NullRange,
                                    nullptr, &done);
  done.wait();
  ++made;
  return out;
}

}  // namespace volcast::ocl
