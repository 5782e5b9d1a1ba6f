// Scalar reference renderer throughput on the paper scene: median time of several runs
// after a warm-up, samples, ns per sample, rays per second, in float and double.
//
// Usage: volcast_bench_reference [DIMS] [SIZE] [RUNS]   (defaults 256 512 5)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

int main(int argc, char** argv) {
  const int dims = argc > 1 ? std::atoi(argv[1]) : 256;
  const int size = argc > 2 ? std::atoi(argv[2]) : 512;
  const int runs = argc > 3 ? std::atoi(argv[3]) : 5;
  if (dims < 2 || size < 1 || runs < 1) {
    std::fprintf(stderr, "usage: volcast_bench_reference [DIMS >= 2] [SIZE >= 1] [RUNS >= 1]\n");
    return 1;
  }
  Scene scene = default_scene();
  if (dims != 256) {
    const std::string json = R"({"volume": {"generator": "paper", "dims": [)" + std::to_string(dims) + "," +
                             std::to_string(dims) + "," + std::to_string(dims) + "]}}";
    Scene s = parse_scene(json, "bench", "");
    scene.volume = s.volume;
    scene.camera = s.camera;
    scene.camera.eye = scene.camera.center + kPaperCubeHalf * (scene.camera.eye - scene.camera.center);
  }
  scene.camera.width = scene.camera.height = size;
  auto renderer = make_scalar_renderer();
  std::printf("# scalar reference, %u hardware threads, paper scene %d^3 uint8, labels, step 1 voxel, "
              "early termination 0.99, perspective 30 deg\n",
              std::thread::hardware_concurrency(), dims);
  std::printf("%-44s %10s %14s %10s %12s %12s\n", "name", "median_ms", "samples", "ns/sample", "Msamples/s",
              "Mrays/s");
  for (Precision p : {Precision::float32, Precision::float64}) {
    scene.render.precision = p;
    renderer->render(scene);  // warm-up
    std::vector<double> seconds;
    std::uint64_t samples = 0;
    for (int r = 0; r < runs; ++r) {
      const RenderResult res = renderer->render(scene);
      seconds.push_back(res.stats.seconds);
      samples = res.stats.samples;
    }
    std::sort(seconds.begin(), seconds.end());
    const double median = seconds[seconds.size() / 2];
    const std::string name = "paper" + std::to_string(dims) + "/" + std::to_string(size) + "x" +
                             std::to_string(size) + "/step1/scalar-" + std::string(to_string(p));
    const double threads = double(std::thread::hardware_concurrency());
    std::printf("%-44s %10.1f %14llu %10.2f %12.1f %12.2f\n", name.c_str(), median * 1e3,
                static_cast<unsigned long long>(samples), median * threads * 1e9 / double(samples),
                double(samples) / median / 1e6, double(size) * size / median / 1e6);
  }
  std::printf("# ns/sample is per thread (wall time x threads / samples)\n");
  return 0;
}
