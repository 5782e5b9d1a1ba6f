// A frame averaged with its jittered passes (volcast/renderer.h, render_passes): what
// `render.passes` asks for, the CLI's --passes, and what volcast view shows once refined.
#include <vector>

#include "volcast/renderer.h"

namespace volcast {

RenderResult render_passes(Renderer& renderer, const Scene& scene, const ProgressFn& progress) {
  const int passes = scene.render.passes;
  const double n = double(passes + 1);
  auto part = [&](int k) -> ProgressFn {
    if (!progress) return {};
    return [&progress, k, n](double p) { progress((double(k) + p) / n); };
  };
  Scene frame = scene;
  frame.render.passes = 0;
  RenderResult result = renderer.render(frame, part(0));
  if (passes == 0) return result;
  std::vector<float>& rgba = result.image.rgba();
  std::vector<double> mean(rgba.begin(), rgba.end());
  for (int k = 1; k <= passes; ++k) {
    Scene jittered = frame;
    jittered.render.quadrature = Quadrature::jittered;
    jittered.render.seed = std::uint32_t(k);
    const RenderResult pass = renderer.render(jittered, part(k));
    const std::vector<float>& x = pass.image.rgba();
    for (std::size_t i = 0; i < mean.size() && i < x.size(); ++i) mean[i] += (double(x[i]) - mean[i]) / double(k + 1);
    result.stats.seconds += pass.stats.seconds;
    result.stats.kernel_seconds += pass.stats.kernel_seconds;
    result.stats.samples += pass.stats.samples;
  }
  for (std::size_t i = 0; i < rgba.size(); ++i) rgba[i] = float(mean[i]);
  ImageMetadata& m = result.image.metadata;
  m.numbers["passes"] = passes;
  m.numbers["render_time_s"] = result.stats.seconds;
  m.numbers["samples"] = double(result.stats.samples);
  if (m.numbers.count("kernel_time_s")) m.numbers["kernel_time_s"] = result.stats.kernel_seconds;
  return result;
}

}  // namespace volcast
