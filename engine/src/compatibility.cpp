// The compatibility table (compatibility.h): the pipeline's options and the rows that exclude
// pairs of them
#include "volcast/compatibility.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "gradient_volume.h"
#include "volcast/error.h"

namespace volcast {

namespace {

using Detect = std::function<bool(const Scene&, RenderPath)>;

// Whether any transfer function of the scene is of `kind`: the volume's, each other volume's,
// each label's
bool any_transfer(const Scene& s, TransferFunction::Kind kind) {
  if (s.transfer.kind() == kind) return true;
  for (const SceneVolume& v : s.more_volumes)
    if (v.transfer.kind() == kind) return true;
  if (s.by_label)
    for (const auto& [label, f] : s.by_label->functions)
      if (f.kind() == kind) return true;
  return false;
}

Detect render(std::function<bool(const RenderSettings&)> f) {
  return [f](const Scene& s, RenderPath) { return f(s.render); };
}
Detect mode_is(RenderMode m) {
  return render([m](const RenderSettings& r) { return r.mode == m; });
}
Detect interpolation_is(Interpolation i) {
  return render([i](const RenderSettings& r) { return r.interpolation == i; });
}
Detect quadrature_is(Quadrature q) {
  return render([q](const RenderSettings& r) { return r.quadrature == q; });
}
Detect classification_is(Classification c) {
  return render([c](const RenderSettings& r) { return r.classification == c; });
}
// Control points: the scene's one function (by label has its own option); a label map or 2D
// boxes: any function of the scene
Detect transfer_is(TransferFunction::Kind k) {
  if (k == TransferFunction::Kind::points)
    return [](const Scene& s, RenderPath) { return s.transfer.kind() == TransferFunction::Kind::points && !s.by_label; };
  return [k](const Scene& s, RenderPath) { return any_transfer(s, k); };
}
// The first function of kind k: a label's, one of several volumes', or the scene's
std::function<std::string(const Scene&)> transfer_at(TransferFunction::Kind k) {
  return [k](const Scene& s) -> std::string {
    if (s.by_label)
      for (const auto& [label, f] : s.by_label->functions)
        if (f.kind() == k) return "transfer.by_label." + std::to_string(label);
    if (s.more_volumes.empty()) return "transfer";
    if (s.transfer.kind() == k) return "volumes[0].transfer";
    for (std::size_t i = 0; i < s.more_volumes.size(); ++i)
      if (s.more_volumes[i].transfer.kind() == k) return "volumes[" + std::to_string(i + 1) + "].transfer";
    return "transfer";
  };
}

Detect scene(std::function<bool(const Scene&)> f) {
  return [f](const Scene& s, RenderPath) { return f(s); };
}

std::vector<StageOption> make_options() {
  using K = TransferFunction::Kind;
  const auto always = [](const Scene&, RenderPath) { return true; };
  return {
      // intervals (model 3): the box, then what cuts it
      {"intervals", "box", "volume", always},
      {"intervals", "clip planes", "render.clip_planes", render([](const RenderSettings& r) { return !r.clip_planes.empty(); })},
      {"intervals", "crop box", "render.crop", render([](const RenderSettings& r) { return r.crop && !r.crop->invert; })},
      {"intervals", "cut-away", "render.crop", render([](const RenderSettings& r) { return r.crop && r.crop->invert; })},
      {"intervals", "host depth", "host", scene([](const Scene& s) { return s.host != nullptr; })},
      // sources (model 13, 14)
      {"sources", "one volume", "volume", always},
      {"sources", "several volumes", "volumes", scene([](const Scene& s) { return !s.more_volumes.empty(); })},
      {"sources", "time series", "volume", scene([](const Scene& s) { return s.series != nullptr; })},
      // sample (model 2, 4): the filter, the positions, the voxels' storage, the OpenCL sampler
      {"sample", "trilinear", "render.interpolation", interpolation_is(Interpolation::trilinear)},
      {"sample", "nearest", "render.interpolation", interpolation_is(Interpolation::nearest)},
      {"sample", "catmull-rom", "render.interpolation", interpolation_is(Interpolation::catmull_rom)},
      {"sample", "bspline", "render.interpolation", interpolation_is(Interpolation::bspline)},
      {"sample", "left", "render.quadrature", quadrature_is(Quadrature::left)},
      {"sample", "jittered", "render.quadrature", quadrature_is(Quadrature::jittered)},
      {"sample", "half storage", "render.storage", render([](const RenderSettings& r) { return r.storage == Storage::half; })},
      {"sample", "image sampler", "render.sampler", render([](const RenderSettings& r) { return r.sampler == Sampler::image; })},
      // classify (model 5)
      {"classify", "control points", "transfer", transfer_is(K::points)},
      {"classify", "label map", "transfer", transfer_is(K::labels), transfer_at(K::labels)},
      {"classify", "2D boxes", "transfer", transfer_is(K::boxes), transfer_at(K::boxes)},
      {"classify", "by label", "transfer.by_label", scene([](const Scene& s) { return s.by_label != nullptr; })},
      {"classify", "pre", "render.classification", classification_is(Classification::pre)},
      {"classify", "pre-weighted", "render.classification", classification_is(Classification::pre_weighted)},
      {"classify", "preintegrated", "render.classification", classification_is(Classification::preintegrated)},
      // shade (model 7, 8)
      {"shade", "shaded", "render.shading", scene([](const Scene& s) { return s.shading_enabled(); })},
      // asked for; on a rank's brick also where auto would choose them (their scale is the
      // whole volume's)
      {"shade", "precomputed gradients", "render.gradients",
       [](const Scene& s, RenderPath p) {
         return s.render.gradients == Gradients::precomputed ||
                (p == RenderPath::rank && s.brick_of && uses_precomputed_gradients(s));
       }},
      {"shade", "shadow rays", "render.shadows", scene([](const Scene& s) { return s.shading_enabled() && s.render.shadows; })},
      {"shade", "ambient occlusion", "render.ambient_occlusion",
       scene([](const Scene& s) { return s.shading_enabled() && s.render.ambient_occlusion.has_value(); })},
      // accumulate (model 6)
      {"accumulate", "optical depth", "render.accumulation",
       render([](const RenderSettings& r) { return r.accumulation == Accumulation::optical_depth; })},
      // output (model 9-12)
      {"output", "composite", "render.mode", mode_is(RenderMode::composite)},
      {"output", "mip", "render.mode", mode_is(RenderMode::mip)},
      {"output", "minip", "render.mode", mode_is(RenderMode::minip)},
      {"output", "average", "render.mode", mode_is(RenderMode::average)},
      {"output", "isosurface", "render.mode", mode_is(RenderMode::isosurface)},
      // paths (model 15): a volume larger than the device in bricks, or a data-parallel rank's
      {"path", "bricks", "volume", [](const Scene&, RenderPath p) { return p != RenderPath::frame; }},
      {"path", "device bricks", "render.max_device_bytes", [](const Scene&, RenderPath p) { return p == RenderPath::bricks; }},
      {"path", "a rank's brick", "volume", [](const Scene& s, RenderPath p) { return p == RenderPath::rank && s.brick_of; }},
      // a volume file larger than the memory budget, its bricks read from the file (model 15.1)
      {"path", "bricks from the file", "volume",
       [](const Scene& s, RenderPath p) { return p == RenderPath::bricks && s.streamed != nullptr; }},
  };
}

const std::vector<std::string> kModes = {"mip", "minip", "average", "isosurface"};
const std::vector<std::string> kPre = {"pre", "pre-weighted", "preintegrated"};

std::vector<Exclusion> make_rows() {
  auto but = [](std::vector<std::string> v, std::initializer_list<std::string> more) {
    v.insert(v.end(), more);
    return v;
  };
  return {
      // Several volumes (model 14): one march of their own, post-classified, each volume by its
      // own control points, label map or 2D boxes, the first also a time series or by label
      {"several volumes", kPre, false, "their shared march classifies each sample after interpolation: use post"},
      // Functions by label (model 5(g))
      {"by label", kPre, false, "functions by label classify after interpolation: use post"},
      // Transfer functions (model 5)
      {"2D boxes", but(kModes, {"pre", "pre-weighted", "preintegrated"}), true,
       "a 2D transfer function classifies each composite sample by its value and gradient, which a classification "
       "before interpolation, over a segment's two ends or of one value a ray does not have: use composite, post"},
      {"label map", {"isosurface", "average", "preintegrated", "half storage"}, true,
       "a label map colours exact integer labels: a level between labels, an average of labels, a segment's integral "
       "and a half float of a label are no label: use control points, or mip / minip with storage native"},
      // Classifications (model 5(c), 5(e))
      {"preintegrated", but(kModes, {"left", "jittered"}), true,
       "pre-integration integrates the transfer function between a composite segment's two end samples: use composite, "
       "quadrature midpoint"},
      {"pre", but(kModes, {"catmull-rom", "bspline"}), true,
       "pre-classification blends classified voxels along composite rays, with the trilinear cell's weights (a cubic "
       "filter's negative weights would blend opacities outside [0, 1]): use composite, trilinear or nearest"},
      {"pre-weighted", but(kModes, {"catmull-rom", "bspline"}), true,
       "pre-classification blends classified voxels along composite rays, with the trilinear cell's weights (a cubic "
       "filter's negative weights would blend opacities outside [0, 1]): use composite, trilinear or nearest"},
      {"image sampler", {"nearest", "catmull-rom", "bspline", "label map", "2D boxes"}, true,
       "the image sampler is the device's trilinear filter of the values, classified by control points: use sampler "
       "buffer"},
      {"precomputed gradients", {"catmull-rom", "bspline"}, true,
       "precomputed gradients replace the trilinear field's central differences; a cubic filter shades with its analytic "
       "gradient: use gradients auto or on-the-fly"},
      // Bricks in depth order (model 15)
      {"bricks from the file", {"several volumes", "time series", "by label", "bspline", "precomputed gradients", "shadow rays",
                                "ambient occlusion"}, false,
       "the volume is larger than the memory budget and stays in its file, a brick read at a time (docs/model.md section "
       "15.1): several volumes, a time series and a label volume are read whole, the B-spline prefilter and the "
       "precomputed gradients' scale are the whole volume's, and shadow and occlusion rays leave the brick; use one "
       "volume, catmull-rom, gradients on-the-fly, no shadows or occlusion, or raise the memory budget (more memory, "
       "or VOLCAST_MAX_MEMORY_BYTES) so the volume is read whole"},
      {"bricks", {"several volumes"}, false,
       "a brick's march reads one volume: bricks of several volumes need the world cut along the first volume's grid, "
       "each brick carrying every volume's overlapping sub-box with its ghosts, and the several-volume march per brick; "
       "render the volumes whole (render.max_device_bytes 0) on a device that holds them"},
      {"device bricks", {"shadow rays", "ambient occlusion"}, false,
       "their rays leave the brick for voxels the device does not hold (the volume is in bricks because it does not "
       "fit): exact shadows would need every brick a shadow ray crosses in one pass; render on a device that holds "
       "the volume, or data-parallel ranks, each holding the volume whole for its shadow rays"},
      {"a rank's brick", {"bspline", "precomputed gradients", "shadow rays", "ambient occlusion"}, true,
       "a rank holds one brick: the B-spline prefilter, the gradients' scale, shadow and occlusion rays need the whole "
       "volume, use catmull-rom and gradients on-the-fly, or a volume every rank reads whole (volcast render reads it "
       "whole for shadow rays and ambient occlusion)"},
  };
}

std::string row_message(const Exclusion& row, const StageOption& b, const std::string& key) {
  return key + ": " + b.name + " with " + row.option + (row.true_exclusion ? " cannot be: " : " is not supported yet: ") +
         row.reason + " (docs/compatibility.md)";
}

}  // namespace

const std::vector<StageOption>& stage_options() {
  static const std::vector<StageOption> options = make_options();
  return options;
}

const StageOption& stage_option(const std::string& name) {
  for (const StageOption& o : stage_options())
    if (o.name == name) return o;
  throw std::logic_error("compatibility: no stage option '" + name + "'");
}

const std::vector<Exclusion>& exclusions() {
  static const std::vector<Exclusion> rows = make_rows();
  return rows;
}

bool excluded(const std::string& a, const std::string& b) {
  for (const Exclusion& row : exclusions()) {
    const bool has_a = std::find(row.with.begin(), row.with.end(), a) != row.with.end();
    const bool has_b = std::find(row.with.begin(), row.with.end(), b) != row.with.end();
    if ((row.option == a && has_b) || (row.option == b && has_a)) return true;
  }
  return false;
}

std::string refusal(const Scene& s, RenderPath path) {
  for (const Exclusion& row : exclusions()) {
    if (!stage_option(row.option).in(s, path)) continue;
    for (const std::string& b : row.with)
      if (const StageOption& o = stage_option(b); o.in(s, path)) return row_message(row, o, o.at ? o.at(s) : o.key);
  }
  return "";
}

std::string refusal_of(const std::string& a, const std::string& b, const std::string& key) {
  for (const Exclusion& row : exclusions())
    if (row.option == a && std::find(row.with.begin(), row.with.end(), b) != row.with.end())
      return row_message(row, stage_option(b), key);
  throw std::logic_error("compatibility: no row refuses " + b + " with " + a);
}

void check_combinations(const Scene& s, RenderPath path) {
  if (std::string why = refusal(s, path); !why.empty()) throw InputError(why);
}

std::string compatibility_markdown() {
  std::ostringstream md;
  md << "| option | refused with | kind | why |\n|---|---|---|---|\n";
  for (const Exclusion& row : exclusions()) {
    std::string with;
    for (const std::string& b : row.with) with += (with.empty() ? "" : ", ") + b;
    md << "| " << row.option << " | " << with << " | " << (row.true_exclusion ? "true exclusion" : "not built yet") << " | "
       << row.reason << " |\n";
  }
  std::size_t pairs = 0;
  for (const Exclusion& row : exclusions()) pairs += row.with.size();
  md << "\n" << exclusions().size() << " rows (" << pairs << " pairs), of which "
     << std::count_if(exclusions().begin(), exclusions().end(), [](const Exclusion& e) { return e.true_exclusion; })
     << " true exclusions.\n\n";
  // The matrix: every option against every other, x where a row refuses the pair
  std::vector<const StageOption*> shown;
  for (const StageOption& o : stage_options())
    if (o.name != "box" && o.name != "one volume") shown.push_back(&o);
  md << "| |";
  for (std::size_t j = 0; j < shown.size(); ++j) md << " " << j + 1 << " |";
  md << "\n|---|";
  for (std::size_t j = 0; j < shown.size(); ++j) md << "---|";
  md << "\n";
  for (std::size_t i = 0; i < shown.size(); ++i) {
    md << "| " << i + 1 << " " << shown[i]->name << " (" << shown[i]->stage << ") |";
    for (std::size_t j = 0; j < shown.size(); ++j)
      md << (i == j ? " - |" : excluded(shown[i]->name, shown[j]->name) ? " x |" : " |");
    md << "\n";
  }
  return md.str();
}

}  // namespace volcast
