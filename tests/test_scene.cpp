// Scene files: valid scenes resolve as documented; every input error names file and key.
#include <doctest/doctest.h>

#include "support/scenes.h"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "settings_table.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("scene") {

namespace {

std::string error_of(const std::string& json, const std::string& base_dir = "") { return test::scene_error(json, base_dir); }

// Checks that parsing fails with a message containing every one of `parts`.
void expect_error(const std::string& json, std::initializer_list<const char*> parts, const std::string& base = "") {
  const std::string msg = error_of(json, base);
  INFO("scene: ", json);
  INFO("message: ", msg);
  CHECK(msg.rfind("s.json: ", 0) == 0);
  for (const char* p : parts) CHECK(msg.find(p) != std::string::npos);
}

const char* kSmall = R"("volume": {"generator": "sphere", "dims": [8, 8, 8]})";

std::string with_small(const std::string& rest) { return std::string("{") + kSmall + (rest.empty() ? "" : ", " + rest) + "}"; }

}  // namespace

TEST_CASE("an empty scene is the paper scene with documented defaults") {
  const Scene s = parse_scene("{}", "s.json", "");
  CHECK(s.volume->dims() == Dims{256, 256, 256});
  CHECK(s.volume->type() == DataType::uint8);
  CHECK(s.transfer.kind() == TransferFunction::Kind::labels);
  CHECK(s.camera.width == 512);
  CHECK(s.camera.projection == Projection::perspective);
  CHECK(s.render.step == 1.0);
  CHECK(s.render.early_termination == 0.99);
  CHECK_FALSE(s.render.background);
  CHECK(s.render.interpolation == Interpolation::trilinear);
}

TEST_CASE("a full scene resolves every key") {
  const Scene s = parse_scene(R"({
    "volume": {"generator": "linear", "dims": [4, 5, 6], "dtype": "uint16", "spacing": [0.5, 1, 2],
               "origin": [1, 2, 3], "axis": "z", "v0": 10, "v1": 1000},
    "transfer": {"points": [[0, 0, 0, 0, 0], [1000, 1, 0.5, 0.25, 0.8]], "opacity_unit_distance": 2.5},
    "camera": {"eye": [10, 0, 0], "center": [0, 0, 0], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 7, "width": 33, "height": 21},
    "render": {"step": 0.25, "interpolation": "nearest", "early_termination": 0.5,
               "background": [0.1, 0.2, 0.3], "precision": "float", "threads": 1}
  })", "s.json", "");
  CHECK(s.volume->dims() == Dims{4, 5, 6});
  CHECK(s.volume->type() == DataType::uint16);
  CHECK(s.volume->spacing() == Vec3d(0.5, 1, 2));
  CHECK(s.volume->box_hi() == Vec3d(2.5, 6, 13));
  CHECK(s.volume->value(0, 0, 0) == 10);
  CHECK(s.volume->value(3, 4, 5) == 1000);
  CHECK(s.transfer.points().size() == 2);
  CHECK(s.transfer.opacity_unit_distance() == 2.5);
  CHECK(s.camera.projection == Projection::orthographic);
  CHECK(s.camera.view_height == 7);
  CHECK(s.camera.width == 33);
  CHECK(s.render.step == 0.25);
  CHECK(s.render.interpolation == Interpolation::nearest);
  CHECK(*s.render.background == Vec3d(0.1, 0.2, 0.3));
  CHECK(s.render.precision == Precision::float32);
}

TEST_CASE("the default step is one voxel of the finest spacing; the default camera frames the box") {
  const Scene s = parse_scene(R"({"volume": {"generator": "constant", "dims": [3, 3, 3], "spacing": [0.5, 0.25, 2]}})",
                              "s.json", "");
  CHECK(s.render.step == 0.25);
  CHECK(s.camera.center == 0.5 * (s.volume->box_lo() + s.volume->box_hi()));
  // A non-paper volume without transfer gets a white ramp over its range
  CHECK(s.transfer.kind() == TransferFunction::Kind::points);
}

TEST_CASE("the gaussian generator is exp(-|s|^2 / (2 sigma^2)) on the box's normalised coordinates") {
  // 5^3 voxels over [0, 4]^3: the centre voxel has s = 0 -> 1; the face centre (4, 2, 2)
  // has |s| = 1 -> exp(-1 / (2 0.25^2)); the corner |s|^2 = 3 -> exp(-3 / (2 0.25^2))
  const Scene s = parse_scene(R"({"volume": {"generator": "gaussian", "dims": [5, 5, 5], "sigma": 0.25}})", "s.json", "");
  CHECK(s.volume->type() == DataType::float32);
  CHECK(s.volume->value(2, 2, 2) == doctest::Approx(1.0));
  CHECK(s.volume->value(4, 2, 2) == doctest::Approx(std::exp(-1 / (2 * 0.0625))).epsilon(1e-6));
  CHECK(s.volume->value(0, 0, 0) == doctest::Approx(std::exp(-3 / (2 * 0.0625))).epsilon(1e-5));
  // The default sigma is 0.3
  const Scene d = parse_scene(R"({"volume": {"generator": "gaussian", "dims": [3, 3, 3]}})", "s.json", "");
  CHECK(d.volume->value(2, 1, 1) == doctest::Approx(std::exp(-1 / (2 * 0.09))).epsilon(1e-6));
}

