// Every render setting, defined once (settings_table.h).
#include "settings_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <utility>

#include "enum_names.h"
#include "format.h"

namespace volcast {

RenderKey table::make_key(const char* key, const char* group, RenderKey::Kind kind, const char* help, const char* doc) {
  RenderKey k;
  k.key = key;
  k.group = group;
  k.kind = kind;
  k.help = help;
  k.doc = doc;
  return k;
}

namespace {

using json = nlohmann::json;
using json_read::Where;
using Kind = RenderKey::Kind;
using table::clip_planes_key;
using table::crop_key;
using table::level_key;
using table::make_key;
using table::settings_object;

RenderKey number(const char* key, const char* group, double RenderSettings::*field, const char* help, const char* doc) {
  RenderKey k = make_key(key, group, Kind::number, help, doc);
  k.read = [field](RenderSettings& s, const json& v, const Where& at) { s.*field = json_read::as_number(v, at); };
  k.show = [field](const RenderSettings& s) { return num(s.*field); };
  k.value = [field](const RenderSettings& s) { return json(s.*field); };
  return k;
}

// A number whose default is derived elsewhere (unset until given)
RenderKey derived_number(const char* key, const char* group, std::optional<double> RenderSettings::*field,
                         const char* help, const char* doc) {
  RenderKey k = make_key(key, group, Kind::number, help, doc);
  k.read = [field](RenderSettings& s, const json& v, const Where& at) { s.*field = json_read::as_number(v, at); };
  k.show = [field](const RenderSettings& s) { return (s.*field) ? num(*(s.*field)) : std::string("derived"); };
  k.value = [field](const RenderSettings& s) { return (s.*field) ? json(*(s.*field)) : json(); };
  return k;
}

template <class T>
RenderKey integer(const char* key, const char* group, T RenderSettings::*field, std::int64_t lo, std::int64_t hi,
                  const char* help, const char* doc) {
  RenderKey k = make_key(key, group, Kind::integer, help, doc);
  k.lo = lo;
  k.hi = hi;
  k.read = [field, lo, hi](RenderSettings& s, const json& v, const Where& at) {
    s.*field = T(json_read::as_integer(v, at, lo, hi));
  };
  k.show = [field](const RenderSettings& s) { return std::to_string(s.*field); };
  k.value = [field](const RenderSettings& s) { return json(s.*field); };
  return k;
}

RenderKey boolean(const char* key, const char* group, bool RenderSettings::*field, const char* help, const char* doc) {
  RenderKey k = make_key(key, group, Kind::boolean, help, doc);
  k.read = [field](RenderSettings& s, const json& v, const Where& at) { s.*field = json_read::as_bool(v, at); };
  k.show = [field](const RenderSettings& s) { return std::string(s.*field ? "true" : "false"); };
  k.value = [field](const RenderSettings& s) { return json(bool(s.*field)); };
  return k;
}

template <class E>
RenderKey choice(const char* key, const char* group, E RenderSettings::*field, E (*parse)(std::string_view),
                 const char* help, const char* doc) {
  RenderKey k = make_key(key, group, Kind::choice, help, doc);
  k.choices = names::list<E>();
  k.read = [field, parse](RenderSettings& s, const json& v, const Where& at) {
    s.*field = json_read::as_choice(v, at, parse);
  };
  k.show = [field](const RenderSettings& s) { return std::string(names::name(s.*field)); };
  k.value = [field](const RenderSettings& s) { return json(std::string(names::name(s.*field))); };
  return k;
}

// The table in three groups (the order of the settings reference)
void add_sampling_keys(std::vector<RenderKey>& keys) {
  keys.push_back(number("step", "sampling", &RenderSettings::step, "sampling step in world units (> 0)",
                        "world units along the ray, > 0; default one voxel of the finest spacing"));
  keys.back().derived_default = true;
  keys.push_back(choice("interpolation", "sampling", &RenderSettings::interpolation, parse_interpolation,
                        "nearest | trilinear | catmull-rom | bspline",
                        "`trilinear` (default), `nearest`, `catmull-rom` (tricubic, interpolating, exact for "
                        "quadratic fields) or `bspline` (the prefiltered cubic B-spline, interpolating, C2, exact for "
                        "cubic fields away from the faces); both tricubic filters shade with their own analytic "
                        "gradient"));
  keys.push_back(number("early_termination", "sampling", &RenderSettings::early_termination,
                        "in (0, 1]; 1 computes the exact integral",
                        "in (0, 1], default 0.99: a ray stops once its opacity reaches it; 1 computes the exact "
                        "integral"));
  {
    RenderKey k = make_key("background", "sampling", Kind::colour, "r,g,b composited under the volume, or none",
                       "`[r, g, b]` (or one number, grey) composited under the volume, making alpha 1; `null` or "
                       "absent: none, transparent (the default)");
    k.read = [](RenderSettings& s, const json& v, const Where& at) {
      if (v.is_null()) s.background.reset();
      else s.background = json_read::as_colour(v, at);
    };
    k.show = [](const RenderSettings& s) {
      return s.background ? "[" + num(s.background->x) + ", " + num(s.background->y) + ", " + num(s.background->z) + "]"
                          : std::string("none");
    };
    k.value = [](const RenderSettings& s) {
      return s.background ? json::array({s.background->x, s.background->y, s.background->z}) : json();
    };
    keys.push_back(k);
  }
  keys.push_back(choice("precision", "sampling", &RenderSettings::precision, parse_precision,
                        "double | float: the scalar renderer's arithmetic",
                        "`double` (default) or `float`: the scalar renderer's arithmetic"));
  keys.push_back(integer("threads", "sampling", &RenderSettings::threads, 0, 1024,
                         "scalar renderer worker threads (0: all)",
                         "scalar renderer worker threads, 0 (default) for all hardware threads"));
}

void add_accuracy_keys(std::vector<RenderKey>& keys) {
  keys.push_back(choice("quadrature", "accuracy", &RenderSettings::quadrature, parse_quadrature,
                        "midpoint | left | jittered",
                        "`midpoint` (default, second order), `left` (the paper's, first order) or `jittered` (one "
                        "offset per pixel from a hash of the pixel and `seed`, identical on every device; averaging "
                        "several seeds converges to the integral, the cure for wood-grain banding)"));
  keys.push_back(integer("seed", "accuracy", &RenderSettings::seed, 0, 4294967295LL,
                         "jitter seed (unsigned 32-bit)", "the jittered quadrature's seed, unsigned 32-bit, default 0"));
  keys.push_back(integer("passes", "accuracy", &RenderSettings::passes, 0, 256, "jittered passes averaged with the frame",
                         "N (0 to 256, default 0): the frame and N jittered passes more (quadrature `jittered`, seeds 1 "
                         "to N), averaged: what volcast view shows once it has refined a view (docs/model.md section 4; "
                         "`--passes`)"));
  keys.push_back(choice("accumulation", "accuracy", &RenderSettings::accumulation, parse_accumulation,
                        "product | optical-depth",
                        "`product` (default: T -= T alpha, Kahan-compensated) or `optical-depth` (the "
                        "Kahan-compensated sum of -log(1 - alpha), T = exp(-tau)): both accurate to rounding over "
                        "millions of segments in float; fast kernel math may undo the compensation"));
  keys.push_back(choice("kernel_math", "accuracy", &RenderSettings::kernel_math, parse_kernel_math,
                        "default | fast | native (OpenCL)",
                        "OpenCL only: `default`, `fast` (`-cl-fast-relaxed-math`) or `native` (`native_` functions)"));
  keys.push_back(choice("classification", "accuracy", &RenderSettings::classification, parse_classification,
                        "post | preintegrated | pre | pre-weighted",
                        "`post` (default: sample, then classify), `preintegrated` (each segment looked up in a "
                        "256 x 256 table over its front and back values, integrated for the step with "
                        "self-attenuation: large steps through sharp transfer functions without slicing artefacts; "
                        "composite mode, midpoint quadrature, control points; shaded at each segment's midpoint), "
                        "`pre` (the paper's: every "
                        "voxel classified, then colour and opacity interpolated trilinearly, so label boundaries "
                        "blend) or `pre-weighted` (the same with opacity-weighted colours, which do not bleed); "
                        "both pre-classifications are for composite mode with trilinear or nearest interpolation "
                        "(docs/model.md section 5(e))"));
  keys.push_back(choice("storage", "accuracy", &RenderSettings::storage, parse_storage,
                        "native | half: the voxels as sampled",
                        "`native` (default, the voxels' own type) or `half` (every voxel rounded to a 16-bit float "
                        "first, in both renderers: half the device memory of float32; under `sampler image` a float "
                        "image of the rounded values, 4 bytes a voxel)"));
  keys.push_back(integer("empty_space_block", "accuracy", &RenderSettings::empty_space_block, 0, 64,
                         "skipping block side in voxels (power of two, 2-64; 0 = off; OpenCL)",
                         "OpenCL only: the side in voxels of the blocks empty-space skipping classifies per transfer "
                         "function (a power of two, 2 to 64; default 4; 0 turns skipping off; the host keeps 8 bytes a block, 1/8 byte a voxel at 4, 1/64 at 8). Exact: images are "
                         "bit-identical with it off (docs/model.md section 6)"));
  keys.push_back(integer("transfer_table", "accuracy", &RenderSettings::transfer_table, 0, 65536,
                         "nodes of the tabulated classification (2-65536; 0 = exact per sample)",
                         "the nodes of the tabulated classification of control points (docs/model.md section 5(d); "
                         "default 4096, 2 to 65536, or 0): full steps of composite rays read the premultiplied colour "
                         "and full-step opacity from the table, linearly interpolated, instead of searching the "
                         "control points and correcting the opacity per sample; 0 evaluates both exactly at every "
                         "sample. The table's error bound is derived in the model and measured in docs/accuracy.md"));
  keys.push_back(number("tolerance", "accuracy", &RenderSettings::tolerance,
                        "RMSE bound: volcast render chooses the settings (0 = off)",
                        "an RMSE bound over R, G, B, A against the converged integral (docs/model.md section 18.1), "
                        "a finite number > 0, or 0 (default) for off: `volcast render` chooses the step, early "
                        "termination and transfer table the scene does not give to meet it, from the error "
                        "estimate, and records the choice in the EXR header, `volcast view` chooses once at "
                        "launch and estimates every full frame against it, Python's one-call "
                        "`volcast.render(..., tolerance=E)` renders the choice; the renderers themselves ignore it"));
  keys.push_back(choice("gradients", "accuracy", &RenderSettings::gradients, parse_gradients,
                        "auto | on-the-fly | precomputed: the shading gradient",
                        "`auto` (default), `on-the-fly` or `precomputed`: the shading gradient of the trilinear "
                        "field from six trilinear samples per shaded sample, or from the voxels' central differences "
                        "precomputed once per volume (half floats, 8 bytes a voxel) and interpolated (docs/model.md "
                        "section 7; the same gradient, exact for `uint8` volumes); `auto` precomputes for shaded "
                        "composites up to 1 GiB of gradients that fit the device with the volume"));
  keys.push_back(integer("max_device_bytes", "sampling", &RenderSettings::max_device_bytes, 0, std::int64_t(1) << 62,
                         "device bytes the volume may take; beyond: bricks (0 = the device's limits; OpenCL)",
                         "OpenCL only: the most bytes the volume may take on the device (its voxels as sampled plus "
                         "the precomputed gradients where used; default 0: the device's largest allocation and memory "
                         "only). A volume beyond it, or beyond the device's limits, is rendered brick by brick: the same "
                         "image (docs/model.md section 15; every mode, an isosurface with max_depth 0; no shadow rays or "
                         "ambient occlusion)"));
  keys.push_back(integer("cache_bytes", "sampling", &RenderSettings::cache_bytes, 0, std::int64_t(1) << 62,
                         "host brick cache of a streamed volume file (0 = a quarter of the memory budget; OpenCL)",
                         "OpenCL only: the most bytes the host brick cache may hold when the volume file is larger "
                         "than the memory budget and streams from the file brick by brick (docs/model.md section "
                         "15.1; default 0: a quarter of the budget, or half of what it leaves beside the frame where "
                         "that is less). Least recently used bricks are evicted; bricks are "
                         "sized so what one brick takes (its read, host and device copies) fits it; more than half of "
                         "what the budget leaves beside the frame is an error naming this key"));
  keys.push_back(choice("sampler", "accuracy", &RenderSettings::sampler, parse_sampler,
                        "buffer | image (OpenCL: hardware trilinear)",
                        "OpenCL only: `buffer` (default, software interpolation) or `image` (a 3D image with the "
                        "device's linear filter: trilinear and control points only; uint8 and uint16 voxels in their "
                        "bytes, other types and `storage half` as float, 4 bytes a voxel; GPUs filter with "
                        "low-precision weights, docs/model.md section 4)"));
}


void add_mode_keys(std::vector<RenderKey>& keys) {
  keys.push_back(choice("mode", "modes", &RenderSettings::mode, parse_render_mode,
                        "composite | isosurface | mip | minip | average",
                        "`composite` (default), `isosurface`, `mip`, `minip` or `average` (the integral of the value "
                        "over the chord divided by its length, an X-ray-like projection)"));
  keys.push_back(number("iso_value", "modes", &RenderSettings::iso_value, "the isosurface's value",
                        "the isosurface's value, required in isosurface mode"));
  keys.push_back(integer("iso_refinements", "modes", &RenderSettings::iso_refinements, 0, 64,
                         "bisections of an isosurface crossing", "bisections of the crossing, 0 to 64, default 8"));
  keys.push_back(integer("max_depth", "modes", &RenderSettings::max_depth, 0, kMaxDepthLimit,
                         "Whitted recursion depth", "Whitted recursion depth, 0 to 8, default 3"));
  {
    RenderKey k = make_key("shading", "modes", Kind::boolean, "true | false: shade (default: when there are lights)",
                       "`true` or `false`; default: on when `lights` is not empty");
    k.read = [](RenderSettings& s, const json& v, const Where& at) { s.shading = json_read::as_bool(v, at); };
    k.show = [](const RenderSettings& s) {
      return s.shading ? std::string(*s.shading ? "true" : "false") : std::string("derived");
    };
    k.value = [](const RenderSettings& s) { return s.shading ? json(*s.shading) : json(); };
    keys.push_back(k);
  }
  keys.push_back(derived_number("gradient_threshold", "modes", &RenderSettings::gradient_threshold,
                                "gradient magnitude of full shading",
                                "the gradient magnitude, value units per world unit, at which shading is fully "
                                "applied; below it the colour fades to the unshaded one; default 0.01 x the value "
                                "range / the finest spacing"));
  keys.push_back(boolean("shadows", "modes", &RenderSettings::shadows, "true | false: shadow rays",
                         "`true` or `false` (default): volumetric shadow rays in composite mode, binary ones at "
                         "isosurfaces"));
  keys.push_back(derived_number("shadow_step", "modes", &RenderSettings::shadow_step, "the shadow rays' step",
                                "the shadow rays' step in world units; default `step`"));
  {
    RenderKey k = make_key("ambient_occlusion", "modes", Kind::occlusion,
                       "RADIUS,DIRECTIONS: local ambient occlusion, or none",
                       "`{\"radius\": R, \"directions\": N}` or null (default): local ambient occlusion, the "
                       "paper's occlusion coefficient f of the ambient term as the mean transmittance over N fixed "
                       "directions (1 to 256) of the neighbourhood of radius R world units (a hemisphere at "
                       "isosurfaces; docs/model.md section 7); on the CLI `R,N` or `none`");
    k.read = [](RenderSettings& s, const json& v, const Where& at) {
      if (!settings_object(v, at, {"radius", "directions"},
                           {{"radius", " (world units, > 0)"}, {"directions", " (an integer in [1, 256])"}})) {
        s.ambient_occlusion.reset();
        return;
      }
      AmbientOcclusion ao;
      ao.radius = json_read::as_number(v["radius"], at / "radius");
      ao.directions = int(json_read::as_integer(v["directions"], at / "directions", 1, kMaxOcclusionDirections));
      s.ambient_occlusion = ao;
    };
    k.show = [](const RenderSettings& s) {
      if (!s.ambient_occlusion) return std::string("null");
      return "{\"radius\": " + num(s.ambient_occlusion->radius) +
             ", \"directions\": " + std::to_string(s.ambient_occlusion->directions) + "}";
    };
    k.value = [](const RenderSettings& s) {
      return s.ambient_occlusion ? json{{"radius", s.ambient_occlusion->radius}, {"directions", s.ambient_occlusion->directions}}
                                 : json();
    };
    keys.push_back(k);
  }
}

std::vector<RenderKey> make_keys() {
  std::vector<RenderKey> keys;
  add_sampling_keys(keys);
  keys.push_back(level_key());
  keys.push_back(clip_planes_key());
  keys.push_back(crop_key());
  add_accuracy_keys(keys);
  add_mode_keys(keys);
  return keys;
}

}  // namespace

std::string RenderKey::flag() const {
  if (!flag_name.empty()) return flag_name;
  std::string f = "--" + key;
  for (char& c : f)
    if (c == '_') c = '-';
  return f;
}

const std::vector<RenderKey>& render_keys() {
  static const std::vector<RenderKey> keys = make_keys();
  return keys;
}

std::vector<std::string> render_key_names() {
  std::vector<std::string> out;
  for (const RenderKey& k : render_keys()) out.push_back(k.key);
  return out;
}

json flag_value(const RenderKey& key, const std::string& text) {
  auto fail = [&](const std::string& expected) -> json {
    throw InputError(key.flag() + ": expected " + expected + ", got '" + text + "'");
  };
  auto number = [&](const std::string& t, double* out) {
    errno = 0;
    char* end = nullptr;
    *out = std::strtod(t.c_str(), &end);
    return !t.empty() && end == t.c_str() + t.size() && errno == 0;
  };
  switch (key.kind) {
    case Kind::number: {
      double v = 0;
      // (a number flag is finite: NaN and infinities have no JSON spelling, so no scene file gives them either)
      return number(text, &v) && std::isfinite(v) ? json(v) : fail("a finite number");
    }
    case Kind::integer: {
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || end != text.c_str() + text.size() || errno != 0)
        return fail("an integer in [" + std::to_string(key.lo) + ", " + std::to_string(key.hi) + "]");
      return json(v);
    }
    case Kind::boolean:
      if (text == "true" || text == "1" || text == "yes" || text == "on") return json(true);
      if (text == "false" || text == "0" || text == "no" || text == "off") return json(false);
      return fail("true or false");
    case Kind::choice:
      return json(text);
    case Kind::colour: {
      if (text == "none") return json(nullptr);
      std::vector<double> c;
      std::stringstream in(text);
      std::string part;
      while (std::getline(in, part, ',')) {
        double v = 0;
        if (!number(part, &v)) return fail("r,g,b (or one number, or none)");
        c.push_back(v);
      }
      if (c.size() == 1) return json(c[0]);
      if (c.size() != 3) return fail("r,g,b (or one number, or none)");
      return json(c);
    }
    case Kind::json: {
      const json v = json::parse(text, nullptr, false);
      if (v.is_discarded()) return fail("JSON text");
      return v;
    }
    case Kind::level: {
      if (text == "auto") return json("auto");
      double pixels = 0;
      if (text.rfind("auto:", 0) == 0 && number(text.substr(5), &pixels) && std::isfinite(pixels))
        return json{{"auto", pixels}};
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || end != text.c_str() + text.size() || errno != 0)
        return fail("a level (an integer >= 0), auto or auto:PIXELS");
      return json(v);
    }
    case Kind::occlusion: {
      if (text == "none") return json(nullptr);
      const std::size_t comma = text.find(',');
      double radius = 0, directions = 0;
      if (comma == std::string::npos || !number(text.substr(0, comma), &radius) ||
          !number(text.substr(comma + 1), &directions) || directions != std::floor(directions))
        return fail("RADIUS,DIRECTIONS (a number and an integer) or none");
      return json{{"radius", radius}, {"directions", std::int64_t(directions)}};
    }
  }
  VOLCAST_UNREACHABLE("a RenderKey kind outside the enumeration");
}

std::string render_keys_markdown() {
  static const std::pair<const char*, const char*> groups[] = {
      {"sampling", "Sampling and output:"},
      {"accuracy", "Accuracy knobs (docs/model.md sections 4, 5, 6 and 10; measured in docs/accuracy.md):"},
      {"modes", "Modes and lighting (docs/model.md sections 7 to 10):"}};
  std::string out;
  for (const auto& [group, title] : groups) {
    out += std::string(out.empty() ? "" : "\n") + title + "\n\n";
    for (const RenderKey& k : render_keys())
      if (k.group == group) out += "- `" + k.key + "` (`" + k.flag() + "`): " + k.doc + ".\n";
  }
  return out;
}

}  // namespace volcast
