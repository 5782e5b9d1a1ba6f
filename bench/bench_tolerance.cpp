// A tolerance against the true error and the cheapest step (docs/accuracy.md, "A tolerance"): on
// a few scenes and the tolerances 1e-2, 3e-3 and 1e-3, the settings choose_settings_for_tolerance
// picks (volcast/tolerance.h, docs/model.md 18.1), the OpenCL frame's true RMSE at them against a
// converged double oracle render, the estimate, the choice's cost and the steady frame; and, by
// sweeping the step (by factors of sqrt 2 from two voxels down, the choice's early termination
// and table kept), the largest step whose frame meets the tolerance and its steady frame.
//
// Usage: volcast_bench_tolerance [--size N] [--runs N] [--device SPEC] [--scan DIR]
//   --size: image width and height (default 96); --runs: timed frames, median (default 3, after
//   one warm-up); --scan: the directory of bench/fetch_scan.sh's ch2bet.json and
//   ch2bet-labels.json (default build/scan; left out when missing).
// Prints a Markdown table on standard output, progress on standard error.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "estimate_bench.h"
#include "volcast/tolerance.h"
#include "volcast/volcast.h"

using namespace volcast;

namespace {

using bench::Case;
using bench::from_json;
using bench::steady_frame;

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

std::vector<Case> scenes(int size, const std::string& scan) {
  const std::string ml = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
    "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0.2, 0.4, 1, 0.05], [0.55, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                 "opacity_unit_distance": 4})";
  std::vector<Case> out;
  out.push_back({"marschner-lobb41", from_json(ml + ", \"lights\": []}", size), 1});
  out.push_back({"marschner-lobb41 shaded", from_json(ml + "}", size), 1});
  out.push_back({"paper128 (labels)", from_json(R"({"volume": {"generator": "paper", "dims": [128, 128, 128]}})", size), 1,
                 1.0 / 128});
  for (const char* file : {"ch2bet.json", "ch2bet-labels.json"}) {
    const std::string path = scan + "/" + file;
    if (!exists(path)) continue;
    Scene s = load_scene(path);
    s.camera.width = s.camera.height = size;
    const Vec3d sp = s.volume->spacing();
    const double voxel = std::min({sp.x, sp.y, sp.z});
    const std::string name = std::string("scan ") + file;
    if (s.by_label) {
      s.lights.clear();
      out.push_back({name + " (labels)", s, voxel, 1.0 / 64});
      continue;
    }
    out.push_back({name + " shaded", s, voxel});
    s.lights.clear();
    out.push_back({name, s, voxel});
  }
  return out;
}

// The converged integral: the double oracle with every knob exact, from 1/8 voxel halved until
// halving changes the RMSE by at most 1e-4 (a tenth of the tightest tolerance) or the step reaches c.finest
Image converged(const Case& c, double* step_voxels, double* change) {
  Scene s = c.scene;
  s.render.early_termination = 1;
  s.render.transfer_table = 0;
  s.render.storage = Storage::native;
  s.render.gradients = Gradients::on_the_fly;
  s.render.precision = Precision::float64;
  auto oracle = make_scalar_renderer();
  double step = 1.0 / 8;
  s.render.step = step * c.voxel;
  Image image = oracle->render(s).image;
  for (;;) {
    s.render.step = step / 2 * c.voxel;
    Image finer = oracle->render(s).image;
    *change = diff_images(image, finer).rmse;
    image = std::move(finer);
    step /= 2;
    std::fprintf(stderr, "%s: reference at %.4g voxel, RMSE change %.3g\n", c.name.c_str(), step, *change);
    if (*change <= 1e-4 || step <= c.finest * (1 + 1e-9)) break;
  }
  *step_voxels = step;
  return image;
}

// The largest step of the sweep (2 voxels, then down by sqrt 2 to 1/64 voxel) whose frame meets
// `tol`, the other settings those of `chosen`; 0 where none does
double cheapest_step(Renderer& renderer, const Scene& chosen, double voxel, double tol, const Image& reference) {
  Scene s = chosen;
  for (double k = 0; k <= 14; ++k) {
    s.render.step = 2 * voxel * std::pow(0.5, k / 2);
    if (diff_images(renderer.render(s).image, reference).rmse <= tol) return s.render.step;
  }
  return 0;
}

void run_case(const Case& c, int runs, Renderer& renderer) {
  double ref_step = 0, change = 0;
  const Image reference = converged(c, &ref_step, &change);
  for (double tol : {1e-2, 3e-3, 1e-3}) {
    const ToleranceChoice choice = choose_settings_for_tolerance(c.scene, tol);  // (OpenCL: float)
    Image image;
    const double frame = steady_frame(renderer, choice.scene, runs, &image);
    const double truth = diff_images(image, reference).rmse;
    const double best = cheapest_step(renderer, choice.scene, c.voxel, tol, reference);
    double best_frame = 0;
    if (best > 0) {
      Scene b = choice.scene;
      b.render.step = best;
      Image ignored;
      best_frame = steady_frame(renderer, b, runs, &ignored);
    }
    const double choose_s = choice.first.seconds + choice.estimate.seconds * choice.rounds;
    std::printf("| %s | %.0e | %.3g | %.2e | %.2e | %.2f | %s | %d | %.1f | %.1f | %.3g | %.1f | %.2f | %.2f |\n",
                c.name.c_str(), tol, choice.scene.render.step / c.voxel, truth, choice.estimate.rmse,
                choice.estimate.rmse / truth, truth <= tol ? "yes" : "**no**", choice.rounds, choose_s * 1e3, frame * 1e3,
                best / c.voxel, best_frame * 1e3, best_frame > 0 ? frame / best_frame : 0.0,
                best_frame > 0 ? (frame + choose_s) / best_frame : 0.0);
    std::fprintf(stderr, "%s, %g: %s\n", c.name.c_str(), tol, choice.describe().c_str());
    std::fflush(stdout);
  }
  std::fprintf(stderr, "%s: reference at %.4g voxel (the RMSE changed %.2g in its last halving)\n", c.name.c_str(),
               ref_step, change);
}

}  // namespace

int main(int argc, char** argv) {
  int size = 96, runs = 3;
  std::string device, scan = "build/scan";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--size") size = std::atoi(v), ++i;
    else if (a == "--runs") runs = std::atoi(v), ++i;
    else if (a == "--device") device = v, ++i;
    else if (a == "--scan") scan = v, ++i;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 1;
    }
  }
  if (size < 1 || runs < 1) {
    std::fprintf(stderr, "--size and --runs must be positive\n");
    return 1;
  }
  OpenClOptions cl;
  cl.device = device;
  auto renderer = make_opencl_renderer(cl);
  std::printf("| scene | tolerance | chosen step (voxels) | true RMSE | estimate | estimate / true | met | rounds | choice ms "
              "| frame ms | cheapest step (voxels) | its frame ms | frame / cheapest | (choice + frame) / cheapest |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : scenes(size, scan)) run_case(c, runs, *renderer);
  return 0;
}
