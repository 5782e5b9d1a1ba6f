// The per-pixel cost of sort-last compositing on one core (docs/scaling.md, "A model of
// compositing"): premultiplied RGBA "over" (front + (1 - front alpha) back) and Z as the
// nearest depth, of a front and a back image of W x H float pixels into the back one, as each
// round of binary swap or radix-k does for its share of the image. Also memcpy of the same
// bytes, the cost of packing a message.
//
// Usage: volcast_bench_composite [--size WxH] [--runs N]
// Prints ns per pixel (median of N) for "over" and for the copy, and bytes per pixel.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

struct Pixels {
  std::vector<float> rgba, z;
  explicit Pixels(std::size_t n) : rgba(4 * n), z(n) {}
};

// back = front over back, pixel by pixel (premultiplied colour; the nearest finite depth)
void over(const Pixels& front, Pixels& back, std::size_t n) {
  const float* f = front.rgba.data();
  float* b = back.rgba.data();
  for (std::size_t i = 0; i < n; ++i) {
    const float t = 1.0f - f[4 * i + 3];
    for (int c = 0; c < 4; ++c) b[4 * i + c] = f[4 * i + c] + t * b[4 * i + c];
    back.z[i] = std::min(front.z[i], back.z[i]);
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int width = 4096, height = 2160, runs = 9;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--size" && i + 1 < argc && std::sscanf(argv[i + 1], "%dx%d", &width, &height) == 2 && width > 0 && height > 0) {
      ++i;
    } else if (a == "--runs" && i + 1 < argc && (runs = std::atoi(argv[i + 1])) > 0) {
      ++i;
    } else {
      std::fprintf(stderr, "usage: volcast_bench_composite [--size WxH] [--runs N]\n");
      return 1;
    }
  }
  const std::size_t n = std::size_t(width) * std::size_t(height);
  Pixels front(n), back(n), copy(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float a = float(i % 97) / 97.0f;
    for (int c = 0; c < 3; ++c) front.rgba[4 * i + c] = a * 0.5f, back.rgba[4 * i + c] = 0.25f;
    front.rgba[4 * i + 3] = a, back.rgba[4 * i + 3] = 0.5f;
    front.z[i] = (i % 3) ? 1.0f : INFINITY, back.z[i] = 2.0f;
  }
  std::vector<double> t_over, t_copy;
  for (int r = 0; r < runs + 1; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    over(front, back, n);
    auto t1 = std::chrono::steady_clock::now();
    std::memcpy(copy.rgba.data(), back.rgba.data(), 4 * n * sizeof(float));
    std::memcpy(copy.z.data(), back.z.data(), n * sizeof(float));
    auto t2 = std::chrono::steady_clock::now();
    if (r == 0) continue;  // a warm-up (first touch of the pages)
    t_over.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / double(n));
    t_copy.push_back(std::chrono::duration<double, std::nano>(t2 - t1).count() / double(n));
  }
  double check = 0;  // the result used, so the loop is not optimised away
  for (std::size_t i = 0; i < n; i += 4099) check += copy.rgba[4 * i] + copy.z[i];
  std::printf("| image | bytes/pixel | over ns/pixel (1 core) | copy ns/pixel | checksum |\n|---|---:|---:|---:|---:|\n");
  std::printf("| %dx%d | %zu | %.3f | %.3f | %.6g |\n", width, height, 5 * sizeof(float), median(t_over), median(t_copy),
              check);
  return 0;
}
