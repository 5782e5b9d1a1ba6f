// The device-portability matrix and its comparison with the oracle.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "check/tolerances.h"
#include "volcast/check.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast {

namespace {

struct Case {
  std::string name;
  std::string json;            // the scene
  check::Tolerance tolerance;  // kSmooth or kDiscrete, by what the scene samples
  bool specialise = true;      // false: the generic program
  bool host = false;           // rendered over a host's tilted plane (host_plane)
  bool series = false;         // a time series: step 1 rendered after step 0 (with_second_step)
};

// The scene as a series of two steps on its grid (docs/model.md section 13): step 0 its own
// volume, step 1 a Gaussian blob. The device renders step 0 and then step 1 on one renderer,
// so a renderer that kept step 0's voxels fails against the oracle's step 1
void with_second_step(Scene& scene) {
  auto series = std::make_shared<TimeSeries>();
  series->steps = {"step 0: " + scene.volume_source, "step 1: gaussian"};
  const std::shared_ptr<const Volume> first = scene.volume;
  GeneratorParams blob;
  blob.kind = GeneratorKind::gaussian;
  blob.type = first->type();
  blob.grid = first->grid();
  blob.sigma = 0.35;
  series->read = [first, blob](int t, std::vector<std::string>*) {
    return t == 0 ? Volume::copy(first->type(), first->grid(), first->data()) : generate(blob);
  };
  scene.series = std::move(series);
  scene.time = 0;
}

// A host's opaque plane through the box centre, tilted to the view, with a checkered
// translucent colour (docs/model.md section 10): each ray ends where it meets the plane
std::shared_ptr<const HostLayer> host_plane(const Scene& scene) {
  auto layer = std::make_shared<HostLayer>();
  const Vec3d c = scene.volume->box_centre(), n = normalize(Vec3d(0.3, 1, 0.5));
  for (int py = 0; py < scene.camera.height; ++py)
    for (int px = 0; px < scene.camera.width; ++px) {
      const Camera::Ray r = scene.camera.ray(px, py);
      const double s = dot(n, r.direction), t = s != 0 ? dot(n, c - r.origin) / s : -1;
      layer->depth.push_back(t >= 0 ? float(t) : std::numeric_limits<float>::infinity());
      const float a = (px / 4 + py / 4) % 2 ? 0.8f : 0.3f;
      for (float v : {0.2f * a, 0.7f * a, 0.4f * a, a}) layer->rgba.push_back(v);
    }
  return layer;
}

// Paper, homogeneous, linear ramps and Marschner-Lobb; both projections, both
// interpolations, both transfer-function kinds, every voxel type, steps 0.25 to 2 voxels,
// odd image sizes, background and early termination on and off, and one generic build.
std::vector<Case> cases() {
  using check::kDiscrete;
  using check::kImage;
  using check::kSmooth;
  using check::kSurface;
  const std::string paper = R"("volume": {"generator": "paper", "dims": [64, 64, 64]})";
  const std::string homogeneous =
      R"("volume": {"generator": "constant", "dims": [17, 13, 9], "spacing": [1, 1.5, 0.8], "origin": [-3, 2, 1]},
         "transfer": {"points": [[0, 0.9, 0.5, 2.0, 0.3], [2, 0.9, 0.5, 2.0, 0.3]], "opacity_unit_distance": 0.7})";
  const std::string ml = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
         "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0.2, 0.4, 1, 0.05], [0.55, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                      "opacity_unit_distance": 4})";
  const std::string ortho = R"("projection": "orthographic")";
  auto scene = [](const std::string& volume, const std::string& camera, const std::string& render) {
    return "{" + volume + ", \"camera\": {" + camera + "}, \"render\": {" + render + "}}";
  };
  return {
      {"paper/perspective/labels/step1/96x96", scene(paper, R"("width": 96, "height": 96)", ""), kDiscrete},
      {"paper/orthographic/labels/step0.5/background/7x5",
       scene(paper, ortho + R"(, "width": 7, "height": 5)", R"("step": 0.5, "background": [0.1, 0.2, 0.3])"), kDiscrete},
      {"paper/perspective/labels/step2/513x257",
       scene(R"("volume": {"generator": "paper", "dims": [48, 48, 48]})", R"("width": 513, "height": 257)",
             R"("step": 2)"),
       kDiscrete},
      {"paper/perspective/labels/step1/96x96/generic", scene(paper, R"("width": 96, "height": 96)", ""), kDiscrete,
       false},
      {"homogeneous/orthographic/trilinear/step0.7/7x5",
       scene(homogeneous, ortho + R"(, "width": 7, "height": 5)", R"("step": 0.7, "early_termination": 1)"), kSmooth},
      {"homogeneous/perspective/trilinear/step2/1x1",
       scene(homogeneous, R"("width": 1, "height": 1)", R"("step": 2, "early_termination": 1)"), kSmooth},
      {"homogeneous/perspective/nearest/step0.25/background/33x17",
       scene(homogeneous, R"("width": 33, "height": 17)",
             R"("step": 0.25, "interpolation": "nearest", "background": [1, 1, 1])"),
       kSmooth},
      {"linear-float32/perspective/trilinear/step0.25/64x48",
       scene(R"("volume": {"generator": "linear", "dims": [24, 20, 28], "axis": "z", "v0": 0, "v1": 1},
                "transfer": {"points": [[0, 1, 0, 0, 0], [0.5, 0, 1, 0, 0.1], [1, 0, 0, 1, 0.3]]})",
             R"("width": 64, "height": 48)", R"("step": 0.25)"),
       kSmooth},
      {"linear-uint16/orthographic/nearest/step1.3/background/40x30",
       scene(R"("volume": {"generator": "linear", "dims": [30, 30, 30], "dtype": "uint16", "axis": "x", "v0": 0, "v1": 4000},
                "transfer": {"points": [[500, 1, 1, 1, 0], [3500, 1, 0.5, 0, 0.2]]})",
             ortho + R"(, "width": 40, "height": 30)", R"("step": 1.3, "interpolation": "nearest", "background": [0, 0, 0.2])"),
       kDiscrete},
      {"linear-int16/perspective/trilinear/step0.5/generic/31x23",
       scene(R"("volume": {"generator": "linear", "dims": [20, 32, 16], "dtype": "int16", "axis": "y", "v0": -1000, "v1": 3000},
                "transfer": {"points": [[-1000, 0, 0, 1, 0.02], [3000, 1, 0, 0, 0.2]]})",
             R"("width": 31, "height": 23)", R"("step": 0.5)"),
       kSmooth, false},
      {"marschner-lobb41/perspective/trilinear/step0.5/64x64", scene(ml, R"("width": 64, "height": 64)", R"("step": 0.5)"),
       kSmooth},
      {"marschner-lobb41/perspective/catmull-rom/step0.5/40x40",
       scene(ml, R"("width": 40, "height": 40)", R"("step": 0.5, "interpolation": "catmull-rom")"), kSmooth},
      {"linear-int16/orthographic/catmull-rom/generic/21x17",
       scene(R"("volume": {"generator": "linear", "dims": [20, 32, 16], "dtype": "int16", "axis": "y", "v0": -1000, "v1": 3000},
                "transfer": {"points": [[-1000, 0, 0, 1, 0.02], [3000, 1, 0, 0, 0.2]]})",
             ortho + R"(, "width": 21, "height": 17)", R"("interpolation": "catmull-rom")"),
       kSmooth, false},
      {"marschner-lobb41/orthographic/nearest/step1/et0.9/48x48",
       scene(ml, ortho + R"(, "width": 48, "height": 48)", R"("step": 1, "interpolation": "nearest", "early_termination": 0.9)"),
       kDiscrete},
      {"paper/perspective/labels/point-light/shadows/64x64",
       scene(paper + R"(, "lights": [{"type": "point", "position": [90, -30, 110], "intensity": 12000}])",
             R"("width": 64, "height": 64)", R"("shadows": true, "shadow_step": 1.5, "background": [0.02, 0.02, 0.03])"),
       kDiscrete},
      {"marschner-lobb41/perspective/cook-torrance/directional/shadows/48x48",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7], "intensity": [1, 0.9, 0.8]}],
                "material": {"model": "cook-torrance", "ka": 0.3, "kd": 0.6, "ks": 0.4, "roughness": 0.25, "ior": 1.4})",
             R"("width": 48, "height": 48)", R"("step": 0.5, "shadows": true, "shadow_step": 1)"),
       kSmooth},
      {"marschner-lobb41/orthographic/blinn-phong/point-light/generic/40x40",
       scene(ml + R"(, "lights": [{"position": [60, 50, 70], "intensity": 8000}],
                "material": {"model": "blinn-phong", "shininess": 20}, "ambient": [0.2, 0.3, 0.4])",
             ortho + R"(, "width": 40, "height": 40)", R"("step": 0.7)"),
       kSmooth, false},
      {"marschner-lobb41/perspective/isosurface/whitted-depth2/shadows/48x48",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.3, -1]}],
                "material": {"ks": 0.4, "kt": 0.3, "ior": 1.3, "roughness": 0.3})",
             R"("width": 48, "height": 48)",
             R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 2, "shadows": true, "step": 0.5, "background": [0.1, 0.1, 0.2])"),
       kSurface},
      {"linear-float32/orthographic/isosurface/generic/17x13",
       scene(R"("volume": {"generator": "linear", "dims": [24, 20, 28], "axis": "z", "v0": 0, "v1": 1},
                "transfer": {"points": [[0, 1, 0.5, 0, 1], [1, 0, 0.5, 1, 1]]},
                "lights": [{"type": "point", "position": [12, 10, 40], "intensity": 900}])",
             ortho + R"(, "eye": [40, 30, 50], "center": [11.5, 9.5, 13.5], "width": 17, "height": 13)",
             R"("mode": "isosurface", "iso_value": 0.37, "max_depth": 0)"),
       kSurface, false},
      {"marschner-lobb41/perspective/mip/step0.5/40x30", scene(ml, R"("width": 40, "height": 30)", R"("mode": "mip", "step": 0.5)"),
       kSmooth},
      {"linear-int16/orthographic/minip/background/25x25",
       scene(R"("volume": {"generator": "linear", "dims": [20, 32, 16], "dtype": "int16", "axis": "y", "v0": -1000, "v1": 3000},
                "transfer": {"points": [[-1000, 0, 0, 1, 0.2], [3000, 1, 0, 0, 1]]})",
             ortho + R"(, "width": 25, "height": 25)", R"("mode": "minip", "background": [0.5, 0.5, 0.5])"),
       kSmooth},
      {"marschner-lobb41/orthographic/average/step0.7/30x30",
       scene(ml, ortho + R"(, "width": 30, "height": 30)", R"("mode": "average", "step": 0.7)"), kSmooth},
      {"marschner-lobb41/perspective/jittered-seed7/optical-depth/step0.8/40x40",
       scene(ml, R"("width": 40, "height": 40)",
             R"("step": 0.8, "quadrature": "jittered", "seed": 7, "accumulation": "optical-depth")"),
       kSmooth},
      {"paper/perspective/labels/left/step1.5/32x32",
       scene(paper, R"("width": 32, "height": 32)", R"("step": 1.5, "quadrature": "left")"), kDiscrete},
      {"marschner-lobb41/perspective/bspline/cook-torrance/step0.5/40x40",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])", R"("width": 40, "height": 40)",
             R"("step": 0.5, "interpolation": "bspline")"),
       kSmooth},
      {"marschner-lobb41/orthographic/bspline/isosurface/generic/32x32",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.3, -1]}])",
             ortho + R"(, "width": 32, "height": 32)",
             R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 0, "interpolation": "bspline")"),
       kSurface, false},
      {"linear-uint16/perspective/trilinear/half/36x28",
       scene(R"("volume": {"generator": "linear", "dims": [30, 30, 30], "dtype": "uint16", "axis": "x", "v0": 0, "v1": 4000},
                "transfer": {"points": [[500, 1, 1, 1, 0], [3500, 1, 0.5, 0, 0.2]]})",
             R"("width": 36, "height": 28)", R"("step": 0.6, "storage": "half")"),
       kSmooth},
      {"marschner-lobb41/perspective/bspline/half/generic/32x32",
       scene(ml, R"("width": 32, "height": 32)", R"("step": 0.5, "interpolation": "bspline", "storage": "half")"), kSmooth,
       false},
      {"marschner-lobb41/perspective/image-float32/step0.5/40x40",
       scene(ml, R"("width": 40, "height": 40)", R"("step": 0.5, "sampler": "image")"), kImage},
      {"linear-uint8/orthographic/image-unorm8/generic/33x21",
       scene(R"("volume": {"generator": "linear", "dims": [25, 19, 31], "dtype": "uint8", "axis": "z", "v0": 10, "v1": 250},
                "transfer": {"points": [[0, 0, 0, 1, 0], [255, 1, 0.3, 0, 0.25]]})",
             ortho + R"(, "width": 33, "height": 21)", R"("step": 0.8, "sampler": "image")"),
       kImage, false},
      {"marschner-lobb41/perspective/image-float32/mip/30x30",
       scene(ml, R"("width": 30, "height": 30)", R"("mode": "mip", "sampler": "image")"), kImage},
      {"marschner-lobb41/perspective/preintegrated/step2/40x40",
       scene(ml, R"("width": 40, "height": 40)", R"("step": 2, "classification": "preintegrated", "early_termination": 1)"),
       kSmooth},
      {"linear-int16/orthographic/preintegrated/optical-depth/generic/23x19",
       scene(R"("volume": {"generator": "linear", "dims": [20, 32, 16], "dtype": "int16", "axis": "y", "v0": -1000, "v1": 3000},
                "transfer": {"points": [[-1000, 0, 0, 1, 0.02], [1000, 0, 1, 0, 0.6], [3000, 1, 0, 0, 0.2]]})",
             ortho + R"(, "width": 23, "height": 19)",
             R"("step": 1.7, "classification": "preintegrated", "accumulation": "optical-depth")"),
       kSmooth, false},
      {"paper/perspective/pre/labels/48x48",
       scene(paper, R"("width": 48, "height": 48)", R"("classification": "pre")"), kSmooth},
      {"paper/orthographic/pre-weighted/labels/point-light/shadows/40x40",
       scene(paper + R"(, "lights": [{"type": "point", "position": [90, -30, 110], "intensity": 12000}])",
             ortho + R"(, "width": 40, "height": 40)",
             R"("classification": "pre-weighted", "shadows": true, "shadow_step": 1.5, "step": 0.7)"),
       kSmooth},
      {"marschner-lobb41/perspective/pre-weighted/cook-torrance/step0.5/40x40",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])", R"("width": 40, "height": 40)",
             R"("step": 0.5, "classification": "pre-weighted")"),
       kSmooth},
      {"linear-int16/orthographic/pre/generic/23x19",
       scene(R"("volume": {"generator": "linear", "dims": [20, 32, 16], "dtype": "int16", "axis": "y", "v0": -1000, "v1": 3000},
                "transfer": {"points": [[-1000, 0, 0, 1, 0.02], [1000, 0, 1, 0, 0.6], [3000, 1, 0, 0, 0.2]]})",
             ortho + R"(, "width": 23, "height": 19)", R"("step": 0.9, "classification": "pre")"),
       kSmooth, false},
      {"marschner-lobb41/perspective/ambient-occlusion/directional/40x40",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}], "ambient": [0.6, 0.6, 0.6])",
             R"("width": 40, "height": 40)",
             R"("step": 0.5, "ambient_occlusion": {"radius": 4, "directions": 8}, "early_termination": 1)"),
       kSmooth},
      {"marschner-lobb41/orthographic/isosurface/ambient-occlusion/whitted/32x32",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.3, -1]}], "material": {"ks": 0.3})",
             ortho + R"(, "width": 32, "height": 32)",
             R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 1, "ambient_occlusion": {"radius": 6, "directions": 12})"),
       kSurface},
      {"marschner-lobb41/perspective/isosurface/transmitted-highlight/blinn-phong/40x40",
       scene(ml + R"(, "lights": [{"type": "point", "position": [20, 20, -40], "intensity": 6000},
                               {"type": "directional", "direction": [-1, -0.3, -1]}],
                "material": {"model": "blinn-phong", "shininess": 12, "ks": 0.2, "kt": 0.5, "ior": 1.4,
                             "transmitted_highlight": true})",
             R"("width": 40, "height": 40)", R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 2)"),
       kSurface},
      {"marschner-lobb41/perspective/clip-planes/crop/cook-torrance/shadows/40x40",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])", R"("width": 40, "height": 40)",
             R"("step": 0.5, "shadows": true, "early_termination": 1,
                "clip_planes": [{"point": [20, 20, 20], "normal": [1, 0.3, 0.2]}, {"point": [0, 0, 34], "normal": [0, 0, -1]}],
                "crop": {"min": [3, 2, 4], "max": [38, 37, 39]})"),
       kSmooth},
      {"marschner-lobb41/orthographic/cut-away/mip/30x30",
       scene(ml, ortho + R"(, "width": 30, "height": 30)",
             R"("mode": "mip", "step": 0.7, "crop": {"min": [20, -1, 20], "max": [41, 41, 41], "invert": true})"),
       kSmooth},
      {"paper/perspective/labels/cut-away/48x48",
       scene(paper, R"("width": 48, "height": 48)", R"("crop": {"min": [32, -1, 32], "max": [70, 70, 70], "invert": true})"),
       kDiscrete},
      {"marschner-lobb41/perspective/isosurface/clip-plane/whitted/32x32",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.3, -1]}], "material": {"ks": 0.3, "kt": 0.2})",
             R"("width": 32, "height": 32)",
             R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 2, "clip_planes": [{"point": [20, 20, 20], "normal": [-1, 0.2, 0.1]}])"),
       kSurface},
      {"marschner-lobb41/perspective/host-plane/shaded/40x40",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])", R"("width": 40, "height": 40)",
             R"("step": 0.6, "background": [0.1, 0.1, 0.2])"),
       kSmooth, true, true},
      {"paper/orthographic/labels/host-plane/37x29",
       scene(paper, ortho + R"(, "width": 37, "height": 29)", R"("crop": {"min": [32, -1, 32], "max": [70, 70, 70], "invert": true})"),
       kDiscrete, true, true},
      {"marschner-lobb41/orthographic/isosurface/host-plane/32x32",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.3, -1]}], "material": {"ks": 0.3})",
             ortho + R"(, "width": 32, "height": 32)", R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 1)"),
       kSurface, true, true},
      {"marschner-lobb41/perspective/by-label/sphere/shaded/shadows/32x32",
       scene(R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                "label_volume": {"generator": "sphere", "dims": [41, 41, 41], "dtype": "uint8", "value": 1, "radius": 14},
                "transfer": {"by_label": {"0": {"points": [[0, 0, 0, 0, 0], [0.5, 0.2, 0.4, 1, 0.02], [1, 0.2, 0.4, 1, 0.05]]},
                                          "1": {"points": [[0, 0, 0, 0, 0], [0.45, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]]}},
                             "opacity_unit_distance": 4},
                "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])",
             R"("width": 32, "height": 32)", R"("step": 0.6, "shadows": true)"),
       kDiscrete},
      {"marschner-lobb41/perspective/by-label/packets/unshaded/40x33",
       scene(R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                "label_volume": {"generator": "linear", "dims": [41, 41, 41], "dtype": "uint8", "axis": "z", "v0": 0, "v1": 3},
                "transfer": {"by_label": {"1": {"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.3, 0.2, 0.25], [1, 1, 1, 0.5, 0.5]]},
                                          "2": {"points": [[0, 0, 0, 0, 0], [0.3, 0.2, 0.5, 1, 0.1], [1, 0.2, 0.5, 1, 0.3]]},
                                          "3": {"preset": "viridis"}}, "opacity_unit_distance": 3})",
             R"("width": 40, "height": 33)", R"("step": 0.5)"),
       kDiscrete},
      {"marschner-lobb41/orthographic/by-label/unlisted-transparent/generic/24x24",
       scene(R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                "label_volume": {"generator": "sphere", "dims": [41, 41, 41], "dtype": "uint16", "value": 9, "radius": 12},
                "transfer": {"by_label": {"9": {"points": [[0, 0, 0, 0, 0], [0.5, 0.9, 0.9, 0.3, 0.2], [1, 1, 1, 1, 0.5]]}}})",
             ortho + R"(, "width": 24, "height": 24)", R"("step": 0.8)"),
       kDiscrete, false},
      {"volumes/marschner-lobb41+gaussian-uint16/perspective/32x28",
       scene(R"("volumes": [
                {"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                 "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0.2, 0.4, 1, 0.05], [0.55, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                              "opacity_unit_distance": 4}},
                {"volume": {"generator": "gaussian", "dims": [23, 19, 31], "dtype": "uint16", "spacing": [1.5, 2, 1.2],
                            "origin": [18, -6, 5]},
                 "transfer": {"points": [[0, 0, 0, 0, 0], [0.3, 1, 0.2, 0.1, 0.1], [1, 1, 0.8, 0.2, 0.6]]}}])",
             R"("width": 32, "height": 28)", R"("step": 0.6)"),
       kSmooth},
      {"volumes/marschner-lobb41+gaussian/perspective/shaded/30x30",
       scene(R"("volumes": [
                {"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                 "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4}},
                {"volume": {"generator": "gaussian", "dims": [21, 21, 21], "spacing": [1.5, 1.5, 1.5], "origin": [15, 8, 10]},
                 "transfer": {"points": [[0, 0, 0, 0, 0], [0.4, 0.2, 0.5, 1, 0.05], [1, 0.2, 0.5, 1, 0.3]]}}],
                "lights": [{"type": "point", "position": [80, 60, 50], "intensity": [4000, 4000, 4000]},
                           {"type": "directional", "direction": [-1, -0.5, -0.7]}],
                "material": {"model": "blinn-phong", "shininess": 20})",
             R"("width": 30, "height": 30)", R"("step": 0.7)"),
       kSmooth},
      {"volumes/three-constant-boxes/orthographic/nearest/background/17x13",
       scene(R"("volumes": [
                {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1}, "transfer": {"points": [[0, 1, 0, 0, 0.1]]}},
                {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1, "origin": [4, 3, 0]},
                 "transfer": {"points": [[0, 0, 1, 0, 0.3]], "opacity_unit_distance": 2}},
                {"volume": {"generator": "sphere", "dims": [12, 12, 12], "value": 1, "origin": [-2, 2, 2]},
                 "transfer": {"points": [[0, 0, 0, 0, 0], [1, 0, 0, 1, 1]]}}])",
             ortho + R"(, "width": 17, "height": 13)", R"("step": 0.9, "interpolation": "nearest", "background": [0.1, 0.1, 0.1])"),
       kDiscrete},
      {"marschner-lobb41/perspective/time-series/step1-after-step0/shaded/32x32",
       scene(ml + R"(, "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])", R"("width": 32, "height": 32)",
             R"("step": 0.7)"),
       kSmooth, true, false, true},
      {"marschner-lobb41/orthographic/time-series/step1-after-step0/generic/24x24",
       scene(ml, ortho + R"(, "width": 24, "height": 24)", R"("step": 0.9)"), kSmooth, false, false, true},
      {"marschner-lobb41/perspective/2d-boxes/shaded/shadows/36x36",
       scene(R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                "transfer": {"boxes": [{"value": [0.3, 0.7], "gradient": [0.02, 0.2], "rgba": [1, 0.6, 0.2, 0.3]},
                                       {"value": [0.5, 1], "rgba": [0.2, 0.4, 1, 0.05]}], "opacity_unit_distance": 4},
                "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}])",
             R"("width": 36, "height": 36)", R"("step": 0.6, "shadows": true)"),
       kDiscrete},
      {"marschner-lobb41/orthographic/2d-boxes/generic/30x30",
       scene(R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
                "transfer": {"boxes": [{"value": [0.4, 0.9], "gradient": [0.05, 1], "rgba": [0.9, 0.9, 0.3, 0.2]}]})",
             ortho + R"(, "width": 30, "height": 30)", R"("step": 0.8)"),
       kDiscrete, false},
      {"sphere-uint16/orthographic/labels/step0.5/32x32",
       scene(R"("volume": {"generator": "sphere", "dims": [24, 24, 24], "dtype": "uint16", "value": 700},
                "transfer": {"labels": {"700": [0.2, 0.9, 0.4, 0.15], "0": [0, 0, 0.05, 0.01]}})",
             ortho + R"(, "width": 32, "height": 32)", R"("step": 0.5)"),
       kDiscrete},
  };
}