TEST_CASE("raw volume files load with dtype, endian and offset, relative to the scene file") {
  test::TempDir dir;
  // 2x2x1 uint16 big-endian after a 3-byte header: values 1, 2, 258, 65535
  const std::string data = std::string("HDR") + std::string("\x00\x01\x00\x02\x01\x02\xff\xff", 8);
  dir.write("v.raw", data);
  const std::string scene = dir.write("s.json", R"({"volume": {"file": "v.raw", "dims": [2, 2, 1], "dtype": "uint16",
      "endian": "big", "offset": 3}})");
  const Scene s = load_scene(scene);
  CHECK(s.volume->value(0, 0, 0) == 1);
  CHECK(s.volume->value(1, 0, 0) == 2);
  CHECK(s.volume->value(0, 1, 0) == 258);
  CHECK(s.volume->value(1, 1, 0) == 65535);
  // little endian float32
  const float f[2] = {1.5f, -2.25f};
  dir.write("f.raw", std::string(reinterpret_cast<const char*>(f), sizeof f));
  const Scene t = parse_scene(R"({"volume": {"file": "f.raw", "dims": [2, 1, 1], "dtype": "float32"}})", "s.json", dir.path());
  CHECK(t.volume->value(1, 0, 0) == -2.25);
}

TEST_CASE("raw file errors: missing file, wrong size with both numbers, missing keys") {
  test::TempDir dir;
  dir.write("short.raw", std::string(7, '\0'));
  expect_error(R"({"volume": {"file": "nope.raw", "dims": [2, 2, 2], "dtype": "uint8"}})",
               {"volume.file", "nope.raw", "cannot open"}, dir.path());
  expect_error(R"({"volume": {"file": "short.raw", "dims": [2, 2, 2], "dtype": "uint8"}})",
               {"volume.file", "has 7 bytes, expected 8"}, dir.path());
  expect_error(R"({"volume": {"file": "short.raw", "dims": [2, 2, 1], "dtype": "uint16", "offset": 1}})",
               {"has 7 bytes, expected 9", "1 header bytes"}, dir.path());
  expect_error(R"({"volume": {"file": "short.raw", "dims": [7, 1, 1]}})", {"volume.dtype", "required"}, dir.path());
  expect_error(R"({"volume": {"file": "short.raw", "dtype": "uint8"}})", {"volume.dims", "required"}, dir.path());
  expect_error(R"({"volume": {"file": "short.raw", "dims": [7, 1, 1], "dtype": "uint8", "endian": "middle"}})",
               {"volume.endian", "little, big"}, dir.path());
  expect_error(R"({"volume": {"file": ".", "dims": [7, 1, 1], "dtype": "uint8"}})", {"not a regular file"}, dir.path());
}

TEST_CASE("dims of zero, overflowing dims and volumes larger than memory are rejected before allocating") {
  expect_error(R"({"volume": {"generator": "constant", "dims": [0, 4, 4]}})", {"volume.dims[0]", ">= 1"});
  expect_error(R"({"volume": {"generator": "constant", "dims": [-3, 4, 4]}})", {"volume.dims[0]"});
  expect_error(R"({"volume": {"generator": "constant", "dims": [4.5, 4, 4]}})", {"volume.dims[0]", "integer"});
  expect_error(R"({"volume": {"generator": "constant", "dims": [4, 4]}})", {"volume.dims", "3 integers"});
  expect_error(R"({"volume": {"generator": "constant", "dims": [4294967296, 4294967296, 4]}})",
               {"volume.dims", "overflow"});
  // 2^20 cubed voxels x 4 bytes = 4 EiB: no machine has it, and nothing is allocated
  expect_error(R"({"volume": {"generator": "constant", "dims": [1048576, 1048576, 1048576]}})",
               {"volume.dims", "of memory are available"});
}

TEST_CASE("unknown keys are errors that list the valid keys") {
  expect_error(R"({"camra": {}})", {"camra", "unknown key", "volume, transfer, camera, render"});
  expect_error(with_small(R"("camera": {"fov": 30})"), {"camera.fov", "unknown key", "fov_y"});
  expect_error(with_small(R"("render": {"stepsize": 1})"), {"render.stepsize", "step"});
  expect_error(with_small(R"("transfer": {"points": [[0, 1, 1, 1, 1]], "unit": 2})"), {"transfer.unit"});
  expect_error(R"({"volume": {"generator": "constant", "radius": 3}})", {"volume.radius", "unknown key"});
  expect_error(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8], "colour": 3}})", {"volume.colour"});
}

