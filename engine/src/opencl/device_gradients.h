// Precomputed gradients (docs/model.md section 7) made on the device, from the voxel buffer
// the kernel samples (kernels/gradients.cl): the bits build_gradient_volume makes on the
// host, without the host array and its copy (a 256^3 volume's gradients are 128 MiB).
#pragma once

#include <cstdint>
#include <optional>

#include "opencl/device.h"
#include "volcast/volume.h"

namespace volcast::ocl {

// The gradient buffer of the voxels in `voxels` (the device copy of `sampled`, in `dtype`, a
// VC_DTYPE_* code: half floats under storage half) at scale `scale` (a power of two), or
// nothing where the device path does not apply (the scale beyond float's normal range) and
// the host builds them. `spare` (a buffer of the same size, else null) is written instead
// of a new one. Waits for the kernel.
std::optional<cl::Buffer> device_gradients(const DeviceContext& device, const cl::Buffer& voxels, int dtype,
                                           const Dims& dims, double scale, cl::Buffer spare);

// How many gradient volumes device_gradients has made in this process (tests: what a frame
// makes again)
std::uint64_t device_gradient_volumes_made();

}  // namespace volcast::ocl
