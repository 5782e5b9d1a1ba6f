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
  std::uint64_t samples = 0;  // segments composited over all pixels
  double seconds = 0;         // wall time of the render
  std::string backend;        // "scalar", "opencl"
  std::string device;         // e.g. "cpu (2 threads, double)"
};

struct RenderResult {
  Image image;  // metadata: renderer, device, step, interpolation, early_termination, ...
  RenderStats stats;
};

// Called from the rendering threads with the fraction of rows done, in [0, 1].
using ProgressFn = std::function<void(double fraction)>;

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string name() const = 0;
  virtual RenderResult render(const Scene& scene, const ProgressFn& progress = {}) = 0;
};

enum class Backend { automatic, scalar, opencl };
std::string_view to_string(Backend backend);
Backend parse_backend(std::string_view name);

// The scalar reference renderer (docs/model.md, in the precision of scene.render).
std::unique_ptr<Renderer> make_scalar_renderer();

// Picks a backend. `automatic` uses OpenCL when a device exists and the scalar renderer
// otherwise; `note` receives one line saying which was chosen and why. Throws
// RuntimeError when an explicitly requested backend is unavailable.
std::unique_ptr<Renderer> make_renderer(Backend backend, std::string* note = nullptr);

}  // namespace volcast
