// Several devices at once (multi_device.h).
#include "opencl/multi_device.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <string>
#include <thread>

#include "invariant.h"
#include "render_common.h"
#include "volcast/error.h"

namespace volcast::ocl {

MultiDeviceRenderer::MultiDeviceRenderer(const OpenClOptions& options, const std::vector<DeviceInfo>& devices) {
  for (const DeviceInfo& d : devices) parts_.push_back({std::make_unique<OpenClRenderer>(options, d.index), 0.0});
}

void MultiDeviceRenderer::cancel() {
  for (Part& p : parts_) p.renderer->cancel();
}

// Every device renders its band on its own thread; the first real failure (before the
// cancellations it caused) is rethrown
std::vector<RenderResult> MultiDeviceRenderer::render_bands(const Scene& scene, const std::vector<int>& edges,
                                                            const ProgressFn& progress) {
  const int height = scene.camera.height;
  std::vector<RenderResult> results(parts_.size());
  std::vector<std::exception_ptr> failures(parts_.size());
  std::vector<double> fraction(parts_.size(), 0.0);
  std::mutex progress_mutex;
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    parts_[i].renderer->set_rows(edges[i], edges[i + 1]);
    threads.emplace_back([&, i] {
      try {
        ProgressFn mine;
        if (progress)
          mine = [&, i](double f) {
            std::lock_guard<std::mutex> guard(progress_mutex);
            fraction[i] = f;
            double done = 0;
            for (std::size_t k = 0; k < parts_.size(); ++k) done += fraction[k] * (edges[k + 1] - edges[k]);
            progress(done / std::max(1, height));
          };
        results[i] = parts_[i].renderer->render(scene, mine);
      } catch (...) {
        failures[i] = std::current_exception();
        cancel();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& f : failures)
    if (f) {
      try {
        std::rethrow_exception(f);
      } catch (const Cancelled&) {
      }
    }
  for (const std::exception_ptr& f : failures)
    if (f) std::rethrow_exception(f);
  return results;
}

RenderResult MultiDeviceRenderer::render(const Scene& scene, const ProgressFn& progress) {
  std::lock_guard<std::mutex> lock(mutex_);
  check_renderable(scene, true);
  check_frame_memory(scene, true);
  const auto start = std::chrono::steady_clock::now();
  const int height = scene.camera.height;
  std::vector<double> speeds;
  for (const Part& p : parts_) speeds.push_back(p.rows_per_second);
  const std::vector<int> edges = band_edges(speeds, height);
  VOLCAST_CHECK_EQ(edges.size(), parts_.size() + 1);
  VOLCAST_CHECK_EQ(edges.back(), height);
  const std::vector<RenderResult> results = render_bands(scene, edges, progress);

  RenderResult out;
  out.image = Image(scene.camera.width, height);
  const std::size_t w = std::size_t(scene.camera.width);
  std::string devices;
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    const RenderResult& r = results[i];
    const std::size_t first = std::size_t(edges[i]) * w, count = std::size_t(edges[i + 1] - edges[i]) * w;
    std::copy_n(r.image.rgba().begin() + std::ptrdiff_t(first * 4), count * 4,
                out.image.rgba().begin() + std::ptrdiff_t(first * 4));
    std::copy_n(r.image.depth().begin() + std::ptrdiff_t(first), count, out.image.depth().begin() + std::ptrdiff_t(first));
    out.stats.samples += r.stats.samples;
    out.stats.kernel_seconds = std::max(out.stats.kernel_seconds, r.stats.kernel_seconds);
    out.stats.build_seconds = std::max(out.stats.build_seconds, r.stats.build_seconds);
    out.stats.upload_bytes += r.stats.upload_bytes;
    devices += (i ? " + " : "") + r.stats.device + " [" + std::to_string(edges[i + 1] - edges[i]) + " rows]";
    // The next frame's bands follow this one's kernel speeds (not the first frame's build
    // and upload)
    if (r.stats.kernel_seconds > 0 && edges[i + 1] > edges[i])
      parts_[i].rows_per_second = double(edges[i + 1] - edges[i]) / r.stats.kernel_seconds;
  }
  out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.stats.backend = "opencl";
  out.stats.device = devices;
  out.stats.build_options = results.front().stats.build_options;
  fill_metadata(out.image, scene, out.stats, "volcast opencl (" + std::to_string(parts_.size()) + " devices)");
  return out;
}

}  // namespace volcast::ocl
