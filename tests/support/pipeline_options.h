// The compatibility table's options (engine/src/compatibility.h) as changes to a small scene,
// for the table's own test and the pairwise test: a 12 x 11 x 10 uint8 volume (a smooth blob
// over a ramp, so every classification and filter has something to do), control points,
// 24 x 24 pixels, orthographic, one voxel steps. Each option's change makes the scene use it
// as the table's predicate sees it; `requires` names the option it needs beside it.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "volcast/compatibility.h"
#include "volcast/scene.h"

namespace volcast::test {

inline std::shared_ptr<const Volume> pipeline_volume(double shift = 0) {
  Grid g;
  g.dims = {12, 11, 10};
  std::vector<std::uint8_t> v(g.voxel_count());
  for (std::uint64_t z = 0; z < 10; ++z)
    for (std::uint64_t y = 0; y < 11; ++y)
      for (std::uint64_t x = 0; x < 12; ++x) {
        const double dx = double(x) - 5.5 - shift, dy = double(y) - 5, dz = double(z) - 4.5;
        const double blob = 200 * std::exp(-(dx * dx + dy * dy + dz * dz) / 12);
        v[x + 12 * (y + 11 * z)] = std::uint8_t(std::lround(std::min(255.0, blob + 4 * double(x))));
      }
  return std::make_shared<const Volume>(Volume::copy(DataType::uint8, g, v.data()));
}

inline TransferFunction pipeline_points() {
  return TransferFunction::from_points(
      {{0, {0, 0, 0, 0}}, {40, {0.2, 0.4, 1, 0.05}}, {120, {1, 0.6, 0.2, 0.3}}, {255, {1, 1, 1, 0.8}}}, 2.0);
}

// The labels of the pipeline volume: 0 outside the blob, 1 and 2 in its halves
inline std::shared_ptr<const Volume> pipeline_labels(const Volume& v) {
  std::vector<std::uint8_t> l(v.voxel_count());
  const auto* d = reinterpret_cast<const std::uint8_t*>(v.data());
  for (std::uint64_t i = 0; i < l.size(); ++i) l[i] = d[i] < 60 ? 0 : (i % 12 < 6 ? 1 : 2);
  return std::make_shared<const Volume>(Volume::copy(DataType::uint8, v.grid(), l.data()));
}

inline Scene pipeline_scene() {
  Scene s;
  s.volume = pipeline_volume();
  s.transfer = pipeline_points();
  s.camera.projection = Projection::orthographic;
  s.camera.center = s.volume->box_centre();
  s.camera.eye = s.camera.center + Vec3d(9, -14, 20);
  s.camera.up = {0, 0, 1};
  s.camera.view_height = 18;
  s.camera.width = s.camera.height = 24;
  s.render.step = 1;
  s.render.early_termination = 1;
  s.render.background = Vec3d(0.1, 0.1, 0.15);
  return s;
}

struct PipelineOption {
  std::string name;      // the table's
  std::string requires;  // another option this one needs (shadow rays need shading), or ""
  void (*apply)(Scene&);
};

inline void add_light(Scene& s) {
  if (!s.lights.empty()) return;
  Light l;
  l.type = Light::Type::directional;
  l.direction = normalize(Vec3d(-0.3, 0.5, -1));
  s.lights.push_back(l);
}

// Every option of the table but the defaults and the paths, in the order the pairwise test
// applies them (sources and transfer functions before what reads them)
inline const std::vector<PipelineOption>& pipeline_options() {
  static const std::vector<PipelineOption> options = {
      {"several volumes", "", [](Scene& s) { add_volume(s, pipeline_volume(3), pipeline_points(), "shifted blob"); }},
      {"time series", "", [](Scene& s) { set_time_series(s, {pipeline_volume(-1), s.volume}, 1); }},
      {"label map", "",
       [](Scene& s) {
         s.transfer = TransferFunction::from_labels({{0, {0, 0, 0, 0}}, {120, {1, 0.3, 0.2, 0.4}}, {200, {0.2, 1, 0.4, 0.9}}}, 2.0);
       }},
      {"2D boxes", "",
       [](Scene& s) {
         s.transfer = TransferFunction::from_boxes(
             {{40, 160, 0, 1e300, {0.3, 0.5, 1, 0.2}}, {100, 255, 5, 1e300, {1, 0.8, 0.3, 0.6}}}, 2.0);
       }},
      {"by label", "",
       [](Scene& s) {
         set_label_transfer(s, pipeline_labels(*s.volume),
                            {{1, pipeline_points()},
                             {2, TransferFunction::from_points({{0, {0, 0, 0, 0}}, {255, {0.2, 1, 0.3, 0.7}}}, 2.0)}});
       }},
      {"clip planes", "", [](Scene& s) { s.render.clip_planes = {ClipPlane{s.volume->box_centre(), {0.6, 0.8, 0}}}; }},
      {"crop box", "", [](Scene& s) { s.render.crop = CropBox{{2, 1, 1}, {8.5, 9, 7}, false}; }},
      // (its bottom at z 1.2, not 1: a chord from the box's face z = 0 to a cut at z = 1 would have
      // its midpoint, where an average takes its label, on the label voxels' tie z = 0.5, where
      // float and double may round to either neighbour: model 5(g)'s boundary, not a fault)
      {"cut-away", "", [](Scene& s) { s.render.crop = CropBox{{2, 1, 1.2}, {8.5, 9, 7}, true}; }},
      {"nearest", "", [](Scene& s) { s.render.interpolation = Interpolation::nearest; }},
      {"catmull-rom", "", [](Scene& s) { s.render.interpolation = Interpolation::catmull_rom; }},
      {"bspline", "", [](Scene& s) { s.render.interpolation = Interpolation::bspline; }},
      {"left", "", [](Scene& s) { s.render.quadrature = Quadrature::left; }},
      {"jittered", "", [](Scene& s) {
         s.render.quadrature = Quadrature::jittered;
         s.render.seed = 7;
       }},
      {"half storage", "", [](Scene& s) { s.render.storage = Storage::half; }},
      {"image sampler", "", [](Scene& s) { s.render.sampler = Sampler::image; }},
      {"pre", "", [](Scene& s) { s.render.classification = Classification::pre; }},
      {"pre-weighted", "", [](Scene& s) { s.render.classification = Classification::pre_weighted; }},
      {"preintegrated", "", [](Scene& s) { s.render.classification = Classification::preintegrated; }},
      {"shaded", "", add_light},
      {"precomputed gradients", "shaded", [](Scene& s) { s.render.gradients = Gradients::precomputed; }},
      {"shadow rays", "shaded", [](Scene& s) {
         add_light(s);
         s.render.shadows = true;
         s.render.shadow_step = 1.5;
       }},
      {"ambient occlusion", "shaded", [](Scene& s) {
         add_light(s);
         s.render.ambient_occlusion = AmbientOcclusion{2, 4};
       }},
      {"optical depth", "", [](Scene& s) { s.render.accumulation = Accumulation::optical_depth; }},
      {"mip", "", [](Scene& s) { s.render.mode = RenderMode::mip; }},
      {"minip", "", [](Scene& s) { s.render.mode = RenderMode::minip; }},
      {"average", "", [](Scene& s) { s.render.mode = RenderMode::average; }},
      {"isosurface", "", [](Scene& s) {
         s.render.mode = RenderMode::isosurface;
         s.render.iso_value = 110;
       }},
      {"host depth", "", [](Scene& s) {
         auto host = std::make_shared<HostLayer>();
         const std::size_t pixels = std::size_t(s.camera.width) * std::size_t(s.camera.height);
         host->depth.assign(pixels, float(length(s.camera.eye - s.camera.center)));
         host->rgba.assign(4 * pixels, 0.5f);
         for (std::size_t i = 0; i < pixels; ++i) host->rgba[4 * i + 3] = 1;
         s.host = host;
       }},
  };
  return options;
}

inline const PipelineOption& pipeline_option(const std::string& name) {
  for (const PipelineOption& o : pipeline_options())
    if (o.name == name) return o;
  throw std::logic_error("no pipeline option '" + name + "'");
}

}  // namespace volcast::test
