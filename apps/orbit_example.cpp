// volcast_orbit: an example host application (docs/api.md walks through it).
//
// Renders an orbit of N frames around a volume to numbered EXRs with one renderer: the
// volume goes to the device once, and each frame changes only the camera. An opaque sphere
// the application draws itself sits inside the volume (its depth and colour go to volcast).
//
//   volcast_orbit OUT_DIR [FRAMES] [VOLUME_FILE]
//
// Without VOLUME_FILE the volume is generated: a 128^3 uint8 field in memory the
// application owns, handed to volcast without a copy (Volume::wrap).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "volcast/volcast.h"

namespace {

// The host's own data: a blob of two overlapping spheres, as a simulation might produce it
std::shared_ptr<std::vector<std::uint8_t>> make_host_field(int n) {
  auto field = std::make_shared<std::vector<std::uint8_t>>(std::size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        auto blob = [&](double cx, double cy, double cz, double r) {
          const double dx = x - cx * n, dy = y - cy * n, dz = z - cz * n;
          return std::exp(-(dx * dx + dy * dy + dz * dz) / (r * r * n * n));
        };
        const double v = blob(0.4, 0.45, 0.5, 0.2) + 0.8 * blob(0.62, 0.55, 0.5, 0.14);
        (*field)[(std::size_t(z) * n + y) * n + x] = std::uint8_t(std::lround(std::fmin(v, 1.0) * 255));
      }
  return field;
}

// The host's own opaque geometry: a sphere it "draws" by ray casting (a real host would read
// its depth buffer back and convert it to distances along Camera::ray), shaded by a
// headlight. volcast renders the volume around it: rays end at its depth and the volume
// composites over its colour (docs/model.md section 10).
std::shared_ptr<const volcast::HostLayer> draw_sphere(const volcast::Camera& camera, const volcast::Vec3d& centre,
                                                       double radius) {
  auto layer = std::make_shared<volcast::HostLayer>();
  for (int py = 0; py < camera.height; ++py)
    for (int px = 0; px < camera.width; ++px) {
      const volcast::Camera::Ray ray = camera.ray(px, py);
      const volcast::Vec3d oc = ray.origin - centre;
      const double b = volcast::dot(oc, ray.direction), disc = b * b - (volcast::dot(oc, oc) - radius * radius);
      const double t = disc >= 0 ? -b - std::sqrt(disc) : -1;
      if (t < 0) {
        layer->depth.push_back(std::numeric_limits<float>::infinity());
        layer->rgba.insert(layer->rgba.end(), {0, 0, 0, 0});
        continue;
      }
      const volcast::Vec3d n = volcast::normalize(ray.origin + t * ray.direction - centre);
      const float lit = float(0.15 + 0.85 * std::max(0.0, -volcast::dot(n, ray.direction)));
      layer->depth.push_back(float(t));
      layer->rgba.insert(layer->rgba.end(), {0.8f * lit, 0.8f * lit, 0.85f * lit, 1.0f});
    }
  return layer;
}

int parse_frames(const std::string& text) {
  std::size_t used = 0;
  int n = 0;
  try {
    n = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || n < 1 || n > 100000)
    throw volcast::InputError("FRAMES: expected an integer in [1, 100000], got '" + text + "'");
  return n;
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: volcast_orbit OUT_DIR [FRAMES] [VOLUME_FILE]\n");
    return 1;
  }
  const std::string out_dir = argv[1];
  const int frames = argc > 2 ? parse_frames(argv[2]) : 36;
  if (!std::filesystem::is_directory(out_dir))
    throw volcast::InputError("OUT_DIR: '" + out_dir + "' is not a directory");

  // 1. The volume: from a file, or wrapped around memory the application owns
  std::shared_ptr<const volcast::Volume> volume;
  if (argc > 3) {
    std::vector<std::string> warnings;
    volume = std::make_shared<volcast::Volume>(volcast::read_volume(argv[3], &warnings));
    for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  } else {
    const int n = 128;
    auto field = make_host_field(n);
    volcast::Grid grid;
    grid.dims = {std::uint64_t(n), std::uint64_t(n), std::uint64_t(n)};
    volume = std::make_shared<volcast::Volume>(
        volcast::Volume::wrap(volcast::DataType::uint8, grid, field->data(), field));  // keeps `field` alive
  }

  // 2. The scene around it: transfer function, camera and settings as in a scene file
  const auto [lo, hi] = volume->range();
  const double mid = lo + 0.5 * (hi - lo);
  volcast::Scene scene = volcast::make_scene(volume, R"({"camera": {"width": 256, "height": 256},
                                                         "render": {"background": [0.02, 0.02, 0.03]}})");
  scene.transfer = volcast::TransferFunction::from_points(
      {{lo, {0.1, 0.3, 1.0, 0.0}}, {mid, {1.0, 0.6, 0.2, 0.02}}, {hi, {1.0, 1.0, 0.9, 0.2}}});

  // 3. One renderer for every frame (OpenCL when a device exists, else the scalar renderer)
  std::string note;
  const std::unique_ptr<volcast::Renderer> renderer = volcast::make_renderer(volcast::Backend::automatic, &note);
  std::printf("%s\n", note.c_str());

  // 4. The orbit: only the camera changes between frames
  const volcast::Vec3d centre = scene.camera.center, offset = scene.camera.eye - scene.camera.center;
  const volcast::Vec3d extent = volume->box_hi() - volume->box_lo();
  // The host's sphere, half inside the volume's blob
  const double radius = 0.14 * std::min({extent.x, extent.y, extent.z});
  const volcast::Vec3d sphere = centre + volcast::Vec3d(0.22 * extent.x, -0.12 * extent.y, 0.08 * extent.z);
  const double pi = std::acos(-1.0);
  for (int f = 0; f < frames; ++f) {
    const double angle = 2 * pi * f / frames;
    scene.camera.eye = centre + volcast::Vec3d(offset.x * std::cos(angle) - offset.y * std::sin(angle),
                                               offset.x * std::sin(angle) + offset.y * std::cos(angle), offset.z);
    const volcast::RenderResult result = renderer->render(scene, draw_sphere(scene.camera, sphere, radius));
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%04d.exr", f);
    volcast::write_exr(result.image, out_dir + name);
    std::printf("frame %d: %.1f ms (%llu bytes uploaded)\n", f, 1e3 * result.stats.seconds,
                static_cast<unsigned long long>(result.stats.upload_bytes));
  }
  return 0;
} catch (const volcast::InputError& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
} catch (const volcast::Error& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 2;
}
