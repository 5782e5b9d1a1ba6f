// The scalar reference renderer: the steps of reference.h over every pixel, on all cores.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "reference/row_pool.h"
#include "reference/scalar_job.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/error.h"
#include "volcast/renderer.h"

namespace volcast {

namespace {

using reference::ScalarJob;

template <class Real, class Voxel>
std::uint64_t render_all(const Scene& scene, const Volume& sampled, Image& image, const ProgressFn& progress,
                         int workers, const std::atomic<bool>& cancel) {
  const ScalarJob<Real, Voxel> job(scene, sampled, image);
  return reference::run_rows(scene.camera.height, workers, progress, cancel, [&](int py) { return job.render_row(py); });
}

template <class Real>
std::uint64_t render_typed(const Scene& scene, Image& image, const ProgressFn& progress, int workers,
                           const std::atomic<bool>& cancel) {
  // (of several volumes, model 14, the first's errors name volumes[0])
  const std::shared_ptr<const Volume> sampled =
      scene.more_volumes.empty()
          ? sampled_volume(scene.volume, scene.render, scene.transfer.kind() == TransferFunction::Kind::labels)
          : sampled_volume_of(scene.volume, scene.render, 0);
  const Volume& v = *sampled;
  switch (v.type()) {
    case DataType::uint8: return render_all<Real, std::uint8_t>(scene, v, image, progress, workers, cancel);
    case DataType::uint16: return render_all<Real, std::uint16_t>(scene, v, image, progress, workers, cancel);
    case DataType::int16: return render_all<Real, std::int16_t>(scene, v, image, progress, workers, cancel);
    case DataType::float32: return render_all<Real, float>(scene, v, image, progress, workers, cancel);
  }
  return 0;
}

class ScalarRenderer final : public Renderer {
 public:
  std::string name() const override { return "scalar"; }
  using Renderer::render;

  // Concurrent renders are independent: each has its own cancel flag, and cancel() raises
  // the flags of the renders in progress
  RenderResult render(const Scene& scene, const ProgressFn& progress) override {
    check_renderable(scene, scene.render.precision == Precision::float32);
    refuse_brick_scene(scene);
    refuse_streamed_scene(scene, "the scalar renderer");
    check_frame_memory(scene, false);
    auto cancel = std::make_shared<std::atomic<bool>>(false);
    {
      std::lock_guard<std::mutex> lock(active_mutex_);
      active_.push_back(cancel);
    }
    struct Done {
      ScalarRenderer* self;
      const std::shared_ptr<std::atomic<bool>>* flag;
      ~Done() {
        std::lock_guard<std::mutex> lock(self->active_mutex_);
        self->active_.erase(std::find(self->active_.begin(), self->active_.end(), *flag));
      }
    } done{this, &cancel};
    const int workers = reference::worker_count(scene.render);
    RenderResult result;
    result.image = Image(scene.camera.width, scene.camera.height);
    const auto start = std::chrono::steady_clock::now();
    result.stats.samples = scene.render.precision == Precision::float32
                               ? render_typed<float>(scene, result.image, progress, workers, *cancel)
                               : render_typed<double>(scene, result.image, progress, workers, *cancel);
    if (*cancel) throw Cancelled("render cancelled");
    result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.stats.backend = "scalar";
    result.stats.device = "cpu (" + std::to_string(workers) + " threads, " +
                          std::string(to_string(scene.render.precision)) + ")";
    fill_metadata(result.image, scene, result.stats, "volcast scalar reference");
    check_finite_image(result.image, "scalar");
    return result;
  }

  void cancel() override {
    std::lock_guard<std::mutex> lock(active_mutex_);
    for (const auto& flag : active_) *flag = true;
  }

 private:
  std::mutex active_mutex_;
  std::vector<std::shared_ptr<std::atomic<bool>>> active_;  // the renders in progress
};

}  // namespace

std::unique_ptr<Renderer> make_scalar_renderer() { return std::make_unique<ScalarRenderer>(); }

}  // namespace volcast
