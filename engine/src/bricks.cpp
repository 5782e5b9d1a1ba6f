// Bricks (bricks.h, docs/model.md section 15).
#include "bricks.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numeric>

#include "invariant.h"
#include "volcast/error.h"

namespace volcast {

std::vector<std::uint64_t> brick_cuts(std::uint64_t n, int count) {
  std::vector<std::uint64_t> cuts(std::size_t(count) + 1);
  for (int i = 0; i <= count; ++i)
    cuts[std::size_t(i)] = std::uint64_t(std::llround(double(i) * double(n - 1) / double(count)));
  return cuts;
}

Brick BrickGrid::brick(int i, int j, int k, const Dims& n) const {
  Brick b;
  b.index = {i, j, k};
  for (int a = 0; a < 3; ++a) {
    const std::vector<std::uint64_t>& c = cuts[std::size_t(a)];
    const std::size_t at = std::size_t(b.index[std::size_t(a)]);
    const std::uint64_t lo = c[at], hi = c[at + 1];
    b.first[std::size_t(a)] = lo >= ghost ? lo - ghost : 0;
    const std::uint64_t last = std::min(hi + ghost, n[std::size_t(a)] - 1);
    b.dims[std::size_t(a)] = last - b.first[std::size_t(a)] + 1;
    b.lo[std::size_t(a)] = at == 0 ? -kBrickUnbounded : float(lo);
    b.hi[std::size_t(a)] = at + 1 == c.size() - 1 ? kBrickUnbounded : float(hi);
  }
  return b;
}

Brick BrickGrid::brick(int index, const Dims& n) const {
  return brick(index % counts[0], (index / counts[0]) % counts[1], index / (counts[0] * counts[1]), n);
}

std::vector<Brick> BrickGrid::bricks(const Dims& n) const {
  std::vector<Brick> out;
  for (int k = 0; k < counts[2]; ++k)
    for (int j = 0; j < counts[1]; ++j)
      for (int i = 0; i < counts[0]; ++i) out.push_back(brick(i, j, k, n));
  return out;
}

std::string BrickGrid::label() const {
  return std::to_string(counts[0]) + "x" + std::to_string(counts[1]) + "x" + std::to_string(counts[2]);
}

std::uint64_t largest_brick_span(const BrickGrid& g, int a, std::uint64_t n) {
  const std::vector<std::uint64_t>& c = g.cuts[std::size_t(a)];
  std::uint64_t widest = 0;
  for (std::size_t i = 0; i + 1 < c.size(); ++i) {
    const std::uint64_t first = c[i] >= g.ghost ? c[i] - g.ghost : 0;
    const std::uint64_t last = std::min(c[i + 1] + g.ghost, n - 1);
    widest = std::max(widest, last - first + 1);
  }
  return widest;
}

BrickGrid plan_bricks(const Dims& n, std::uint64_t bytes_per_voxel, std::uint64_t budget, std::uint64_t ghost) {
  VOLCAST_CHECK(bytes_per_voxel > 0);
  VOLCAST_CHECK(ghost >= kBrickGhost);
  BrickGrid g;
  g.ghost = ghost;
  for (int a = 0; a < 3; ++a) g.cuts[std::size_t(a)] = brick_cuts(n[std::size_t(a)], 1);
  // One brick is the whole volume (no ghosts to add)
  if (n[0] * n[1] * n[2] * bytes_per_voxel <= budget) return g;
  for (;;) {
    std::array<std::uint64_t, 3> span{};
    for (int a = 0; a < 3; ++a) span[std::size_t(a)] = largest_brick_span(g, a, n[std::size_t(a)]);
    if (span[0] * span[1] * span[2] * bytes_per_voxel <= budget) return g;
    // Halve the axis with the most voxels a brick
    int a = 0;
    for (int b = 1; b < 3; ++b)
      if (span[std::size_t(b)] > span[std::size_t(a)]) a = b;
    const int count = g.counts[std::size_t(a)] * 2;
    if ((n[std::size_t(a)] - 1) / std::uint64_t(count) < kMinBrickVoxels)
      throw InputError("render.max_device_bytes: the volume (" + std::to_string(n[0]) + " x " + std::to_string(n[1]) +
                       " x " + std::to_string(n[2]) + " voxels, " + std::to_string(bytes_per_voxel) +
                       " bytes a voxel on the device) does not fit " + std::to_string(budget) +
                       " bytes even in bricks of " + std::to_string(kMinBrickVoxels) +
                       " voxels an axis with their ghosts; allow more device bytes");
    g.counts[std::size_t(a)] = count;
    g.cuts[std::size_t(a)] = brick_cuts(n[std::size_t(a)], count);
  }
}

BrickGrid bricks_for_count(const Dims& n, int count) {
  VOLCAST_CHECK(count >= 1);
  std::vector<int> factors;
  for (int c = count, f = 2; c > 1;) {
    if (c % f == 0) {
      factors.push_back(f);
      c /= f;
    } else {
      ++f;
    }
  }
  std::sort(factors.rbegin(), factors.rend());
  BrickGrid g;
  for (int a = 0; a < 3; ++a) g.cuts[std::size_t(a)] = brick_cuts(n[std::size_t(a)], 1);
  for (int f : factors) {
    int a = 0;
    double widest = 0;
    for (int b = 0; b < 3; ++b) {
      const double span = double(n[std::size_t(b)] - 1) / g.counts[std::size_t(b)];
      if (span > widest) widest = span, a = b;
    }
    g.counts[std::size_t(a)] *= f;
    if ((n[std::size_t(a)] - 1) / std::uint64_t(g.counts[std::size_t(a)]) < kMinBrickVoxels)
      throw InputError(std::to_string(count) + " bricks (one a process): the volume (" + std::to_string(n[0]) + " x " +
                       std::to_string(n[1]) + " x " + std::to_string(n[2]) + " voxels) cannot be cut into " +
                       std::to_string(count) + " bricks of at least " + std::to_string(kMinBrickVoxels) +
                       " voxels an axis; use fewer processes");
    g.cuts[std::size_t(a)] = brick_cuts(n[std::size_t(a)], g.counts[std::size_t(a)]);
  }
  return g;
}

std::vector<int> brick_order(const BrickGrid& g, const Grid& grid, const Camera& camera) {
  // The eye's brick per axis (clamped to the grid); parallel rays: the end they come from
  std::array<int, 3> e{0, 0, 0};
  const Vec3d view = -camera.w();
  const double eye[3] = {camera.eye.x, camera.eye.y, camera.eye.z}, o[3] = {grid.origin.x, grid.origin.y, grid.origin.z},
               s[3] = {grid.spacing.x, grid.spacing.y, grid.spacing.z}, d[3] = {view.x, view.y, view.z};
  for (int a = 0; a < 3; ++a) {
    const int last = g.counts[std::size_t(a)] - 1;
    if (camera.projection == Projection::orthographic) {
      e[std::size_t(a)] = d[a] < 0 ? last : 0;
      continue;
    }
    const double q = (eye[a] - o[a]) / s[a];
    const std::vector<std::uint64_t>& c = g.cuts[std::size_t(a)];
    int at = 0;
    while (at < last && q >= double(c[std::size_t(at) + 1])) ++at;
    e[std::size_t(a)] = at;
  }
  std::vector<int> order(std::size_t(g.size()));
  std::iota(order.begin(), order.end(), 0);
  auto distance = [&](int index) {
    const int i = index % g.counts[0], j = (index / g.counts[0]) % g.counts[1], k = index / (g.counts[0] * g.counts[1]);
    return std::abs(i - e[0]) + std::abs(j - e[1]) + std::abs(k - e[2]);
  };
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return distance(x) < distance(y); });
  return order;
}

