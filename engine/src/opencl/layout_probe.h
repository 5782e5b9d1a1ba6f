// Asks a device how its OpenCL C compiler lays out the shared parameter struct.
#pragma once

#include <cstdint>
#include <vector>

namespace volcast::ocl {

// sizeof(VcRenderParams) then the offset of each member in VC_RENDER_PARAMS_MEMBERS order,
// as compiled for device `index`.
std::vector<std::uint32_t> device_params_layout(int index);

// The same numbers as this host compiler lays the struct out.
std::vector<std::uint32_t> host_params_layout();

}  // namespace volcast::ocl
