// The pairwise test of features (issue 32 item 5): a covering set of small scenes, generated
// from the compatibility table (engine/src/compatibility.h), in which every pair of options
// the table allows appears at least once, each rendered on the double oracle and on every
// OpenCL CPU device under test with both kernel drivers (packets and one ray per work-item),
// held to the limits `volcast check` gives a case of its kind. An option added to the table
// and to tests/support/pipeline_options.h is tested against every other from then on.
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "check/cases.h"
#include "check/tolerances.h"
#include "volcast/compatibility.h"
#include "support/devices.h"
#include "support/pipeline_options.h"
#include "support/within_check.h"
#include "volcast/check.h"
#include "volcast/renderer.h"

using namespace volcast;

namespace {

// The groups of alternatives: a scene takes one value of each; "" is the group's absence
const std::vector<std::vector<std::string>>& groups() {
  static const std::vector<std::vector<std::string>> g = {
      {"", "several volumes"},
      {"", "time series"},
      {"control points", "label map", "2D boxes", "by label"},
      {"", "clip planes"},
      {"", "crop box", "cut-away"},
      {"", "host depth"},
      {"trilinear", "nearest", "catmull-rom", "bspline"},
      {"", "left", "jittered"},
      {"", "half storage"},
      {"", "image sampler"},
      {"", "pre", "pre-weighted", "preintegrated"},
      {"", "shaded"},
      {"", "precomputed gradients"},
      {"", "shadow rays"},
      {"", "ambient occlusion"},
      {"", "optical depth"},
      {"composite", "mip", "minip", "average", "isosurface"},
  };
  return g;
}

using Value = std::pair<int, std::string>;  // group, option ("" for none)
using Assignment = std::map<int, std::string>;

int group_of(const std::string& option) {
  for (std::size_t g = 0; g < groups().size(); ++g)
    for (const std::string& v : groups()[g])
      if (v == option) return int(g);
  throw std::logic_error("no group holds '" + option + "'");
}

std::string required(const std::string& option) {
  if (option.empty() || option == "control points" || option == "trilinear" || option == "composite") return "";
  return test::pipeline_option(option).requires;
}

// Whether the assignment, with what its options require, holds no pair the table refuses
bool consistent(const Assignment& a) {
  Assignment full = a;
  for (const auto& [g, v] : a)
    if (const std::string r = required(v); !r.empty()) {
      const auto it = full.find(group_of(r));
      if (it != full.end() && it->second != r) return false;
      full[group_of(r)] = r;
    }
  for (auto i = full.begin(); i != full.end(); ++i)
    for (auto j = std::next(i); j != full.end(); ++j)
      if (!i->second.empty() && !j->second.empty() && excluded(i->second, j->second)) return false;
  return true;
}

using Pair = std::pair<Value, Value>;

std::set<Pair> allowed_pairs() {
  std::set<Pair> pairs;
  for (int g = 0; g < int(groups().size()); ++g)
    for (int h = g + 1; h < int(groups().size()); ++h)
      for (const std::string& a : groups()[std::size_t(g)])
        for (const std::string& b : groups()[std::size_t(h)])
          if (consistent({{g, a}, {h, b}})) pairs.insert({{g, a}, {h, b}});
  return pairs;
}

std::vector<Pair> pairs_of(const Assignment& a) {
  std::vector<Pair> out;
  for (auto i = a.begin(); i != a.end(); ++i)
    for (auto j = std::next(i); j != a.end(); ++j) out.push_back({{i->first, i->second}, {j->first, j->second}});
  return out;
}

// The greedy covering (AETG-like, deterministic): each scene starts from the first pair not
// yet covered and takes, group by group, the consistent value that covers most new pairs
std::vector<Assignment> covering_set() {
  std::set<Pair> uncovered = allowed_pairs();
  std::vector<Assignment> scenes;
  while (!uncovered.empty()) {
    const Pair first = *uncovered.begin();
    Assignment a{{first.first.first, first.first.second}, {first.second.first, first.second.second}};
    for (int g = 0; g < int(groups().size()); ++g) {
      if (a.count(g)) continue;
      std::string best;
      int best_score = -1;
      for (const std::string& v : groups()[std::size_t(g)]) {
        Assignment trial = a;
        trial[g] = v;
        if (!consistent(trial)) continue;
        int score = 0;
        for (const auto& [h, w] : a) score += int(uncovered.count(h < g ? Pair{{h, w}, {g, v}} : Pair{{g, v}, {h, w}}));
        if (score > best_score) best = v, best_score = score;
      }
      REQUIRE_MESSAGE(best_score >= 0, "no value of group ", g, " is consistent with the scene");
      a[g] = best;
    }
    for (const auto& [g, v] : Assignment(a))
      if (const std::string r = required(v); !r.empty()) a[group_of(r)] = r;
    for (const Pair& p : pairs_of(a)) uncovered.erase(p);
    scenes.push_back(a);
  }
  return scenes;
}

std::string describe(const Assignment& a) {
  std::string s;
  for (const auto& [g, v] : a)
    if (!v.empty()) s += (s.empty() ? "" : ", ") + v;
  return s.empty() ? "defaults" : s;
}

Scene scene_of(const Assignment& a) {
  Scene s = test::pipeline_scene();
  for (const test::PipelineOption& o : test::pipeline_options())
    if (a.at(group_of(o.name)) == o.name) o.apply(s);
  return s;
}

// How the scene samples, for its limits: the outliers float rounding may make
check::Kind kind_of(const Assignment& a) {
  auto has = [&](const std::string& o) { return a.at(group_of(o)) == o; };
  if (has("isosurface")) return check::Kind::surface;
  if (has("nearest") || has("label map") || has("2D boxes") || has("by label")) return check::Kind::discrete;
  if (has("image sampler")) return check::Kind::image;
  return check::Kind::smooth;
}

// The largest error the portability suite measured on a case of each kind: the loosest limit
// `volcast check` gives such a case
check::Measured loosest(check::Kind kind) {
  check::Measured m{0, 0};
  for (const check::Case& c : check::portability_cases())
    if (c.kind == kind) m = {std::max(m.max_abs, c.measured.max_abs), std::max(m.rmse, c.measured.rmse)};
  return m;
}

}  // namespace