PixelRect brick_footprint(const Brick& b, const Grid& grid, const Camera& camera) {
  const int width = camera.width, height = camera.height;
  const PixelRect all{0, 0, width, height};
  const Vec3d lo = grid.box_lo(), hi = grid.box_hi();
  const double s[3] = {grid.spacing.x, grid.spacing.y, grid.spacing.z}, o[3] = {grid.origin.x, grid.origin.y, grid.origin.z};
  const double box_lo[3] = {lo.x, lo.y, lo.z}, box_hi[3] = {hi.x, hi.y, hi.z};
  // The owned box in world units, within the volume box
  double a[3], z[3];
  for (int i = 0; i < 3; ++i) {
    a[i] = std::max(box_lo[i], o[i] + double(b.lo[std::size_t(i)]) * s[i]);
    z[i] = std::min(box_hi[i], o[i] + double(b.hi[std::size_t(i)]) * s[i]);
  }
  const Vec3d u = camera.u(), v = camera.v(), w = camera.w();
  const bool perspective = camera.projection == Projection::perspective;
  const double half = perspective ? std::tan(camera.fov_y * 3.14159265358979323846 / 360) : camera.view_height / 2;
  const double aspect = double(width) / double(height);
  double x_min = 1e300, x_max = -1e300, y_min = 1e300, y_max = -1e300;
  for (int c = 0; c < 8; ++c) {
    const Vec3d p{(c & 1) ? z[0] : a[0], (c & 2) ? z[1] : a[1], (c & 4) ? z[2] : a[2]};
    const Vec3d d = p - camera.eye;
    double sx = dot(d, u), sy = dot(d, v);
    if (perspective) {
      const double depth = -dot(d, w);
      if (!(depth > 1e-9 * (1 + length(d)))) return all;
      sx /= depth, sy /= depth;
    }
    // Pixel coordinates of the point (vol_camera_ray inverted): centres at integers
    const double px = (sx / (aspect * half) + 1) * width / 2 - 0.5, py = (1 - sy / half) * height / 2 - 0.5;
    x_min = std::min(x_min, px), x_max = std::max(x_max, px);
    y_min = std::min(y_min, py), y_max = std::max(y_max, py);
  }
  auto clampi = [](double x, int limit) { return int(std::clamp(x, 0.0, double(limit))); };
  PixelRect r;
  r.x0 = clampi(std::floor(x_min) - 1, width);
  r.x1 = clampi(std::ceil(x_max) + 2, width);
  r.y0 = clampi(std::floor(y_min) - 1, height);
  r.y1 = clampi(std::ceil(y_max) + 2, height);
  return r;
}

