// The process-wide program cache.
#include "opencl/program_cache.h"

#include <chrono>
#include <map>
#include <mutex>
#include <tuple>

#include "io/temporaries.h"
#include "volcast/error.h"

namespace volcast::ocl {

BuiltProgram get_program(const DeviceContext& device, const std::string& source_name, const char* source,
                         const std::string& options) {
  using Key = std::tuple<cl_device_id, const char*, std::string>;
  static std::mutex mutex;
  static std::map<Key, cl::Program> cache;
  const Key key{device.device(), source, options};
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(key); it != cache.end()) return {it->second, 0.0, true};

  // The options are recorded in the program source too, so a dumped source says how it was built
  const std::string text = "/* volcast build options: " + options + " */\n" + source;
  cl::Program program;
  const auto start = std::chrono::steady_clock::now();
  try {
    program = cl::Program(device.context, text);
    io::RuntimeSignalScope signals;  // (the compiler may install its handlers: temporaries.h)
    program.build({device.device}, options.c_str());
  } catch (const cl::Error& e) {
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device.device);
    } catch (const cl::Error&) {
      log = "(no build log available)";
    }
    throw RuntimeError("OpenCL build of " + source_name + " failed with " + error_name(e.err()) + " on " +
                       device.info.label() + "\nbuild options: " + options + "\nbuild log:\n" + log);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cache.emplace(key, program);
  return {program, seconds, false};
}

}  // namespace volcast::ocl
