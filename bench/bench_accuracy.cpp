// Speed against accuracy: every knob swept one at a time around the quality default, plus a
// small factorial of step x interpolation x early termination, on OpenCL, each run's error
// measured against a converged double-precision reference: computed from the continuous
// field where the scene's generator has a closed form (analytic_reference.h), from the
// voxels with the scalar oracle otherwise (the paper's label map, the real scan).
//
// Usage: volcast_bench_accuracy [--size N] [--big-size N] [--runs N] [--device SPEC] [--csv FILE]
//                               [--scan SCENE.json] [--scenes A,B,...] [--families A,B,...]
//                               [--ref-min-step VOXELS]
// Prints Markdown (the scenes and their references, the one-at-a-time table, the reference
// convergence, the presets) on stdout and progress on stderr; writes the CSV (default
// bench/results/accuracy.csv relative to the working directory). --big-size is the image
// size of the scenes with the most samples per ray (default --size); --scenes and
// --families restrict the sweep (a quick check of the pipeline); the scan is read from
// --scan (default build/scan/ch2bet.json, written by bench/fetch_scan.sh) and skipped, with
// a note, when that file is missing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "analytic_reference.h"
#include "bench_common.h"
#include "volcast/devices.h"
#include "volcast/generators.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

// How a scene's reference image is made
enum class ReferenceKind {
  closed_form,  // a constant field: 1 - (1 - a)^(L / unit) per ray, exact
  analytic,     // the generator's continuous field, integrated by midpoint at a refined step
  voxels,       // the double oracle on the voxels (trilinear, or nearest for labels), refined step
};

const char* to_string(ReferenceKind k) {
  switch (k) {
    case ReferenceKind::closed_form: return "closed-form";
    case ReferenceKind::analytic: return "analytic";
    case ReferenceKind::voxels: return "voxel-oracle";
  }
  return "?";
}

