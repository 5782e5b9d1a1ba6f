// Speed against accuracy: every knob swept one at a time around the quality default, plus a
// small factorial of step x interpolation x early termination, on OpenCL, each run's error
// measured against a converged double-precision reference.
//
// Usage: volcast_bench_accuracy [--size N] [--runs N] [--device SPEC] [--csv FILE]
// Prints a Markdown table and the presets derived from it; writes the CSV (default
// bench/results/accuracy.csv relative to the working directory).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "volcast/devices.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

struct SceneCase {
  std::string name;
  Scene scene;
  double voxel;  // the finest spacing: steps are given in voxels
  bool smooth;   // presets are derived from smooth scenes; label maps alias at any step
};

struct Run {
  std::string family, knob;
  double step_voxels;
  RenderSettings settings;
};

Scene from_json(const std::string& json, int size) {
  Scene s = parse_scene(json, "bench", "");
  s.camera.width = s.camera.height = size;
  return s;
}

std::vector<SceneCase> scenes(int size) {
  std::vector<SceneCase> out;
  out.push_back({"homogeneous", from_json(R"({"volume": {"generator": "constant", "dims": [33, 33, 33]},
      "transfer": {"points": [[0, 1, 0.6, 0.3, 0.05], [2, 1, 0.6, 0.3, 0.05]]}})", size), 1, true});
  out.push_back({"linear-ramp", from_json(R"({"volume": {"generator": "linear", "dims": [33, 33, 33], "axis": "z"},
      "transfer": {"points": [[0, 0, 0, 1, 0], [1, 1, 0.5, 0, 0.2]]}})", size), 1, true});
  out.push_back({"marschner-lobb41", from_json(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0.2, 0.4, 1, 0.05], [0.55, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                   "opacity_unit_distance": 4}})", size), 1, true});
  out.push_back({"paper128", from_json(R"({"volume": {"generator": "paper", "dims": [128, 128, 128]}})", size), 1, false});
  return out;
}

// The quality default and the knobs, one family at a time, then the factorial
std::vector<Run> runs() {
  RenderSettings base;
  base.step = 0.5;  // voxels here; scaled per scene
  base.interpolation = Interpolation::trilinear;
  base.early_termination = 0.99;
  std::vector<Run> out;
  out.push_back({"default", "default", 0.5, base});
  for (double step : {0.125, 0.25, 1.0, 2.0}) {
    char name[32];
    std::snprintf(name, sizeof name, "step %.3g", step);
    out.push_back({"step", name, step, base});
  }
  for (Interpolation i : {Interpolation::nearest, Interpolation::catmull_rom}) {
    RenderSettings s = base;
    s.interpolation = i;
    out.push_back({"interpolation", std::string(to_string(i)), 0.5, s});
  }
  for (double et : {0.9, 0.95, 1.0}) {
    RenderSettings s = base;
    s.early_termination = et;
    char name[32];
    std::snprintf(name, sizeof name, "et %.3g", et);
    out.push_back({"early_termination", name, 0.5, s});
  }
  for (Quadrature q : {Quadrature::left, Quadrature::jittered}) {
    RenderSettings s = base;
    s.quadrature = q;
    out.push_back({"quadrature", std::string(to_string(q)), 0.5, s});
  }
  {
    RenderSettings s = base;
    s.accumulation = Accumulation::optical_depth;
    out.push_back({"accumulation", "optical-depth", 0.5, s});
  }
  for (KernelMath m : {KernelMath::fast, KernelMath::native}) {
    RenderSettings s = base;
    s.kernel_math = m;
    out.push_back({"kernel_math", std::string(to_string(m)), 0.5, s});
  }
  // Convergence: error against step for left (first order) and midpoint (second order)
  for (Quadrature q : {Quadrature::left, Quadrature::midpoint})
    for (double step : {2.0, 1.0, 0.5, 0.25, 0.125}) {
      RenderSettings s = base;
      s.quadrature = q;
      s.early_termination = 1.0;
      char name[64];
      std::snprintf(name, sizeof name, "%s step %.3g", std::string(to_string(q)).c_str(), step);
      out.push_back({"convergence", name, step, s});
    }
  for (double step : {0.125, 0.25, 0.5, 1.0, 2.0})
    for (Interpolation i : {Interpolation::nearest, Interpolation::trilinear})
      for (double et : {0.95, 1.0}) {
        RenderSettings s = base;
        s.interpolation = i;
        s.early_termination = et;
        char name[96];
        std::snprintf(name, sizeof name, "step %.3g %s et %.3g", step, std::string(to_string(i)).c_str(), et);
        out.push_back({"factorial", name, step, s});
      }
  return out;
}

int non_finite(const Image& img) {
  int n = 0;
  for (float v : img.rgba()) n += !std::isfinite(v);
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  int size = 128, repeats = 3;
  std::string csv_path = "bench/results/accuracy.csv";
  OpenClOptions cl;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--size") { size = std::atoi(v); ++i; }
    else if (a == "--runs") { repeats = std::max(1, std::atoi(v)); ++i; }
    else if (a == "--device") { cl.device = v; ++i; }
    else if (a == "--csv") { csv_path = v; ++i; }
    else { std::fprintf(stderr, "unknown argument '%s'\n", a.c_str()); return 1; }
  }
  auto oracle = make_scalar_renderer();
  auto device = make_opencl_renderer(cl);
  std::ofstream csv(csv_path);
  if (!csv) {
    std::fprintf(stderr, "cannot write %s\n", csv_path.c_str());
    return 1;
  }
  csv << "scene,family,knob,step_voxels,interpolation,early_termination,quadrature,accumulation,kernel_math,"
         "ms,kernel_ms,samples,ns_per_sample,max_abs,rmse,psnr,non_finite\n";
  std::printf("# %dx%d images; OpenCL device: %s; times: median of %d after one warm-up\n\n", size, size,
              select_device(cl.device).label().c_str(), repeats);
  std::printf("| scene | family | knob | ms | ns/sample | max abs | RMSE | PSNR dB |\n|---|---|---|---|---|---|---|---|\n");

  struct Row {
    std::string scene, family, knob;
    RenderSettings settings;
    double step_voxels, kernel_ms, max_abs;
    bool smooth;
  };
  std::vector<Row> rows;
  std::vector<std::string> convergence;
  for (SceneCase& sc : scenes(size)) {
    // The reference: the double oracle, no early termination, midpoint, at 1/32 voxel; the
    // change from 1/16 is compared with 1/10 of the smallest error measured below and printed
    Scene ref_scene = sc.scene;
    ref_scene.render.early_termination = 1.0;
    ref_scene.render.precision = Precision::float64;
    double ref_step = sc.voxel / 16;
    ref_scene.render.step = ref_step;
    Image reference = oracle->render(ref_scene).image;
    ref_scene.render.step = ref_step / 2;
    Image finer = oracle->render(ref_scene).image;
    const double ref_change = diff_images(reference, finer).max_abs;
    reference = finer;
    ref_step /= 2;

    double smallest_error = std::numeric_limits<double>::infinity();
    for (const Run& run : runs()) {
      Scene s = sc.scene;
      s.render = run.settings;
      s.render.step = run.step_voxels * sc.voxel;
      std::vector<double> ms, kms;
      RenderResult r;
      for (int k = 0; k < 1 + repeats; ++k) {
        r = device->render(s);
        if (k > 0) {
          ms.push_back(r.stats.seconds * 1e3);
          kms.push_back(r.stats.kernel_seconds * 1e3);
        }
      }
      std::sort(ms.begin(), ms.end());
      std::sort(kms.begin(), kms.end());
      const double med = ms[ms.size() / 2], kmed = kms[kms.size() / 2];
      const ImageDiff d = diff_images(reference, r.image);
      if (d.max_abs > 0) smallest_error = std::min(smallest_error, d.max_abs);
      const double ns = r.stats.samples ? kmed * 1e6 / double(r.stats.samples) : 0;
      csv << sc.name << "," << run.family << ",\"" << run.knob << "\"," << run.step_voxels << ","
          << to_string(s.render.interpolation) << "," << s.render.early_termination << "," << to_string(s.render.quadrature)
          << "," << to_string(s.render.accumulation) << "," << to_string(s.render.kernel_math) << "," << med << "," << kmed
          << "," << r.stats.samples << "," << ns << "," << d.max_abs << "," << d.rmse << "," << d.psnr << ","
          << non_finite(r.image) << "\n";
      if (run.family != "factorial" && run.family != "convergence")
        std::printf("| %s | %s | %s | %.2f | %.2f | %.3g | %.3g | %.1f |\n", sc.name.c_str(), run.family.c_str(),
                    run.knob.c_str(), med, ns, d.max_abs, d.rmse, d.psnr);
      rows.push_back({sc.name, run.family, run.knob, s.render, run.step_voxels, kmed, d.max_abs, sc.smooth});
    }
    char line[256];
    std::snprintf(line, sizeof line, "%s: reference step %.4g voxel; halving the step before it changed max abs by %.3g, "
                  "the smallest error measured is %.3g: %s", sc.name.c_str(), ref_step / sc.voxel, ref_change,
                  smallest_error, ref_change <= smallest_error / 10 ? "converged" : "NOT converged to 1/10");
    convergence.push_back(line);
  }
  std::printf("\n## Reference convergence\n\n");
  for (const std::string& c : convergence) std::printf("- %s\n", c.c_str());

  // Presets: the configuration of least total kernel time over the scenes whose worst error
  // over the scenes meets the tier
  std::printf("\n## Presets (worst max abs over the smooth scenes, their total kernel ms)\n\n");
  struct Tier {
    const char* name;
    double max_abs;
  };
  for (Tier tier : {Tier{"draft", 5e-2}, Tier{"interactive", 1e-2}, Tier{"reference", 1e-3}}) {
    std::string best;
    double best_ms = std::numeric_limits<double>::infinity(), best_err = 0;
    std::vector<std::string> knobs;
    for (const Row& r : rows)
      if (std::find(knobs.begin(), knobs.end(), r.family + "/" + r.knob) == knobs.end()) knobs.push_back(r.family + "/" + r.knob);
    for (const std::string& k : knobs) {
      double total = 0, worst = 0;
      for (const Row& r : rows)
        if (r.smooth && r.family + "/" + r.knob == k) {
          total += r.kernel_ms;
          worst = std::max(worst, r.max_abs);
        }
      if (worst <= tier.max_abs && total < best_ms) {
        best_ms = total;
        best = k;
        best_err = worst;
      }
    }
    std::printf("- %s (max abs <= %.0e): %s, worst max abs %.3g, total kernel %.1f ms\n", tier.name, tier.max_abs,
                best.empty() ? "none meets it" : best.c_str(), best_err, best_ms);
  }
  return 0;
}