namespace {

// A sample count's bits in a state's last float
std::uint32_t count_of(const float* state) {
  std::uint32_t n;
  std::memcpy(&n, state + 7, 4);
  return n;
}

// The nearer of two isosurface states (model 15): the back's hit where it is nearer (the
// front's none: infinitely far)
void keep_nearer(float* f, const float* b) {
  if (b[6] < f[6]) std::memcpy(f, b, 7 * sizeof(float));
}

// The extreme of two mip / minip states (model 15): the back's where the front has none, or
// the back's is strictly beyond it, or equal and at a smaller t; with it the slot of its label
// (functions by label, model 5(g))
void keep_extreme(float* f, const float* b, bool is_mip) {
  if (!(b[6] < INFINITY)) return;
  const bool better = !(f[6] < INFINITY) || (is_mip ? b[0] > f[0] : b[0] < f[0]) || (b[0] == f[0] && b[6] < f[6]);
  if (better) {
    f[0] = b[0];
    f[2] = b[2];
    f[6] = b[6];
  }
}

}  // namespace

void composite_states(float* front, const float* back, std::size_t pixels, RenderMode mode) {
  for (std::size_t i = 0; i < pixels; ++i) {
    float* f = front + i * kBrickStateFloats;
    const float* b = back + i * kBrickStateFloats;
    const std::uint32_t n = count_of(f) + count_of(b);
    if (mode == RenderMode::mip || mode == RenderMode::minip) {
      keep_extreme(f, b, mode == RenderMode::mip);
    } else if (mode == RenderMode::isosurface) {
      keep_nearer(f, b);
    } else if (mode == RenderMode::average) {
      f[0] += b[0];
      f[1] += b[1];
      f[2] = std::max(f[2], b[2]);  // the midpoint's slot: its brick's, 0 in the others (model 15)
    } else {
      VOLCAST_CHECK(mode == RenderMode::composite);
      const float t = f[3];
      for (int c = 0; c < 3; ++c) f[c] += t * b[c];
      f[3] = t * b[3];
      f[4] += b[4];
      f[5] += b[5];
      if (!(f[6] < INFINITY)) f[6] = b[6];
    }
    std::memcpy(f + 7, &n, 4);
  }
}

