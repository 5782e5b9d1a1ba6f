// Per-device OpenCL state shared within a process: the device, a context and a profiling
// queue, created on first use and kept.
#pragma once

#include <memory>
#include <string>

#include "opencl/cl.h"
#include "volcast/devices.h"

namespace volcast::ocl {

struct DeviceContext {
  DeviceInfo info;
  cl::Device device;
  cl::Context context;
  cl::CommandQueue queue;  // in-order, profiling enabled
};

// The context of device `index` (as numbered by list_devices()). Thread-safe.
std::shared_ptr<DeviceContext> device_context(int index);

}  // namespace volcast::ocl
