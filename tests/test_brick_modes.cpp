// Bricks in the output modes beyond composite, pre-integration and functions by label (docs/
// model.md section 15): the projections' states composed in any order, and on every OpenCL
// device a mip, minip, average, isosurface, pre-integrated or by-label frame rendered brick by
// brick against the same frame rendered whole, bit for bit, on both kernel drivers; bricks
// marched apart and composited (the data-parallel path without MPI); the refusals.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "bricks.h"
#include "data_parallel.h"
#include "support/bricks_apart.h"
#include "support/devices.h"
#include "volcast/renderer.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("brick modes") {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// One pixel's state: value (or the first interval's sum), the second sum, the depth, the count
std::vector<float> state(float first, float second, float depth, std::uint32_t count) {
  std::vector<float> s = {first, second, 0, 1, 0, 0, depth, 0};
  std::memcpy(&s[7], &count, 4);
  return s;
}

std::uint32_t count_of(const std::vector<float>& s) {
  std::uint32_t n;
  std::memcpy(&n, &s[7], 4);
  return n;
}

// front over back in `mode`, one pixel
std::vector<float> over(std::vector<float> front, const std::vector<float>& back, RenderMode mode) {
  composite_states(front.data(), back.data(), 1, mode);
  return front;
}

}  // namespace

TEST_CASE("projection states compose by max, min (ties to the nearer t) and sums, in either order") {
  // mip: 0.7 at t = 5 beats 0.4 at t = 2 from either side -> (0.7, 5)
  const std::vector<float> a = state(0.4f, 0, 2.0f, 3), b = state(0.7f, 0, 5.0f, 4);
  for (const auto& s : {over(a, b, RenderMode::mip), over(b, a, RenderMode::mip)}) {
    CHECK(s[0] == 0.7f);
    CHECK(s[6] == 5.0f);
    CHECK(count_of(s) == 7);
  }
  // minip: 0.4 at t = 2 from either side
  for (const auto& s : {over(a, b, RenderMode::minip), over(b, a, RenderMode::minip)}) {
    CHECK(s[0] == 0.4f);
    CHECK(s[6] == 2.0f);
  }
  // A tie: the first sample holding the extreme, the smaller t, whichever comes first
  const std::vector<float> c = state(0.7f, 0, 3.0f, 1);
  CHECK(over(b, c, RenderMode::mip)[6] == 3.0f);
  CHECK(over(c, b, RenderMode::mip)[6] == 3.0f);
  // A state with no sample (depth infinite) changes nothing, in front or behind
  const std::vector<float> none = state(0, 0, kInf, 0);
  CHECK(over(none, b, RenderMode::mip) == b);
  CHECK(over(b, none, RenderMode::minip) == b);
  CHECK(over(none, none, RenderMode::mip)[6] == kInf);
  // average: the two intervals' sums add -> (1.5 + 0.25, 2 + 0.5), the depth untouched
  const std::vector<float> s = over(state(1.5f, 2.0f, kInf, 2), state(0.25f, 0.5f, kInf, 6), RenderMode::average);
  CHECK(s[0] == 1.75f);
  CHECK(s[1] == 2.5f);
  CHECK(s[6] == kInf);
  CHECK(count_of(s) == 8);
  // Functions by label (model 5(g)): the slot of the label (s2) goes with the extreme; an
  // average's is the one brick's that owns the midpoint, the others holding 0
  std::vector<float> la = a, lb = b, mid = state(1.5f, 2.0f, kInf, 2);
  la[2] = 1, lb[2] = 3, mid[2] = 2;
  CHECK(over(la, lb, RenderMode::mip)[2] == 3);
  CHECK(over(lb, la, RenderMode::mip)[2] == 3);
  CHECK(over(la, lb, RenderMode::minip)[2] == 1);
  CHECK(over(lb, la, RenderMode::minip)[2] == 1);
  CHECK(over(mid, state(0.25f, 0.5f, kInf, 6), RenderMode::average)[2] == 2);
  CHECK(over(state(0.25f, 0.5f, kInf, 6), mid, RenderMode::average)[2] == 2);
}

#ifdef VOLCAST_WITH_OPENCL

