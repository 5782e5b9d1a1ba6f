// A transfer-function edit (docs/model.md section 17, what a renderer derives): one OpenCL
// renderer that renders a scene and then the scene with another transfer function renders
// exactly what a fresh renderer renders for the edited scene, bit for bit, on every device and
// both kernel drivers: control points (moved, opacities, presets; exact and tabulated, shaded
// and unshaded), a label map, functions by label and several volumes. The edit derives only
// what depends on the transfer function: neither the gradients nor the block ranges are made
// again, and nothing of the volume is sent again (upload_bytes 0).
#include <doctest/doctest.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gradient_volume.h"
#include "opencl/skipping.h"
#include "support/devices.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/transfer_function.h"

using namespace volcast;

TEST_SUITE("edits") {

#ifdef VOLCAST_WITH_OPENCL
namespace {

// A Gaussian blob of 33^3 float32 voxels (values 0 to 1) under control points that leave the
// outer shell clear, so an edit that moves the clear ramp changes the transparent blocks
const char* kBlob = R"("volume": {"generator": "gaussian", "dims": [33, 33, 33], "dtype": "float32"})";
const char* kPoints = R"({"points": [[0, 0, 0, 0, 0], [0.2, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]]})";
const char* kLight = R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}])";
const char* kCamera = R"("camera": {"width": 40, "height": 36})";

Scene blob(const std::string& lights, const std::string& render) {
  return parse_scene("{" + std::string(kBlob) + R"(, "transfer": )" + kPoints + ", " + lights + ", " + kCamera +
                         R"(, "render": {"step": 0.7)" + render + "}}",
                     "edits", "");
}

// The clear ramp moved up (more blocks transparent) and the opacity doubled
TransferFunction moved_points() {
  return TransferFunction::from_points({{0, {0, 0, 0, 0}}, {0.45, {0, 0, 0, 0}}, {0.7, {0.2, 0.6, 1, 0.5}},
                                        {1, {1, 1, 1, 0.9}}});
}
// Every opacity halved: the transparent blocks stay, the table changes
TransferFunction halved(const TransferFunction& t) {
  std::vector<ControlPoint> points = t.points();
  for (ControlPoint& p : points) p.rgba.a /= 2;
  return TransferFunction::from_points(std::move(points), t.opacity_unit_distance());
}

struct Case {
  std::string what;
  Scene scene;
  std::vector<std::pair<std::string, std::function<void(Scene&)>>> edits;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  const auto point_edits = [] {
    return std::vector<std::pair<std::string, std::function<void(Scene&)>>>{
        {"control points moved", [](Scene& s) { s.transfer = moved_points(); }},
        {"opacity halved", [](Scene& s) { s.transfer = halved(s.transfer); }},
        {"the opacity unit doubled", [](Scene& s) {
           s.transfer = TransferFunction::from_points(s.transfer.points(), 2 * s.transfer.opacity_unit_distance());
         }},
        {"a preset (mri-brain over the values)", [](Scene& s) {
           s.transfer = preset_transfer(find_preset("mri-brain"), 0.5, 1.0, s.transfer.opacity_unit_distance());
         }},
        {"another preset (viridis over the upper half)", [](Scene& s) {
           s.transfer = preset_transfer(find_preset("viridis"), 0.75, 0.5, s.transfer.opacity_unit_distance());
         }}};
  };
  out.push_back({"points, exact, unshaded", blob(R"("lights": [])", R"(, "transfer_table": 0)"), point_edits()});
  out.push_back({"points, table, unshaded", blob(R"("lights": [])", ""), point_edits()});
  out.push_back({"points, table, shaded (precomputed gradients)", blob(kLight, ""), point_edits()});
  out.push_back({"points, exact, shaded", blob(kLight, R"(, "transfer_table": 0)"), point_edits()});
  // A label map over the paper's labels: a label's colour and opacity changed, one made clear
  Scene labels = parse_scene(R"({"volume": {"generator": "paper", "dims": [41, 41, 41]},
      "transfer": {"labels": {"1": [1, 1, 1, 0.05], "2": [1, 0, 0, 0.2], "3": [1, 1, 0, 0.6]}},
      "lights": [], "camera": {"width": 40, "height": 36}, "render": {"step": 0.7}})", "edits", "");
  out.push_back({"a label map", labels, {
      {"a label's colour and opacity", [](Scene& s) {
         s.transfer = TransferFunction::from_labels({{1, {1, 1, 1, 0.05}}, {2, {0, 1, 0, 0.5}}, {3, {1, 1, 0, 0.6}}});
       }},
      {"a label made clear", [](Scene& s) {
         s.transfer = TransferFunction::from_labels({{1, {1, 1, 1, 0}}, {2, {1, 0, 0, 0.2}}, {3, {1, 1, 0, 0.6}}});
       }}}});
  // Functions by label over the blob: one label's points moved (the labels listed stay)
  Scene by_label = parse_scene("{" + std::string(kBlob) + R"(,
      "label_volume": {"generator": "paper", "dims": [33, 33, 33]},
      "transfer": {"by_label": {"0": )" + kPoints + R"(, "2": {"points": [[0, 0, 0, 1, 0], [0.3, 0, 0, 1, 0.4]]}}},
      )" + kLight + ", " + kCamera + R"(, "render": {"step": 0.7}})", "edits", "");
  out.push_back({"by label", by_label, {
      {"label 2's points moved", [](Scene& s) {
         auto l = std::make_shared<LabelTransfer>(*s.by_label);
         l->functions[2] = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {0.6, {0, 1, 0, 0}}, {1, {0, 1, 0, 0.8}}});
         s.by_label = l;
       }},
      {"label 0's opacity halved (the scene's transfer)", [](Scene& s) { s.transfer = halved(s.transfer); }}}});
  // Two volumes: the second's function and the first's edited
  Scene two = parse_scene(R"({"volumes": [
      {"volume": {"generator": "gaussian", "dims": [33, 33, 33], "dtype": "float32"}, "transfer": )" +
                              std::string(kPoints) + R"(},
      {"volume": {"generator": "gaussian", "dims": [33, 33, 33], "dtype": "float32", "origin": [10, 0, 0]},
       "transfer": {"points": [[0, 0, 0, 0, 0], [0.3, 0, 0, 0, 0], [1, 0.2, 0.4, 1, 0.5]]}}],
      "lights": [], "camera": {"width": 40, "height": 36}, "render": {"step": 0.7}})", "edits", "");
  out.push_back({"several volumes", two, {
      {"the second volume's points moved", [](Scene& s) { s.more_volumes[0].transfer = moved_points(); }},
      {"the first volume's opacity halved", [](Scene& s) { s.transfer = halved(s.transfer); }}}});
  return out;
}

}  // namespace

