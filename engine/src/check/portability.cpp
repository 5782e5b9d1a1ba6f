// The device-portability matrix and its comparison with the oracle.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "check/cases.h"
#include "check/tolerances.h"
#include "volcast/check.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast {

namespace {

using check::Case;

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
      o << ", worst " << w->name << ": " << describe(*w);
    }
  }
  return o.str();
}

std::string describe(const CaseResult& c) {
  std::ostringstream o;
  o.precision(3);
  o << "max abs " << c.max_abs << " (limit " << c.max_abs_limit << "), rmse " << c.rmse << " (limit " << c.rmse_limit
    << "), outliers " << c.outliers << " (limit " << c.outlier_limit << ", largest " << c.outlier_max_abs << ", cap "
    << c.outlier_cap << "), depth " << c.depth_max_abs << " (limit " << c.depth_limit << ", largest " << c.depth_worst
    << ", cap " << c.depth_cap << "), depth mismatch " << c.depth_mismatch << " (limit " << check::kDepthOutliers << ")";
  return o.str();
}

bool is_pocl(const DeviceInfo& device) {
  return device.platform.find("Portable Computing Language") != std::string::npos;
}

std::vector<std::string> portability_case_names() {
  std::vector<std::string> names;
  for (const Case& c : check::portability_cases()) names.push_back(c.name);
  return names;
}

namespace {

// The renderers of one device: the specialised and the generic program, and on a CPU device
// (where the default is packets of rays) the same with one ray per work-item, the driver GPUs run
struct DeviceRenderers {
  std::unique_ptr<Renderer> specialised, generic, one_ray_specialised, one_ray_generic;
  bool pocl = false;
};

DeviceRenderers renderers_for(const DeviceInfo& device) {
  DeviceRenderers r;
  OpenClOptions o;
  o.device = std::to_string(device.index);
  r.specialised = make_opencl_renderer(o);
  o.specialise = false;
  r.generic = make_opencl_renderer(o);
  if (device.type == "cpu") {
    o.packets = 0;
    r.one_ray_generic = make_opencl_renderer(o);
    o.specialise = true;
    r.one_ray_specialised = make_opencl_renderer(o);
  }
  r.pocl = is_pocl(device);
  return r;
}

CaseResult run_case(const Case& c, Scene& scene, const Image& expected, Renderer& renderer, bool hardware_filtering,
                    const std::string& name, const std::string& failure_dir) {
  CaseResult result;
  result.name = name;
  try {
    if (c.series) {
      set_time(scene, 0);
      renderer.render(scene);  // step 0 on the device first
      set_time(scene, 1);
    }
    const Image actual = renderer.render(scene).image;
    const check::Tolerance t =
        check::limits(c.kind, c.measured, std::size_t(expected.width()) * std::size_t(expected.height()),
                      hardware_filtering);
    check::compare_colour(expected, actual, t, result);
    check::compare_depth(expected, actual, scene, result);
    result.pass = result.max_abs <= result.max_abs_limit && result.rmse <= result.rmse_limit &&
                  result.outliers <= result.outlier_limit && result.outlier_max_abs <= result.outlier_cap &&
                  result.depth_max_abs <= result.depth_limit && result.depth_worst <= result.depth_cap &&
                  result.depth_mismatch <= check::kDepthOutliers;
    if (!result.pass && !failure_dir.empty()) write_failure_images(failure_dir, name, expected, actual);
  } catch (const Error& e) {
    result.error = e.what();
  }
  return result;
}

}  // namespace

std::vector<DeviceReport> check_devices(const std::vector<int>& device_indices, const std::string& failure_dir,
                                        const std::function<void(const DeviceInfo&, const CaseResult&)>& on_case) {
  const std::vector<DeviceInfo> all = list_devices();
  std::vector<DeviceReport> reports;
  std::vector<DeviceRenderers> renderers;
  for (int index : device_indices) {
    if (index < 0 || index >= int(all.size())) throw RuntimeError("no OpenCL device with index " + std::to_string(index));
    DeviceReport r;
    r.device = all[std::size_t(index)];
    reports.push_back(r);
    renderers.push_back(renderers_for(r.device));
  }
  auto oracle = make_scalar_renderer();
  for (const Case& c : check::portability_cases()) {
    Scene scene = parse_scene(c.json, c.name, "");
    if (c.host) scene.host = host_plane(scene);
    if (c.series) {
      with_second_step(scene);
      set_time(scene, 1);
    }
    const Image expected = oracle->render(scene).image;
    for (std::size_t d = 0; d < reports.size(); ++d) {
      const DeviceRenderers& r = renderers[d];
      std::vector<std::pair<Renderer*, std::string>> drivers{{(c.specialise ? r.specialised : r.generic).get(), c.name}};
      if (r.one_ray_specialised)
        drivers.push_back({(c.specialise ? r.one_ray_specialised : r.one_ray_generic).get(), c.name + " [one ray]"});
      for (const auto& [renderer, name] : drivers) {
        CaseResult result = run_case(c, scene, expected, *renderer, !r.pocl, name, failure_dir);
        if (on_case) on_case(reports[d].device, result);
        reports[d].cases.push_back(result);
      }
    }
  }
  return reports;
}

}  // namespace volcast