namespace {

// Scenes of each projection over a Marschner-Lobb field, with a transfer function that
// shows low values (minip) as well as high ones
struct ModeCase {
  const char* name;
  std::string json;
};

std::vector<ModeCase> mode_cases() {
  const std::string ml = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0.2, 0.4, 1, 0.9], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.8]]})";
  const std::string cam = R"("camera": {"width": 40, "height": 36})";
  std::vector<ModeCase> out;
  for (const char* mode : {"mip", "minip", "average"}) {
    const std::string m = std::string(R"("mode": ")") + mode + "\"";
    out.push_back({mode, "{" + ml + ", " + cam + R"(, "render": {"step": 0.7, )" + m + "}}"});
    out.push_back({mode, "{" + ml + R"(, "camera": {"width": 32, "height": 30, "projection": "orthographic"},
        "render": {"step": 0.6, "interpolation": "catmull-rom", "background": [0.1, 0.2, 0.3], )" + m + "}}"});
    out.push_back({mode, "{" + ml + R"(, "camera": {"width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3],
        "fov_y": 80}, "render": {"step": 0.5, "interpolation": "nearest", )" + m + "}}"});
    // A clip plane and a cut-away crop box: up to two intervals a chord
    out.push_back({mode, "{" + ml + ", " + cam + R"(, "render": {"step": 0.7, "storage": "half",
        "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}],
        "crop": {"min": [5, 5, 5], "max": [22, 30, 19], "invert": true}, )" + m + "}}"});
  }
  // Isosurfaces, the primary ray alone (max_depth 0), lit, a step of at most the spacing
  const std::string light = R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]},
      {"type": "point", "position": [60, 50, 70], "intensity": 2000}])";
  const std::string iso = R"("mode": "isosurface", "iso_value": 0.5, "max_depth": 0)";
  out.push_back({"isosurface", "{" + ml + ", " + light + ", " + cam + R"(, "render": {"step": 0.7, )" + iso + "}}"});
  out.push_back({"isosurface", "{" + ml + ", " + light + R"(, "camera": {"width": 32, "height": 30, "projection": "orthographic"},
      "render": {"step": 1, "interpolation": "catmull-rom", "background": [0.1, 0.2, 0.3], )" + iso + "}}"});
  out.push_back({"isosurface", "{" + ml + ", " + light + R"(, "camera": {"width": 40, "height": 36, "eye": [17, 22, 25],
      "center": [40, 0, 3], "fov_y": 80}, "render": {"step": 0.5, "gradients": "precomputed", )" + iso + "}}"});
  out.push_back({"isosurface", "{" + ml + ", " + light + ", " + cam + R"(, "render": {"step": 0.9, "storage": "half",
      "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}],
      "crop": {"min": [5, 5, 5], "max": [22, 30, 19], "invert": true}, )" + iso + "}}"});
  return out;
}

}  // namespace

TEST_CASE("a mip, minip, average or isosurface frame rendered brick by brick is the whole frame's, bit for bit, on both drivers") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (int packets : {-1, 0}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = packets;
      auto whole_renderer = make_opencl_renderer(o), bricked_renderer = make_opencl_renderer(o);
      for (const ModeCase& c : mode_cases()) {
        INFO(d.label(), packets == 0 ? " [one ray]" : "", ": ", c.json);
        Scene s = parse_scene(c.json, "brick modes", "");
        const RenderResult whole = whole_renderer->render(s);
        REQUIRE(whole.stats.bricks.empty());
        // 2x2x2 bricks of at most 24^3 voxels (float32; half storage takes 2 bytes a voxel,
        // precomputed gradients 8 more)
        s.render.max_device_bytes = 24 * 24 * 24 * ((s.render.storage == Storage::half ? 2 : 4) +
                                                     (s.render.gradients == Gradients::precomputed ? 8 : 0));
        const RenderResult bricked = bricked_renderer->render(s);
        CHECK(bricked.stats.bricks == "2x2x2");
        CHECK(bricked.image.rgba() == whole.image.rgba());
        CHECK(bricked.image.depth() == whole.image.depth());
        // (an isosurface's brick samples its bracket's start again where the brick before took it)
        if (s.render.mode != RenderMode::isosurface) CHECK(bricked.stats.samples == whole.stats.samples);
        // Something was drawn
        CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
      }
    }
  }
}

