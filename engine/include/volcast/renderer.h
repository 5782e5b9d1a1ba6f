// The renderer interface: every backend (scalar reference, OpenCL) renders a Scene into an
// Image that follows docs/model.md.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast {

struct RenderStats {
  std::uint64_t samples = 0;   // segments composited over all pixels
  double seconds = 0;          // wall time of the render (uploads and read-back included)
  double kernel_seconds = 0;   // OpenCL: device time of the kernels, from profiling events
  double build_seconds = 0;    // OpenCL: program build time (0 when the program was cached)
  std::uint64_t upload_bytes = 0;  // OpenCL: voxel bytes sent to the device for this frame (0 when reused)
  std::string backend;         // "scalar", "opencl"
  std::string device;          // e.g. "cpu (2 threads, double)"
  std::string build_options;   // OpenCL: the program's build options
  std::string bricks;          // OpenCL: the brick grid ("2x2x2") of a bricked frame (docs/model.md 15), else ""
  // OpenCL, a volume streamed from its file (docs/model.md 15.1): the bricks read from the file
  // this frame, those skipped unread (transparent by their value range), the voxel bytes read,
  // and the most bytes the host brick cache held during the frame within its bound `cache_bytes`
  std::uint64_t bricks_read = 0, bricks_skipped = 0, bytes_read = 0, cache_peak_bytes = 0, cache_bytes = 0;
};

struct RenderResult {
  Image image;  // metadata: renderer, device, step, interpolation, early_termination, ...
  RenderStats stats;
};

// Called with the fraction of the image done, in [0, 1]; calls are serialised (never two
// at once) but may come from a rendering thread. An exception it throws stops that render
// (only that one) and propagates from render().
using ProgressFn = std::function<void(double fraction)>;

// Thread safety: a Renderer renders one scene at a time; concurrent render() calls on one
// object are serialised (OpenCL) or independent (scalar). cancel() may be called from any
// thread. Different Renderer objects may render concurrently. A scene (and its volume) must
// not change while a render reads it.
//
// Reuse: the OpenCL renderer keeps the last volume it rendered on the device (and the
// tables derived from it) and uploads again only for another volume, a new
// Volume::generation() or other sampling settings; a new camera, transfer function, lights
// or step reuse it. It holds a reference to that volume until it renders another.
class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string name() const = 0;
  // Throws InputError for a scene the model rejects, RuntimeError for device failures and
  // Cancelled when cancel() stopped it.
  virtual RenderResult render(const Scene& scene, const ProgressFn& progress = {}) = 0;
  // Makes on the host, ahead of its frame, what a frame of `next` derives from its volume (the
  // OpenCL renderer: the voxels as sampled, their half floats, the skipping block ranges and
  // plan, uniform blocks, and the precomputed gradients of the image sampler (those of a voxel
  // buffer are made on the device at the frame); the scalar renderer nothing), so that the frame
  // of that volume only uploads them. May run on another thread while render() runs (a batch
  // of time steps prefetches the next step during the current frame: render_frames in
  // volcast/frames.h). Keeps the last; no image changes. Throws what the making throws.
  virtual void prefetch(const Scene& next) { (void)next; }
  // The same over a host's opaque geometry (docs/model.md section 10; Scene::host): rays stop
  // at `host->depth`, the volume composites over `host->rgba`. Throws InputError for a layer
  // of the wrong size or with bad values (HostLayer::validate).
  RenderResult render(const Scene& scene, std::shared_ptr<const HostLayer> host, const ProgressFn& progress = {});
  // Renders into host memory: `rgba` receives width x height pixels of 4 floats
  // (premultiplied, row 0 at the top), rows `row_stride` floats apart (0: width x 4);
  // `depth`, when not null, width x height floats. The renderer renders into its own image
  // and copies it; nothing is written when render() throws. `metadata`, when not null,
  // receives the frame's (RenderResult::image.metadata: what write_exr stores as volcast:*).
  RenderStats render_into(const Scene& scene, float* rgba, std::size_t row_stride = 0, float* depth = nullptr,
                          const ProgressFn& progress = {}, ImageMetadata* metadata = nullptr);
  // Asks a render in progress on another thread to stop soon (between rows or tiles); the
  // render then throws Cancelled. Has no effect on renders started after it returns.
  virtual void cancel() = 0;
};

// The frame of `scene` and, with scene.render.passes = N > 0, N jittered passes more (render
// quadrature jittered, seeds 1 to N), averaged by the running mean volcast view keeps (in
// double: mean += (x - mean) / (k + 1)); the depth and the host layer's are the first frame's;
// the metadata says volcast:passes N and the passes' total time and samples. Progress runs
// over all N + 1 frames. (docs/model.md section 4, "Passes")
RenderResult render_passes(Renderer& renderer, const Scene& scene, const ProgressFn& progress = {});

enum class Backend { automatic, scalar, opencl };
std::string_view to_string(Backend backend);
Backend parse_backend(std::string_view name);

// The scalar reference renderer (docs/model.md, in the precision of scene.render).
std::unique_ptr<Renderer> make_scalar_renderer();

struct OpenClOptions {
  std::string device;       // index or name substring; "" = VOLCAST_DEVICE, else the first GPU, else the first
  bool specialise = true;   // compile only what the scene uses into the program (false: one generic program)
  // Pixels per side of one dispatch's square tile; 0 (the default): bands of whole rows, each
  // sized from the measured time per pixel to take about a quarter of a second (one dispatch
  // for most frames on a CPU, where each costs about 1 ms of launch and tail)
  int tile_size = 0;
  // Work-group shape in work-items: -1 the shape measured best on PoCL for the kernel that
  // runs (8x8 for one ray per work-item, 4x4 packets for the packet kernel: PoCL keeps every
  // work-item's private packet state in one frame, which at 64 work-items overflows L1,
  // docs/performance.md); 0 the implementation chooses
  int local_x = -1, local_y = -1;
  // Empty-space skipping along the ray (beyond the per-ray box): -1 decides per frame from
  // the share of transparent blocks (docs/model.md section 6), 0 never, 1 always
  int skip_along_rays = -1;
  // Packets of 8 or 16 rays marched in vector lanes (docs/performance.md): -1 on CPU devices for
  // the scenes the packet kernel covers (composite, post-classification from a table,
  // nearest or trilinear buffer sampling, product accumulation) and shades in vector lanes
  // (unshaded, or without shadow rays from precomputed gradients), 0 never, 1 wherever
  // covered (shadow rays and on-the-fly gradients lane by lane)
  int packets = -1;
  // Rays per packet (the packet drivers' vector lanes, -DVC_LANES): 0 the device's float vector
  // width, 16 where its native or preferred width is 16 (AVX-512), 8 otherwise; 8 or 16
  // forces that width. The image does not depend on it (a lane is one ray: the same samples,
  // docs/model.md section 6); the speed does (docs/performance.md, "16 lanes")
  int packet_lanes = 0;
};

// The OpenCL renderer on the selected device. Throws RuntimeError when there is no such
// device (listing the devices found) or the build has no OpenCL.
std::unique_ptr<Renderer> make_opencl_renderer(const OpenClOptions& options = {});

// Picks a backend. `automatic` uses OpenCL when a device exists and the scalar renderer
// otherwise; `note` receives one line saying which was chosen and why. Throws
// RuntimeError when an explicitly requested backend is unavailable.
std::unique_ptr<Renderer> make_renderer(Backend backend, std::string* note = nullptr,
                                        const OpenClOptions& options = {});

}  // namespace volcast