TEST_CASE("wrong types and out-of-range values name the key path") {
  expect_error(with_small(R"("camera": {"fov_y": "wide"})"), {"camera.fov_y", "expected a number", "string"});
  expect_error(with_small(R"("camera": {"fov_y": 180})"), {"camera.fov_y", "(0, 180)"});
  expect_error(with_small(R"("camera": {"eye": [1, 2]})"), {"camera.eye", "3 numbers"});
  expect_error(with_small(R"("camera": {"eye": [1, "x", 2]})"), {"camera.eye[1]", "expected a number"});
  expect_error(with_small(R"("camera": {"eye": [0, 0, 0], "center": [0, 0, 0]})"), {"camera.center", "differ"});
  expect_error(with_small(R"("camera": {"eye": [0, 0, 5], "center": [0, 0, 0], "up": [0, 0, 1]})"),
               {"camera.up", "parallel"});
  expect_error(with_small(R"("camera": {"projection": "fisheye"})"), {"camera.projection", "orthographic, perspective"});
  expect_error(with_small(R"("camera": {"projection": "orthographic", "view_height": 0})"), {"camera.view_height"});
  expect_error(with_small(R"("camera": {"width": 0})"), {"camera.width"});
  expect_error(with_small(R"("camera": {"height": 1.5})"), {"camera.height", "integer"});
  expect_error(with_small(R"("render": {"step": 0})"), {"render.step", "> 0"});
  expect_error(with_small(R"("render": {"step": -1})"), {"render.step"});
  expect_error(with_small(R"("render": {"early_termination": 1.5})"), {"render.early_termination", "(0, 1]"});
  expect_error(with_small(R"("render": {"early_termination": 0})"), {"render.early_termination"});
  expect_error(with_small(R"("render": {"interpolation": "cubic"})"), {"render.interpolation", "nearest, trilinear"});
  expect_error(with_small(R"("render": {"background": [1, 1]})"), {"render.background"});
  expect_error(with_small(R"("render": {"background": [-1, 1, 1]})"), {"render.background", ">= 0"});
  expect_error(with_small(R"("render": {"precision": "quad"})"), {"render.precision", "float, double"});
  expect_error(with_small(R"("render": 3)"), {"render", "expected an object"});
  expect_error(R"({"volume": {"generator": "cloud"}})", {"volume.generator", "paper, constant, sphere"});
  expect_error(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8], "dtype": "int64"}})",
               {"volume.dtype", "uint8, uint16, int16, float32"});
  expect_error(R"({"volume": {"generator": "sphere", "radius": -1, "dims": [8, 8, 8]}})", {"volume.radius", "> 0"});
  expect_error(R"({"volume": {"generator": "gaussian", "sigma": 0, "dims": [8, 8, 8]}})", {"volume.sigma", "> 0"});
  expect_error(R"({"volume": {"generator": "gaussian", "sigma": -0.5, "dims": [8, 8, 8]}})", {"volume.sigma", "> 0"});
  expect_error(R"({"volume": {"generator": "gaussian", "sigma": "wide", "dims": [8, 8, 8]}})",
               {"volume.sigma", "expected a number", "string"});
  expect_error(R"({"volume": {"generator": "gaussian", "radius": 2}})", {"volume.radius", "unknown key", "sigma"});
  expect_error(R"({"volume": {"generator": "linear", "dims": [8, 8, 8], "axis": 3}})", {"volume.axis"});
  expect_error(R"({"volume": {"generator": "linear", "dims": [8, 8, 8], "axis": "w"}})", {"volume.axis", "x, y, z"});
  expect_error(R"({"volume": {"generator": "sphere", "file": "x.raw"}})", {"volume", "exactly one of"});
  expect_error(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8], "spacing": [1, 0, 1]}})",
               {"volume.spacing[1]", "> 0"});
  expect_error(R"([1, 2])", {"top level", "expected an object"});
}

TEST_CASE("transfer function errors name the entry") {
  expect_error(with_small(R"("transfer": {"points": []})"), {"transfer.points", "non-empty"});
  expect_error(with_small(R"("transfer": {"points": [[0, 1, 1, 1]]})"), {"transfer.points[0]", "[value, r, g, b, a]"});
  expect_error(with_small(R"("transfer": {"points": [[0, 1, 1, 1, 2]]})"), {"transfer.points[0]", "opacity"});
  expect_error(with_small(R"("transfer": {"points": [[5, 1, 1, 1, 1], [1, 1, 1, 1, 1]]})"),
               {"transfer.points[1]", "non-decreasing"});
  expect_error(with_small(R"("transfer": {"points": [[0, 1, 1, 1, 1]], "opacity_unit_distance": 0})"),
               {"transfer.opacity_unit_distance", "> 0"});
  expect_error(with_small(R"("transfer": {})"), {"transfer", "exactly one of 'points', 'labels', 'preset' or 'boxes'"});
  expect_error(with_small(R"("transfer": {"labels": {"1": [1, 1, 1, 1]}})"), {"transfer.labels", "integer volume"});
  const std::string u8 = R"({"volume": {"generator": "paper", "dims": [8, 8, 8]}, "transfer": )";
  expect_error(u8 + R"({"labels": {"one": [1, 1, 1, 1]}}})", {"transfer.labels.one", "integers"});
  expect_error(u8 + R"({"labels": {"300": [1, 1, 1, 1]}}})", {"transfer.labels.300", "[0, 255]"});
  expect_error(u8 + R"({"labels": {"2": [1, 1, 1]}}})", {"transfer.labels.2", "4 numbers"});
  expect_error(u8 + R"({"labels": {"2": [1, 1, 1, -0.5]}}})", {"transfer.labels", "opacity"});
}

