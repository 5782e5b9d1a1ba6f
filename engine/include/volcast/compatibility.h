// Every combination of features volcast does not render, stated once (docs/compatibility.md;
// the table is engine/src/compatibility.cpp), as the settings table states every setting: the ray pipeline's stage options (docs/model.md,
// "the ray pipeline"), each found in a scene by one predicate, and the rows that exclude
// option A with options B, each with its reason and whether it is a true exclusion (the model
// has no meaning for the pair) or not built yet. Scene validation (Scene::validate), the
// bricked and data-parallel frames, the viewer (through Python's Scene.refusal), `volcast
// compatibility` and docs/compatibility.md's matrix all read it, and the pairwise test
// (tests/test_pairwise.cpp) renders every pair of options it allows. Supporting a pair is
// deleting its name from a row, with the renderers that now serve it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "volcast/scene.h"

namespace volcast {

// Where a frame renders: the whole volume in one march, bricks of it in depth order on one
// device (a volume larger than the device), or one rank's brick of a data-parallel frame
enum class RenderPath { frame, bricks, rank };

struct StageOption {
  std::string stage;  // intervals, sources, sample, classify, shade, output, path
  std::string name;   // "clip planes", "mip", ...: unique
  std::string key;    // the scene key an error about it names
  std::function<bool(const Scene&, RenderPath)> in;  // whether the scene (on that path) uses it
  std::function<std::string(const Scene&)> at = nullptr;  // where the scene sets it, when not `key`
};

struct Exclusion {
  std::string option;                // A
  std::vector<std::string> with;     // B: each refused together with A
  bool true_exclusion = false;       // the model has no meaning for the pair; else not built yet
  std::string reason;                // why, and what to use instead
};

// Every stage option, in the docs' order; the first of each stage is the default
const std::vector<StageOption>& stage_options();
const StageOption& stage_option(const std::string& name);

// Every row; at most one row names a given pair
const std::vector<Exclusion>& exclusions();

// Whether the table refuses the pair (either order)
bool excluded(const std::string& a, const std::string& b);

// The first row the scene meets on `path`: "<key>: <B> with <A> is not <supported|built>: reason
// (docs/compatibility.md)"; empty when none
std::string refusal(const Scene& scene, RenderPath path = RenderPath::frame);

// The row's message for the pair, naming `key`: for refusals made where the scene cannot hold
// the pair (a scene file's several volumes, one of which is a time series)
std::string refusal_of(const std::string& a, const std::string& b, const std::string& key);

// InputError with refusal(scene, path) when it is not empty
void check_combinations(const Scene& scene, RenderPath path = RenderPath::frame);

// docs/compatibility.md's table and matrix (between its "compatibility" markers)
std::string compatibility_markdown();

}  // namespace volcast
