// How the OpenCL frame time scales: with image size, volume size (and one anisotropic
// volume), step, opacity (rays that terminate early against rays that cross everything),
// empty-space skipping, and the work-group shape and tile size. The paper scene, unshaded,
// framed as the built-in default view. Thread counts are a property of the PoCL process:
// bench/run_scaling.sh runs this once per POCL_MAX_PTHREAD_COUNT.
//
// Usage: volcast_bench_scaling [--runs N] [--device SPEC] [--only SWEEP,...] [--label TEXT]
// Prints one Markdown table per sweep: ms per frame (median of N after 2 warm-ups), kernel
// ms, effective samples (box chord / step over the pixels), samples taken, ns per effective
// sample, and the device memory the frame needs.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench_common.h"
#include "volcast/devices.h"
#include "volcast/generators.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

// The paper scene at `dims` and `spacing`, unshaded, the default view scaled to the box
Scene paper(const Dims& dims, const Vec3d& spacing, int size) {
  GeneratorParams p;
  p.kind = GeneratorKind::paper;
  p.type = DataType::uint8;
  p.grid.dims = dims;
  p.grid.spacing = spacing;
  Scene s = default_scene();
  const Scene reference_view = s;
  s.volume = std::make_shared<const Volume>(generate(p));
  s.lights.clear();
  s.render.shadows = false;
  // The same view of the new box: eye and centre scaled with the box
  const Vec3d c0 = reference_view.volume->box_centre(), c1 = s.volume->box_centre();
  const double scale = length(s.volume->box_hi() - s.volume->box_lo()) /
                       length(reference_view.volume->box_hi() - reference_view.volume->box_lo());
  s.camera.center = c1;
  s.camera.eye = c1 + scale * (reference_view.camera.eye - c0);
  s.camera.width = s.camera.height = size;
  const Vec3d sp = s.volume->spacing();
  s.render.step = std::min({sp.x, sp.y, sp.z});
  return s;
}