TEST_SUITE("pairwise") {

TEST_CASE("the covering set holds every pair of options the table allows, and no pair it refuses") {
  const std::vector<Assignment> scenes = covering_set();
  std::set<Pair> covered;
  for (const Assignment& a : scenes) {
    INFO(describe(a));
    const Scene s = scene_of(a);
    CHECK(refusal(s).empty());
    // Each option is in the scene as the table's predicates see it, and no other is
    std::vector<std::pair<int, std::string>> seen;
    for (const StageOption& o : stage_options())
      if (o.stage != "path" && o.name != "box" && o.name != "one volume") {
        INFO(o.name);
        CHECK(o.in(s, RenderPath::frame) == (a.at(group_of(o.name)) == o.name));
      }
    for (const Pair& p : pairs_of(a)) covered.insert(p);
  }
  for (const Pair& p : allowed_pairs()) {
    INFO(p.first.second, " with ", p.second.second);
    CHECK(covered.count(p) == 1);
  }
  MESSAGE(scenes.size(), " scenes cover ", allowed_pairs().size(), " allowed pairs of options");
  CHECK(scenes.size() < 120);
}

TEST_CASE("every scene of the covering set renders on both kernel drivers within check's limits of its kind") {
  const std::vector<DeviceInfo> devices = test::devices_under_test();
  if (devices.empty()) {
    test::missing("an OpenCL device");
    return;
  }
  const std::vector<Assignment> scenes = covering_set();
  const std::shared_ptr<Renderer> oracle = make_scalar_renderer();
  struct Driver {
    std::string name;
    std::shared_ptr<Renderer> renderer;
  };
  std::vector<Driver> drivers;
  for (const DeviceInfo& d : devices)
    for (int packets : {16, 8, 0}) {
      // (a CPU device's packet drivers of 16 and of 8 lanes wherever they cover the scene, lit
      // or not, and its one-ray driver; another device's default driver)
      if (packets != 16 && d.type != "cpu") continue;
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = d.type == "cpu" ? (packets > 0 ? 1 : 0) : -1;
      o.packet_lanes = d.type == "cpu" ? packets : 0;
      o.specialise = false;  // one generic program a driver, not one a scene
      const std::string lanes = packets > 0 ? " [packets of " + std::to_string(packets) + "]" : " [one ray]";
      drivers.push_back({d.label() + (d.type == "cpu" ? lanes : ""), make_opencl_renderer(o)});
    }
  for (const Assignment& a : scenes) {
    const Scene s = scene_of(a);
    const Image expected = oracle->render(s).image;
    const std::size_t pixels = std::size_t(s.camera.width) * std::size_t(s.camera.height);
    const check::Tolerance t = check::limits(kind_of(a), loosest(kind_of(a)), pixels, false);
    for (const Driver& d : drivers) {
      INFO(describe(a), " on ", d.name);
      const Image actual = d.renderer->render(s).image;
      test::check_within(expected, actual, s, t);
    }
  }
}

}  // TEST_SUITE