namespace {

// The most voxels a step moves along an axis: step / the smallest spacing
double step_voxels(const Scene& scene) {
  const Grid g = scene.geometry();
  return scene.render.step / std::min({g.spacing.x, g.spacing.y, g.spacing.z});
}

// Whether the scene's samples pair across a step (a bracket, a segment's two ends)
bool pairs_samples(const Scene& scene) {
  return scene.render.mode == RenderMode::isosurface || scene.render.classification == Classification::preintegrated;
}

}  // namespace

std::uint64_t brick_ghost(const Scene& scene) {
  if (!pairs_samples(scene)) return kBrickGhost;
  return std::max<std::uint64_t>(kBrickGhost, 2 + std::uint64_t(std::ceil(step_voxels(scene))));
}

bool brick_holds_whole(const Scene& scene) {
  return scene.shading_enabled() && (scene.render.shadows || scene.render.ambient_occlusion.has_value());
}

Brick held_whole(Brick b, const Dims& n) {
  b.first = {0, 0, 0};
  b.dims = n;
  return b;
}

std::string brick_value_refusal(const Scene& scene, std::uint64_t ghost, bool whole) {
  const RenderSettings& r = scene.render;
  const bool iso = r.mode == RenderMode::isosurface;
  if (!pairs_samples(scene)) return "";
  const std::string model = " (docs/model.md section 15)";
  if (iso && r.max_depth > 0 && (scene.material.ks > 0 || scene.material.kt > 0))
    return "render.max_depth: an isosurface through bricks takes the primary ray alone: its reflected and transmitted "
           "rays leave the brick" + model + "; set render.max_depth to 0, or material.ks and material.kt to 0";
  if (iso && !whole && !scene.lights.empty() && (r.shadows || r.ambient_occlusion))
    return std::string(r.shadows ? "render.shadows" : "render.ambient_occlusion") +
           ": an isosurface through bricks takes the primary ray alone: shadow and occlusion rays leave the brick" + model;
  if (step_voxels(scene) > double(ghost - 2))
    return std::string("render.step: ") + (iso ? "an isosurface" : "pre-integrated classification") + " in bricks of " +
           std::to_string(ghost) + " ghost voxels needs a step of at most " + std::to_string(ghost - 2) +
           " times the smallest voxel spacing (the step is " + std::to_string(step_voxels(scene)) + " times it): a " +
           (iso ? "crossing's bracket" : "segment") + " then lies within the ghosts of the brick owning its end" + model;
  return "";
}

std::shared_ptr<const Volume> crop_brick(const Volume& v, const Brick& b) {
  Grid grid;
  grid.dims = b.dims;
  grid.spacing = v.spacing();
  grid.origin = v.grid().position(b.first[0], b.first[1], b.first[2]);
  auto out = std::make_shared<Volume>(v.type(), grid);
  const std::size_t voxel = bytes_per_voxel(v.type());
  const std::size_t row = std::size_t(b.dims[0]) * voxel;
  const std::byte* from = v.data();
  std::byte* to = out->data();
  for (std::uint64_t z = 0; z < b.dims[2]; ++z)
    for (std::uint64_t y = 0; y < b.dims[1]; ++y)
      std::memcpy(to + std::size_t(b.dims[0] * (y + b.dims[1] * z)) * voxel,
                  from + std::size_t(v.index(b.first[0], b.first[1] + y, b.first[2] + z)) * voxel, row);
  return out;
}

}  // namespace volcast
