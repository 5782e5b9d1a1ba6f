// Empty-space skipping: block ranges, transparent blocks, the frame's plan (skipping.h).
#include "opencl/skipping.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "block_distance.h"
#include "invariant.h"
#include "label_slots.h"
#include "parallel_for.h"

namespace volcast::ocl {

namespace {

// lo = min(lo, a), hi = max(hi, b) over `count` entries (restrict: the voxel types alias
// everything, which would otherwise keep the loop scalar)
template <class V>
void widen(V* __restrict lo, V* __restrict hi, const V* __restrict a, const V* __restrict b, std::uint64_t count) {
  for (std::uint64_t i = 0; i < count; ++i) {
    lo[i] = std::min(lo[i], a[i]);
    hi[i] = std::max(hi[i], b[i]);
  }
}

// The range of every block of `side` voxels over its voxels and `reach` more on each side
// (clamped to the volume)
template <class V>
BlockRanges block_ranges_of(const Volume& v, int side, int threads, std::uint64_t reach = 1) {
  BlockRanges r;
  r.side = side;
  const Dims n = v.dims();
  const std::uint64_t s = std::uint64_t(side);
  r.nx = (n[0] + s - 1) / s;
  r.ny = (n[1] + s - 1) / s;
  r.nz = (n[2] + s - 1) / s;
  auto first = [&](std::uint64_t b) { return b * s >= reach ? b * s - reach : 0; };
  auto last = [&](std::uint64_t b, std::uint64_t size) { return std::min(size - 1, (b + 1) * s + reach); };
  // Separable, in the voxels' own type (min and max commute with the monotone conversion to
  // float, and float voxels are finite): ranges over the z reach per (x, y, block z), then
  // over the y reach per (x, block y, block z), both along whole rows of x (contiguous, so
  // vectorised), then over the x reach of the remaining sixteenth. Each pass in slabs of
  // blocks on the host's threads, each slab writing its own entries.
  const V* d = v.data_as<V>();
  const std::uint64_t nx = n[0], nxy = n[0] * n[1];
  std::vector<V> lo_z(std::size_t(nxy * r.nz)), hi_z(lo_z.size());
  parallel_for(r.nz, [&](std::uint64_t k0, std::uint64_t k1) {
    for (std::uint64_t k = k0; k < k1; ++k) {
      V* lo = lo_z.data() + nxy * k;
      V* hi = hi_z.data() + nxy * k;
      std::copy(d + nxy * first(k), d + nxy * (first(k) + 1), lo);
      std::copy(d + nxy * first(k), d + nxy * (first(k) + 1), hi);
      for (std::uint64_t z = first(k) + 1; z <= last(k, n[2]); ++z) widen(lo, hi, d + nxy * z, d + nxy * z, nxy);
    }
  }, threads);
  const std::uint64_t rows = r.ny * r.nz;  // (block y, block z)
  std::vector<V> lo_y(std::size_t(nx * rows)), hi_y(lo_y.size());
  parallel_for(rows, [&](std::uint64_t r0, std::uint64_t r1) {
    for (std::uint64_t jk = r0; jk < r1; ++jk) {
      const std::uint64_t j = jk % r.ny, k = jk / r.ny;
      V* lo = lo_y.data() + nx * jk;
      V* hi = hi_y.data() + nx * jk;
      const V* lz = lo_z.data() + nxy * k;
      const V* hz = hi_z.data() + nxy * k;
      std::copy(lz + nx * first(j), lz + nx * (first(j) + 1), lo);
      std::copy(hz + nx * first(j), hz + nx * (first(j) + 1), hi);
      for (std::uint64_t y = first(j) + 1; y <= last(j, n[1]); ++y) widen(lo, hi, lz + nx * y, hz + nx * y, nx);
    }
  }, threads);
  r.lo.resize(std::size_t(r.nx * rows));
  r.hi.resize(r.lo.size());
  parallel_for(rows, [&](std::uint64_t r0, std::uint64_t r1) {
    for (std::uint64_t jk = r0; jk < r1; ++jk) {
      const V* lo = lo_y.data() + nx * jk;
      const V* hi = hi_y.data() + nx * jk;
      for (std::uint64_t i = 0; i < r.nx; ++i) {
        V l = lo[first(i)], h = hi[first(i)];
        for (std::uint64_t x = first(i) + 1; x <= last(i, n[0]); ++x) {
          l = std::min(l, lo[x]);
          h = std::max(h, hi[x]);
        }
        r.lo[std::size_t(i + r.nx * jk)] = float(l);
        r.hi[std::size_t(i + r.nx * jk)] = float(h);
      }
    }
  }, threads);
  return r;
}

}  // namespace

std::atomic<std::uint64_t> ranges_made{0};

BlockRanges block_ranges(const Volume& v, int side, int threads) {
  ++ranges_made;
  switch (v.type()) {
    case DataType::uint8: return block_ranges_of<std::uint8_t>(v, side, threads);
    case DataType::uint16: return block_ranges_of<std::uint16_t>(v, side, threads);
    case DataType::int16: return block_ranges_of<std::int16_t>(v, side, threads);
    case DataType::float32: return block_ranges_of<float>(v, side, threads);
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

std::uint64_t block_ranges_made() { return ranges_made; }

std::vector<std::uint8_t> uniform_blocks(const Volume& v, std::uint64_t bx, std::uint64_t by, std::uint64_t bz,
                                         int threads) {
  // A block is uniform when every voxel within 2 of it (the reach of the trilinear gradient
  // stencil of any sample whose voxel coordinate falls in the block) holds the same value: its
  // range over that reach is one value (the voxels are finite, docs/model.md section 1), found
  // as block_ranges finds a block's, along whole rows
  BlockRanges r;
  switch (v.type()) {
    case DataType::uint8: r = block_ranges_of<std::uint8_t>(v, int(kUniformBlock), threads, 2); break;
    case DataType::uint16: r = block_ranges_of<std::uint16_t>(v, int(kUniformBlock), threads, 2); break;
    case DataType::int16: r = block_ranges_of<std::int16_t>(v, int(kUniformBlock), threads, 2); break;
    case DataType::float32: r = block_ranges_of<float>(v, int(kUniformBlock), threads, 2); break;
  }
  if (r.nx != bx || r.ny != by || r.nz != bz)
    VOLCAST_UNREACHABLE("uniform blocks asked for another grid than kUniformBlock voxels a side");
  std::vector<std::uint8_t> flags(r.lo.size());
  for (std::size_t b = 0; b < flags.size(); ++b) flags[b] = r.lo[b] == r.hi[b] ? 1 : 0;
  return flags;
}

// The values a sample in block b can take: its voxels' range, for Catmull-Rom widened by half
// its spread on each side (the tensor weights' positive sum is below 1.5)
namespace {

std::pair<double, double> sample_interval(const BlockRanges& r, std::size_t b, bool catmull_rom) {
  return sample_range({r.lo[b], r.hi[b]}, catmull_rom);
}

// The control points as the kernel gets them: rounded to float, values below float's normal
// range as 0 (a device may flush them); points that round together keep their order (the
// later still wins at a step)
TransferFunction as_kernel_gets(const TransferFunction& tf) {
  if (tf.kind() == TransferFunction::Kind::boxes) {
    // 2D boxes (model 5(f)): their value bounds as floats; max_opacity_on ignores the gradient
    std::vector<TransferBox> boxes = tf.boxes();
    for (TransferBox& b : boxes) b.value_lo = double(float(b.value_lo)), b.value_hi = double(float(b.value_hi));
    return TransferFunction::from_boxes(std::move(boxes), tf.opacity_unit_distance());
  }
  std::vector<ControlPoint> points = tf.points();
  for (ControlPoint& p : points) {
    const float f = float(p.value);
    p.value = std::abs(f) < std::numeric_limits<float>::min() ? 0.0 : double(f);
  }
  return TransferFunction::from_points(std::move(points), tf.opacity_unit_distance());
}

// The flags of the block ranges met so far, by the bits of (lo, hi): a direct-mapped table, a
// later range replacing an earlier one in its entry
class RangeFlags {
 public:
  RangeFlags() : entries_(kEntries) {}
  std::uint8_t* find(float lo, float hi) {
    Entry& e = entries_[index(bits(lo), bits(hi))];
    return e.used && e.lo == bits(lo) && e.hi == bits(hi) ? &e.flag : nullptr;
  }
  std::uint8_t* add(float lo, float hi, bool flag) {
    Entry& e = entries_[index(bits(lo), bits(hi))];
    e = Entry{bits(lo), bits(hi), std::uint8_t(flag ? 1 : 0), true};
    return &e.flag;
  }

 private:
  static constexpr std::size_t kEntries = 4096;
  struct Entry {
    std::uint32_t lo = 0, hi = 0;
    std::uint8_t flag = 0;
    bool used = false;
  };
  static std::uint32_t bits(float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  }
  static std::size_t index(std::uint32_t lo, std::uint32_t hi) {
    return std::size_t(((lo * 0x9E3779B1u) ^ (hi * 0x85EBCA77u)) >> 20) % kEntries;
  }
  std::vector<Entry> entries_;
};

}  // namespace

std::vector<std::uint8_t> empty_blocks(const BlockRanges& r, const Scene& scene, const TransferTable* table,
                                       const std::vector<TransferTable>* slot_tables) {
  // By label (model 5(g)): transparent only where every label's function (and table) is
  if (scene.by_label) {
    std::vector<std::uint8_t> all(r.lo.size(), 1);
    const std::vector<TransferFunction> functions = label_slot_functions(scene);
    for (std::size_t i = 0; i < functions.size(); ++i) {
      Scene one = scene;
      one.by_label = nullptr;
      one.transfer = functions[i];
      const std::vector<std::uint8_t> flags = empty_blocks(r, one, slot_tables ? &(*slot_tables)[i] : nullptr);
      for (std::size_t b = 0; b < all.size(); ++b) all[b] = all[b] && flags[b] ? 1 : 0;
    }
    return all;
  }
  std::vector<std::uint8_t> flags(r.lo.size(), 0);
  if (scene.transfer.kind() == TransferFunction::Kind::labels) {
    // Labels are sampled nearest: transparent when no label in [lo, hi] has opacity
    const auto [type_lo, type_hi] = type_limits(scene.volume->type());
    const std::int64_t base = std::int64_t(type_lo);
    std::vector<std::uint32_t> visible(std::size_t(type_hi - type_lo + 2), 0);  // prefix counts
    for (const auto& [label, c] : scene.transfer.labels())
      if (c.a > 0 && label >= base && label <= std::int64_t(type_hi)) visible[std::size_t(label - base + 1)] = 1;
    for (std::size_t i = 1; i < visible.size(); ++i) visible[i] += visible[i - 1];
    // (the values a block's samples round to, clamped to the type's labels: a B-spline's
    // coefficients, which a label's label map under bspline reads, may lie outside it)
    const std::int64_t top = std::int64_t(type_hi);  // (a structured binding no lambda may capture)
    const auto label_index = [base, top](double v) { return std::size_t(std::clamp(std::int64_t(v), base, top) - base); };
    for (std::size_t b = 0; b < flags.size(); ++b) {
      const std::size_t lo = label_index(std::floor(double(r.lo[b]))), hi = label_index(std::ceil(double(r.hi[b])));
      flags[b] = visible[hi + 1] == visible[lo] ? 1 : 0;
    }
    return flags;
  }
  const bool catmull_rom = scene.render.interpolation == Interpolation::catmull_rom;
  if (scene.render.mode == RenderMode::isosurface) {
    // Isosurfaces: 1 where every sample of the block lies on one side of the iso value, so no
    // crossing can be found there (the ranges widened as below)
    const double iso = scene.render.iso_value;
    for (std::size_t b = 0; b < flags.size(); ++b) {
      const auto [lo, hi] = sample_interval(r, b, catmull_rom);
      const double slack = 1e-5 * (std::abs(lo) + std::abs(hi) + (hi - lo) + std::abs(iso));
      flags[b] = hi + slack < iso || lo - slack > iso ? 1 : 0;
    }
    return flags;
  }
  // Tabulated classification (model 5(d)): full steps read the table, so a block is also
  // transparent only if no node its values can reach with a nonzero weight has opacity:
  // nodes floor(q) to ceil(q) of the node coordinates q of [lo, hi], widened by more than the
  // rounding of the float q (an exact node, q integral, gives its neighbour weight 0)
  std::vector<std::uint32_t> opaque_nodes;  // prefix counts of nodes with float alpha > 0
  if (table) {
    opaque_nodes.assign(std::size_t(table->size) + 1, 0);
    for (int i = 0; i < table->size; ++i)
      opaque_nodes[std::size_t(i) + 1] = opaque_nodes[std::size_t(i)] + (float(table->rgba[4 * std::size_t(i) + 3]) > 0 ? 1 : 0);
  }
  auto table_transparent = [&](double lo, double hi) {
    if (!table) return true;
    const double top = table->size - 1;
    const double m = 1e-5 * ((std::abs(lo) + std::abs(hi) + std::abs(table->x_lo)) * table->scale + 1);
    const double m0 = (lo == hi && lo == table->x_lo) ? 0 : m;  // q = 0 exactly in float
    const double q0 = std::clamp(std::floor((lo - table->x_lo) * table->scale - m0), 0.0, top);
    const double q1 = std::clamp(std::ceil((hi - table->x_lo) * table->scale + m0), 0.0, top);
    return opaque_nodes[std::size_t(q1) + 1] == opaque_nodes[std::size_t(q0)];
  };
  const TransferFunction kernel_points = as_kernel_gets(scene.transfer);
  // A flag is a function of the block's range alone: slabs of blocks on the host's threads,
  // each remembering the flags of the ranges it met (a scan's blocks share far fewer ranges than
  // there are blocks)
  parallel_for(flags.size(), [&](std::uint64_t b0, std::uint64_t b1) {
    RangeFlags known;
    for (std::size_t b = std::size_t(b0); b < std::size_t(b1); ++b) {
      std::uint8_t* flag = known.find(r.lo[b], r.hi[b]);
      if (!flag) {
        const auto [lo, hi] = sample_interval(r, b, catmull_rom);
        const double slack = 1e-5 * (std::abs(lo) + std::abs(hi) + (hi - lo));  // 0 for a block of zeros: exact
        flag = known.add(r.lo[b], r.hi[b],
                         kernel_points.max_opacity_on(lo - slack, hi + slack) <= 0 && table_transparent(lo - slack, hi + slack));
      }
      flags[b] = *flag;
    }
  }, 0, 4096);
  return flags;
}

bool skipping(const Scene& scene) {
  const RenderSettings& r = scene.render;
  if (r.empty_space_block <= 0) return false;
  // Pre-classification stays exact (model 5(e)): a block's ranges cover the cells its samples read
  return (r.mode == RenderMode::composite && r.classification != Classification::preintegrated) ||
         r.mode == RenderMode::isosurface;
}

bool skip_in_ray(const Scene& scene, double transparent_fraction_in_box) {
  const Interpolation i = scene.render.interpolation;
  const bool cubic = scene.transfer.kind() == TransferFunction::Kind::points &&
                     (i == Interpolation::catmull_rom || i == Interpolation::bspline);
  const bool expensive = scene.shading_enabled() || cubic;
  return transparent_fraction_in_box >= (expensive ? 0.2 : 0.3);
}

namespace {

SkipPlanInputs::Table table_key(const TransferTable& t) { return {t.size, t.x_lo, t.scale, t.rgba}; }

}  // namespace

bool SkipPlanInputs::same_as(const SkipPlanInputs& o) const {
  return sampled == o.sampled && side == o.side && along == o.along && by_label == o.by_label && mode == o.mode &&
         classification == o.classification && iso_value == o.iso_value && interpolation == o.interpolation &&
         shading == o.shading && tables == o.tables && transfer == o.transfer;
}

SkipPlan EmptySpaceSkipping::plan(const Scene& scene, const Volume& sampled, const TransferTable* table, int along,
                                  const std::vector<TransferTable>* slot_tables) {
  SkipPlan plan;
  if (!skipping(scene)) return plan;
  // Everything the flags, the box and the choice of testing along the rays read
  SkipPlanInputs in;
  in.sampled = &sampled;
  in.side = scene.render.empty_space_block;
  in.along = along;
  in.transfer = scene.transfer;
  in.by_label = scene.by_label;
  in.mode = scene.render.mode;
  in.classification = scene.render.classification;
  in.iso_value = scene.render.iso_value;
  in.interpolation = scene.render.interpolation;
  in.shading = scene.shading_enabled();
  if (table) in.tables.push_back(table_key(*table));
  if (slot_tables)
    for (const TransferTable& t : *slot_tables) in.tables.push_back(table_key(t));
  if (last_ && last_->inputs.same_as(in)) return last_->plan;
  if (ranges_.side != scene.render.empty_space_block) ranges_ = block_ranges(sampled, scene.render.empty_space_block);
  const BlockRanges& r = ranges_;
  plan.flags = empty_blocks(r, scene, table, slot_tables);
  int shift = 0;
  while ((1 << shift) < r.side) ++shift;
  plan.shift = shift;
  plan.blocks_x = int(r.nx);
  plan.blocks_y = int(r.ny);
  plan.blocks = std::int64_t(r.nx * r.ny * r.nz);
  // The box of the non-transparent blocks in voxel coordinates, widened by more than the
  // rounding of q; far away and empty when every block is transparent
  std::uint64_t lo[3] = {~0ull, ~0ull, ~0ull}, hi[3] = {0, 0, 0};
  bool any = false;
  auto flag = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k) { return plan.flags[std::size_t(i + r.nx * (j + r.ny * k))]; };
  for (std::uint64_t k = 0; k < r.nz; ++k)
    for (std::uint64_t j = 0; j < r.ny; ++j)
      for (std::uint64_t i = 0; i < r.nx; ++i)
        if (!flag(i, j, k)) {
          const std::uint64_t b[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], b[a]);
            hi[a] = std::max(hi[a], b[a]);
          }
          any = true;
        }
  const double side = r.side;
  const Dims n = sampled.dims();
  const double margin = 1e-3 + 1e-6 * double(std::max({n[0], n[1], n[2]}));
  for (int a = 0; a < 3; ++a) {
    plan.lo[a] = any ? float(double(lo[a]) * side - margin) : -1e30f;
    plan.hi[a] = any ? float(double(hi[a] + 1) * side + margin) : -1e30f;
  }
  // The transparent share of the blocks inside the box decides the test along the ray
  std::uint64_t inside = 0, transparent = 0;
  if (any)
    for (std::uint64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::uint64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::uint64_t i = lo[0]; i <= hi[0]; ++i) {
          ++inside;
          transparent += flag(i, j, k);
        }
  // (isosurface searches test blocks along every ray: most blocks hold no crossing)
  const bool iso = scene.render.mode == RenderMode::isosurface;
  const bool test_along = along < 0 ? iso || skip_in_ray(scene, double(transparent) / double(inside)) : along > 0;
  plan.in_ray = (any || iso) && test_along;
  // Along the ray the flags are distances: a ray in a transparent block leaps the cube of
  // transparent blocks around it, one in a non-transparent block tests again only after
  // the cube of non-transparent blocks around it (model section 6)
  // (the distances are the flags' alone: the last plan's where its flags were these, of these ranges)
  std::vector<std::uint8_t> blocks = plan.flags;
  if (plan.in_ray) {
    const bool same = last_ && last_->plan.in_ray && last_->inputs.sampled == in.sampled && last_->inputs.side == in.side &&
                      last_->transparent == blocks;
    plan.flags = same ? last_->plan.flags : octant_skip_distances(blocks, r.nx, r.ny, r.nz);
  }
  last_ = Last{std::move(in), plan, std::move(blocks)};
  return plan;
}

}  // namespace volcast::ocl