TEST_CASE("invalid JSON names the byte offset") {
  expect_error("{\"camera\": {\"width\": 64,}}", {"invalid JSON at byte"});
  expect_error("", {"invalid JSON"});
  // A number beyond double's range is an input error naming the file and the number (the
  // scene fuzzer's finding: it escaped as nlohmann's out_of_range)
  expect_error(R"({"render": {"step": 1e400}})", {"invalid JSON", "1e400", "1.8e308"});
  expect_error("1E111311ht\":", {"invalid JSON"});
}

TEST_CASE("load_scene names the missing scene file") {
  try {
    load_scene("/nonexistent/scene.json");
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("/nonexistent/scene.json") != std::string::npos);
  }
}

TEST_CASE("the example scene in README.md parses") {
  const std::string readme = test::read_file(VOLCAST_SOURCE_DIR "/README.md");
  const std::size_t start = readme.find("```json\n");
  REQUIRE(start != std::string::npos);
  const std::size_t end = readme.find("```", start + 8);
  const Scene s = parse_scene(readme.substr(start + 8, end - start - 8), "README.md", "");
  CHECK(s.volume->dims() == Dims{256, 256, 256});
  CHECK(s.transfer.labels().size() == 3);
  CHECK(*s.render.background == Vec3d(0.02, 0.02, 0.03));
}

TEST_CASE("lights, material, ambient and the render modes resolve from the scene file") {
  const Scene s = parse_scene(R"({
    "volume": {"generator": "sphere", "dims": [8, 8, 8]},
    "lights": [{"type": "point", "position": [1, 2, 3], "intensity": 5},
               {"type": "directional", "direction": [0, 0, -1], "intensity": [1, 0.5, 0.25]}],
    "ambient": [0.1, 0.2, 0.3],
    "material": {"model": "blinn-phong", "ka": 0.1, "kd": 0.5, "ks": 0.2, "kt": 0.1, "shininess": 8, "ior": 1.33,
                 "transmitted_highlight": true},
    "render": {"mode": "isosurface", "iso_value": 0.5, "iso_refinements": 4, "max_depth": 2, "shadows": true,
               "shadow_step": 0.5, "shading": true, "gradient_threshold": 0.2}
  })", "s.json", "");
  REQUIRE(s.lights.size() == 2);
  CHECK(s.lights[0].type == Light::Type::point);
  CHECK(s.lights[0].intensity == Vec3d(5, 5, 5));
  CHECK(s.lights[1].intensity == Vec3d(1, 0.5, 0.25));
  CHECK(s.ambient == Vec3d(0.1, 0.2, 0.3));
  CHECK(s.material.model == SpecularModel::blinn_phong);
  CHECK(s.material.transmitted_highlight);
  CHECK(s.material.fresnel_f0() == doctest::Approx(std::pow(0.33 / 2.33, 2)));
  CHECK(s.render.mode == RenderMode::isosurface);
  CHECK(s.render.max_depth == 2);
  CHECK(s.shadow_step() == 0.5);
  CHECK(s.gradient_threshold() == 0.2);
  CHECK(s.shading_enabled());
  // Defaults: shading follows the lights (a headlight where the scene gives none, docs/model.md
  // section 16; "lights": [] none); the shadow step is the step
  const Scene d = parse_scene(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}})", "s.json", "");
  CHECK(d.shading_enabled());
  REQUIRE(d.lights.size() == 1);
  CHECK(d.lights[0].type == Light::Type::directional);
  CHECK_FALSE(parse_scene(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}, "lights": []})", "s.json", "")
                  .shading_enabled());
  CHECK_FALSE(d.material.transmitted_highlight);
  CHECK(d.shadow_step() == d.render.step);
  CHECK(d.render.mode == RenderMode::composite);
}

