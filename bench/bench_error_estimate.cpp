// The error estimate against the true error (docs/accuracy.md, "The error estimate"): on a few
// scenes and settings, the OpenCL frame's RMSE and max error against a converged double oracle
// render (docs/accuracy.md's voxel references), the estimate's (volcast/error_estimate.h), and
// the estimate's cost against the steady frame's.
//
// Usage: volcast_bench_error_estimate [--size N] [--runs N] [--rays N] [--seeds N] [--cost-size N] [--device SPEC]
//                                     [--scan SCENE.json]
//   --size: image width and height (default 128); --runs: timed frames, median (default 3,
//   after one warm-up); --rays: the estimate's pixels (default 0: 256, 4096 for isosurfaces); --seeds: estimates with
//   seeds 0 .. N-1, whose spread the table gives (default 5); --cost-size: the image of the
//   second table, the estimate's cost (as volcast render makes it: drawn by the frame, the total
//   only) against a steady frame at the scenes' defaults (default
//   512, 0 for none); --scan: the scan's scene (default build/scan/ch2bet.json, from
//   bench/fetch_scan.sh; left out when missing, and also rendered unshaded).
// Prints Markdown tables on standard output, progress on standard error.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "estimate_bench.h"
#include "volcast/volcast.h"

using namespace volcast;

namespace {

using bench::Case;
using bench::from_json;
using bench::steady_frame;

std::vector<Case> scenes(int size, const std::string& scan) {
  const std::string ml = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
    "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0.2, 0.4, 1, 0.05], [0.55, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                 "opacity_unit_distance": 4})";
  std::vector<Case> out;
  out.push_back({"marschner-lobb41", from_json(ml + ", \"lights\": []}", size), 1});
  out.push_back({"marschner-lobb41 shaded", from_json(ml + "}", size), 1});
  // Other modes: the isosurface f = 0.5 (its hits converge slowly: 1/64 voxel) and MIP
  out.push_back({"marschner-lobb41 isosurface",
                 from_json(ml + R"(, "render": {"mode": "isosurface", "iso_value": 0.5}})", size), 1, 1.0 / 64});
  out.push_back({"marschner-lobb41 mip", from_json(ml + R"(, "lights": [], "render": {"mode": "mip"}})", size), 1});
  out.push_back({"gaussian64", from_json(R"({"volume": {"generator": "gaussian", "dims": [64, 64, 64], "sigma": 0.3},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.1, 0.2, 0.4, 1, 0.004], [0.45, 0.3, 0.5, 1, 0.01], [0.55, 1, 0.5, 0.1, 0.06],
                              [0.8, 1, 0.8, 0.4, 0.02], [1, 1, 1, 1, 0.15]]}, "lights": []})", size), 1});
  // (a label map converges at first order: its reference goes to 1/128 voxel)
  out.push_back({"paper128 (labels)", from_json(R"({"volume": {"generator": "paper", "dims": [128, 128, 128]}})", size), 1,
                 1.0 / 128});
  struct stat st {};
  if (::stat(scan.c_str(), &st) == 0) {
    Scene s = load_scene(scan);
    s.camera.width = s.camera.height = size;
    const Vec3d sp = s.volume->spacing();
    out.push_back({"scan ch2bet shaded", s, std::min({sp.x, sp.y, sp.z})});
    s.lights.clear();
    out.push_back({"scan ch2bet", s, std::min({sp.x, sp.y, sp.z})});
  }
  return out;
}

// The converged integral: the double oracle with every knob exact, from 1/8 voxel halved until
// halving changes the RMSE by no more than 1/10 of `smallest` (or the step reaches c.finest)
Image converged(const Case& c, double smallest, double* step_voxels, double* change) {
  Scene s = c.scene;
  s.render.early_termination = 1;
  s.render.transfer_table = 0;
  s.render.storage = Storage::native;
  s.render.gradients = Gradients::on_the_fly;
  s.render.precision = Precision::float64;
  s.render.quadrature = Quadrature::midpoint;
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
    if (*change <= smallest / 10 || step <= c.finest * (1 + 1e-9)) break;
  }
  *step_voxels = step;
  return image;
}

struct Variant {
  std::string name;
  double step_voxels;
  double early_termination;
  int transfer_table;
};


struct Options {
  int size = 128, runs = 3, rays = 0, seeds = 5, cost_size = 512;
  std::string device, scan = "build/scan/ch2bet.json";
};