std::string file_name(const std::string& case_name) {
  std::string s = case_name;
  std::replace(s.begin(), s.end(), '/', '_');
  return s;
}

void write_failure_images(const std::string& dir, const std::string& name, const Image& expected, const Image& actual) {
  Image diff(expected.width(), expected.height());
  for (std::size_t i = 0; i < diff.rgba().size(); ++i) diff.rgba()[i] = std::abs(expected.rgba()[i] - actual.rgba()[i]);
  const std::string base = dir + "/" + file_name(name);
  write_exr(expected, base + ".expected.exr");
  write_exr(actual, base + ".actual.exr");
  write_exr(diff, base + ".diff.exr");
}

}  // namespace

// Depth agrees within one step where both are finite, and within 1% of a step but at rare
// pixels; finiteness may differ at rare pixels where 1 - T reaches 0.5 at the very end of
// the chord (or a ray grazes an isosurface)
void check::compare_depth(const Image& expected, const Image& actual, const Scene& scene, CaseResult& r) {
  const double diagonal = length(scene.volume->box_hi() - scene.volume->box_lo());
  r.depth_limit = scene.render.step + 1e-4 * diagonal;
  const double tight = 0.01 * scene.render.step + 1e-5 * diagonal;
  std::size_t mismatched = 0, outliers = 0;
  for (std::size_t i = 0; i < expected.depth().size(); ++i) {
    const double a = expected.depth()[i], b = actual.depth()[i];
    if (std::isfinite(a) != std::isfinite(b)) {
      ++mismatched;
    } else if (std::isfinite(a)) {
      r.depth_max_abs = std::max(r.depth_max_abs, std::abs(a - b));
      if (std::abs(a - b) > tight) ++outliers;
    }
  }
  r.depth_mismatch = double(mismatched) / double(expected.depth().size());
  r.depth_outliers = double(outliers) / double(expected.depth().size());
}