TEST_CASE("light, material and mode errors name the key path") {
  expect_error(with_small(R"("lights": {})"), {"lights", "array"});
  expect_error(with_small(R"("lights": [{"type": "spot", "position": [0, 0, 0]}])"), {"lights[0].type", "point, directional"});
  expect_error(with_small(R"("lights": [{"type": "point"}])"), {"lights[0].position", "required"});
  expect_error(with_small(R"("lights": [{"type": "directional"}])"), {"lights[0].direction", "required"});
  expect_error(with_small(R"("lights": [{"type": "directional", "direction": [0, 0, 0]}])"), {"lights[0].direction", "zero"});
  expect_error(with_small(R"("lights": [{"position": [0, 0, 0], "direction": [0, 0, 1]}])"), {"lights[0].direction", "point light"});
  expect_error(with_small(R"("lights": [{"position": [0, 0, 0], "intensity": -1}])"), {"lights[0].intensity", ">= 0"});
  expect_error(with_small(R"("lights": [{"position": [0, 0, 0], "colour": 1}])"), {"lights[0].colour", "unknown key"});
  expect_error(with_small(R"("ambient": "bright")"), {"ambient", "expected"});
  expect_error(with_small(R"("material": {"model": "phong"})"), {"material.model", "cook-torrance, blinn-phong"});
  expect_error(with_small(R"("material": {"roughness": 0})"), {"material.roughness"});
  expect_error(with_small(R"("material": {"kd": -0.5})"), {"material.kd"});
  expect_error(with_small(R"("material": {"f0": 1.5})"), {"material.f0"});
  expect_error(with_small(R"("material": {"transmitted_highlight": "yes"})"), {"material.transmitted_highlight"});
  expect_error(with_small(R"("material": {"ior": 1.5, "f0": 0.04})"), {"material", "not both"});
  expect_error(with_small(R"("material": {"gloss": 1})"), {"material.gloss", "unknown key"});
  expect_error(with_small(R"("render": {"mode": "xray"})"), {"render.mode", "composite, isosurface, mip, minip, average"});
  expect_error(with_small(R"("render": {"mode": "isosurface"})"), {"render.iso_value", "required"});
  expect_error(with_small(R"("render": {"max_depth": 9})"), {"render.max_depth", "[0, 8]"});
  expect_error(with_small(R"("render": {"iso_refinements": -1})"), {"render.iso_refinements"});
  expect_error(with_small(R"("render": {"shadows": "yes"})"), {"render.shadows", "true or false"});
  expect_error(with_small(R"("render": {"shadow_step": 0})"), {"render.shadow_step", "> 0"});
  expect_error(with_small(R"("render": {"gradient_threshold": -1})"), {"render.gradient_threshold"});
  // A combination the compatibility table refuses is refused when the scene is complete (its
  // overrides given), not when it is read
  CHECK_THROWS_WITH_AS(
      parse_scene(R"({"volume": {"generator": "paper", "dims": [8, 8, 8]}, "render": {"mode": "isosurface", "iso_value": 1}})",
                  "s.json", "").validate(),
      doctest::Contains("render.mode: isosurface with label map cannot be"), InputError);
}

TEST_CASE("accuracy knobs resolve from the scene file and reject bad values") {
  const Scene s = parse_scene(with_small(R"("render": {"quadrature": "jittered", "seed": 4000000000,
      "accumulation": "optical-depth", "kernel_math": "fast"})"), "s.json", "");
  CHECK(s.render.quadrature == Quadrature::jittered);
  CHECK(s.render.seed == 4000000000u);
  CHECK(s.render.accumulation == Accumulation::optical_depth);
  CHECK(s.render.kernel_math == KernelMath::fast);
  expect_error(with_small(R"("render": {"quadrature": "simpson"})"), {"render.quadrature", "midpoint, left, jittered"});
  expect_error(with_small(R"("render": {"seed": -1})"), {"render.seed", "[0, 4294967295]"});
  expect_error(with_small(R"("render": {"seed": 1.5})"), {"render.seed", "integer"});
  expect_error(with_small(R"("render": {"accumulation": "sum"})"), {"render.accumulation", "product, optical-depth"});
  expect_error(with_small(R"("render": {"kernel_math": "unsafe"})"), {"render.kernel_math", "default, fast, native"});
  const Scene t = parse_scene(with_small(R"("render": {"classification": "preintegrated", "storage": "half",
      "sampler": "image", "interpolation": "bspline"})"), "s.json", "");
  CHECK(t.render.classification == Classification::preintegrated);
  CHECK(t.render.storage == Storage::half);
  CHECK(t.render.sampler == Sampler::image);
  CHECK(t.render.interpolation == Interpolation::bspline);
  expect_error(with_small(R"("render": {"classification": "pre-integrated"})"),
               {"render.classification", "post, preintegrated, pre, pre-weighted"});
  expect_error(with_small(R"("render": {"storage": "float16"})"), {"render.storage", "native, half"});
  expect_error(with_small(R"("render": {"sampler": 3})"), {"render.sampler"});
  expect_error(with_small(R"("render": {"interpolation": "cubic"})"), {"render.interpolation", "bspline"});
  CHECK(parse_scene(with_small(R"("render": {"empty_space_block": 0})"), "s.json", "").render.empty_space_block == 0);
  CHECK(parse_scene(with_small(R"("render": {"empty_space_block": 32})"), "s.json", "").render.empty_space_block == 32);
  expect_error(with_small(R"("render": {"empty_space_block": 12})"), {"render.empty_space_block", "power of two"});
  expect_error(with_small(R"("render": {"empty_space_block": 1})"), {"render.empty_space_block", "power of two"});
  expect_error(with_small(R"("render": {"empty_space_block": 128})"), {"render.empty_space_block"});
  expect_error(with_small(R"("render": {"empty_space_block": "big"})"), {"render.empty_space_block"});
  CHECK(parse_scene(with_small(R"("render": {"max_device_bytes": 123456789})"), "s.json", "").render.max_device_bytes == 123456789);
  expect_error(with_small(R"("render": {"max_device_bytes": -1})"), {"render.max_device_bytes"});
  expect_error(with_small(R"("render": {"max_device_bytes": 1.5})"), {"render.max_device_bytes"});
  expect_error(with_small(R"("render": {"max_device_bytes": "1GB"})"), {"render.max_device_bytes"});
  expect_error(with_small(R"("render": {"max_device_bytes": 1e30})"), {"render.max_device_bytes"});
}