TEST_CASE("projection bricks marched apart and composited are the whole frame, in the order and reversed") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    o.packets = 0;
    const std::vector<ModeCase> cases = mode_cases();
    for (const ModeCase& c : cases) {
      const Scene s = parse_scene(c.json, "brick modes", "");
      const RenderResult whole = make_opencl_renderer(o)->render(s);
      for (int count : {2, 3, 4}) {
        for (bool reversed : {false, true}) {
          INFO(d.label(), ": ", c.json, ", ", count, " bricks", reversed ? ", reversed" : "");
          const BrickGrid grid = bricks_for_count(s.volume->dims(), count);
          std::vector<int> order = brick_order(grid, s.volume->grid(), s.camera);
          if (reversed) std::reverse(order.begin(), order.end());
          BrickMarcher marcher(o);
          std::vector<float> composited;
          for (int index : order) {
            RenderStats stats;
            std::vector<float> part = marcher.march(s, grid, index, stats);
            if (composited.empty()) {
              composited = std::move(part);
            } else if (reversed) {
              // Back to front: each brick's state goes in front of those before it
              composite_states(part.data(), composited.data(), part.size() / kBrickStateFloats, s.render.mode);
              composited = std::move(part);
            } else {
              composite_states(composited.data(), part.data(), part.size() / kBrickStateFloats, s.render.mode);
            }
          }
          const RenderResult r = marcher.finish(s, composited);
          // mip, minip and the nearest hit: exact in any order; average: the sums in another
          // order, within float rounding
          if (s.render.mode == RenderMode::average) {
            CHECK(diff_images(r.image, whole.image).max_abs <= 1e-6);
          } else {
            CHECK(r.image.rgba() == whole.image.rgba());
          }
          CHECK(r.image.depth() == whole.image.depth());
        }
      }
    }
  }
}

namespace {

// A scene whose step is longer than the spacing: within `max_device_bytes` one device renders
// it in bricks with wider ghosts, the whole frame bit for bit; a data-parallel rank (3 ghost
// voxels) refuses it with `why`
void check_long_step(Scene s, const DeviceInfo& d, std::uint64_t max_device_bytes, const std::string& why) {
  INFO(d.label(), ": step ", s.render.step);
  OpenClOptions o;
  o.device = std::to_string(d.index);
  o.packets = 0;
  const RenderResult whole = make_opencl_renderer(o)->render(s);
  Scene bricked = s;
  bricked.render.max_device_bytes = max_device_bytes;
  const RenderResult b = make_opencl_renderer(o)->render(bricked);
  CHECK_FALSE(b.stats.bricks.empty());
  CHECK(b.image.rgba() == whole.image.rgba());
  CHECK(b.image.depth() == whole.image.depth());
  CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
  RenderStats stats;
  CHECK_THROWS_WITH(BrickMarcher(o).march(s, bricks_for_count(s.volume->dims(), 2), 0, stats), doctest::Contains(why.c_str()));
}

}  // namespace