double CaseResult::severity() const {
  if (!error.empty()) return INFINITY;
  return std::max({max_abs / max_abs_limit, rmse / rmse_limit, depth_max_abs / depth_limit,
                   depth_mismatch / check::kDepthMismatch, depth_outliers / check::kDepthMismatch});
}

bool DeviceReport::pass() const {
  return !cases.empty() && std::all_of(cases.begin(), cases.end(), [](const CaseResult& c) { return c.pass; });
}

const CaseResult* DeviceReport::worst() const {
  const CaseResult* w = nullptr;
  for (const CaseResult& c : cases)
    if (!w || c.severity() > w->severity()) w = &c;
  return w;
}

std::string DeviceReport::verdict() const {
  std::ostringstream o;
  o << (pass() ? "PASS " : "FAIL ") << device.label() << ": " << cases.size() << " cases";
  if (const CaseResult* w = worst()) {
    if (!w->error.empty()) {
      o << ", " << w->name << " failed: " << w->error;
    } else {
      o.precision(3);
      o << ", worst " << w->name << ": max abs " << w->max_abs << " (limit " << w->max_abs_limit << "), rmse "
        << w->rmse << " (limit " << w->rmse_limit << "), depth " << w->depth_max_abs << " (limit " << w->depth_limit
        << "), depth mismatch " << w->depth_mismatch << " (limit " << check::kDepthMismatch << ")";
    }
  }
  return o.str();
}