TEST_CASE("knob combinations no renderer serves are refused before rendering, naming the key and the reason") {
  struct Case {
    const char* json;
    const char* key;
    const char* reason;
  };
  const std::string labels = R"("volume": {"generator": "paper", "dims": [8, 8, 8]})";
  const std::string points = R"("volume": {"generator": "sphere", "dims": [8, 8, 8]})";
  const Case cases[] = {
      {R"("render": {"sampler": "image", "interpolation": "nearest"})", "render.interpolation", "device's trilinear filter"},
      {R"("render": {"sampler": "image", "interpolation": "catmull-rom"})", "render.interpolation", "use sampler buffer"},
      {R"("render": {"classification": "preintegrated", "mode": "mip"})", "render.mode", "use composite"},
      {R"("render": {"classification": "preintegrated", "quadrature": "left"})", "render.quadrature", "midpoint"},
  };
  auto scalar = make_scalar_renderer();
  for (const Case& c : cases) {
    INFO(c.json);
    const Scene s = parse_scene("{" + points + ", " + c.json + "}", "s.json", "");
    try {
      scalar->render(s);
      FAIL("expected an error");
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(c.key) != std::string::npos);
      CHECK(std::string(e.what()).find(c.reason) != std::string::npos);
    }
  }
  for (const char* json : {R"("render": {"storage": "half"})", R"("render": {"sampler": "image"})",
                           R"("render": {"classification": "preintegrated"})"}) {
    INFO(json);
    const Scene s = parse_scene("{" + labels + ", " + json + "}", "s.json", "");
    CHECK_THROWS_AS(scalar->render(s), InputError);
  }
}

TEST_CASE("non-finite float voxels are replaced with a warning naming the count and the first byte offset") {
  test::TempDir dir;
  const float inf = std::numeric_limits<float>::infinity();
  const float voxels[6] = {1.5f, std::numeric_limits<float>::quiet_NaN(), -2.5f, inf, -inf, 7.0f};
  dir.write("nan.raw", std::string(reinterpret_cast<const char*>(voxels), sizeof voxels));
  const Scene s = parse_scene(R"({"volume": {"file": "nan.raw", "dims": [6, 1, 1], "dtype": "float32"}})", "s.json",
                              dir.path());
  REQUIRE(s.warnings.size() == 1);
  const std::string& w = s.warnings[0];
  INFO(w);
  CHECK(w.find("s.json: volume.file") == 0);
  CHECK(w.find("3 non-finite values (1 NaN, 1 +Inf, 1 -Inf; the first at byte offset 4)") != std::string::npos);
  // -> NaN and -Inf become the smallest finite value -2.5, +Inf the largest 7
  CHECK(s.volume->value(1, 0, 0) == -2.5);
  CHECK(s.volume->value(3, 0, 0) == 7.0);
  CHECK(s.volume->value(4, 0, 0) == -2.5);
  CHECK(s.volume->value(0, 0, 0) == 1.5);
  CHECK(s.volume->range() == std::pair<double, double>(-2.5, 7.0));
  // A finite file has no warning
  const float fine[2] = {0.0f, 1.0f};
  dir.write("fine.raw", std::string(reinterpret_cast<const char*>(fine), sizeof fine));
  CHECK(parse_scene(R"({"volume": {"file": "fine.raw", "dims": [2, 1, 1], "dtype": "float32"}})", "s.json", dir.path())
            .warnings.empty());
}

