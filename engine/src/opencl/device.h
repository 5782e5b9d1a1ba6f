// Per-device OpenCL state shared within a process: the device, a context and a profiling
// queue, created on first use and kept.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "opencl/cl.h"
#include "volcast/devices.h"

namespace volcast::ocl {

struct DeviceContext {
  DeviceInfo info;
  cl::Device device;
  cl::Context context;
  cl::CommandQueue queue;  // in-order, profiling enabled
  // On a device that runs commands inline (runs_inline), the frames of every renderer in the
  // process take turns through this: two threads' frames on PoCL's basic device at once
  // deadlocked inside PoCL (pocl_update_event_running, the api suite's threaded case)
  std::mutex turn;
};

// PoCL's basic device, which runs each command in the thread that enqueues it
bool runs_inline(const DeviceInfo& info);

// The context of device `index` (as numbered by list_devices()). Thread-safe.
std::shared_ptr<DeviceContext> device_context(int index);

}  // namespace volcast::ocl
