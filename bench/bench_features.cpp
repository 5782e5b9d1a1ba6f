// The cost of each rendering feature on the paper scene: unshaded, Blinn-Phong,
// Cook-Torrance, with shadows, isosurfaces with max_depth 0 / 1 / 3, pre-classification,
// ambient occlusion, the transmitted highlight and clipping, each with the
// specialised and the generic OpenCL program (and optionally the scalar oracle).
//
// Usage: volcast_bench_features [--size N] [--runs N] [--device SPEC] [--scalar]
// Prints ms per frame (median of --runs after 2 warm-up frames) per configuration.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

struct Config {
  std::string name;
  Scene scene;
};

std::vector<Config> configs(int size) {
  Scene base = default_scene();  // the paper scene with its point light
  base.camera.width = base.camera.height = size;
  const std::vector<Light> light = base.lights;
  auto with = [&](auto&& change) {
    Scene s = base;
    s.lights.clear();
    s.render.shadows = false;
    change(s);
    return s;
  };
  std::vector<Config> out;
  out.push_back({"unshaded", with([](Scene&) {})});
  out.push_back({"blinn-phong", with([&](Scene& s) {
                   s.lights = light;
                   s.material.model = SpecularModel::blinn_phong;
                 })});
  out.push_back({"cook-torrance", with([&](Scene& s) { s.lights = light; })});
  out.push_back({"cook-torrance+shadows", with([&](Scene& s) {
                   s.lights = light;
                   s.render.shadows = true;
                   s.render.shadow_step = 2.0;
                 })});
  for (int depth : {0, 1, 3})
    out.push_back({"isosurface/max_depth" + std::to_string(depth), with([&](Scene& s) {
                     // The sphere's surface (between labels 1 and 2), a glassy mirror
                     s.lights = light;
                     s.transfer = TransferFunction::from_points({{0, {1, 0.9, 0.8, 1}}, {3, {1, 0.9, 0.8, 1}}});
                     s.render.mode = RenderMode::isosurface;
                     s.render.iso_value = 1.5;
                     s.render.max_depth = depth;
                     s.material.ks = 0.3;
                     s.material.kt = 0.3;
                   })});
  // The paper's last terms (issue 14): pre-classified labels, ambient occlusion, the
  // transmitted highlight
  out.push_back({"pre", with([](Scene& s) { s.render.classification = Classification::pre; })});
  out.push_back({"pre-weighted", with([](Scene& s) { s.render.classification = Classification::pre_weighted; })});
  out.push_back({"cook-torrance+occlusion R8 N8", with([&](Scene& s) {
                   s.lights = light;
                   s.render.ambient_occlusion = AmbientOcclusion{8, 8};
                 })});
  out.push_back({"cook-torrance+occlusion R8 N32", with([&](Scene& s) {
                   s.lights = light;
                   s.render.ambient_occlusion = AmbientOcclusion{8, 32};
                 })});
  // Clipping (issue 16): a plane through the centre, a kept crop box, the cut-away box
  const Vec3d centre = base.volume->box_centre();
  const double side = base.volume->box_hi().x - base.volume->box_lo().x;
  ClipPlane plane;
  plane.point = centre;
  plane.normal = {1, 0.3, 0.2};
  CropBox quarter;
  quarter.min = centre;
  quarter.max = base.volume->box_hi() + Vec3d(side, side, side);
  // Planes and boxes that keep everything: the mechanism's own cost, the image unchanged
  ClipPlane outside = plane;
  outside.point = base.volume->box_lo() - Vec3d(side, side, side);
  CropBox elsewhere;
  elsewhere.min = base.volume->box_hi() + Vec3d(side, side, side);
  elsewhere.max = elsewhere.min + Vec3d(side, side, side);
  elsewhere.invert = true;
  out.push_back({"unshaded+clip plane keeping all", with([&](Scene& s) { s.render.clip_planes = {outside}; })});
  out.push_back({"unshaded+cut-away of nothing", with([&](Scene& s) { s.render.crop = elsewhere; })});
  out.push_back({"unshaded+clip plane", with([&](Scene& s) { s.render.clip_planes = {plane}; })});
  out.push_back({"unshaded+crop", with([&](Scene& s) { s.render.crop = quarter; })});
  out.push_back({"unshaded+cut-away", with([&](Scene& s) {
                   s.render.crop = quarter;
                   s.render.crop->invert = true;
                 })});
  out.push_back({"cook-torrance+clip plane", with([&](Scene& s) {
                   s.lights = light;
                   s.render.clip_planes = {plane};
                 })});
  const Scene iso = out[5].scene;  // isosurface/max_depth1
  out.push_back({"isosurface/max_depth1+occlusion R8 N8", [&] {
                   Scene s = iso;
                   s.render.ambient_occlusion = AmbientOcclusion{8, 8};
                   return s;
                 }()});
  out.push_back({"isosurface/max_depth1+transmitted", [&] {
                   Scene s = iso;
                   s.material.transmitted_highlight = true;
                   return s;
                 }()});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int size = 512, runs = 5;
  bool scalar = false;
  OpenClOptions cl;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--size") { size = std::atoi(v); ++i; }
    else if (a == "--runs") { runs = std::max(1, std::atoi(v)); ++i; }
    else if (a == "--device") { cl.device = v; ++i; }
    else if (a == "--scalar") { scalar = true; }
    else { std::fprintf(stderr, "unknown argument '%s'\n", a.c_str()); return 1; }
  }
  std::printf("# paper scene 256^3, %dx%d, step 1 voxel; 2 warm-up frames, median of %d\n", size, size, runs);
  std::printf("%-34s %14s %14s %14s\n", "feature", "opencl_ms", "generic_ms", "scalar_ms");
  OpenClOptions generic = cl;
  generic.specialise = false;
  auto specialised_renderer = make_opencl_renderer(cl);
  auto generic_renderer = make_opencl_renderer(generic);
  auto scalar_renderer = make_scalar_renderer();
  auto median_ms = [&](Renderer& r, const Scene& s, int n) {
    std::vector<double> t;
    for (int i = 0; i < 2 + n; ++i) {
      const double sec = r.render(s).stats.seconds;
      if (i >= 2) t.push_back(sec);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2] * 1e3;
  };
  for (const Config& c : configs(size)) {
    const double a = median_ms(*specialised_renderer, c.scene, runs);
    const double b = median_ms(*generic_renderer, c.scene, runs);
    const double sc = scalar ? median_ms(*scalar_renderer, c.scene, 1) : 0.0;
    std::printf("%-34s %14.1f %14.1f %14s\n", c.name.c_str(), a, b, scalar ? std::to_string(int(sc)).c_str() : "-");
    std::fflush(stdout);
  }
  return 0;
}
