// Builds OpenCL programs and keeps them per (device, source, options) for the process.
#pragma once

#include <string>

#include "opencl/device.h"

namespace volcast::ocl {

struct BuiltProgram {
  cl::Program program;
  double build_seconds = 0;  // the time of the build that made it (0 if it came from the cache)
  bool from_cache = false;
};

// The program of `source` (named `source_name` in messages) built for the device with
// `options`. A build failure throws RuntimeError with the device, the options and the full
// build log. Thread-safe.
BuiltProgram get_program(const DeviceContext& device, const std::string& source_name, const char* source,
                         const std::string& options);

}  // namespace volcast::ocl
