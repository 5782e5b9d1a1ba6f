// Frame times of the paper scene per backend: 3 warm-up frames, then the median of 10.
//
// Usage: volcast_bench_render [--sizes 512,1024]
//                             [--backends scalar,opencl,opencl-noskip,opencl-generic,opencl-nopackets,
//                                         opencl-packets,opencl-lanes8,opencl-lanes16,opencl-exact,
//                                         opencl-noinray,opencl-bricks=BYTES]
//                             [--scene SCENE.json] (default: the unshaded paper scene)
//                             [--device SPEC] [--local WxH] [--tile N] [--runs N]
// Prints ms per frame, rays per second and effective samples per second: box chord / step
// summed over the pixels, the same count for every backend whatever it skips; the samples
// actually taken (as a fraction of those); and the first frame's time (upload, program
// build, empty-space classification) apart from the steady state. opencl-noskip turns
// empty-space skipping off, opencl-nopackets turns the packet kernel off (one ray per work-item
// instead), opencl-packets forces it wherever it covers the scene, opencl-lanes8 and
// opencl-lanes16 force packets of 8 or 16 rays (OpenClOptions::packet_lanes; the packets
// themselves where the renderer picks them), opencl-exact turns the
// transfer table off (render.transfer_table 0), opencl-noinray turns skipping along the ray off
// (OpenClOptions::skip_along_rays 0: the box clip alone; several volumes: no jumps), opencl-bricks=BYTES sets render.max_device_bytes
// (docs/model.md section 15: brick by brick beyond it; the grid follows the name).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "volcast/devices.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

int main(int argc, char** argv) {
  std::vector<int> sizes{512, 1024};
  std::vector<std::string> backends{"scalar", "opencl", "opencl-noskip", "opencl-generic"};
  OpenClOptions cl;
  int runs = 10, warmup = 3;
  std::string scene_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--sizes") { sizes.clear(); for (auto& s : bench::split(v)) sizes.push_back(std::atoi(s.c_str())); ++i; }
    else if (a == "--backends") { backends = bench::split(v); ++i; }
    else if (a == "--device") { cl.device = v; ++i; }
    else if (a == "--local") { std::sscanf(v, "%dx%d", &cl.local_x, &cl.local_y); ++i; }
    else if (a == "--tile") { cl.tile_size = std::atoi(v); ++i; }
    else if (a == "--runs") { runs = std::max(1, std::atoi(v)); ++i; }
    else if (a == "--scene") { scene_path = v; ++i; }
    else { std::fprintf(stderr, "unknown argument '%s'\n", a.c_str()); return 1; }
  }
  // The unshaded paper scene of issue 3: the default view without its light; or a scene file
  Scene scene;
  std::string scene_name = "paper256";
  if (scene_path.empty()) {
    scene = default_scene();
    scene.lights.clear();
    scene.render.shadows = false;
    std::printf("# paper scene 256^3 uint8, labels, step 1 voxel, early termination 0.99, perspective 30 deg; "
                "%d warm-up frames, median of %d\n", warmup, runs);
  } else {
    scene = load_scene(scene_path);
    scene_name = scene_path.substr(scene_path.find_last_of('/') + 1);
    scene_name = scene_name.substr(0, scene_name.rfind('.'));
    const Dims n = scene.volume->dims();
    std::printf("# %s: %llux%llux%llu %s, step %g, %s; %d warm-up frames, median of %d\n", scene_path.c_str(),
                (unsigned long long)n[0], (unsigned long long)n[1], (unsigned long long)n[2],
                std::string(to_string(scene.volume->type())).c_str(), scene.render.step,
                scene.shading_enabled() ? "shaded" : "unshaded", warmup, runs);
  }
  std::printf("%-44s %9s %9s %9s %9s %11s %8s %9s  %s\n", "name", "first_ms", "ms/frame", "kernel_ms", "Mrays/s",
              "Msamples/s", "taken", "build_s", "device");
  for (int size : sizes) {
    scene.camera.width = scene.camera.height = size;
    const double samples = bench::effective_samples(scene);
    for (const std::string& b : backends) {
      std::unique_ptr<Renderer> r;
      OpenClOptions o = cl;
      o.specialise = b != "opencl-generic";
      if (b == "opencl-nopackets") o.packets = 0;
      if (b == "opencl-packets") o.packets = 1;
      if (b == "opencl-noinray") o.skip_along_rays = 0;
      if (b == "opencl-lanes8") o.packet_lanes = 8;
      if (b == "opencl-lanes16") o.packet_lanes = 16;
      if (b == "scalar") r = make_scalar_renderer();
      else r = make_opencl_renderer(o);
      Scene sc = scene;
      if (b == "opencl-noskip") sc.render.empty_space_block = 0;
      if (b == "opencl-exact") sc.render.transfer_table = 0;
      // opencl-bricks=BYTES: render.max_device_bytes (docs/model.md 15), the grid in the name
      if (b.rfind("opencl-bricks=", 0) == 0) sc.render.max_device_bytes = std::strtoull(b.c_str() + 14, nullptr, 10);
      std::vector<double> wall, kernel;
      RenderStats last;
      double build = 0, first = 0;
      for (int i = 0; i < warmup + runs; ++i) {
        const RenderResult res = r->render(sc);
        if (i == 0) {
          build = res.stats.build_seconds;
          first = res.stats.seconds;
        }
        if (i >= warmup) {
          wall.push_back(res.stats.seconds);
          kernel.push_back(res.stats.kernel_seconds);
        }
        last = res.stats;
      }
      std::sort(wall.begin(), wall.end());
      std::sort(kernel.begin(), kernel.end());
      const double ms = wall[wall.size() / 2] * 1e3, kms = kernel[kernel.size() / 2] * 1e3;
      const std::string name = scene_name + "/" + std::to_string(size) + "x" + std::to_string(size) +
                               (scene_path.empty() ? "/step1/" : "/") + b +
                               (last.bricks.empty() ? "" : " (" + last.bricks + ")");
      std::printf("%-44s %9.1f %9.1f %9.1f %9.2f %11.1f %8.3f %9.2f  %s\n", name.c_str(), first * 1e3, ms, kms,
                  double(size) * size / (ms * 1e-3) / 1e6, samples / (ms * 1e-3) / 1e6, double(last.samples) / samples,
                  build, last.device.c_str());
      std::fflush(stdout);
    }
  }
  return 0;
}
