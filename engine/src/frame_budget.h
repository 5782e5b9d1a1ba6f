// What a frame holds and costs, counted before it renders: its buffers against the memory
// budget (check_fits_in_memory), and on the scalar renderer its samples against a cap.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volcast/scene.h"

namespace volcast {

// One buffer a frame holds at its peak: what it is and its bytes
struct FrameBuffer {
  std::string what;
  std::uint64_t bytes = 0;
};

// Every buffer a frame of `scene` holds at its peak (docs/input-errors.md, "the frame's
// buffers"). The scalar renderer (device_copies false): the image (RGBA and depth, 20 bytes
// a pixel), the precomputed gradients (8 a voxel). The OpenCL renderer (device_copies true;
// on a CPU device its buffers are host memory too): the device's image, depth and sample
// counts (24 bytes a pixel, kept for the next frame of the same size), the host's image and
// the counts read back (24), the voxels as sampled on the device and a derived float32
// copy on the host (B-spline coefficients, half-rounded values), the gradients on both
// sides (16 a voxel), the label slots (1), the host layer's copies, and an allowance for the
// tables, block flags and parameters. The EXR writer's half copy (--half, 8 bytes a pixel)
// comes after the frame and is not counted.
std::vector<FrameBuffer> frame_buffers(const Scene& scene, bool device_copies);
std::uint64_t frame_bytes(const Scene& scene, bool device_copies);  // their sum

// The bytes one voxel takes on the device (model 15): as sampled (section 4), the
// precomputed gradients (section 7) and the label slots (5(g)); `largest` the largest of the
// allocations per voxel
struct VoxelBytes {
  std::uint64_t total = 0, largest = 0;
};
VoxelBytes device_bytes_per_voxel(const Scene& scene);

// The primary samples a frame takes, about: the sum over its pixels' rays of the chord
// through the volume's box over render.step, from at most 128 x 128 rays spread over the
// image (each standing for its share of the pixels)
double estimate_frame_samples(const Scene& scene);

// The scalar renderer's cap on a frame's primary samples (tens of seconds to minutes on a
// few cores): 2^31, or VOLCAST_MAX_FRAME_SAMPLES (an integer > 0) where set
double max_frame_samples();
constexpr double kMaxFrameSamples = 2147483648.0;

// Throws InputError naming render.step when the frame's estimated samples exceed
// max_frame_samples(), with both numbers, before anything renders
void check_frame_cost(const Scene& scene);

}  // namespace volcast
