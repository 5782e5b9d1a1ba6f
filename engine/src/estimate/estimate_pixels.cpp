// The error estimate's pixels (estimate/estimate_pixels.h).
#include "estimate/estimate_pixels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace volcast::estimate {

namespace {

using reference::PixelAt;

// lowbias32 (the jitter's hash, model section 4)
std::uint32_t hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

// The frame's density (model 18): 1 + 3 g / mean(g), g a pixel's largest absolute difference
// to its 4 neighbours over R, G, B, A; uniform (1) for a frame without contrast
std::vector<double> density(const Image& frame) {
  const int w = frame.width(), h = frame.height();
  std::vector<double> g(std::size_t(w) * std::size_t(h), 0.0);
  double sum = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = frame.pixel(x, y);
      double most = 0;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        const float* q = frame.pixel(nx, ny);
        for (int c = 0; c < 4; ++c) {
          const double d = std::abs(double(p[c]) - double(q[c]));
          if (std::isfinite(d)) most = std::max(most, d);
        }
      }
      g[std::size_t(y) * std::size_t(w) + std::size_t(x)] = most;
      sum += most;
    }
  const double mean = sum / double(g.size());
  for (double& v : g) v = mean > 0 ? 1 + 3 * v / mean : 1;
  return g;
}

// A pixel of the cell [x0, x1) x [y0, y1) drawn with probability density / mass at u in [0, 1);
// its weight mass / density
PixelAt draw(const std::vector<double>& q, int width, int x0, int x1, int y0, int y1, double u, double* weight) {
  double mass = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) mass += q[std::size_t(y) * std::size_t(width) + std::size_t(x)];
  double target = u * mass, run = 0;
  PixelAt last{x1 - 1, y1 - 1};
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const double d = q[std::size_t(y) * std::size_t(width) + std::size_t(x)];
      run += d;
      if (run > target) {
        *weight = mass / d;
        return {x, y};
      }
    }
  *weight = mass / q[std::size_t(last.y) * std::size_t(width) + std::size_t(last.x)];
  return last;
}

}  // namespace

PixelSample sample_pixels(int width, int height, int rays, std::uint32_t seed, const Image* frame) {
  PixelSample s;
  if (std::int64_t(width) * height <= rays) {
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) s.pixels.push_back({x, y});
    s.weights.assign(s.pixels.size(), 1.0);
    return s;
  }
  const std::vector<double> q = frame ? density(*frame) : std::vector<double>();
  const double aspect = double(width) / double(height);
  const int gx = std::clamp(int(std::lround(std::sqrt(double(rays) * aspect))), 1, width);
  const int gy = std::clamp(int((rays + gx - 1) / gx), 1, height);
  for (int j = 0; j < gy; ++j)
    for (int i = 0; i < gx; ++i) {
      const int x0 = int(std::int64_t(i) * width / gx), x1 = int(std::int64_t(i + 1) * width / gx);
      const int y0 = int(std::int64_t(j) * height / gy), y1 = int(std::int64_t(j + 1) * height / gy);
      const std::uint32_t h = hash32(std::uint32_t(i + gx * j) ^ (seed * 0x9E3779B9u));
      if (frame) {
        double weight = 1;
        s.pixels.push_back(draw(q, width, x0, x1, y0, y1, double(h >> 8) * (1.0 / 16777216.0), &weight));
        s.weights.push_back(weight);
      } else {
        s.pixels.push_back({x0 + int(h % std::uint32_t(x1 - x0)), y0 + int(hash32(h) % std::uint32_t(y1 - y0))});
        s.weights.push_back(double(x1 - x0) * double(y1 - y0));
      }
    }
  return s;
}

}  // namespace volcast::estimate