TEST_CASE("a pre-integrated frame rendered brick by brick is the whole frame's, bit for bit, also with a long step; marched apart, within 1e-5") {
  const std::string ml = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]],
                   "opacity_unit_distance": 3}, )";
  // Shaded (model 5(c)): lit at each segment's midpoint, its gradient's stencil in the ghosts
  const std::string lit = ml + R"("lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]},
      {"type": "point", "position": [60, -20, 50], "intensity": [3000, 2500, 2000]}], )";
  const std::string unlit = ml + R"("lights": [], )";  // (no headlight: as the cases were written)
  struct Case {
    std::string json;
    std::uint64_t bytes_per_voxel;  // on the device: 2x2x2 bricks of 24^3 voxels fit 24^3 times this
  };
  const std::vector<Case> cases = {
      {unlit + R"("camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "classification": "preintegrated",
          "early_termination": 1}})", 4},
      {unlit + R"("camera": {"width": 32, "height": 30, "projection": "orthographic"}, "render": {"step": 1,
          "classification": "preintegrated", "background": [0.1, 0.2, 0.3], "early_termination": 0.95}})", 4},
      {unlit + R"("camera": {"width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3], "fov_y": 80},
          "render": {"step": 0.5, "classification": "preintegrated", "accumulation": "optical-depth", "early_termination": 1,
          "interpolation": "catmull-rom", "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}],
          "crop": {"min": [5, 5, 5], "max": [22, 30, 19], "invert": true}}})", 4},
      {lit + R"("camera": {"width": 40, "height": 36}, "render": {"step": 0.9, "classification": "preintegrated",
          "gradients": "on-the-fly", "early_termination": 1}})", 4},
      {lit + R"("material": {"model": "blinn-phong", "shininess": 20}, "camera": {"width": 32, "height": 30},
          "render": {"step": 2.5, "classification": "preintegrated", "interpolation": "catmull-rom",
          "background": [0.1, 0.2, 0.3], "early_termination": 0.95}})", 6},  // (5 ghosts a side)
      {lit + R"("camera": {"width": 32, "height": 30, "projection": "orthographic"}, "render": {"step": 0.7,
          "classification": "preintegrated", "gradients": "precomputed", "early_termination": 1}})", 12},
  };
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (int packets : {-1, 0}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = packets;
      auto whole_renderer = make_opencl_renderer(o), bricked_renderer = make_opencl_renderer(o);
      for (const Case& c : cases) {
        INFO(d.label(), packets == 0 ? " [one ray]" : "", ": ", c.json);
        Scene s = parse_scene(c.json, "brick modes", "");
        const RenderResult whole = whole_renderer->render(s);
        s.render.max_device_bytes = 24 * 24 * 24 * c.bytes_per_voxel;
        const RenderResult bricked = bricked_renderer->render(s);
        CHECK(bricked.stats.bricks == "2x2x2");
        CHECK(bricked.image.rgba() == whole.image.rgba());
        CHECK(bricked.image.depth() == whole.image.depth());
        CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
        if (packets != 0 || s.render.early_termination < 1) continue;
        // Bricks marched apart (from the start state each) and composited front to back:
        // "over" in another grouping, within float rounding
        s.render.max_device_bytes = 0;
        CHECK(diff_images(test::marched_apart(o, s, 3).image, whole.image).max_abs <= 1e-5);
      }
    }
    // A step of 4.5 voxels with Catmull-Rom (a reach of 2): one device's bricks hold 2 + 5
    // ghost voxels a side, and the frame is the whole one; a rank's brick holds 3, which cover
    // a step of one voxel only
    Scene s = parse_scene(ml + R"("camera": {"width": 32, "height": 30}, "render": {"step": 4.5,
        "classification": "preintegrated", "interpolation": "catmull-rom"}})", "brick modes", "");
    check_long_step(s, d, 30 * 30 * 30 * 4, "render.step: pre-integrated classification in bricks of 3 ghost voxels");
  }
}

