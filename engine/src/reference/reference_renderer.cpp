// The scalar reference renderer: the steps of reference.h over every pixel, on all cores.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "reference/reference.h"
#include "render_common.h"
#include "volcast/error.h"
#include "volcast/renderer.h"

namespace volcast {

namespace {

using reference::CameraRays;
using reference::GridView;

template <class Real, class Voxel>
class ScalarJob {
 public:
  ScalarJob(const Scene& scene, Image& image)
      : scene_(scene),
        image_(image),
        grid_(scene.volume->data_as<Voxel>(), scene.volume->grid()),
        rays_(scene.camera),
        lo_(scene.volume->box_lo()),
        hi_(scene.volume->box_hi()),
        step_(Real(scene.render.step)),
        early_termination_(Real(scene.render.early_termination)),
        unit_(Real(scene.transfer.opacity_unit_distance())),
        labels_(scene.transfer.kind() == TransferFunction::Kind::labels) {
    if (labels_) label_classifier_.emplace(scene.transfer, scene.volume->type());
    else points_classifier_.emplace(scene.transfer);
  }

  // Renders row py; returns the number of segments composited.
  std::uint64_t render_row(int py) const {
    std::uint64_t samples = 0;
    for (int px = 0; px < scene_.camera.width; ++px) {
      const reference::RayResult<Real> r = render_pixel(px, py);
      samples += r.samples;
      Vec3<Real> c = r.color;
      Real alpha = 1 - r.transmittance;
      // Composite the background under the volume: C += T * background, A = 1
      if (scene_.render.background) {
        c = c + r.transmittance * Vec3<Real>(*scene_.render.background);
        alpha = 1;
      }
      float* out = image_.pixel(px, py);
      out[0] = float(c.x);
      out[1] = float(c.y);
      out[2] = float(c.z);
      out[3] = float(alpha);
    }
    return samples;
  }

 private:
  reference::RayResult<Real> render_pixel(int px, int py) const {
    // Generate the camera ray and clip it to the volume box
    const reference::Ray<Real> ray = rays_.ray(px, py);
    const auto chord = reference::intersect_box(ray, lo_, hi_);
    if (!chord) return {};
    // March front to back: sample at each segment's midpoint, classify, correct opacity
    auto segment = [&](Real t_mid, Real d) {
      const Vec3<Real> p = ray.origin + t_mid * ray.direction;
      const reference::Sample<Real> s = classify(p);
      return std::make_pair(s.color, reference::segment_alpha(s.opacity, d, unit_));
    };
    return reference::integrate_ray(chord->t_in, chord->t_out, step_, early_termination_, segment);
  }

  reference::Sample<Real> classify(const Vec3<Real>& p) const {
    // Labels are looked up with nearest sampling so they never blend
    if (labels_) return (*label_classifier_)(reference::sample_nearest(grid_, p));
    const Real value = scene_.render.interpolation == Interpolation::nearest ? reference::sample_nearest(grid_, p)
                                                                             : reference::sample_trilinear(grid_, p);
    return (*points_classifier_)(value);
  }

  const Scene& scene_;
  Image& image_;
  GridView<Real, Voxel> grid_;
  CameraRays<Real> rays_;
  Vec3<Real> lo_, hi_;
  Real step_, early_termination_, unit_;
  bool labels_;
  std::optional<reference::PointsClassifier<Real>> points_classifier_;
  std::optional<reference::LabelClassifier<Real>> label_classifier_;
};

int worker_count(const RenderSettings& settings) {
  if (settings.threads > 0) return settings.threads;
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

// Rows are handed out one at a time from a shared counter, so uneven rows balance.
template <class Real, class Voxel>
std::uint64_t render_all(const Scene& scene, Image& image, const ProgressFn& progress, int workers,
                         const std::atomic<bool>& cancel) {
  const ScalarJob<Real, Voxel> job(scene, image);
  std::atomic<int> next_row{0};
  std::atomic<std::uint64_t> samples{0};
  std::mutex progress_mutex;
  int rows_done = 0;
  const int height = scene.camera.height;
  auto work = [&] {
    std::uint64_t mine = 0;
    for (int py = next_row++; py < height && !cancel; py = next_row++) {
      mine += job.render_row(py);
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(double(++rows_done) / height);
      }
    }
    samples += mine;
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return samples;
}

template <class Real>
std::uint64_t render_typed(const Scene& scene, Image& image, const ProgressFn& progress, int workers,
                           const std::atomic<bool>& cancel) {
  switch (scene.volume->type()) {
    case DataType::uint8: return render_all<Real, std::uint8_t>(scene, image, progress, workers, cancel);
    case DataType::uint16: return render_all<Real, std::uint16_t>(scene, image, progress, workers, cancel);
    case DataType::int16: return render_all<Real, std::int16_t>(scene, image, progress, workers, cancel);
    case DataType::float32: return render_all<Real, float>(scene, image, progress, workers, cancel);
  }
  return 0;
}

class ScalarRenderer final : public Renderer {
 public:
  std::string name() const override { return "scalar"; }

  RenderResult render(const Scene& scene, const ProgressFn& progress) override {
    check_renderable(scene);
    cancel_ = false;
    const int workers = worker_count(scene.render);
    RenderResult result;
    result.image = Image(scene.camera.width, scene.camera.height);
    const auto start = std::chrono::steady_clock::now();
    result.stats.samples = scene.render.precision == Precision::float32
                               ? render_typed<float>(scene, result.image, progress, workers, cancel_)
                               : render_typed<double>(scene, result.image, progress, workers, cancel_);
    if (cancel_) throw Cancelled("render cancelled");
    result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.stats.backend = "scalar";
    result.stats.device = "cpu (" + std::to_string(workers) + " threads, " +
                          std::string(to_string(scene.render.precision)) + ")";
    fill_metadata(result.image, scene, result.stats, "volcast scalar reference");
    return result;
  }

  void cancel() override { cancel_ = true; }

 private:
  std::atomic<bool> cancel_{false};
};

}  // namespace

std::unique_ptr<Renderer> make_scalar_renderer() { return std::make_unique<ScalarRenderer>(); }

}  // namespace volcast
