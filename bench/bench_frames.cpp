// What a host application pays per frame with one renderer (docs/api.md, "Many frames"):
// the first frame (upload, program build, empty-space tables), then frames where only the
// camera changes (an orbit), where only the transfer function changes, where the host
// changed its voxels (Volume::touch: upload again), and a new renderer per frame.
//
// Usage: volcast_bench_frames [--size N] [--frames N] [--backend opencl|scalar] [--volume N]
// The volume is an N^3 uint8 field in host memory, wrapped without a copy (Volume::wrap).
// Prints the median ms of each kind of frame and the bytes uploaded.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "volcast/volcast.h"

using namespace volcast;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void report(const char* what, const std::vector<double>& ms, std::uint64_t upload) {
  std::printf("%-34s %9.1f ms  (median of %zu; %llu bytes uploaded per frame)\n", what, median(ms), ms.size(),
              static_cast<unsigned long long>(upload));
}

}  // namespace

int main(int argc, char** argv) {
  int size = 512, frames = 12, n = 256;
  std::string backend = "opencl";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--size") size = std::atoi(argv[i + 1]);
    else if (a == "--frames") frames = std::max(3, std::atoi(argv[i + 1]));
    else if (a == "--backend") backend = argv[i + 1];
    else if (a == "--volume") n = std::atoi(argv[i + 1]);
    else { std::fprintf(stderr, "unknown argument '%s'\n", a.c_str()); return 1; }
  }
  // The host's field: a smooth blob, 0 outside
  auto field = std::make_shared<std::vector<std::uint8_t>>(std::size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = x - 0.5 * n, dy = y - 0.5 * n, dz = z - 0.5 * n;
        const double r2 = (dx * dx + dy * dy + dz * dz) / (0.16 * n * n);
        (*field)[(std::size_t(z) * n + y) * n + x] = std::uint8_t(r2 < 1 ? std::lround(255 * (1 - r2)) : 0);
      }
  Grid grid;
  grid.dims = {std::uint64_t(n), std::uint64_t(n), std::uint64_t(n)};
  auto volume = std::make_shared<Volume>(Volume::wrap(DataType::uint8, grid, field->data(), field));
  Scene scene = make_scene(volume, "{\"camera\": {\"width\": " + std::to_string(size) + ", \"height\": " +
                                       std::to_string(size) + "}}");
  scene.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {64, {1, 0.6, 0.3, 0.02}}, {255, {1, 1, 1, 0.3}}});
  const Backend b = parse_backend(backend);
  std::unique_ptr<Renderer> renderer = make_renderer(b);
  std::printf("# %d^3 uint8 host field, %dx%d, step 1 voxel, backend %s, %d frames each\n", n, size, size,
              renderer->name().c_str(), frames);

  const Vec3d centre = scene.camera.center, offset = scene.camera.eye - scene.camera.center;
  auto orbit = [&](int f) {
    const double a = 2 * std::acos(-1.0) * f / frames;
    scene.camera.eye = centre + Vec3d(offset.x * std::cos(a) - offset.y * std::sin(a),
                                      offset.x * std::sin(a) + offset.y * std::cos(a), offset.z);
  };
  RenderResult r = renderer->render(scene);
  std::printf("%-34s %9.1f ms  (%llu bytes uploaded, program build %.1f ms)\n", "first frame", 1e3 * r.stats.seconds,
              static_cast<unsigned long long>(r.stats.upload_bytes), 1e3 * r.stats.build_seconds);

  // `frames` frames, each after `change(f)`, rendered by `render()`: wall ms (renderer
  // creation included) and the most bytes any of them uploaded
  auto measure = [&](const char* what, const auto& change, const auto& render) {
    std::vector<double> ms;
    std::uint64_t up = 0;
    for (int f = 1; f <= frames; ++f) {
      change(f);
      const auto start = std::chrono::steady_clock::now();
      const RenderResult frame = render();
      ms.push_back(1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      up = std::max(up, frame.stats.upload_bytes);
    }
    report(what, ms, up);
  };
  const auto same_renderer = [&] { return renderer->render(scene); };
  measure("camera only (orbit)", orbit, same_renderer);
  measure("transfer function only", [&](int f) {
    scene.transfer = TransferFunction::from_points(
        {{0, {1, 1, 1, 0}}, {double(32 + 8 * f), {1, 0.6, 0.3, 0.02}}, {255, {1, 1, 1, 0.3}}});
  }, same_renderer);
  measure("voxels changed (touch)", [&](int f) {
    (*field)[std::size_t(f)] = std::uint8_t(f);  // the host changed its data in place
    volume->touch();
  }, same_renderer);
  measure("a new renderer per frame", orbit, [&] { return make_renderer(b)->render(scene); });
  return 0;
}