TEST_CASE("labels averaged, odd label keys, out-of-range generator values, huge images are errors") {
  const std::string u8 = R"({"volume": {"generator": "paper", "dims": [8, 8, 8]}, )";
  CHECK_THROWS_WITH_AS(parse_scene(u8 + R"("render": {"mode": "average"}})", "s.json", "").validate(),
                       doctest::Contains("render.mode: average with label map cannot be"), InputError);
  for (const char* key : {" 3", "+3", "03", "3 "})
    expect_error(u8 + R"("transfer": {"labels": {")" + key + R"(": [1, 1, 1, 1]}}})", {"transfer.labels", "plainly"});
  expect_error(R"({"volume": {"generator": "constant", "dims": [4, 4, 4], "dtype": "uint8", "value": 300}})",
               {"volume.value", "outside the range of uint8 [0, 255]"});
  expect_error(R"({"volume": {"generator": "linear", "dims": [4, 4, 4], "dtype": "int16", "v1": 40000}})",
               {"volume.v1", "int16"});
  expect_error(with_small(R"("camera": {"width": 65536, "height": 65536})"), {"camera.width", "2^28"});
  // A box of 1e300 spacing still gets a finite default camera (no overflow in its length)
  const Scene big = parse_scene(R"({"volume": {"generator": "constant", "dims": [2, 2, 2], "spacing": [1e300, 1e300, 1e300]}})",
                                "s.json", "");
  CHECK(is_finite(big.camera.eye));
}

TEST_CASE("a volume file in a scene takes its geometry from the file; other volume keys are refused") {
  const std::string dir = std::string(VOLCAST_SOURCE_DIR) + "/tests/data";
  const Scene s = parse_scene(R"({"volume": {"file": "nrrd/ushort_gzip_big.nrrd"}})", "s.json", dir);
  CHECK(s.volume->dims() == Dims{4, 3, 2});
  CHECK(s.volume->type() == DataType::uint16);
  CHECK(s.volume->spacing().z == 2);
  CHECK(s.volume_source == dir + "/nrrd/ushort_gzip_big.nrrd");
  expect_error(R"({"volume": {"file": "nrrd/ushort_gzip_big.nrrd", "dims": [4, 3, 2]}})", {"volume", "dims"}, dir);
  expect_error(R"({"volume": {"file": "missing.nii.gz"}})", {"volume.file", "missing.nii.gz"}, dir);
  // A volume file on its own is a scene of defaults around it
  const Scene alone = load_scene(dir + "/metaimage/vtk_compressed.mha");
  CHECK(alone.volume->dims() == Dims{4, 3, 2});
  CHECK_FALSE(alone.render.background.has_value());  // (none, as a scene file: one rule, section 16)
  CHECK(alone.transfer.kind() == TransferFunction::Kind::points);
}

TEST_CASE("a volume file that is a symlink loop is an input error naming the path") {
  test::TempDir dir;
  const std::string a = dir.file("a.nrrd"), b = dir.file("b.nrrd");
  REQUIRE(::symlink(b.c_str(), a.c_str()) == 0);
  REQUIRE(::symlink(a.c_str(), b.c_str()) == 0);
  expect_error(R"({"volume": {"file": "a.nrrd"}})", {"volume.file", "a.nrrd", "symbolic links"}, dir.path());
}

TEST_CASE("the settings table defines every render key: the parser, the flags and the README's reference come from it") {
  // The README's reference is the table's, as `volcast settings --markdown` prints it
  const std::string readme = test::read_file(std::string(VOLCAST_SOURCE_DIR) + "/README.md");
  const std::string begin = "<!-- render keys: generated by `volcast settings --markdown` -->\n";
  const std::string end = "<!-- end of render keys -->";
  const std::size_t a = readme.find(begin), b = readme.find(end);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  const std::string block = readme.substr(a + begin.size(), b - a - begin.size());
  INFO("regenerate with: build/apps/volcast settings --markdown");
  CHECK(block == render_keys_markdown());
  // Every key reads what the table prints of a setting back to the same setting, and every
  // choice parses; a key outside the table is refused, naming the table's keys
  const Scene base = make_scene(std::make_shared<const Volume>(Volume(DataType::uint8, Grid{{4, 4, 4}, {1, 1, 1}, {0, 0, 0}})));
  for (const RenderKey& k : render_keys()) {
    INFO("key ", k.key);
    CHECK(k.flag().rfind("--", 0) == 0);
    CHECK(k.flag().find('_') == std::string::npos);
    std::vector<std::string> values;
    if (k.kind == RenderKey::Kind::choice) values = k.choices;
    else if (k.kind == RenderKey::Kind::boolean) values = {"true", "false"};
    else if (k.kind == RenderKey::Kind::integer) values = {std::to_string(k.lo == 0 && k.key == "empty_space_block" ? 16 : k.lo)};
    else if (k.kind == RenderKey::Kind::colour) values = {"0.5,0.25,1"};
    else if (k.kind == RenderKey::Kind::occlusion) values = {"2.5,12", "none"};
    else if (k.kind == RenderKey::Kind::level) values = {"0", "auto", "auto:2"};
    else if (k.key == "clip_planes") values = {R"([{"point": [1, 2, 3], "normal": [0, 0.6, 0.8]}])", "[]"};
    else if (k.key == "crop") values = {R"({"min": [0, 0, 0], "max": [1, 2, 3], "invert": true})", "null"};
    else values = {"0.75"};
    for (const std::string& v : values) {
      Scene s = base;
      nlohmann::json render = {{k.key, flag_value(k, v)}};
      if (k.key == "mode" && v == "isosurface") render["iso_value"] = 1;
      update_scene(s, nlohmann::json{{"render", render}}.dump(), "t");
      const nlohmann::json shown = nlohmann::json::parse(k.kind == RenderKey::Kind::choice ? "\"" + k.show(s.render) + "\""
                                                                                          : k.show(s.render));
      CHECK(shown == flag_value(k, v));
    }
  }
  CHECK_THROWS_WITH_AS(parse_scene(R"({"render": {"stepp": 1}})", "t.json", ""),
                       doctest::Contains("unknown key 'stepp', expected one of: step, interpolation"), InputError);
}

