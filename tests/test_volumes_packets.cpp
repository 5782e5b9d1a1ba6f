// Several volumes in packets of 8 or 16 rays (kernels/drivers/volumes_packets.cl, docs/model.md
// section 14): with every option the compatibility table lets several volumes take, the packet
// driver (forced) at either width takes the one-ray driver's samples, the same count, and gives
// its image to float rounding (the one-ray image the pairwise and several-volume suites hold to
// the oracle), on every CPU device under test, and the two widths give one image; and the
// renderer picks the packets by itself for a composite frame on a CPU device, lit or not, not
// with shadow rays or for a projection.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "support/devices.h"
#include "support/pipeline_options.h"
#include "volcast/compatibility.h"
#include "volcast/renderer.h"

using namespace volcast;

TEST_SUITE("volumes packets") {

namespace {

// The largest difference of any channel of any pixel
double max_difference(const Image& a, const Image& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.rgba().size(); ++i) worst = std::max(worst, std::abs(double(a.rgba()[i]) - double(b.rgba()[i])));
  return worst;
}

std::shared_ptr<Renderer> driver(const DeviceInfo& d, int packets, int lanes = 0) {
  OpenClOptions o;
  o.device = std::to_string(d.index);
  o.packets = packets;
  o.packet_lanes = lanes;
  o.specialise = false;  // (one generic program a driver)
  return make_opencl_renderer(o);
}

bool ran_packets(const RenderResult& r) { return r.stats.build_options.find("-DVC_PACKETS=1") != std::string::npos; }

}  // namespace

TEST_CASE("with every option several volumes take, the packets of 8 and of 16 take the one-ray driver's samples and its image") {
  std::vector<DeviceInfo> cpus;
  for (const DeviceInfo& d : test::devices_under_test())
    if (d.type == "cpu") cpus.push_back(d);
  if (cpus.empty()) {
    test::missing("an OpenCL CPU device");
    return;
  }
  std::vector<std::string> names{""};
  for (const test::PipelineOption& o : test::pipeline_options())
    if (o.name != "several volumes" && !excluded("several volumes", o.name) &&
        (o.requires.empty() || !excluded("several volumes", o.requires)))
      names.push_back(o.name);
  CHECK(names.size() > 15);
  for (const DeviceInfo& d : cpus) {
    const std::shared_ptr<Renderer> packets = driver(d, 1, 8), sixteen = driver(d, 1, 16), one_ray = driver(d, 0);
    for (const std::string& name : names) {
      Scene s = test::pipeline_scene();
      s.camera.width = 37, s.camera.height = 23;  // (rows that end in a part of a packet of 8 and of 16)
      test::pipeline_option("several volumes").apply(s);
      if (!name.empty()) {
        const test::PipelineOption& o = test::pipeline_option(name);
        if (!o.requires.empty()) test::pipeline_option(o.requires).apply(s);
        o.apply(s);
      }
      s.render.early_termination = name == "jittered" ? 0.95 : 1;  // (early termination too, once)
      INFO("several volumes with ", name.empty() ? "the defaults" : name, " on ", d.label());
      const RenderResult a = packets->render(s), b = one_ray->render(s);
      CHECK(ran_packets(a) == (s.render.mode == RenderMode::composite &&
                               s.render.accumulation == Accumulation::product && s.render.sampler != Sampler::image));
      CHECK_FALSE(ran_packets(b));
      CHECK(a.stats.samples == b.stats.samples);
      const double diff = max_difference(a.image, b.image);
      INFO("max difference ", diff);
      CHECK(diff <= 1e-6);
      // 16 lanes: the same rays, samples and image as 8 (and the 8-lane program where 8 run)
      const RenderResult c = sixteen->render(s);
      CHECK(ran_packets(c) == ran_packets(a));
      if (ran_packets(a)) {
        CHECK(a.stats.build_options.find("-DVC_LANES=8") != std::string::npos);
        CHECK(c.stats.build_options.find("-DVC_LANES=16") != std::string::npos);
      }
      CHECK(c.stats.samples == b.stats.samples);
      const double wide = max_difference(c.image, a.image);
      INFO("16 lanes against 8: max difference ", wide);
      CHECK(wide <= 1e-6);
    }
  }
}

TEST_CASE("a composite frame of several volumes on a CPU device runs in packets of its width by default, lit or not; with shadow rays or as a projection not") {
  std::vector<DeviceInfo> cpus;
  for (const DeviceInfo& d : test::devices_under_test())
    if (d.type == "cpu") cpus.push_back(d);
  if (cpus.empty()) {
    test::missing("an OpenCL CPU device");
    return;
  }
  Scene s = test::pipeline_scene();
  test::pipeline_option("several volumes").apply(s);
  const std::shared_ptr<Renderer> r = driver(cpus.front(), -1);
  const RenderResult first = r->render(s);
  CHECK(ran_packets(first));
  // ... of the device's width (docs/model.md section 6: 16 where its native or preferred float
  // vector width is 16 or more, else 8)
  const DeviceInfo& d = cpus.front();
  const int wide = std::max(d.native_float_width, d.preferred_float_width) >= 16 ? 16 : 8;
  CHECK(first.stats.build_options.find("-DVC_LANES=" + std::to_string(wide)) != std::string::npos);
  test::add_light(s);
  CHECK(ran_packets(r->render(s)));
  s.render.shadows = true;
  CHECK_FALSE(ran_packets(r->render(s)));
  s.render.shadows = false;
  s.lights.clear();
  s.render.mode = RenderMode::mip;
  CHECK_FALSE(ran_packets(r->render(s)));
}

}  // TEST_SUITE
