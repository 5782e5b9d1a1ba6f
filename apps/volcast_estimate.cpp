// The error estimate on the command line (apps/volcast_estimate.h).
#include "volcast_estimate.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "app_support.h"
#include "volcast/error.h"

using namespace volcast;

std::string record_estimate(const Scene& scene, const std::string& backend, RenderResult& result,
                            ErrorEstimate* estimate) {
  if (scene.brick_of) return "a brick of a data-parallel frame: the estimate needs the whole volume";
  EstimateOptions options;
  // The scalar renderer in double computes what the oracle does; every other renderer in float
  options.float_arithmetic = !(backend == "scalar" && scene.render.precision == Precision::float64);
  options.frame = &result.image;  // (the pixels drawn where the frame changes most)
  options.per_source = false;     // (the header holds the total)
  ErrorEstimate e;
  try {
    e = estimate_error(scene, options);
  } catch (const InputError& error) {  // (a scene the oracle refuses: the frame is written without)
    return error.what();
  }
  result.image.metadata.strings["error_estimate"] = describe_estimate(e);
  result.image.metadata.numbers["error_estimate_time_s"] = e.seconds;
  if (estimate) *estimate = e;
  return "";
}

void add_error_channel(Renderer& renderer, const Scene& scene, const ErrorEstimate& estimate, RenderResult& result) {
  const auto start = std::chrono::steady_clock::now();
  Scene half = scene;
  half.render.step = scene.render.step / 2;  // (the shadow step, where it follows the step, halves too)
  const Image at_half = render_passes(renderer, half).image;
  Image& image = result.image;
  const double k = estimate.step_factor;
  // The termination part where the march stopped early: the transmittance left, 1 - A (a
  // composite without a background, whose alpha is not 1 - T)
  const RenderSettings& r = scene.render;
  const double stop = r.mode == RenderMode::composite && !r.background && r.early_termination < 1
                          ? 1 - r.early_termination : -1;
  std::vector<float>& error = image.error();
  error.assign(std::size_t(image.width()) * std::size_t(image.height()), 0.0f);
  for (std::size_t i = 0; i < error.size(); ++i) {
    const float* a = &image.rgba()[4 * i];
    const float* b = &at_half.rgba()[4 * i];
    double sum = 0;
    for (int c = 0; c < 4; ++c) sum += (k * (double(a[c]) - double(b[c]))) * (k * (double(a[c]) - double(b[c])));
    const double left = 1 - double(a[3]);
    error[i] = float(std::sqrt(sum / 4) + (left <= stop ? left : 0.0));
  }
  char text[160];
  std::snprintf(text, sizeof text, "rms over R, G, B, A of %.4g (I_h - I_h/2)%s", k,
                stop >= 0 ? ", plus 1 - A where the march stopped early" : "");
  image.metadata.strings["error_channel"] = text;
  image.metadata.numbers["error_channel_time_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

ToleranceChoice apply_tolerance(Scene& scene, const std::string& backend) {
  if (scene.brick_of)
    throw InputError("render.tolerance: a data-parallel frame's bricks cannot be estimated (the estimate needs the whole "
                     "volume); give the settings instead");
  ToleranceOptions options;
  options.float_arithmetic = !(backend == "scalar" && scene.render.precision == Precision::float64);
  ToleranceChoice choice = choose_settings_for_tolerance(scene, scene.render.tolerance, options);
  scene = choice.scene;
  return choice;
}

void record_tolerance(const ToleranceChoice& choice, RenderResult& result) {
  ImageMetadata& m = result.image.metadata;
  m.numbers["tolerance"] = choice.scene.render.tolerance;
  m.numbers["transfer_table"] = choice.scene.render.transfer_table;
  m.strings["tolerance_choice"] = choice.describe();
}

std::string estimate_summary(const RenderResult& result) {
  const ImageMetadata& m = result.image.metadata;
  const auto e = m.strings.find("error_estimate");
  if (e == m.strings.end()) return "";
  const auto t = m.numbers.find("error_estimate_time_s");
  char seconds[32] = "";
  if (t != m.numbers.end()) std::snprintf(seconds, sizeof seconds, " (%.3f s)", t->second);
  std::string choice;
  const auto c = m.strings.find("tolerance_choice");
  const auto tol = m.numbers.find("tolerance");
  if (c != m.strings.end() && tol != m.numbers.end()) choice = ", tolerance " + num(tol->second) + ": " + c->second;
  return ", error estimate " + e->second + seconds + choice;
}

int print_estimate(const Scene& scene, int rays) {
  EstimateOptions options;
  options.rays = rays;
  const ErrorEstimate e = estimate_error(scene, options);
  char line[160];
  std::snprintf(line, sizeof line,
                "estimate:     RMSE %.3e, max %.3e against the converged integral (%d pixels, %.3f s, %.1f M oracle "
                "samples)\n",
                e.rmse, e.max, e.rays, e.seconds, double(e.samples) / 1e6);
  std::cout << line;
  auto part = [&](const char* name, const ErrorPart& p, const std::string& note) {
    std::snprintf(line, sizeof line, "  %-17s RMSE %.3e, max %.3e", name, p.rmse, p.max);
    std::cout << line << note << "\n";
  };
  char step[160];
  std::snprintf(step, sizeof step, " (step %g; order %d, observed %.2f, correlation of halvings %.2f, factor %.3f)",
                scene.render.step, e.order, e.observed_order, e.step_correlation, e.step_factor);
  part("step:", e.step, step);
  char bound[96] = "";
  if (scene.render.early_termination < 1)
    std::snprintf(bound, sizeof bound, " (transmittance left where rays stopped: at most %.3e)",
                  e.early_termination_bound);
  part("early termination:", e.early_termination, bound);
  part("transfer table:", e.transfer_table, "");
  part("storage:", e.storage, "");
  part("precision:", e.precision, " (float against double)");
  return 0;
}
