// Data-parallel frames on OpenCL (data_parallel.h).
#include "data_parallel.h"

#include "opencl/opencl_renderer.h"
#include "volcast/devices.h"
#include "volcast/error.h"

namespace volcast {

BrickMarcher::BrickMarcher(const OpenClOptions& options) {
  const std::vector<DeviceInfo> devices = select_devices(options.device);
  if (devices.empty()) throw RuntimeError("data-parallel frames: no OpenCL device");
  renderer_ = std::make_unique<ocl::OpenClRenderer>(options, devices.front().index);
}

BrickMarcher::~BrickMarcher() = default;

std::vector<float> BrickMarcher::march(const Scene& scene, const BrickGrid& grid, int index, RenderStats& stats) {
  return renderer_->march_brick(scene, grid, index, stats);
}

RenderResult BrickMarcher::finish(const Scene& scene, const std::vector<float>& state) {
  return renderer_->finish_bricks(scene, state);
}

std::string BrickMarcher::device() const { return renderer_->device().label(); }

}  // namespace volcast
