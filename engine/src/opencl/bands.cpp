// The rows each device renders (bands.h).
#include "opencl/bands.h"

#include <algorithm>
#include <cmath>

namespace volcast::ocl {

std::vector<int> band_edges(const std::vector<double>& rows_per_second, int height) {
  double measured = 0;
  int measured_count = 0;
  for (double s : rows_per_second)
    if (s > 0) {
      measured += s;
      ++measured_count;
    }
  const double fallback = measured_count ? measured / measured_count : 1.0;
  std::vector<double> speed;
  double total_speed = 0;
  for (double s : rows_per_second) {
    speed.push_back(s > 0 ? s : fallback);
    total_speed += speed.back();
  }
  const int n = int(rows_per_second.size());
  const bool one_each = height >= n;
  std::vector<int> edges{0};
  double acc = 0;
  for (int i = 0; i < n; ++i) {
    acc += speed[std::size_t(i)];
    int edge = i + 1 == n ? height : int(std::lround(height * acc / total_speed));
    // Leave at least one row for this device and for each one after it
    if (one_each) edge = std::clamp(edge, edges.back() + 1, height - (n - 1 - i));
    edge = std::clamp(edge, edges.back(), height);
    edges.push_back(edge);
  }
  return edges;
}

}  // namespace volcast::ocl
