#pragma once
// Batches of frames from one scene (README, "batches of frames"; issue 15 item 3): an orbit,
// a sweep of a render setting or of the transfer function, or the time steps of a series.
// Frame i is a function of the scene as loaded and of i only, so a batch split among
// processes (`volcast render --frames SPEC --shard K/N`, the Dask batch of
// python/volcast_batch.py) renders the frames a serial run renders, bit for bit.
//
//   orbit:N[:DEGREES]  the eye turned about the axis through camera.center along camera.up
//                      by DEGREES * i / N (default 360), the lights turned with it (a
//                      turntable: the volume seems to spin under a fixed rig)
//   KEY:A:B:N          the render setting KEY (a number or integer key of "render") from A to
//                      B in N frames, ends included: A + (B - A) * i / (N - 1); an integer
//                      key's ends are whole numbers in its range, the frames between take
//                      the nearest integer
//   shift:A:B:N        the transfer function (control points, or 2D boxes' value bounds)
//                      slid along the value axis by A to B, ends included, as dragging a
//                      window's level
//   time               every step of the scene's time series (the same as --time all; one
//                      frame for a volume that is not a series)
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast {

class FrameBatch {
 public:
  // Parses SPEC for `scene` (as loaded, with the command line's settings applied); throws
  // InputError naming what is wrong in it (where: "--frames", say)
  FrameBatch(const std::string& spec, const Scene& scene, const std::string& where = "frames");

  int count() const { return count_; }
  // Whether frame i is time step i (the batch "time"); else every frame keeps the scene's step
  bool steps_time() const { return kind_ == Kind::time; }
  const std::string& spec() const { return spec_; }
  // What frame i shows, for a log line: "orbit 90 degrees", "render.iso_value 120", ...
  std::string describe(int i) const;
  // Sets frame i's camera, lights, setting, transfer function or time step in `scene` (the
  // scene the batch was made from, or one that frames of this batch were applied to)
  void apply(Scene& scene, int i, std::vector<std::string>* warnings = nullptr) const;

 private:
  enum class Kind { orbit, setting, shift, time };
  Kind kind_ = Kind::orbit;
  std::string spec_, where_, key_;
  int count_ = 0;
  bool integer_ = false;
  double a_ = 0, b_ = 0, degrees_ = 360;
  Camera camera_;             // the scene's own camera and lights (orbit)
  std::vector<Light> lights_;
  TransferFunction transfer_;  // the scene's own transfer function (shift)

  double value(int i) const;  // the setting's or the shift's value at frame i
};

// One frame of render_frames: its position in the frames given, its number in the batch (its
// time step without a batch), the image, the warnings of applying it (a time step's read), and
// whether a time step was read for it and how long the frame waited for that read (what the
// read-ahead left of it)
struct RenderedFrame {
  std::size_t position = 0;
  int index = 0;
  RenderResult result;
  std::vector<std::string> warnings;
  bool read = false;
  double read_seconds = 0;
};

// Renders `frames` of `batch` (null: the scene's time steps `frames`) from `scene` in order,
// each through render_passes after applying it (FrameBatch::apply, or set_time), and calls
// `done` with each on this thread (`scene` is then that frame's, and `done` must not change
// it). While a frame renders, the next frame's time step, where it is another, is read
// (TimeSeries::read) and prefetched (Renderer::prefetch) on another thread: the images are
// those of applying and rendering each frame in turn, and a read's error is thrown at the
// frame that needs the step, as without the read-ahead. `progress` gets the frame's position
// and its own progress (0 to 1).
using FrameDoneFn = std::function<void(RenderedFrame&)>;
using FrameProgressFn = std::function<void(std::size_t position, double progress)>;
void render_frames(Renderer& renderer, Scene& scene, const FrameBatch* batch, const std::vector<int>& frames,
                   const FrameDoneFn& done, const FrameProgressFn& progress = {});

// The frames of a batch of `count` that shard K of N renders: i = K, K + N, K + 2N, ...
// (round robin, so the shards' costs stay even along an orbit). Throws InputError unless
// TEXT is "K/N" with 0 <= K < N.
struct Shard {
  int index = 0, count = 1;
};
Shard parse_shard(const std::string& text, const std::string& where = "--shard");
std::vector<int> shard_frames(int count, const Shard& shard);

}  // namespace volcast
