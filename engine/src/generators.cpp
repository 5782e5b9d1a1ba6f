// Built-in volume generators: fields of the world position, sampled at the voxels.
#include "volcast/generators.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "volcast/error.h"
#include "invariant.h"

namespace volcast {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The box's normalised coordinates s in [-1, 1]^3 (0 on an axis with one voxel), with the
// box computed once rather than per voxel.
class Normaliser {
 public:
  explicit Normaliser(const Grid& grid) : lo_(grid.box_lo()), hi_(grid.box_hi()) {}
  Vec3d operator()(const Vec3d& p) const {
    Vec3d s;
    for (int a = 0; a < 3; ++a) s[a] = hi_[a] > lo_[a] ? 2 * (p[a] - lo_[a]) / (hi_[a] - lo_[a]) - 1 : 0.0;
    return s;
  }

 private:
  Vec3d lo_, hi_;
};

double max_abs(const Vec3d& s) { return std::max({std::abs(s.x), std::abs(s.y), std::abs(s.z)}); }

}  // namespace

std::string_view to_string(GeneratorKind kind) {
  switch (kind) {
    case GeneratorKind::paper: return "paper";
    case GeneratorKind::constant: return "constant";
    case GeneratorKind::sphere: return "sphere";
    case GeneratorKind::linear: return "linear";
    case GeneratorKind::marschner_lobb: return "marschner-lobb";
    case GeneratorKind::gaussian: return "gaussian";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

GeneratorKind parse_generator_kind(std::string_view name) {
  for (GeneratorKind k : {GeneratorKind::paper, GeneratorKind::constant, GeneratorKind::sphere,
                          GeneratorKind::linear, GeneratorKind::marschner_lobb, GeneratorKind::gaussian})
    if (name == to_string(k)) return k;
  throw InputError("unknown generator '" + std::string(name) +
                   "', expected one of: paper, constant, sphere, linear, marschner-lobb, gaussian");
}

Field make_field(const GeneratorParams& params) {
  const Grid grid = params.grid;
  switch (params.kind) {
    case GeneratorKind::paper:
      // A cube holding a sphere holding a small cube (the seed paper's test scene)
      return [normalised = Normaliser(grid)](const Vec3d& p) {
        const Vec3d s = normalised(p);
        if (max_abs(s) <= kPaperCoreHalf) return 3.0;
        if (length(s) <= kPaperSphereRadius) return 2.0;
        if (max_abs(s) <= kPaperCubeHalf) return 1.0;
        return 0.0;
      };
    case GeneratorKind::constant:
      return [v = params.value](const Vec3d&) { return v; };
    case GeneratorKind::sphere: {
      const Vec3d lo = grid.box_lo(), hi = grid.box_hi();
      const Vec3d c = params.center.value_or(0.5 * (lo + hi));
      const Vec3d extent = hi - lo;
      const double r = params.radius.value_or(0.4 * std::min({extent.x, extent.y, extent.z}));
      return [c, r, v = params.value](const Vec3d& p) { return length(p - c) <= r ? v : 0.0; };
    }
    case GeneratorKind::linear: {
      const int a = params.axis;
      const double lo = grid.box_lo()[a], hi = grid.box_hi()[a];
      const double v0 = params.v0, v1 = params.v1;
      return [a, lo, hi, v0, v1](const Vec3d& p) {
        const double f = hi > lo ? (p[a] - lo) / (hi - lo) : 0.0;
        return v0 + (v1 - v0) * f;
      };
    }
    case GeneratorKind::marschner_lobb:
      // rho(x, y, z) = (1 - sin(pi z / 2) + alpha (1 + rho_r(sqrt(x^2 + y^2)))) / (2 (1 + alpha)),
      // rho_r(r) = cos(2 pi fM cos(pi r / 2)), on [-1, 1]^3
      return [normalised = Normaliser(grid)](const Vec3d& p) {
        const Vec3d s = normalised(p);
        const double r = std::sqrt(s.x * s.x + s.y * s.y);
        const double rho_r = std::cos(2 * kPi * kMarschnerLobbFm * std::cos(kPi * r / 2));
        return (1 - std::sin(kPi * s.z / 2) + kMarschnerLobbAlpha * (1 + rho_r)) /
               (2 * (1 + kMarschnerLobbAlpha));
      };
    case GeneratorKind::gaussian:
      // f = exp(-|s|^2 / (2 sigma^2)): 1 at the box centre, a smooth blob with no closed
      // surface, whose every level set is an ellipsoid (a sphere in s)
      return [normalised = Normaliser(grid), two_sigma2 = 2 * params.sigma * params.sigma](const Vec3d& p) {
        const Vec3d s = normalised(p);
        return std::exp(-dot(s, s) / two_sigma2);
      };
  }
  throw InputError("unknown generator");
}

Volume generate(const GeneratorParams& params) {
  if (params.axis < 0 || params.axis > 2) throw InputError("linear: axis must be 0, 1 or 2");
  if (params.kind == GeneratorKind::gaussian && !(params.sigma > 0 && std::isfinite(params.sigma)))
    throw InputError("gaussian: sigma must be a finite number > 0");
  Volume volume(params.type, params.grid);
  const Field field = make_field(params);
  const Dims n = params.grid.dims;
  // Slices in parallel: generating 256^3 serially takes long enough to notice
  const unsigned workers = std::max(1u, std::min<unsigned>(std::thread::hardware_concurrency(), 16));
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < workers; ++w)
    pool.emplace_back([&, w] {
      for (std::uint64_t k = w; k < n[2]; k += workers)
        for (std::uint64_t j = 0; j < n[1]; ++j)
          for (std::uint64_t i = 0; i < n[0]; ++i) volume.set_value(i, j, k, field(params.grid.position(i, j, k)));
    });
  for (auto& t : pool) t.join();
  return volume;
}

TransferFunction paper_transfer_function() {
  return TransferFunction::from_labels({{1, {1.0, 1.0, 1.0, 0.006}},
                                        {2, {1.0, 0.0, 0.0, 0.04}},
                                        {3, {1.0, 1.0, 0.0, 0.3}}},
                                       1.0);
}

}  // namespace volcast
