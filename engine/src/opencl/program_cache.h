// Builds OpenCL programs and keeps them per (device, source, options) for the process.
#pragma once

#include <string>

#include "opencl/device.h"

namespace volcast::ocl {

struct BuiltProgram {
  cl::Program program;
  double build_seconds = 0;  // the time of the build that made it (0 if it came from the cache)
  bool from_cache = false;  // kept by this process
  bool from_disk = false;   // loaded from the binaries another process kept (program_store.h)
};

// The program of `source` (named `source_name` in messages) built for the device with
// `options`. A build failure throws RuntimeError with the device, the options and the full
// build log. Thread-safe. A program not yet built in this process is loaded from the
// binary store (program_store.h) where one is kept for it, else built from source and kept there.
BuiltProgram get_program(const DeviceContext& device, const std::string& source_name, const char* source,
                         const std::string& options);

// The same without the process's cache: from the binary store where it keeps this program
// for the device, else from source, then kept there (tests call it to see the store at work)
BuiltProgram build_program(const DeviceContext& device, const std::string& source_name, const std::string& source,
                           const std::string& options);

}  // namespace volcast::ocl
