// Backend names and selection.
#include "volcast/renderer.h"

#include <algorithm>
#include <cstring>
#include <string>
#include <utility>

#include "volcast/devices.h"
#include "volcast/error.h"
#include "invariant.h"

namespace volcast {

std::string_view to_string(Backend backend) {
  switch (backend) {
    case Backend::automatic: return "auto";
    case Backend::scalar: return "scalar";
    case Backend::opencl: return "opencl";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

Backend parse_backend(std::string_view name) {
  for (Backend b : {Backend::automatic, Backend::scalar, Backend::opencl})
    if (name == to_string(b)) return b;
  throw InputError("unknown backend '" + std::string(name) + "', expected one of: auto, scalar, opencl");
}

namespace {

std::string device_labels(const std::string& spec) {
  std::string out;
  for (const DeviceInfo& d : select_devices(spec)) out += (out.empty() ? "" : " + ") + d.label();
  return out;
}

}  // namespace

RenderResult Renderer::render(const Scene& scene, std::shared_ptr<const HostLayer> host, const ProgressFn& progress) {
  Scene over = scene;
  over.host = std::move(host);
  return render(over, progress);
}

RenderStats Renderer::render_into(const Scene& scene, float* rgba, std::size_t row_stride, float* depth,
                                  const ProgressFn& progress, ImageMetadata* metadata) {
  if (rgba == nullptr) throw InputError("render_into: the rgba pointer is null");
  const std::size_t w = std::size_t(scene.camera.width), h = std::size_t(scene.camera.height);
  if (row_stride == 0) row_stride = 4 * w;
  if (row_stride < 4 * w)
    throw InputError("render_into: a row stride of " + std::to_string(row_stride) + " floats is less than 4 x width = " +
                     std::to_string(4 * w));
  RenderResult r = render(scene, progress);
  VOLCAST_CHECK_EQ(std::size_t(r.image.width()), w);
  VOLCAST_CHECK_EQ(std::size_t(r.image.height()), h);
  for (std::size_t y = 0; y < h; ++y)
    std::memcpy(rgba + y * row_stride, r.image.rgba().data() + y * 4 * w, 4 * w * sizeof(float));
  if (depth) std::copy(r.image.depth().begin(), r.image.depth().end(), depth);
  if (metadata) *metadata = std::move(r.image.metadata);
  return r.stats;
}

std::unique_ptr<Renderer> make_renderer(Backend backend, std::string* note, const OpenClOptions& options) {
  auto say = [&](const std::string& s) {
    if (note) *note = s;
  };
  switch (backend) {
    case Backend::opencl: {
      auto r = make_opencl_renderer(options);
      say("backend: opencl on " + device_labels(options.device));
      return r;
    }
    case Backend::automatic:
      if (opencl_compiled_in() && !list_devices().empty()) {
        auto r = make_opencl_renderer(options);
        say("backend: opencl on " + device_labels(options.device));
        return r;
      }
      say(opencl_compiled_in() ? "backend: scalar (no OpenCL device found)"
                               : "backend: scalar (this build has no OpenCL backend)");
      return make_scalar_renderer();
    case Backend::scalar:
      say("backend: scalar");
      return make_scalar_renderer();
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

}  // namespace volcast
