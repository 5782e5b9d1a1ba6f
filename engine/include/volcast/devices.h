// OpenCL device discovery and selection, without OpenCL types.
//
// Devices are numbered in platform order, then device order within a platform: the
// numbering `volcast devices` prints and `--device N` takes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace volcast {

struct DeviceInfo {
  int index = -1;
  std::string platform;
  std::string name;
  std::string type;  // "cpu", "gpu", "accelerator", "other"
  unsigned compute_units = 0;
  std::uint64_t global_memory = 0;   // bytes
  std::uint64_t max_allocation = 0;  // bytes, CL_DEVICE_MAX_MEM_ALLOC_SIZE
  bool image_support = false;
  bool double_support = false;
  // Floats in the device's vector registers (CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT; PoCL's
  // pthread-skylake-avx512 reports 16) and the width it prefers for kernels
  // (CL_DEVICE_PREFERRED_VECTOR_WIDTH_FLOAT): the packet drivers' lanes follow them
  // (OpenClOptions::packet_lanes)
  unsigned native_float_width = 0, preferred_float_width = 0;
  std::string opencl_c_version;  // e.g. "OpenCL C 1.2 pocl"
  std::string driver_version;

  // "0: pthread-skylake-avx512 (Portable Computing Language, cpu)"
  std::string label() const;
};

// True when this build has the OpenCL backend.
bool opencl_compiled_in();

// Every OpenCL device found; empty when there is no platform (never throws for that).
std::vector<DeviceInfo> list_devices();

// Picks a device from `spec`: a decimal index, or a case-insensitive substring of the name,
// the platform or the OpenCL C version (so "pocl" finds PoCL's CPU device). An empty spec uses the VOLCAST_DEVICE environment variable, and when that is
// unset too the first GPU, else the first device. Throws RuntimeError listing the devices
// found when nothing matches or there is no device.
DeviceInfo select_device(const std::string& spec);

// Several devices: "all" (every device found), or a comma-separated list of specs as
// select_device takes them ("0,1", "pocl,nvidia"; a device may be listed twice); anything
// else is one device. Throws RuntimeError as select_device does, naming the list item.
std::vector<DeviceInfo> select_devices(const std::string& spec);

}  // namespace volcast