// One scene: every variant's frame, estimate (and its spread over seeds) and true error
void run_case(const Case& c, const Options& opt, Renderer& renderer) {
  const std::vector<Variant> variants{{"defaults, step 1 voxel", 1, kDefaultEarlyTermination, 4096},
                                      {"step 2 voxels", 2, kDefaultEarlyTermination, 4096},
                                      {"step 0.5 voxel, no termination", 0.5, 1, 4096},
                                      {"step 0.25 voxel, exact knobs", 0.25, 1, 0}};
  struct Row {
    const Variant* v;
    Image image;
    double frame_s, lo, hi, guided_lo, guided_hi;
    ErrorEstimate e, guided;  // the pixels uniformly in their cells, and drawn by the frame
  };
  std::vector<Row> rows;
  double smallest = 1;
  for (const Variant& v : variants) {
    Scene s = c.scene;
    s.render.step = v.step_voxels * c.voxel;
    s.render.early_termination = v.early_termination;
    s.render.transfer_table = v.transfer_table;
    Row row{&v, Image(), 0, 1e300, 0, 1e300, 0, ErrorEstimate(), ErrorEstimate()};
    row.frame_s = steady_frame(renderer, s, opt.runs, &row.image);
    EstimateOptions o;
    o.rays = opt.rays;
    for (int seed = 0; seed < opt.seeds; ++seed) {
      o.seed = std::uint32_t(seed);
      o.frame = nullptr;
      const ErrorEstimate u = estimate_error(s, o);
      o.frame = &row.image;
      const ErrorEstimate g = estimate_error(s, o);
      if (seed == 0) row.e = u, row.guided = g;
      row.lo = std::min(row.lo, u.rmse), row.hi = std::max(row.hi, u.rmse);
      row.guided_lo = std::min(row.guided_lo, g.rmse), row.guided_hi = std::max(row.guided_hi, g.rmse);
    }
    smallest = std::min(smallest, row.e.rmse);
    std::fprintf(stderr, "%s, %s: frame %.3f s, estimate %.3f s\n", c.name.c_str(), v.name.c_str(), row.frame_s,
                 row.e.seconds);
    rows.push_back(std::move(row));
  }
  double ref_step = 0, change = 0;
  const Image reference = converged(c, smallest, &ref_step, &change);
  for (const Row& r : rows) {
    const ImageDiff d = diff_images(r.image, reference);
    std::printf("| %s | %s | %.2e | %.2e | %.2f | %.2f-%.2f | %.2f | %.2f-%.2f | %.2f, %.2f | %.2e | %.2e | %.2e | %.3f | "
                "%.3f |\n",
                c.name.c_str(), r.v->name.c_str(), d.rmse, r.e.rmse, r.e.rmse / d.rmse, r.lo / d.rmse, r.hi / d.rmse,
                r.guided.rmse / d.rmse, r.guided_lo / d.rmse, r.guided_hi / d.rmse, r.guided.observed_order,
                r.guided.step_correlation, d.max_abs, r.e.max, r.guided.max, r.guided.seconds, r.frame_s);
  }
  std::fprintf(stderr, "%s: reference at %.4g voxel (the RMSE changed %.2g in its last halving)\n", c.name.c_str(),
               ref_step, change);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--size") opt.size = std::atoi(v), ++i;
    else if (a == "--runs") opt.runs = std::atoi(v), ++i;
    else if (a == "--rays") opt.rays = std::atoi(v), ++i;
    else if (a == "--seeds") opt.seeds = std::atoi(v), ++i;
    else if (a == "--cost-size") opt.cost_size = std::atoi(v), ++i;
    else if (a == "--device") opt.device = v, ++i;
    else if (a == "--scan") opt.scan = v, ++i;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 1;
    }
  }
  if (opt.size < 1 || opt.runs < 1 || opt.seeds < 1 || opt.cost_size < 0) {
    std::fprintf(stderr, "--size, --runs and --seeds must be positive, --cost-size at least 0\n");
    return 1;
  }
  OpenClOptions cl;
  cl.device = opt.device;
  auto renderer = make_opencl_renderer(cl);
  std::printf("| scene | settings | true RMSE | uniform | / true | over %d seeds | drawn by the frame / true | over %d "
              "seeds | p', c | true max | max, uniform | max, drawn | estimate s | frame s |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
              opt.seeds, opt.seeds);
  for (const Case& c : scenes(opt.size, opt.scan)) run_case(c, opt, *renderer);
  if (opt.cost_size == 0) return 0;
  // The cost at a larger image: the estimate's pixels are as many, the frame's grow
  std::printf("\n| scene (%dx%d, defaults) | estimate s | steady frame s | estimate / frame |\n|---|---|---|---|\n",
              opt.cost_size, opt.cost_size);
  for (const Case& c : scenes(opt.cost_size, opt.scan)) {
    Image image;
    const double frame = steady_frame(*renderer, c.scene, opt.runs, &image);
    EstimateOptions o;
    o.rays = opt.rays;
    o.frame = &image;
    o.per_source = false;  // (what volcast render records: the total)
    const double e = estimate_error(c.scene, o).seconds;
    std::printf("| %s | %.3f | %.3f | %.2f |\n", c.name.c_str(), e, frame, e / frame);
  }
  return 0;
}