std::vector<std::string> portability_case_names() {
  std::vector<std::string> names;
  for (const Case& c : cases()) names.push_back(c.name);
  return names;
}

std::vector<DeviceReport> check_devices(const std::vector<int>& device_indices, const std::string& failure_dir,
                                        const std::function<void(const DeviceInfo&, const CaseResult&)>& on_case) {
  const std::vector<DeviceInfo> all = list_devices();
  std::vector<DeviceReport> reports;
  std::vector<std::unique_ptr<Renderer>> specialised, generic;
  for (int index : device_indices) {
    if (index < 0 || index >= int(all.size())) throw RuntimeError("no OpenCL device with index " + std::to_string(index));
    DeviceReport r;
    r.device = all[std::size_t(index)];
    reports.push_back(r);
    OpenClOptions o;
    o.device = std::to_string(index);
    specialised.push_back(make_opencl_renderer(o));
    o.specialise = false;
    generic.push_back(make_opencl_renderer(o));
  }
  auto oracle = make_scalar_renderer();
  for (const Case& c : cases()) {
    Scene scene = parse_scene(c.json, c.name, "");
    if (c.host) scene.host = host_plane(scene);
    if (c.series) {
      with_second_step(scene);
      set_time(scene, 1);
    }
    const Image expected = oracle->render(scene).image;
    for (std::size_t d = 0; d < reports.size(); ++d) {
      CaseResult result;
      result.name = c.name;
      result.max_abs_limit = c.tolerance.max_abs;
      result.rmse_limit = c.tolerance.rmse;
      try {
        Renderer& renderer = *(c.specialise ? specialised : generic)[d];
        if (c.series) {
          set_time(scene, 0);
          renderer.render(scene);  // step 0 on the device first
          set_time(scene, 1);
        }
        const Image actual = renderer.render(scene).image;
        const ImageDiff diff = diff_images(expected, actual);
        result.max_abs = diff.max_abs;
        result.rmse = diff.rmse;
        check::compare_depth(expected, actual, scene, result);
        result.pass = diff.max_abs <= c.tolerance.max_abs && diff.rmse <= c.tolerance.rmse &&
                      result.depth_max_abs <= result.depth_limit && result.depth_mismatch <= check::kDepthMismatch &&
                      result.depth_outliers <= check::kDepthMismatch;
        if (!result.pass && !failure_dir.empty()) write_failure_images(failure_dir, c.name, expected, actual);
      } catch (const Error& e) {
        result.error = e.what();
      }
      if (on_case) on_case(reports[d].device, result);
      reports[d].cases.push_back(result);
    }
  }
  return reports;
}

}  // namespace volcast