TEST_CASE("scene_state_json beside the scene's volume section gives the same scene and the same image") {
  // Scenes of every transfer kind, light kind and the structured render keys, changed after
  // loading as a viewer changes them (numbers that 9 digits do not round-trip)
  struct Case {
    std::string volume;  // the scene's volume section ("" for the built-in paper volume)
    std::string rest;
  };
  const std::vector<Case> cases = {
      {"", ""},
      {R"("volume": {"generator": "marschner-lobb", "dims": [24, 20, 22], "spacing": [1, 1.1, 0.9]})",
       R"("transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]], "opacity_unit_distance": 3},
          "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8], "intensity": [0.9, 0.8, 0.7]},
                     {"type": "point", "position": [30, -10, 40]}], "ambient": [0.3, 0.3, 0.35],
          "material": {"ka": 0.25, "ior": 1.4, "roughness": 0.2},
          "render": {"background": [0.1, 0.2, 0.3], "clip_planes": [{"point": [10, 10, 10], "normal": [1, 0.2, 0]}],
                     "crop": {"min": [2, 2, 2], "max": [20, 18, 19], "invert": true}, "ambient_occlusion": {"radius": 2, "directions": 4},
                     "shadow_step": 1.3, "interpolation": "catmull-rom"}, "camera": {"width": 20, "height": 16})"},
      {R"("volume": {"generator": "paper", "dims": [30, 30, 30]})",
       R"("transfer": {"labels": {"1": [1, 1, 1, 0.05], "2": [1, 0, 0, 0.3], "3": [1, 1, 0, 0.9]}},
          "camera": {"width": 18, "height": 14, "projection": "orthographic"}, "render": {"mode": "mip"})"},
      {R"("volume": {"generator": "marschner-lobb", "dims": [20, 20, 20]})",
       R"("transfer": {"boxes": [{"value": [0.3, 0.7], "gradient": [0, 0.2], "rgba": [1, 0.5, 0.2, 0.6]}]},
          "camera": {"width": 16, "height": 16})"},
  };
  for (const Case& c : cases) {
    INFO(c.volume);
    const std::string text = "{" + c.volume + (c.volume.empty() || c.rest.empty() ? "" : ", ") + c.rest + "}";
    Scene a = c.volume.empty() ? default_scene() : parse_scene(text, "a.json", "");
    a.camera.width = 24;
    a.camera.height = 18;
    a.camera.eye = a.camera.eye + Vec3d(std::sqrt(2.0), -1.0 / 3.0, std::acos(-1.0));
    a.render.step = a.render.step * (1 + 1e-12);
    a.render.early_termination = 0.987654321012;
    const nlohmann::json state = nlohmann::json::parse(scene_state_json(a));
    nlohmann::json again = c.volume.empty() ? nlohmann::json::object() : nlohmann::json::parse("{" + c.volume + "}");
    for (const auto& item : state.items()) again[item.key()] = item.value();
    const Scene b = parse_scene(again.dump(), "b.json", "");
    CHECK(b.camera.eye == a.camera.eye);
    CHECK(b.camera.width == a.camera.width);
    CHECK(b.transfer == a.transfer);
    CHECK(b.lights.size() == a.lights.size());
    CHECK(b.ambient == a.ambient);
    for (const RenderKey& k : render_keys()) {
      INFO(k.key);
      REQUIRE(k.value);
      CHECK(k.value(b.render) == k.value(a.render));
    }
    // Writing b gives the same text: nothing is lost or rounded on the way
    CHECK(scene_state_json(b) == scene_state_json(a));
    const RenderResult ra = test::render_scalar(a), rb = test::render_scalar(b);
    CHECK(ra.image.rgba() == rb.image.rgba());
  }
}

}  // TEST_SUITE
