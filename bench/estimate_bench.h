// What the error-estimate and tolerance benches share (bench_error_estimate.cpp,
// bench_tolerance.cpp): a scene case, a scene from JSON at a size, and a steady frame's time.
#pragma once

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "volcast/image.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace volcast::bench {

inline double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

struct Case {
  std::string name;
  Scene scene;
  double voxel;              // the finest spacing: steps are given in voxels
  double finest = 1.0 / 32;  // the reference's smallest step, in voxels
};

inline Scene from_json(const std::string& json, int size) {
  Scene s = parse_scene(json, "bench", "");
  s.camera.width = s.camera.height = size;
  return s;
}

// The steady frame: one warm-up (the kernel built, the volume uploaded), then the median of `runs`
inline double steady_frame(Renderer& renderer, const Scene& s, int runs, Image* image) {
  *image = renderer.render(s).image;
  std::vector<double> seconds;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    *image = renderer.render(s).image;
    seconds.push_back(seconds_since(t0));
  }
  std::sort(seconds.begin(), seconds.end());
  return seconds[seconds.size() / 2];
}

}  // namespace volcast::bench
