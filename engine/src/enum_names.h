// Every enumeration's names, once: to_string and parse_* (settings.h) are one generic
// lookup over these tables, the "expected one of" lists and the settings table's choices
// (settings_table.h) are derived from them.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "invariant.h"
#include "volcast/error.h"
#include "volcast/camera.h"
#include "volcast/lighting.h"
#include "volcast/settings.h"

namespace volcast::names {

template <class E>
using Table = std::vector<std::pair<E, std::string_view>>;

// The names of each enumeration, in the order the docs list them
inline const Table<Interpolation>& of(Interpolation) {
  static const Table<Interpolation> t{{Interpolation::nearest, "nearest"}, {Interpolation::trilinear, "trilinear"},
                                      {Interpolation::catmull_rom, "catmull-rom"}, {Interpolation::bspline, "bspline"}};
  return t;
}
inline const Table<Precision>& of(Precision) {
  static const Table<Precision> t{{Precision::float32, "float"}, {Precision::float64, "double"}};
  return t;
}
inline const Table<RenderMode>& of(RenderMode) {
  static const Table<RenderMode> t{{RenderMode::composite, "composite"}, {RenderMode::isosurface, "isosurface"},
                                   {RenderMode::mip, "mip"}, {RenderMode::minip, "minip"},
                                   {RenderMode::average, "average"}};
  return t;
}
inline const Table<Quadrature>& of(Quadrature) {
  static const Table<Quadrature> t{{Quadrature::midpoint, "midpoint"}, {Quadrature::left, "left"},
                                   {Quadrature::jittered, "jittered"}};
  return t;
}
inline const Table<Accumulation>& of(Accumulation) {
  static const Table<Accumulation> t{{Accumulation::product, "product"}, {Accumulation::optical_depth, "optical-depth"}};
  return t;
}
inline const Table<KernelMath>& of(KernelMath) {
  static const Table<KernelMath> t{{KernelMath::standard, "default"}, {KernelMath::fast, "fast"},
                                   {KernelMath::native, "native"}};
  return t;
}
inline const Table<Classification>& of(Classification) {
  static const Table<Classification> t{{Classification::post, "post"},
                                       {Classification::preintegrated, "preintegrated"},
                                       {Classification::pre, "pre"},
                                       {Classification::pre_weighted, "pre-weighted"}};
  return t;
}
inline const Table<Storage>& of(Storage) {
  static const Table<Storage> t{{Storage::native, "native"}, {Storage::half, "half"}};
  return t;
}
inline const Table<Sampler>& of(Sampler) {
  static const Table<Sampler> t{{Sampler::buffer, "buffer"}, {Sampler::image, "image"}};
  return t;
}
inline const Table<Gradients>& of(Gradients) {
  static const Table<Gradients> t{{Gradients::automatic, "auto"}, {Gradients::on_the_fly, "on-the-fly"},
                                  {Gradients::precomputed, "precomputed"}};
  return t;
}
inline const Table<Quality>& of(Quality) {
  static const Table<Quality> t{{Quality::draft, "draft"}, {Quality::interactive, "interactive"},
                                {Quality::reference, "reference"}};
  return t;
}

inline const Table<Projection>& of(Projection) {
  static const Table<Projection> t{{Projection::orthographic, "orthographic"}, {Projection::perspective, "perspective"}};
  return t;
}
inline const Table<SpecularModel>& of(SpecularModel) {
  static const Table<SpecularModel> t{{SpecularModel::cook_torrance, "cook-torrance"},
                                      {SpecularModel::blinn_phong, "blinn-phong"}};
  return t;
}

template <class E>
std::string_view name(E value) {
  for (const auto& [v, n] : of(E{}))
    if (v == value) return n;
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

template <class E>
std::vector<std::string> list(E = E{}) {
  std::vector<std::string> out;
  for (const auto& entry : of(E{})) out.emplace_back(entry.second);
  return out;
}

// "unknown <what> '<name>', expected one of: a, b, c"
template <class E>
E parse(std::string_view text, const char* what) {
  std::string expected;
  for (const auto& [v, n] : of(E{})) {
    if (n == text) return v;
    expected += (expected.empty() ? "" : ", ") + std::string(n);
  }
  throw InputError("unknown " + std::string(what) + " '" + std::string(text) + "', expected one of: " + expected);
}

}  // namespace volcast::names
