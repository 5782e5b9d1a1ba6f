// Several devices at once (docs/performance.md): each renders a band of rows, sized by the
// rows per second it managed in the previous frame (equal bands in the first), all at the
// same time; the bands are copied into one image. Every pixel is computed as its device
// computes it alone, so identical devices give the single-device image exactly.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "opencl/bands.h"
#include "opencl/opencl_renderer.h"
#include "volcast/renderer.h"

namespace volcast::ocl {

class MultiDeviceRenderer final : public Renderer {
 public:
  MultiDeviceRenderer(const OpenClOptions& options, const std::vector<DeviceInfo>& devices);
  std::string name() const override { return "opencl"; }
  void cancel() override;
  using Renderer::render;
  RenderResult render(const Scene& scene, const ProgressFn& progress) override;

 private:
  struct Part {
    std::unique_ptr<OpenClRenderer> renderer;
    double rows_per_second;  // 0: not measured yet
  };
  std::vector<RenderResult> render_bands(const Scene& scene, const std::vector<int>& edges, const ProgressFn& progress);
  std::vector<Part> parts_;
  std::mutex mutex_;
};

}  // namespace volcast::ocl
