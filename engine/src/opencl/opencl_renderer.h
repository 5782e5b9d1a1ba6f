// The OpenCL renderer of one device: the frame. It asks the device volume for the voxels
// (device_volume.h), builds the kernel's parameters and tables (kernel_params.h,
// transfer_buffers.h, skipping.h), gets the program specialised to them (program_cache.h),
// dispatches it in tiles and reads the image back. multi_device.h splits a frame between
// several of these.
#pragma once

#include <chrono>

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <tuple>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "bricks.h"
#include "opencl/brick_cache.h"
#include "opencl/device.h"
#include "transfer_table.h"
#include "opencl/device_volume.h"
#include "opencl/transfer_buffers.h"
#include "volcast/renderer.h"

namespace volcast::ocl {

class OpenClRenderer final : public Renderer {
 public:
  OpenClRenderer(const OpenClOptions& options, int device_index);
  ~OpenClRenderer() override;

  std::string name() const override { return "opencl"; }
  void cancel() override { cancel_ = true; }
  using Renderer::render;
  RenderResult render(const Scene& scene, const ProgressFn& progress) override;
  void prefetch(const Scene& next) override;

  // Data-parallel frames (data_parallel.h): brick `index` of `grid` alone, marched from the
  // start state; returns every pixel's march state (kBrickStateFloats each)
  std::vector<float> march_brick(const Scene& scene, const BrickGrid& grid, int index, RenderStats& stats);
  // The image from the bricks' composited state, by the pass after the last brick, on the
  // kernel of the last march_brick (of the same scene)
  RenderResult finish_bricks(const Scene& scene, const std::vector<float>& state);

  // Renders only rows [begin, end) of later images (the multi-device renderer's share)
  void set_rows(int begin, int end) { rows_ = {begin, end}; }
  const DeviceInfo& device() const { return device_->info; }
  // What the last whole (unbricked) frame held, as allocated: its distinct device buffers
  // (CL_MEM_SIZE) and on the host the image and sample counts read back and a derived
  // volume; frame_budget.h counts the frame before it renders, at least this (a test holds it)
  std::uint64_t last_frame_bytes() const { return last_frame_bytes_; }

 private:
  struct Frame;
  struct Buffers;
  struct BrickFrame;
  struct BrickPass;
  // Brick `index` of `grid`: its frame prepared and bound over `state`, dispatched over its
  // footprint; returns the kernel's seconds
  double march_one(const Scene& scene, const Volume& sampled, BrickFrame& bf, const BrickGrid& grid, int index,
                   const cl::Buffer& state, BrickPass& pass, const ProgressFn& progress);
  // The brick of bf (its voxels set) prepared and bound over `state` into `pass`, then (where
  // `march`) dispatched over its footprint; returns the kernel's seconds
  double march_voxels(const Scene& scene, const BrickFrame& bf, const cl::Buffer& state, BrickPass& pass,
                      const ProgressFn& progress, bool march = true);
  // A volume streamed from its file (model 15.1): bricks read through the cache
  // (streamed_bricks.cpp)
  RenderResult render_streamed(const Scene& scene, const ProgressFn& progress);
  BrickCache stream_cache_;
  cl::Buffer start_state(const Scene& scene);
  RenderResult write_pass(const Scene& scene, BrickPass& pass, double& kernel_seconds);
  // The write pass and the frame's statistics over `base` (a streamed frame's counts): what a
  // bricked frame (bricked_frames.cpp, streamed_bricks.cpp) ends with
  RenderResult finish_bricked(const Scene& scene, BrickPass& pass, double kernel_seconds, double build_seconds,
                              std::uint64_t uploaded, const BrickGrid& grid, std::chrono::steady_clock::time_point start,
                              const RenderStats& base);
  std::unique_ptr<BrickPass> part_;  // the last march_brick's kernel, for finish_bricks
  RenderResult render_checked(const Scene& scene, const ProgressFn& progress);
  // Brick by brick (model 15): a volume whose device copy does not fit
  RenderResult render_bricked(const Scene& scene, const BrickGrid& grid, const ProgressFn& progress);
  // Several volumes (model 14): vc_raycast_volumes over every volume (float32, half or images), its
  // tables made by a VolumesTables and sent by send_volumes (several_volumes.cpp)
  RenderResult render_volumes(const Scene& scene, const ProgressFn& progress);
  struct VolumesTables;
  std::uint64_t send_volumes(const Scene& scene, VolumesTables& tables);
  RenderResult read_back(const Scene& scene, const cl::Buffer& image, const cl::Buffer& depth, const cl::Buffer& counts);
  Frame prepare(const Scene& scene, const BrickFrame* brick = nullptr);
  void preintegration(const Scene& scene, VcRenderParams& params);
  // (reuse_outputs: the whole frame's path, which reads its outputs back before the next)
  cl::Kernel bind(const Scene& scene, const Frame& frame, Buffers& buffers, int& tile_arg,
                  const cl::Buffer* brick_state = nullptr, bool reuse_outputs = false);
  // (over the pixels of `rect` only, where given)
  double dispatch(cl::Kernel& kernel, int first_tile_arg, int lanes, const Scene& scene, const ProgressFn& progress,
                  const PixelRect* rect = nullptr);

