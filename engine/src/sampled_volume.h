// The voxels the renderers sample (docs/model.md section 4, "What is sampled"): the scene's
// volume itself, or a float32 volume derived from it: the cubic B-spline coefficients
// (interpolation bspline) and/or every value rounded to half precision (storage half).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "volcast/settings.h"
#include "volcast/volume.h"

namespace volcast {

// True when the settings sample a derived volume rather than the scene's own voxels (a
// label map always samples the voxels themselves, nearest).
bool samples_derived_volume(const RenderSettings& r, bool labels);

// The volume the renderers sample for these settings: `v` itself when nothing is derived;
// otherwise a float32 volume of the same grid holding the B-spline coefficients of `v`
// (bspline), each rounded to the nearest half (storage half; ties to even). Throws
// InputError (naming render.storage) when a value is beyond half's range of +-65504, and
// (naming render.interpolation) when a B-spline coefficient is beyond float's.
std::shared_ptr<const Volume> sampled_volume(const std::shared_ptr<const Volume>& v, const RenderSettings& r,
                                             bool labels);

// sampled_volume of volume `index` of a scene of several (model 14; 0 the scene's first, never
// a label map): its InputErrors name the entry, "volumes[index]: render.storage: ...".
std::shared_ptr<const Volume> sampled_volume_of(const std::shared_ptr<const Volume>& v, const RenderSettings& r,
                                                std::size_t index);

// Cubic B-spline interpolation coefficients of the voxels, per axis the recursive filter of
// Unser (pole sqrt(3) - 2, gain 6) with mirror-symmetric boundaries, computed in double.
std::vector<double> bspline_coefficients(const Volume& v);

// The mirror-symmetric extension of index j on an axis of n voxels: period 2 (n - 1),
// reflected about 0 and n - 1; 0 when n = 1.
std::int64_t mirror_index(std::int64_t j, std::int64_t n);

// IEEE binary16 of a float (round to nearest even), and back; half_bits throws nothing and
// gives infinity beyond the range (sampled_volume checks the range first).
std::uint16_t half_bits(float x);
float half_value(std::uint16_t bits);
// out[i] = half_bits(in[i]) for i < count, in runs on `threads` threads (0: the machine's,
// parallel_for.h)
void half_bits_of(const float* in, std::uint64_t count, std::uint16_t* out, int threads = 0);

}  // namespace volcast
