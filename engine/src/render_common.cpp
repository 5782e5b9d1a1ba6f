// Scene checks and image metadata shared by the backends.
#include "render_common.h"

#include <string>

#include "volcast/error.h"

namespace volcast {

void check_renderable(const Scene& scene) {
  if (!scene.volume) throw InputError("scene has no volume");
  scene.validate();
  if (scene.transfer.kind() == TransferFunction::Kind::labels && !is_integer(scene.volume->type()))
    throw InputError("transfer.labels: a label map needs an integer volume, the volume is float32");
  if (scene.transfer.kind() == TransferFunction::Kind::points && scene.transfer.points().empty())
    throw InputError("transfer.points: at least one control point is needed");
  const double diagonal = length(scene.volume->box_hi() - scene.volume->box_lo());
  if (diagonal / scene.render.step > kMaxSegmentsPerRay)
    throw InputError("render.step: " + std::to_string(scene.render.step) +
                     " is too small for this volume: a ray could take more than 1e12 segments");
}

void fill_metadata(Image& image, const Scene& scene, const RenderStats& stats, const std::string& renderer) {
  ImageMetadata& m = image.metadata;
  m.strings["renderer"] = renderer;
  m.strings["device"] = stats.device;
  m.strings["interpolation"] = std::string(to_string(scene.render.interpolation));
  m.strings["projection"] = std::string(to_string(scene.camera.projection));
  m.strings["scene"] = scene.source;
  m.numbers["step"] = scene.render.step;
  m.numbers["early_termination"] = scene.render.early_termination;
  m.numbers["width"] = scene.camera.width;
  m.numbers["height"] = scene.camera.height;
  m.numbers["render_time_s"] = stats.seconds;
  m.numbers["samples"] = double(stats.samples);
  if (!stats.build_options.empty()) {
    m.strings["build_options"] = stats.build_options;
    m.numbers["kernel_time_s"] = stats.kernel_seconds;
    m.numbers["build_time_s"] = stats.build_seconds;
    m.strings["precision"] = "float";
  } else {
    m.strings["precision"] = std::string(to_string(scene.render.precision));
  }
}

}  // namespace volcast