struct SceneCase {
  std::string name;
  Scene scene;
  double voxel;  // the finest spacing: steps are given in voxels
  bool smooth;   // presets are derived from smooth scenes; label maps alias at any step
  // The generator whose continuous field the scene samples, when it has a closed form; its
  // grid and type are taken from the scene's volume (and checked against the voxels)
  std::optional<GeneratorParams> field;
  std::string description;  // for the scenes table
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

GeneratorParams generator(GeneratorKind kind) {
  GeneratorParams p;
  p.kind = kind;
  return p;
}

bool file_exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// The scenes; `big` is the image size of those with the most samples per ray. The
// Marschner-Lobb pair is one continuous scene (the same 40-unit box and transfer function)
// sampled at 41^3 and at 161^3 (spacing 1/4), so their errors against the field show what
// resolution buys.
std::vector<SceneCase> scenes(int size, int big, const std::string& scan_path) {
  const std::string ml_tf = R"("transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0.2, 0.4, 1, 0.05], [0.55, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                   "opacity_unit_distance": 4})";
  std::vector<SceneCase> out;
  GeneratorParams constant = generator(GeneratorKind::constant);
  constant.value = 1;
  out.push_back({"homogeneous", from_json(R"({"volume": {"generator": "constant", "dims": [33, 33, 33]},
      "transfer": {"points": [[0, 1, 0.6, 0.3, 0.05], [2, 1, 0.6, 0.3, 0.05]]}})", size), 1, true, constant,
                 "constant 1, 33^3"});
  GeneratorParams ramp = generator(GeneratorKind::linear);
  ramp.axis = 2;
  out.push_back({"linear-ramp", from_json(R"({"volume": {"generator": "linear", "dims": [33, 33, 33], "axis": "z"},
      "transfer": {"points": [[0, 0, 0, 1, 0], [1, 1, 0.5, 0, 0.2]]}})", size), 1, true, ramp,
                 "linear 0 to 1 along z, 33^3"});
  out.push_back({"marschner-lobb41", from_json(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]}, )" +
      ml_tf + "}", size), 1, true, generator(GeneratorKind::marschner_lobb), "Marschner-Lobb, 41^3"});
  out.push_back({"marschner-lobb161", from_json(R"({"volume": {"generator": "marschner-lobb", "dims": [161, 161, 161],
      "spacing": [0.25, 0.25, 0.25]}, )" + ml_tf + "}", big), 0.25, true, generator(GeneratorKind::marschner_lobb),
                 "Marschner-Lobb, 161^3 at spacing 1/4 (the 41^3 box)"});
  GeneratorParams blob = generator(GeneratorKind::gaussian);
  blob.sigma = 0.3;
  // Nested translucent shells: blue haze, orange shell around f = 0.5, a white core
  out.push_back({"gaussian64", from_json(R"({"volume": {"generator": "gaussian", "dims": [64, 64, 64], "sigma": 0.3},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.1, 0.2, 0.4, 1, 0.004], [0.45, 0.3, 0.5, 1, 0.01], [0.55, 1, 0.5, 0.1, 0.06],
                              [0.8, 1, 0.8, 0.4, 0.02], [1, 1, 1, 1, 0.15]]}})", size), 1, true, blob,
                 "gaussian sigma 0.3, 64^3"});
  out.push_back({"paper128", from_json(R"({"volume": {"generator": "paper", "dims": [128, 128, 128]}})", size), 1, false,
                 std::nullopt, "paper label map, 128^3"});
  if (file_exists(scan_path)) {
    Scene scan = load_scene(scan_path);
    scan.camera.width = scan.camera.height = big;
    const Vec3d sp = scan.volume->spacing();
    const Dims n = scan.volume->dims();
    // Real data: reported, but left out of the presets like the label map (the tiers are
    // measured on fields with known convergence)
    // Named after the scene file: build/scan/ch2bet.json is "scan-ch2bet"
    std::string stem = scan_path.substr(scan_path.find_last_of('/') + 1);
    stem = stem.substr(0, stem.rfind('.'));
    out.push_back({"scan-" + stem, scan, std::min({sp.x, sp.y, sp.z}), false, std::nullopt,
                   "MRI T1 " + scan.volume_source.substr(scan.volume_source.find_last_of('/') + 1) + ", " +
                       std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]) + " " +
                       std::string(to_string(scan.volume->type()))});
  }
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
  for (Interpolation i : {Interpolation::nearest, Interpolation::catmull_rom, Interpolation::bspline}) {
    RenderSettings s = base;
    s.interpolation = i;
    out.push_back({"interpolation", std::string(to_string(i)), 0.5, s});
  }
  // Pre-integration at the default step and at the large steps it exists for
  for (double step : {0.5, 1.0, 2.0}) {
    RenderSettings s = base;
    s.classification = Classification::preintegrated;
    char name[48];
    std::snprintf(name, sizeof name, "preintegrated step %.3g", step);
    out.push_back({"classification", name, step, s});
  }
  // Pre-classification (model 5(e)): the classified voxels blended, the paper's and the
  // opacity-weighted; against the field (post-classification of the continuous field)
  for (Classification c : {Classification::pre, Classification::pre_weighted}) {
    RenderSettings s = base;
    s.classification = c;
    out.push_back({"classification", std::string(to_string(c)), 0.5, s});
  }
  {
    RenderSettings s = base;
    s.storage = Storage::half;
    out.push_back({"storage", "half", 0.5, s});
  }
  {
    RenderSettings s = base;
    s.sampler = Sampler::image;
    out.push_back({"sampler", "image", 0.5, s});
  }
  // The transfer table (model 5(d); the default has 4096 nodes): exact evaluation, coarser, finer
  for (int nodes : {0, 256, 65536}) {
    RenderSettings s = base;
    s.transfer_table = nodes;
    out.push_back({"transfer_table", nodes == 0 ? std::string("exact") : std::to_string(nodes) + " nodes", 0.5, s});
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

bool selected(const std::vector<std::string>& filter, const std::string& name) {
  return filter.empty() || std::find(filter.begin(), filter.end(), name) != filter.end();
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int size = 128, big_size = 0, repeats = 3;
  std::string csv_path = "bench/results/accuracy.csv", scan_path = "build/scan/ch2bet.json";
  std::vector<std::string> scene_filter, family_filter;
  double ref_min_step = 1.0 / 1024;  // voxels: the finest reference step tried
  OpenClOptions cl;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--size") { size = std::atoi(v); ++i; }
    else if (a == "--big-size") { big_size = std::atoi(v); ++i; }
    else if (a == "--runs") { repeats = std::max(1, std::atoi(v)); ++i; }
    else if (a == "--device") { cl.device = v; ++i; }
    else if (a == "--csv") { csv_path = v; ++i; }
    else if (a == "--scan") { scan_path = v; ++i; }
    else if (a == "--scenes") { scene_filter = bench::split(v); ++i; }
    else if (a == "--families") { family_filter = bench::split(v); ++i; }
    else if (a == "--ref-min-step") { ref_min_step = std::atof(v); ++i; }
    else { std::fprintf(stderr, "unknown argument '%s'\n", a.c_str()); return 1; }
  }
  if (big_size <= 0) big_size = size;
  if (size <= 0 || !(ref_min_step > 0)) {
    std::fprintf(stderr, "--size and --ref-min-step must be > 0\n");
    return 1;
  }
  const auto t_start = std::chrono::steady_clock::now();
  auto oracle = make_scalar_renderer();
  auto device = make_opencl_renderer(cl);
  std::ofstream csv(csv_path);
  if (!csv) {
    std::fprintf(stderr, "cannot write %s\n", csv_path.c_str());
    return 1;
  }
  csv << "scene,family,knob,step_voxels,interpolation,early_termination,quadrature,accumulation,kernel_math,"
         "ms,kernel_ms,samples,ns_per_sample,max_abs,rmse,psnr,non_finite,reference,reference_step_voxels,width,height,"
         "max_abs_voxels,rmse_voxels,classification,storage,sampler\n";
  char big_note[96] = "";
  if (big_size != size)
    std::snprintf(big_note, sizeof big_note, " (%dx%d for marschner-lobb161 and the scan)", big_size, big_size);
  std::printf("OpenCL device: %s; %dx%d images%s; times: median of %d after one warm-up.\n\n",
              select_device(cl.device).label().c_str(), size, size, big_note, repeats);

  struct Row {
    std::string scene, family, knob;
    RenderSettings settings;
    double step_voxels, ms, kernel_ms, ns, max_abs, rmse, psnr;
    double max_abs_voxels;  // against the converged trilinear render of the voxels
    bool smooth;
  };
  std::vector<Row> rows;
  std::vector<std::string> convergence, scene_lines, notes;
  std::vector<SceneCase> cases = scenes(size, big_size, scan_path);
  if (!file_exists(scan_path)) {
    const std::string note = "The real scan was skipped: " + scan_path + " does not exist (bench/fetch_scan.sh writes it).";
    std::fprintf(stderr, "%s\n", note.c_str());
    notes.push_back(note);
  }
  for (const std::string& name : scene_filter)
    if (std::none_of(cases.begin(), cases.end(), [&](const SceneCase& c) { return c.name == name; })) {
      std::fprintf(stderr, "--scenes: unknown scene '%s', expected one of:", name.c_str());
      for (const SceneCase& c : cases) std::fprintf(stderr, " %s", c.name.c_str());
      std::fprintf(stderr, "\n");
      return 1;
    }
  for (SceneCase& sc : cases) {
    if (!selected(scene_filter, sc.name)) continue;
    const auto t_scene = std::chrono::steady_clock::now();
    ReferenceKind kind = ReferenceKind::voxels;
    Field field;
    if (sc.field) {
      kind = sc.field->kind == GeneratorKind::constant ? ReferenceKind::closed_form : ReferenceKind::analytic;
      sc.field->grid = sc.scene.volume->grid();
      sc.field->type = sc.scene.volume->type();
      field = make_field(*sc.field);
      // The continuous field must be what the voxels hold at the voxel centres, reached the
      // way the renderers reach them (box-centred): else the reference is another scene
      const double mismatch = bench::max_voxel_mismatch(*sc.scene.volume, field);
      std::fprintf(stderr, "%s: field at the voxel centres against the voxels: max abs %.3g\n", sc.name.c_str(), mismatch);
      if (!(mismatch <= 1e-6)) {
        std::fprintf(stderr, "%s: the analytic field does not match the voxels (%.3g): a bench bug\n", sc.name.c_str(),
                     mismatch);
        return 2;
      }
      char line[160];
      std::snprintf(line, sizeof line, "%s: the field at the voxel centres equals the voxels to %.3g (max abs)",
                    sc.name.c_str(), mismatch);
      notes.push_back(line);
    }

    // Every run on the device first: the reference is refined against their errors
    struct Measured {
      const Run* run;
      Scene scene;
      RenderResult result;
      double ms, kernel_ms;
    };
    std::vector<Measured> measured;
    const std::vector<Run> all_runs = runs();
    for (const Run& run : all_runs) {
      if (!selected(family_filter, run.family)) continue;
      Scene s = sc.scene;
      s.render = run.settings;
      s.render.step = run.step_voxels * sc.voxel;
      std::vector<double> ms, kms;
      RenderResult r;
      try {
        r = device->render(s);  // the warm-up; a knob this scene cannot take is skipped
      } catch (const InputError& e) {
        std::fprintf(stderr, "%s: %s skipped: %s\n", sc.name.c_str(), run.knob.c_str(), e.what());
        continue;
      }
      for (int k = 1; k < 1 + repeats; ++k) {
        r = device->render(s);
        if (k > 0) {
          ms.push_back(r.stats.seconds * 1e3);
          kms.push_back(r.stats.kernel_seconds * 1e3);
        }
      }
      std::sort(ms.begin(), ms.end());
      std::sort(kms.begin(), kms.end());
      measured.push_back({&run, s, std::move(r), ms[ms.size() / 2], kms[kms.size() / 2]});
    }
    const double sweep_s = seconds_since(t_scene);
    std::fprintf(stderr, "%s: %zu runs on the device in %.1f s\n", sc.name.c_str(), measured.size(), sweep_s);

    auto smallest_error = [&](const Image& reference) {
      double e = std::numeric_limits<double>::infinity();
      for (const Measured& m : measured) {
        const double d = diff_images(reference, m.result.image).max_abs;
        if (d > 0) e = std::min(e, d);
      }
      return e;
    };

    // The reference: the closed form, or midpoint without early termination in double at
    // 1/16 voxel, halved until halving changes no pixel by more than 1/10 of the smallest
    // error measured against it (or the step reaches --ref-min-step). Scenes with a field
    // get two: the field's (the total error, reconstruction included) and the voxels'
    // (the rendering error of the knobs on the same trilinear voxels, which the presets use)
    struct Reference {
      ReferenceKind kind;
      Image image;
      double step = 0, change = 0, smallest = 0, seconds = 0;
      bool converged = true;
    };
    auto make_reference = [&](ReferenceKind k) {
      const auto t_ref = std::chrono::steady_clock::now();
      Reference ref{k, Image(), 0, 0, 0, 0, true};
      Scene ref_scene = sc.scene;
      ref_scene.render.early_termination = 1.0;
      ref_scene.render.precision = Precision::float64;
      ref_scene.render.quadrature = Quadrature::midpoint;
      ref_scene.render.accumulation = Accumulation::product;
      ref_scene.render.transfer_table = 0;  // the exact control points (model 5(a))
      auto render_reference = [&](double step_voxels) {
        const auto t0 = std::chrono::steady_clock::now();
        Image img;
        if (k == ReferenceKind::analytic) {
          img = bench::render_field(ref_scene, field, step_voxels * sc.voxel);
        } else {
          ref_scene.render.step = step_voxels * sc.voxel;
          img = oracle->render(ref_scene).image;
        }
        std::fprintf(stderr, "%s: %s reference at %.4g voxel in %.1f s\n", sc.name.c_str(), to_string(k), step_voxels,
                     seconds_since(t0));
        return img;
      };
      if (k == ReferenceKind::closed_form) {
        ref.image = bench::render_constant(ref_scene, sc.field->value);
        ref.smallest = smallest_error(ref.image);
      } else {
        ref.step = 1.0 / 16;
        ref.image = render_reference(ref.step);
        for (;;) {
          Image finer = render_reference(ref.step / 2);
          ref.change = diff_images(ref.image, finer).max_abs;
          ref.image = std::move(finer);
          ref.step /= 2;
          ref.smallest = smallest_error(ref.image);
          if (ref.change <= ref.smallest / 10 || ref.step / 2 < ref_min_step * (1 - 1e-9)) break;
        }
        ref.converged = ref.change <= ref.smallest / 10;
      }
      ref.seconds = seconds_since(t_ref);
      char line[512];
      if (k == ReferenceKind::closed_form)
        std::snprintf(line, sizeof line, "%s: closed-form reference 1 - (1 - a)^(L / unit), exact; the smallest error "
                      "measured is %.3g", sc.name.c_str(), ref.smallest);
      else
        std::snprintf(line, sizeof line, "%s: %s reference at step %.4g voxel; halving the step before it changed max "
                      "abs by %.3g, the smallest error measured is %.3g: %s", sc.name.c_str(), to_string(k), ref.step,
                      ref.change, ref.smallest, ref.converged ? "converged" : "NOT converged to 1/10");
      convergence.push_back(line);
      std::fprintf(stderr, "%s\n", line);
      return ref;
    };
    const Reference reference = make_reference(kind);
    const Reference voxel_reference = kind == ReferenceKind::voxels ? reference : make_reference(ReferenceKind::voxels);
    const double ref_s = reference.seconds + (kind == ReferenceKind::voxels ? 0 : voxel_reference.seconds);
    const double ref_step = reference.step;
    const bool converged = reference.converged && voxel_reference.converged;
    char line[512];
    char step_text[32] = "exact";
    if (kind != ReferenceKind::closed_form) std::snprintf(step_text, sizeof step_text, "1/%.0f", 1 / ref_step);
    std::snprintf(line, sizeof line, "| %s | %s | %dx%d | %s | %s | %s | %.1f | %.1f |", sc.name.c_str(),
                  sc.description.c_str(), sc.scene.camera.width, sc.scene.camera.height, to_string(kind), step_text,
                  kind == ReferenceKind::closed_form && voxel_reference.converged ? "-" : (converged ? "yes" : "no"),
                  sweep_s, ref_s);
    scene_lines.push_back(line);

    // The errors against the reference
    for (const Measured& m : measured) {
      const Run& run = *m.run;
      const RenderSettings& rs = m.scene.render;
      const ImageDiff d = diff_images(reference.image, m.result.image);
      const ImageDiff dv = diff_images(voxel_reference.image, m.result.image);
      const double ns = m.result.stats.samples ? m.kernel_ms * 1e6 / double(m.result.stats.samples) : 0;
      csv << sc.name << "," << run.family << ",\"" << run.knob << "\"," << run.step_voxels << ","
          << to_string(rs.interpolation) << "," << rs.early_termination << "," << to_string(rs.quadrature) << ","
          << to_string(rs.accumulation) << "," << to_string(rs.kernel_math) << "," << m.ms << "," << m.kernel_ms << ","
          << m.result.stats.samples << "," << ns << "," << d.max_abs << "," << d.rmse << "," << d.psnr << ","
          << non_finite(m.result.image) << "," << to_string(kind) << "," << ref_step << "," << m.scene.camera.width
          << "," << m.scene.camera.height << "," << dv.max_abs << "," << dv.rmse << "," << to_string(rs.classification)
          << "," << to_string(rs.storage) << "," << to_string(rs.sampler) << "\n";
      rows.push_back({sc.name, run.family, run.knob, rs, run.step_voxels, m.ms, m.kernel_ms, ns, d.max_abs, d.rmse,
                      d.psnr, dv.max_abs, sc.smooth});
    }
    csv.flush();
    std::fprintf(stderr, "%s: done in %.1f s (total %.1f s)\n", sc.name.c_str(), seconds_since(t_scene),
                 seconds_since(t_start));
  }

  // The scenes and their references
  std::printf("| scene | volume | image | reference | reference step (voxels) | converged | sweep s | reference s |\n"
              "|---|---|---|---|---|---|---|---|\n");
  for (const std::string& l : scene_lines) std::printf("%s\n", l.c_str());
  if (!notes.empty()) std::printf("\n");
  for (const std::string& n : notes) std::printf("- %s\n", n.c_str());

  // The one-at-a-time runs (the factorial and convergence rows are in the CSV)
  std::printf("\nErrors against the scene's reference (the field where it has one), and max abs against the "
              "converged trilinear render of the voxels (\"vs voxels\": the rendering error alone):\n");
  // Each knob's speed-up over the scene's quality default (kernel time), and its error
  // relative to the default's (max abs against the voxels)
  auto default_of = [&](const std::string& scene) -> const Row* {
    for (const Row& r : rows)
      if (r.scene == scene && r.family == "default") return &r;
    return nullptr;
  };
  std::printf("\n| scene | family | knob | ms | ns/sample | speed-up | max abs | RMSE | PSNR dB | max abs vs voxels | "
              "error / default's |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
    if (r.family != "factorial" && r.family != "convergence") {
      const Row* d = default_of(r.scene);
      const double speedup = d && r.kernel_ms > 0 ? d->kernel_ms / r.kernel_ms : 0;
      const double relative = d && d->max_abs_voxels > 0 ? r.max_abs_voxels / d->max_abs_voxels : 0;
      std::printf("| %s | %s | %s | %.2f | %.2f | %.2fx | %.3g | %.3g | %.1f | %.3g | %.2g |\n", r.scene.c_str(),
                  r.family.c_str(), r.knob.c_str(), r.ms, r.ns, speedup, r.max_abs, r.rmse, r.psnr, r.max_abs_voxels,
                  relative);
    }
  std::printf("\nReference convergence:\n\n");
  for (const std::string& c : convergence) std::printf("- %s\n", c.c_str());

  // Presets: the configuration of least total kernel time over the scenes whose worst error
  // over the scenes meets the tier
  std::printf("\nPresets (worst max abs against the voxels' converged render over the smooth scenes, their total "
              "kernel ms; the error a knob adds, not the grid's reconstruction error, which no knob of a preset "
              "removes):\n\n");
  struct Tier {
    const char* name;
    double max_abs;
  };
  for (Tier tier : {Tier{"draft", 5e-2}, Tier{"interactive", 1e-2}, Tier{"reference", 1e-3}}) {
    std::string best, closest;
    double best_ms = std::numeric_limits<double>::infinity(), best_err = 0;
    double closest_err = std::numeric_limits<double>::infinity();
    std::vector<std::string> knobs;
    // Candidates: what a preset can set on every backend and scene (step, interpolation,
    // early termination, quadrature); not the OpenCL-only or scene-restricted knobs
    for (const Row& r : rows)
      if (r.family != "classification" && r.family != "storage" && r.family != "sampler" && r.family != "kernel_math" &&
          std::find(knobs.begin(), knobs.end(), r.family + "/" + r.knob) == knobs.end())
        knobs.push_back(r.family + "/" + r.knob);
    for (const std::string& k : knobs) {
      double total = 0, worst = 0;
      for (const Row& r : rows)
        if (r.smooth && r.family + "/" + r.knob == k) {
          total += r.kernel_ms;
          worst = std::max(worst, r.max_abs_voxels);
        }
      if (worst <= tier.max_abs && total < best_ms) {
        best_ms = total;
        best = k;
        best_err = worst;
      }
      if (worst < closest_err) {
        closest_err = worst;
        closest = k;
      }
    }
    if (!best.empty())
      std::printf("- %s (max abs <= %.0e): %s, worst max abs %.3g, total kernel %.1f ms\n", tier.name, tier.max_abs,
                  best.c_str(), best_err, best_ms);
    else
      // Say how close the sweep came, and where the worst error was
      std::printf("- %s (max abs <= %.0e): none meets it; the closest is %s, worst max abs %.3g\n", tier.name,
                  tier.max_abs, closest.empty() ? "-" : closest.c_str(), closest_err);
  }
  // Ambient occlusion (model 7): its two knobs on the smooth scenes and the scan, each lit by
  // one directional light and shaded; the error of a direction count is measured against
  // 256 directions at the same radius (the device's render: the sphere's sampling error is
  // far above float rounding), the cost against the same shaded scene without occlusion
  if (selected(family_filter, "ambient_occlusion")) {
    std::printf("\nAmbient occlusion (`render.ambient_occlusion`, docs/model.md section 7), each scene shaded by one "
                "directional light (Cook-Torrance, step 0.5 voxel): max abs against the same radius with 256 "
                "directions, and the kernel time against the shaded scene without occlusion:\n\n"
                "| scene | radius (voxels) | directions | ms | slowdown | max abs vs 256 directions | RMSE |\n"
                "|---|---|---|---|---|---|---|\n");
    for (const SceneCase& sc : cases) {
      if (!selected(scene_filter, sc.name) || sc.name == "homogeneous" || sc.name == "linear-ramp" ||
          sc.name == "paper128" || sc.name == "marschner-lobb161")
        continue;
      Scene s = sc.scene;
      s.render = RenderSettings();
      s.render.step = 0.5 * sc.voxel;
      Light light;
      light.type = Light::Type::directional;
      light.direction = {-1, -0.5, -0.7};
      s.lights = {light};
      auto kernel_ms = [&](const Scene& scene, Image* image) {
        std::vector<double> t;
        RenderResult r = device->render(scene);
        for (int k = 0; k < repeats; ++k) {
          r = device->render(scene);
          t.push_back(r.stats.kernel_seconds * 1e3);
        }
        std::sort(t.begin(), t.end());
        if (image) *image = r.image;
        return t[t.size() / 2];
      };
      const double plain_ms = kernel_ms(s, nullptr);
      for (double radius : {2.0, 8.0}) {
        Scene ref = s;
        ref.render.ambient_occlusion = AmbientOcclusion{radius * sc.voxel, 256};
        const Image reference = device->render(ref).image;
        for (int n : {4, 16, 64}) {
          Scene o = s;
          o.render.ambient_occlusion = AmbientOcclusion{radius * sc.voxel, n};
          Image img;
          const double ms = kernel_ms(o, &img);
          const ImageDiff d = diff_images(reference, img);
          std::printf("| %s | %g | %d | %.2f | %.2fx | %.3g | %.3g |\n", sc.name.c_str(), radius, n, ms,
                      plain_ms > 0 ? ms / plain_ms : 0.0, d.max_abs, d.rmse);
          std::fflush(stdout);
        }
      }
      std::fprintf(stderr, "%s: ambient occlusion done (total %.1f s)\n", sc.name.c_str(), seconds_since(t_start));
    }
  }
  std::fprintf(stderr, "total %.1f s\n", seconds_since(t_start));
  std::printf("\nTotal benchmark time: %.0f s.\n", seconds_since(t_start));
  return 0;
}