TEST_CASE("a frame classified by label rendered brick by brick is the whole frame's, bit for bit; marched apart, within 1e-5") {
  // The Marschner-Lobb field classified by the paper phantom's labels (0 to 3), shaded or not
  // (gradients on the fly: automatic ones would be precomputed whole and on the fly in bricks),
  // composite and each other mode (the label of a projection's extreme, of an average's
  // midpoint, of a surface's hit: model 5(g))
  const std::string base = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "label_volume": {"generator": "paper", "dims": [41, 41, 41]},
      "transfer": {"by_label": {"1": {"points": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 0.2]]},
                                "2": {"points": [[0, 1, 0, 0, 0.1], [1, 1, 0.5, 0, 0.6]]},
                                "3": {"points": [[0, 0, 0, 1, 0.4], [1, 1, 1, 0, 0.9]]}}}, )";
  const std::vector<std::string> cases = {
      base + R"("lights": [], "camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "early_termination": 1}})",
      base + R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 32, "height": 30,
          "projection": "orthographic"}, "render": {"step": 0.6, "background": [0.1, 0.2, 0.3], "early_termination": 0.95,
          "gradients": "on-the-fly"}})",
      base + R"("lights": [], "camera": {"width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3], "fov_y": 80},
          "render": {"step": 0.5, "interpolation": "catmull-rom", "early_termination": 1,
          "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}]}})",
      base + R"("camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "mode": "mip", "early_termination": 1}})",
      base + R"("camera": {"width": 32, "height": 30, "projection": "orthographic"}, "render": {"step": 0.6,
          "mode": "minip", "background": [0.1, 0.2, 0.3], "early_termination": 1}})",
      base + R"("camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "mode": "average", "early_termination": 1,
          "crop": {"min": [5, 5, 5], "max": [22, 30, 19], "invert": true}}})",
      base + R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 40, "height": 36},
          "render": {"step": 0.7, "mode": "isosurface", "iso_value": 0.5, "max_depth": 0, "early_termination": 1,
          "gradients": "on-the-fly"}})",
  };
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (int packets : {-1, 0}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = packets;
      auto whole_renderer = make_opencl_renderer(o), bricked_renderer = make_opencl_renderer(o);
      for (const std::string& json : cases) {
        INFO(d.label(), packets == 0 ? " [one ray]" : "", ": ", json);
        Scene s = parse_scene(json, "brick modes", "");
        REQUIRE(bool(s.by_label));
        const RenderMode mode = s.render.mode;
        const RenderResult whole = whole_renderer->render(s);
        // (a voxel's label slot takes a byte on the device beside its float32 value)
        s.render.max_device_bytes = 24 * 24 * 24 * 5;
        const RenderResult bricked = bricked_renderer->render(s);
        CHECK(bricked.stats.bricks == "2x2x2");
        CHECK(bricked.image.rgba() == whole.image.rgba());
        CHECK(bricked.image.depth() == whole.image.depth());
        CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
        if (packets != 0 || s.render.early_termination < 1) continue;
        // Bricks marched apart and composited front to back: "over" grouped otherwise (mip,
        // minip and the nearest hit exact)
        s.render.max_device_bytes = 0;
        const Image apart = test::marched_apart(o, s, 4).image;
        if (mode == RenderMode::composite || mode == RenderMode::average) CHECK(diff_images(apart, whole.image).max_abs <= 1e-5);
        else CHECK(apart.rgba() == whole.image.rgba());
        // (a composite's depth is the nearest brick's own where its T alone reaches 0.5)
        if (mode != RenderMode::composite) CHECK(apart.depth() == whole.image.depth());
      }
    }
  }
}

TEST_CASE("isosurfaces with Whitted or shadow rays are refused through bricks; a long step takes wider ghosts") {
  const std::string base = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 16, "height": 16},
      "render": {"mode": "isosurface", "iso_value": 0.5, "max_device_bytes": 60000)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"(, "step": 0.5})", "render.max_depth: an isosurface through bricks"},
      {R"(, "step": 0.5, "max_depth": 0, "shadows": true})", "render.shadows: shadow rays with device bricks"},
  };
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    auto r = make_opencl_renderer(o);
    for (const auto& c : cases) {
      const std::string& render = c.first;
      const std::string& why = c.second;
      INFO(render);
      const Scene s = parse_scene(base + render + "}", "brick modes", "");
      try {
        r->render(s);
        FAIL("expected an error");
      } catch (const Error& e) {
        const std::string m = e.what();
        CHECK(m.find(why) != std::string::npos);
        CHECK(m.find("render.max_device_bytes") != std::string::npos);
        CHECK(m.find("docs/model.md section 15") != std::string::npos);
      }
    }
    // max_depth 3 with ks and kt 0 sends no Whitted rays: bricks take it
    Scene s = parse_scene(base + R"(, "step": 0.5}})", "brick modes", "");
    s.material.ks = 0;
    CHECK_FALSE(r->render(s).stats.bricks.empty());
    // A step of 4.5 voxels with Catmull-Rom: one device's bricks take it (7 ghost voxels a
    // side), a rank's not
    Scene far = parse_scene(base + R"(, "step": 4.5, "max_depth": 0, "interpolation": "catmull-rom"}})", "brick modes", "");
    far.camera.width = far.camera.height = 32;
    far.render.max_device_bytes = 0;
    check_long_step(far, d, 30 * 30 * 30 * 4, "render.step: an isosurface in bricks of 3 ghost voxels");
  }
}

#endif

}  // TEST_SUITE