struct Row {
  std::string name;
  double ms, kernel_ms, effective, taken, device_bytes;
};

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  std::string label = "default threads";
  std::vector<std::string> only;
  OpenClOptions cl;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--runs") { runs = std::max(1, std::atoi(v)); ++i; }
    else if (a == "--device") { cl.device = v; ++i; }
    else if (a == "--only") { only = bench::split(v); ++i; }
    else if (a == "--label") { label = v; ++i; }
    else { std::fprintf(stderr, "unknown argument '%s'\n", a.c_str()); return 1; }
  }
  auto wanted = [&](const std::string& sweep) { return only.empty() || std::find(only.begin(), only.end(), sweep) != only.end(); };
  std::printf("OpenCL device: %s (%s); %d warm-up frames, median of %d\n", select_device(cl.device).label().c_str(),
              label.c_str(), 2, runs);

  auto measure = [&](const std::string& name, const Scene& s, const OpenClOptions& o) {
    auto r = make_opencl_renderer(o);
    std::vector<double> wall, kernel;
    RenderStats last;
    for (int i = 0; i < 2 + runs; ++i) {
      const RenderResult res = r->render(s);
      if (i >= 2) {
        wall.push_back(res.stats.seconds);
        kernel.push_back(res.stats.kernel_seconds);
      }
      last = res.stats;
    }
    std::sort(wall.begin(), wall.end());
    std::sort(kernel.begin(), kernel.end());
    // Device memory: the voxels in their type, and per pixel RGBA + depth (float) and a
    // sample count (uint); the tables are a few kB
    const double pixels = double(s.camera.width) * s.camera.height;
    const double bytes = double(s.volume->size_bytes()) + pixels * (4 * 4 + 4 + 4);
    return Row{name, wall[wall.size() / 2] * 1e3, kernel[kernel.size() / 2] * 1e3, bench::effective_samples(s),
               double(last.samples), bytes};
  };
  auto table = [&](const char* title, const std::vector<Row>& rows) {
    std::printf("\n%s\n\n| case | ms/frame | kernel ms | effective Msamples | taken | ns/effective sample | device MB |\n"
                "|---|---|---|---|---|---|---|\n", title);
    for (const Row& r : rows)
      std::printf("| %s | %.1f | %.1f | %.1f | %.2f | %.2f | %.1f |\n", r.name.c_str(), r.ms, r.kernel_ms, r.effective / 1e6,
                  r.taken / r.effective, r.kernel_ms * 1e6 / r.effective, r.device_bytes / 1e6);
    std::fflush(stdout);
  };

  // One throwaway measurement first: the first frames of a process run slower (PoCL's
  // thread pool and caches warming), which would otherwise land on the first case
  measure("warm-up", paper({256, 256, 256}, {1, 1, 1}, 512), cl);

  if (wanted("image")) {
    std::vector<Row> rows;
    const Scene base = paper({256, 256, 256}, {1, 1, 1}, 256);
    for (int size : {256, 512, 1024, 2048}) {
      Scene s = base;
      s.camera.width = s.camera.height = size;
      rows.push_back(measure(std::to_string(size) + "^2", s, cl));
    }
    table("Image size (paper 256^3, step 1 voxel):", rows);
  }
  if (wanted("volume")) {
    std::vector<Row> rows;
    for (std::uint64_t n : {64, 128, 256, 512})
      rows.push_back(measure(std::to_string(n) + "^3", paper({n, n, n}, {1, 1, 1}, 512), cl));
    rows.push_back(measure("256x256x128, spacing 1x1x2", paper({256, 256, 128}, {1, 1, 2}, 512), cl));
    table("Volume size (512^2 image, step 1 voxel of the finest spacing, the same view):", rows);
  }
  if (wanted("step")) {
    std::vector<Row> rows;
    const Scene base = paper({256, 256, 256}, {1, 1, 1}, 512);
    for (double step : {0.25, 0.5, 1.0, 2.0}) {
      Scene s = base;
      s.render.step = step;
      char name[32];
      std::snprintf(name, sizeof name, "step %.2g voxel", step);
      rows.push_back(measure(name, s, cl));
    }
    table("Step (paper 256^3, 512^2):", rows);
  }
  if (wanted("opacity")) {
    std::vector<Row> rows;
    const Scene base = paper({256, 256, 256}, {1, 1, 1}, 512);
    rows.push_back(measure("paper labels (low opacity: rays cross the volume)", base, cl));
    for (double a : {0.05, 0.5}) {
      Scene s = base;
      std::map<std::int64_t, Rgba> labels = s.transfer.labels();
      for (auto& [label_value, c] : labels)
        if (c.a > 0) c.a = a;
      s.transfer = TransferFunction::from_labels(labels, s.transfer.opacity_unit_distance());
      char name[96];
      std::snprintf(name, sizeof name, "every visible label at opacity %.2g (early termination 0.99)", a);
      rows.push_back(measure(name, s, cl));
    }
    table("Opacity (paper 256^3, 512^2, step 1 voxel):", rows);
  }
  if (wanted("skipping")) {
    std::vector<Row> rows;
    const Scene base = paper({256, 256, 256}, {1, 1, 1}, 512);
    for (int block : {0, 4, 8, 16, 32}) {
      Scene s = base;
      s.render.empty_space_block = block;
      rows.push_back(measure(block ? "empty-space blocks of " + std::to_string(block) : std::string("skipping off"), s, cl));
    }
    table("Empty-space skipping (paper 256^3, 512^2, step 1 voxel):", rows);
  }
  if (wanted("workgroup")) {
    std::vector<Row> rows;
    const Scene base = paper({256, 256, 256}, {1, 1, 1}, 512);
    for (auto [lx, ly] : {std::pair<int, int>{8, 8}, {4, 4}, {8, 4}, {16, 4}, {16, 16}, {32, 2}, {0, 0}}) {
      OpenClOptions o = cl;
      o.local_x = lx;
      o.local_y = ly;
      rows.push_back(measure(lx ? "work-group " + std::to_string(lx) + "x" + std::to_string(ly) : std::string("work-group: PoCL's choice"), base, o));
    }
    for (int tile : {64, 128, 256, 512}) {
      OpenClOptions o = cl;
      o.tile_size = tile;
      rows.push_back(measure("tile " + std::to_string(tile) + " (work-group 8x8)", base, o));
    }
    table("Work-group shape and tile size (paper 256^3, 512^2, step 1; default 8x8, adaptive bands):", rows);
  }
  return 0;
}
