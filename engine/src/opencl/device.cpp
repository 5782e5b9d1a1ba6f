// OpenCL platform and device discovery, selection and per-device contexts.
#include "opencl/device.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "io/temporaries.h"
#include "volcast/error.h"

namespace volcast {

namespace {

std::string device_type(cl_device_type t) {
  if (t & CL_DEVICE_TYPE_GPU) return "gpu";
  if (t & CL_DEVICE_TYPE_CPU) return "cpu";
  if (t & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  return "other";
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\0' || std::isspace(static_cast<unsigned char>(s.back())))) s.pop_back();
  return s;
}

struct Found {
  DeviceInfo info;
  cl::Device device;
};

// Every device of every platform, numbered; errors of a single platform are skipped.
std::vector<Found> discover() {
  // (PoCL's LLVM installs its SIGINT/SIGTERM handlers here: volcast's cleanup goes back on top)
  io::RuntimeSignalScope signals;
  std::vector<Found> found;
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error&) {
    return found;  // no ICD or no platform: no devices
  }
  for (const cl::Platform& platform : platforms) {
    std::vector<cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;
    }
    const std::string platform_name = trim(platform.getInfo<CL_PLATFORM_NAME>());
    for (const cl::Device& d : devices) {
      Found f;
      f.device = d;
      DeviceInfo& i = f.info;
      i.index = int(found.size());
      i.platform = platform_name;
      i.name = trim(d.getInfo<CL_DEVICE_NAME>());
      i.type = device_type(d.getInfo<CL_DEVICE_TYPE>());
      i.compute_units = d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
      i.global_memory = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
      i.max_allocation = d.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
      i.image_support = d.getInfo<CL_DEVICE_IMAGE_SUPPORT>() == CL_TRUE;
      i.double_support = d.getInfo<CL_DEVICE_DOUBLE_FP_CONFIG>() != 0;
      i.native_float_width = d.getInfo<CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT>();
      i.preferred_float_width = d.getInfo<CL_DEVICE_PREFERRED_VECTOR_WIDTH_FLOAT>();
      i.opencl_c_version = trim(d.getInfo<CL_DEVICE_OPENCL_C_VERSION>());
      i.driver_version = trim(d.getInfo<CL_DRIVER_VERSION>());
      found.push_back(std::move(f));
    }
  }
  return found;
}

std::mutex& discovery_mutex() {
  static std::mutex m;
  return m;
}

// Discovery runs once per process: devices do not come and go under a renderer.
const std::vector<Found>& devices_found() {
  std::lock_guard<std::mutex> lock(discovery_mutex());
  static const std::vector<Found> found = discover();
  return found;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

std::string listing(const std::vector<Found>& found) {
  if (found.empty()) return "no OpenCL device was found (is an ICD such as pocl-opencl-icd installed?)";
  std::string s = "devices found:";
  for (const Found& f : found) s += " [" + f.info.label() + "]";
  return s;
}

}  // namespace

std::string DeviceInfo::label() const { return std::to_string(index) + ": " + name + " (" + platform + ", " + type + ")"; }

bool opencl_compiled_in() { return true; }

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> out;
  for (const Found& f : devices_found()) out.push_back(f.info);
  return out;
}

DeviceInfo select_device(const std::string& spec_in) {
  const std::vector<Found>& found = devices_found();
  std::string spec = spec_in;
  if (spec.empty()) {
    const char* env = std::getenv("VOLCAST_DEVICE");
    if (env && *env) spec = env;
  }
  if (found.empty()) throw RuntimeError("no usable OpenCL device: " + listing(found));
  if (spec.empty()) {
    for (const Found& f : found)
      if (f.info.type == "gpu") return f.info;
    return found.front().info;
  }
  const bool numeric = std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c); });
  if (numeric) {
    const long index = std::strtol(spec.c_str(), nullptr, 10);
    if (index >= 0 && index < long(found.size())) return found[std::size_t(index)].info;
    throw RuntimeError("no OpenCL device with index " + spec + "; " + listing(found));
  }
  // A substring of the name, the platform or the OpenCL C version ("OpenCL C 1.2 PoCL")
  for (const Found& f : found)
    for (const std::string& field : {f.info.name, f.info.platform, f.info.opencl_c_version})
      if (lower(field).find(lower(spec)) != std::string::npos) return f.info;
  throw RuntimeError("no OpenCL device matches '" + spec + "'; " + listing(found));
}

std::vector<DeviceInfo> select_devices(const std::string& spec) {
  if (lower(spec) == "all") {
    std::vector<DeviceInfo> all;
    for (const Found& f : devices_found()) all.push_back(f.info);
    if (all.empty()) throw RuntimeError("no usable OpenCL device: " + listing(devices_found()));
    return all;
  }
  if (spec.find(',') == std::string::npos) return {select_device(spec)};
  std::vector<DeviceInfo> out;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = spec.find(',', begin);
    const std::string item = spec.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (item.empty()) throw RuntimeError("device list '" + spec + "': an empty item; expected specs separated by commas");
    try {
      out.push_back(select_device(item));
    } catch (const RuntimeError& e) {
      throw RuntimeError("device list '" + spec + "', item '" + item + "': " + e.what());
    }
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return out;
}

namespace ocl {

bool runs_inline(const DeviceInfo& info) {
  return info.platform == "Portable Computing Language" && info.name.rfind("basic", 0) == 0;
}

std::shared_ptr<DeviceContext> device_context(int index) {
  static std::mutex mutex;
  static std::map<int, std::shared_ptr<DeviceContext>> contexts;
  const std::vector<Found>& found = devices_found();
  if (index < 0 || index >= int(found.size())) throw RuntimeError("no OpenCL device with index " + std::to_string(index));
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = contexts[index];
  if (!slot) {
    const Found& f = found[std::size_t(index)];
    try {
      io::RuntimeSignalScope signals;
      auto ctx = std::make_shared<DeviceContext>();
      ctx->info = f.info;
      ctx->device = f.device;
      ctx->context = cl::Context(f.device);
      ctx->queue = cl::CommandQueue(ctx->context, f.device, CL_QUEUE_PROFILING_ENABLE);
      slot = ctx;
    } catch (const cl::Error& e) {
      rethrow(e, f.info.label());
    }
  }
  return slot;
}

}  // namespace ocl
}  // namespace volcast