TEST_CASE("an edit renders what a fresh renderer renders for the edited scene, and derives nothing of the volume again") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (const int packets : {-1, 0}) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = packets;
      for (const Case& c : cases()) {
        const std::shared_ptr<Renderer> kept = make_opencl_renderer(o);
        Scene scene = c.scene;
        const Image first = kept->render(scene).image;
        for (const auto& edit : c.edits) {
          INFO(d.label(), packets == 0 ? " [one ray]: " : ": ", c.what, ", ", edit.first);
          Scene edited = scene;
          edit.second(edited);
          const std::uint64_t ranges = ocl::block_ranges_made(), gradients = gradient_volumes_made();
          const RenderResult after = kept->render(edited);
          CHECK(ocl::block_ranges_made() == ranges);
          CHECK(gradient_volumes_made() == gradients);
          CHECK(after.stats.upload_bytes == 0);
          const RenderResult fresh = make_opencl_renderer(o)->render(edited);
          CHECK(after.image.rgba() == fresh.image.rgba());
          CHECK(after.image.depth() == fresh.image.depth());
          CHECK(after.stats.samples == fresh.stats.samples);
          // ... and back: the first image again
          const RenderResult back = kept->render(scene);
          CHECK(back.image.rgba() == first.rgba());
          CHECK(back.stats.upload_bytes == 0);
        }
      }
    }
  }
}

TEST_CASE("an edit by label renders the new functions even where the old ones are freed first") {
  // The viewer's and Python's set_label_transfer replace the scene's functions by label, and the
  // old ones go: new ones may then be made at their address (they were, in half the rounds, before
  // the plan held the functions it was made from, and the exact functions' plan was reused stale)
  for (const DeviceInfo& d : test::devices_under_test()) {
    for (const int table : {4096, 0}) {  // (tabulated, and exact: the plan then reads no table)
      OpenClOptions o;
      o.device = std::to_string(d.index);
      Scene scene;
      for (const Case& c : cases())
        if (c.what == "by label") scene = c.scene;
      REQUIRE(bool(scene.by_label));
      scene.render.transfer_table = table;
      const std::shared_ptr<Renderer> kept = make_opencl_renderer(o);
      kept->render(scene);
      for (int round = 0; round < 4; ++round) {
        INFO(d.label(), ", table ", table, ", round ", round);
        LabelTransfer copy = *scene.by_label;
        const double at = round % 2 ? 0.3 : 0.6;  // (label 2 clear below `at`, in turn)
        copy.functions[2] = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {at, {0, 1, 0, 0}}, {1, {0, 1, 0, 0.8}}});
        scene.by_label.reset();  // (the old functions freed before the new are made)
        scene.by_label = std::make_shared<const LabelTransfer>(std::move(copy));
        const RenderResult after = kept->render(scene);
        const RenderResult fresh = make_opencl_renderer(o)->render(scene);
        CHECK(after.image.rgba() == fresh.image.rgba());
        CHECK(after.stats.samples == fresh.stats.samples);
      }
    }
  }
}

TEST_CASE("the edits change the image (the cases above compare different frames)") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    for (const Case& c : cases())
      for (const auto& edit : c.edits) {
        INFO(d.label(), ": ", c.what, ", ", edit.first);
        Scene edited = c.scene;
        edit.second(edited);
        const std::shared_ptr<Renderer> r = make_opencl_renderer(o);
        CHECK(r->render(edited).image.rgba() != r->render(c.scene).image.rgba());
      }
  }
}
#endif

}  // TEST_SUITE
