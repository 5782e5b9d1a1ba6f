// The kernel's view of a scene: the parameter block (kernels/shared/raycast_params.h), the
// light table, the build options that specialise the program, and whether the packet
// kernel covers the frame.
#pragma once

#include <string>
#include <vector>

#include "../../../kernels/shared/raycast_params.h"
#include "volcast/devices.h"
#include "volcast/scene.h"

namespace volcast::ocl {

// The VC_DTYPE_* of a voxel type
int dtype_code(DataType t);

// The parameter block of docs/model.md's quantities for this scene (camera frame in double,
// then stored as float: the kernel's arithmetic is float). The frame fills in what depends
// on the upload and the tables (image scale, table, skipping, gradients, pre-integration).
VcRenderParams make_params(const Scene& s);

// Two float4 per light: (position or the direction towards the light, type), (intensity);
// then, with ambient occlusion, one float4 (x, y, z, 0) per occlusion direction
std::vector<float> light_table(const Scene& s);

// Build options: the voxel type always; with specialisation every feature switch too.
// `dtype` is the VC_DTYPE_* of the buffer the kernel samples; `image` the sampler image.
std::string build_options(const VcRenderParams& p, int dtype, bool image, bool specialise, KernelMath math);

// Whether the packet kernel (vc_raycast_packets, 8 or 16 rays per work-item in vector lanes)
// covers the frame: composite, labels or control points (tabulated or not, post- or
// pre-classified, model 5(e); not 2D boxes, by label only tabulated), nearest or trilinear
// from a buffer, product accumulation, 32-bit voxel indices and short axes
bool packets_cover(const VcRenderParams& p, bool image);

// The packet drivers' rays per work-item on `device` (-DVC_LANES): `requested` (OpenClOptions::
// packet_lanes) when 8 or 16; 0 picks by the device, 16 where its native or preferred float
// vector width is 16 or more, else 8 (docs/performance.md, "16 lanes"). Throws RuntimeError
// for any other value.
int packet_lanes(const DeviceInfo& device, int requested);

}  // namespace volcast::ocl
