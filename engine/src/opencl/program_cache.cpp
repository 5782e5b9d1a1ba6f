// The process-wide program cache, over the binaries kept on disk (program_store.h).
#include "opencl/program_cache.h"

#include <chrono>
#include <map>
#include <mutex>
#include <tuple>

#include "io/temporaries.h"
#include "opencl/program_store.h"
#include "volcast/error.h"

namespace volcast::ocl {

namespace {

// The program the store keeps for `key`, built for the device; a null program where none is
// kept or the runtime no longer takes it
cl::Program from_store(const DeviceContext& device, const std::string& store, const ProgramKey& key,
                       const std::string& options) {
  const auto binary = load_program_binary(store, key);
  if (!binary) return {};
  try {
    cl::Program program(device.context, {device.device}, cl::Program::Binaries{*binary});
    io::RuntimeSignalScope signals;
    program.build({device.device}, options.c_str());
    return program;
  } catch (const cl::Error&) {
    return {};
  }
}

cl::Program from_source(const DeviceContext& device, const std::string& source_name, const std::string& text,
                        const std::string& options) {
  cl::Program program;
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
  return program;
}

}  // namespace

BuiltProgram build_program(const DeviceContext& device, const std::string& source_name, const std::string& source,
                           const std::string& options) {
  // The options are recorded in the program source too, so a dumped source says how it was built
  const std::string text = "/* volcast build options: " + options + " */\n" + source;
  const auto start = std::chrono::steady_clock::now();
  const std::string store = program_store_dir();
  const DeviceInfo& info = device.info;
  const ProgramKey key =
      program_key(info.platform + "\n" + info.name + "\n" + info.driver_version + "\n" + info.opencl_c_version, options, text);
  BuiltProgram built;
  built.program = from_store(device, store, key, options);
  built.from_disk = built.program() != nullptr;
  if (!built.from_disk) {
    built.program = from_source(device, source_name, text, options);
    if (!store.empty()) {
      try {
        const std::vector<std::vector<unsigned char>> binaries = built.program.getInfo<CL_PROGRAM_BINARIES>();
        if (binaries.size() == 1) store_program_binary(store, key, binaries.front());
      } catch (const cl::Error&) {
        // (a runtime that gives no binary: nothing kept)
      }
    }
  }
  built.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return built;
}

BuiltProgram get_program(const DeviceContext& device, const std::string& source_name, const char* source,
                         const std::string& options) {
  using Key = std::tuple<cl_device_id, const char*, std::string>;
  static std::mutex mutex;
  static std::map<Key, cl::Program> cache;
  const Key key{device.device(), source, options};
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(key); it != cache.end()) return {it->second, 0.0, true, false};
  BuiltProgram built = build_program(device, source_name, source, options);
  cache.emplace(key, built.program);
  return built;
}

}  // namespace volcast::ocl
