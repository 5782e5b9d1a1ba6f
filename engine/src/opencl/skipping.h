// Empty-space skipping for the OpenCL kernel (docs/model.md section 6), in the manner of
// Open VKL's grid accelerator: the value range of every block of the sampled volume, made
// once per volume and block side, and per frame the blocks in which every sample is
// transparent under the scene's transfer function (or holds no iso crossing), the box of
// the others, and whether rays test blocks along the way. Free of OpenCL: the kernel gets
// the plan's flags and numbers as they are.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "transfer_table.h"
#include "volcast/scene.h"

namespace volcast::ocl {

// The value range of every block of `side` voxels: over voxels [b side - 1, (b + 1) side + 1]
// per axis, clamped to the volume: the reach of every filter for samples whose voxel
// coordinate falls in the block.
struct BlockRanges {
  int side = 0;
  std::uint64_t nx = 0, ny = 0, nz = 0;
  std::vector<float> lo, hi;
};
// Slabs of z on `threads` threads (0: the machine's, parallel_for.h), the same bits on any number.
BlockRanges block_ranges(const Volume& v, int side, int threads = 0);
// How many times block_ranges has run in this process (tests: what a frame makes again)
std::uint64_t block_ranges_made();

// 1 for the blocks in which every sample is transparent under this transfer function (asked
// of the public model, TransferFunction::max_opacity_on, with the control points as the
// float kernel gets them), no node of the transfer table its values reach has opacity, or,
// for isosurfaces, every sample lies on one side of the iso value. The value interval is
// widened for what the float kernel may compute beyond the voxels (Catmull-Rom's negative
// weights, and a relative 1e-5 for rounding). Each flag is its block's range's alone (control
// points: in slabs of blocks on the host's threads, the same flags on any number).
std::vector<std::uint8_t> empty_blocks(const BlockRanges& r, const Scene& scene, const TransferTable* table,
                                       const std::vector<TransferTable>* slot_tables = nullptr);

// Skipping applies to composite rays with post-classification (a pre-integrated segment
// spans two samples, so one transparent end says nothing about the segment), their shadow
// rays, and isosurface searches (primary, shadow and Whitted rays)
bool skipping(const Scene& scene);

// Whether rays also test the blocks they cross, beyond clipping to the box of the
// non-transparent blocks (one slab test per ray). A test is paid at every block a ray
// crosses and saves only the samples in transparent blocks inside the box
// (docs/performance.md): so it is made when at least 30% of the box's blocks are
// transparent, or a fifth where samples are expensive (shaded or tricubic).
bool skip_in_ray(const Scene& scene, double transparent_fraction_in_box);

// What the kernel gets for one frame
struct SkipPlan {
  // per block: 1 transparent; when in_ray the 8 octants' distances (octant_skip_distances)
  std::vector<std::uint8_t> flags = {0};
  int shift = -1;  // log2 of the block side; -1: no skipping
  int blocks_x = 0, blocks_y = 0;
  std::int64_t blocks = 0;  // blocks_x blocks_y blocks_z: one octant's flags
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the non-transparent blocks' box (voxel coordinates)
  bool in_ray = false;
};

// What a plan is made from: a frame whose inputs equal the last frame's reuses its plan
// (a camera move, a steady frame), so the blocks are classified once per transfer function
struct SkipPlanInputs {
  const Volume* sampled = nullptr;
  int side = 0, along = 0;
  TransferFunction transfer;
  // The scene's LabelTransfer (immutable: a new one is a new object), held so that no new one
  // is made where it was while it is the last plan's
  std::shared_ptr<const LabelTransfer> by_label;
  RenderMode mode = RenderMode::composite;
  Classification classification = Classification::post;
  double iso_value = 0;
  Interpolation interpolation = Interpolation::trilinear;
  bool shading = false;
  struct Table {  // what the flags read of a transfer table
    int size = 0;
    double x_lo = 0, scale = 0;
    std::vector<double> rgba;
    bool operator==(const Table& o) const { return size == o.size && x_lo == o.x_lo && scale == o.scale && rgba == o.rgba; }
  };
  std::vector<Table> tables;  // the frame's table, or each label slot's
  bool same_as(const SkipPlanInputs& o) const;
};

class EmptySpaceSkipping {
 public:
  // Forgets the block ranges and the last plan (a new volume was uploaded)
  void reset() {
    ranges_ = BlockRanges();
    last_.reset();
  }
  // Takes block ranges made ahead of the frame (of the sampled volume now uploaded)
  void adopt(BlockRanges ranges) { ranges_ = std::move(ranges); }
  // The plan for this frame over `sampled` (what the kernel samples); `along` is
  // OpenClOptions::skip_along_rays (-1: skip_in_ray decides, 0: never, 1: always)
  // `slot_tables`: by label (model 5(g)), each slot's table (null: untabulated)
  SkipPlan plan(const Scene& scene, const Volume& sampled, const TransferTable* table, int along,
                const std::vector<TransferTable>* slot_tables = nullptr);

 private:
  BlockRanges ranges_;  // of the sampled volume (side 0: not made yet)
  struct Last {
    SkipPlanInputs inputs;
    SkipPlan plan;
    // its blocks' flags before the distances (an edit that leaves them, as a new opacity
    // often does, takes the distances made from them)
    std::vector<std::uint8_t> transparent;
  };
  std::optional<Last> last_;  // the last frame's plan and what it was made from
};

// The side of a uniform block in voxels: VC_BLOCK_SHIFT in kernels/shared/raycast_params.h
constexpr std::uint64_t kUniformBlock = 8;
// 1 for the blocks of kUniformBlock voxels where every voxel within the reach of the
// trilinear gradient stencil holds the same value (shaded composites skip the gradient);
// slabs of blocks on `threads` threads (0: the machine's), the same bits on any number
std::vector<std::uint8_t> uniform_blocks(const Volume& v, std::uint64_t bx, std::uint64_t by, std::uint64_t bz,
                                         int threads = 0);

}  // namespace volcast::ocl