  OpenClOptions options_;
  std::pair<int, int> rows_{0, std::numeric_limits<int>::max()};
  // Adaptive dispatch (tile_size 0): the kernel seconds per pixel of the last dispatch() call,
  // the time one band aims at, a fresh renderer's first band, and the bounds on a band: a
  // call's first (the last call's rate may be a cheaper scene's) and its growth
  double seconds_per_pixel_ = 0;
  static constexpr double kDispatchSeconds = 0.25, kFirstBandPixels = 65536, kMaxFirstBandPixels = 1 << 20,
                          kBandGrowth = 4;
  std::shared_ptr<DeviceContext> device_;
  std::atomic<bool> cancel_{false};
  std::mutex render_mutex_;  // one render at a time: the device volume and tables are shared state
  // The last prefetch (Renderer::prefetch), until a frame of its volume takes it
  std::mutex prefetch_mutex_;
  std::shared_ptr<HostDerived> prefetched_;
  std::shared_ptr<HostDerived> take_prefetched(const Scene& scene);
  DeviceVolume volume_;
  struct TableCache {  // the last transfer table and what it was built from (model 5(d))
    TransferFunction transfer;
    double lo = 0, hi = 0, step = 0;
    int size = 0;
    std::optional<TransferTable> table;
  } table_cache_;
  // Several volumes (model 14): their voxels on the device (float32 or half in one buffer, or
  // an image each) and their precomputed gradients where a frame asked, kept while they stay
  struct VolumesUpload {
    std::vector<std::tuple<const Volume*, const std::byte*, std::uint64_t>> key;
    cl::Buffer voxels, gradients;     // (gradients: none until a frame precomputes them)
    std::vector<cl::Image3D> images;  // the image sampler's, a volume each
    std::vector<BlockRanges> ranges;  // each volume's, for its transparent blocks a frame
    std::vector<double> unscale;      // each volume's gradients' 1 / (2 s)
    std::vector<float> image_scales;  // each image's read scale
    bool bspline = false;             // the voxels are the volumes' B-spline coefficients
    bool half = false;                // ... rounded to half, held as halves
    bool image = false;               // ... in images
  } volumes_;
  // The output buffers of the last whole (unbricked) frame, reused by the next of the same
  // size: fresh ones cost a page fault per 4 KiB written (at 1024^2 about 24 MiB a frame)
  struct Outputs {
    std::size_t pixels = 0;
    cl::Buffer image, depth, counts;
  } outputs_;
  std::uint64_t last_frame_bytes_ = 0, read_back_bytes_ = 0;  // (last_frame_bytes; read_back's host side)
  struct Preintegration {  // the last pre-integration table and what it was built from
    std::optional<PreintegrationKey> key;
    cl::Buffer buffer;
    int size = 0;
    double lo = 0, scale = 0;
  } preint_;
};

}  // namespace volcast::ocl
