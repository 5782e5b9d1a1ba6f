// What an OpenCL frame holds (opencl_renderer.cpp and bricked_frames.cpp): the parameters
// and tables it dispatches, its buffers, and a bricked frame's bricks and passes.
#pragma once

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bricks.h"
#include "opencl/cl.h"
#include "opencl/opencl_renderer.h"
#include "opencl/program_cache.h"
#include "opencl/skipping.h"
#include "opencl/kernel_params.h"
#include "transfer_table.h"

namespace volcast::ocl {

// What one frame dispatches: the parameters, the tables they index, the program
struct OpenClRenderer::Frame {
  VcRenderParams params;
  std::optional<TransferTable> table;  // the tabulated classification of control points (model 5(d))
  std::vector<TransferTable> slot_tables;  // by label (model 5(g)): each slot's, `table` slot 0's
  SkipPlan skip;
  bool packets = false;     // vc_raycast_packets, `lanes` rays per work-item
  int lanes = 1;            // rays per work-item: 1, or the packets' 8 or 16 (packet_lanes)
  bool need_blocks = false;  // the uniform-block flags (shaded composites)
  std::string options;
  BuiltProgram built;
  std::uint64_t upload_bytes = 0;
};

// One brick of a bricked frame (model 15): its voxels as sampled, the whole volume's ranges
// and gradient scale, its place in the grid and in the order
struct OpenClRenderer::BrickFrame {
  std::shared_ptr<const Volume> voxels;
  std::pair<double, double> value_range{0, 0}, sample_range{0, 0};
  double gradient_scale = 0;
  Brick brick;
};

// The frame's buffers, alive until the image is read back
struct OpenClRenderer::Buffers {
  cl::Buffer params, values, colors, full_step, log1m, lights, empty, image, depth, counts, preint, blocks, gradients;
  cl::Buffer label_slots, slot_points;  // by label (model 5(g)): each voxel's slot, each slot's control points
  cl::Buffer host_depth, host_rgba;  // the host's opaque geometry (model 10), or one-element stand-ins
  cl::Buffer brick_state;  // a one-element stand-in where the frame is not bricked
};

// One brick's pass: its frame, buffers and bound kernel
struct OpenClRenderer::BrickPass {
  Frame f;
  Buffers b;
  cl::Kernel kernel;
  int tile_arg = 0;
  cl::Buffer state;
  int width = 0, height = 0;
};


// The ray-cast kernel's source, embedded at build time (kernels/raycast.cl and its parts)
extern const char* const kKernel_raycast;

// A read-only device copy of `data`
template <class T>
cl::Buffer input_buffer(cl::Context& ctx, const std::vector<T>& data) {
  return cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, data.size() * sizeof(T), const_cast<T*>(data.data()));
}

// The bytes of the distinct memory objects among `mems` (CL_MEM_SIZE): shared ones once
inline std::uint64_t distinct_bytes(std::initializer_list<const cl::Memory*> mems) {
  std::vector<cl_mem> seen;
  std::uint64_t sum = 0;
  for (const cl::Memory* m : mems) {
    if (!(*m)() || std::find(seen.begin(), seen.end(), (*m)()) != seen.end()) continue;
    seen.push_back((*m)());
    sum += m->getInfo<CL_MEM_SIZE>();
  }
  return sum;
}

}  // namespace volcast::ocl
