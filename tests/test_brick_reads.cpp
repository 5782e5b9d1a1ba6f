// Bricks read alone (docs/model.md section 15, docs/scaling.md): load_scene_brick reads only a
// brick's voxels of a raw file with the whole volume's geometry and defaults, or says why it
// reads whole; a box of a NRRD, NIfTI or DICOM file read alone is that box of the whole read on
// every orientation, and bad files fail as the whole read does; on every OpenCL device bricks
// each read alone, marched and composited, are the whole frame.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bricks.h"
#include "io/volume_io.h"
#include "support/readers.h"
#include "data_parallel.h"
#include "sampled_volume.h"
#include "support/devices.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("brick reads") {

namespace {

// A raw Marschner-Lobb field of 41 x 37 x 45 float32 voxels in `dir` and a scene over it
// with `transfer` (a JSON member, or "" for none)
std::string raw_scene(const test::TempDir& dir, const std::string& transfer, const std::string& render = "") {
  const Scene g = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 37, 45]}})", "gen", "");
  write_volume(*g.volume, dir.file("ml.raw"));
  return dir.write("scene.json", std::string(R"({"volume": {"file": "ml.raw", "dims": [41, 37, 45], "dtype": "float32",
      "spacing": [1, 1.2, 0.9], "origin": [3, -2, 1]}, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "camera": {"width": 40, "height": 36}, "render": {"early_termination": 1)") + render + "}" +
                     (transfer.empty() ? "" : ", " + transfer) + "}");
}

const char* const kPoints = R"("transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3],
    [1, 1, 1, 1, 0.7]], "opacity_unit_distance": 3})";

}  // namespace

TEST_CASE("load_scene_brick reads only the brick's voxels and keeps the whole volume's geometry and defaults") {
  test::TempDir dir;
  const std::string path = raw_scene(dir, kPoints);
  const Scene whole = load_scene(path);
  std::string why;
  const Dims first{17, 0, 20}, dims{24, 37, 25};
  const std::optional<Scene> b = load_scene_brick(path, [&](const Grid& g) {
    CHECK(g.dims == whole.volume->dims());
    return std::pair<Dims, Dims>{first, dims};
  }, &why);
  REQUIRE(b);
  REQUIRE(b->brick_of);
  CHECK(b->volume->dims() == dims);
  CHECK(b->brick_of->first == first);
  CHECK(b->brick_of->whole.dims == whole.volume->dims());
  CHECK(b->geometry().box_lo() == whole.volume->box_lo());
  CHECK(b->geometry().box_hi() == whole.volume->box_hi());
  for (std::uint64_t z = 0; z < dims[2]; z += 3)
    for (std::uint64_t y = 0; y < dims[1]; y += 2)
      for (std::uint64_t x = 0; x < dims[0]; ++x)
        REQUIRE(b->volume->value(x, y, z) == whole.volume->value(x + first[0], y + first[1], z + first[2]));
  // The defaults that depend on the grid are the whole volume's
  CHECK(b->camera.eye == whole.camera.eye);
  CHECK(b->camera.center == whole.camera.center);
  CHECK(b->render.step == whole.render.step);
  CHECK(b->transfer == whole.transfer);
  // Only data-parallel frames render it
  CHECK_THROWS_WITH_AS(test::render_scalar(*b), doctest::Contains("one brick of a larger volume"), InputError);
  // Scenes it does not serve say why
  test::TempDir other;
  for (const auto& c : std::vector<std::pair<std::string, const char*>>{
           {raw_scene(other, ""), "transfer function is not given"},
           {raw_scene(other, R"("transfer": {"preset": "ct-bone"})"), "transfer function is not given"},
           {other.write("g.json", R"({"volume": {"generator": "sphere", "dims": [20, 20, 20]}, "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}})"),
            "not one raw"},
           // (the default camera frames the visible content: every voxel)
           {other.write("n.json", R"({"volume": {"file": ")" + dir.file("ml.raw") + R"(", "dims": [41, 37, 45], "dtype": "float32"},
                          "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}})"),
            "it gives no camera"}}) {
    INFO(c.first);
    why.clear();
    CHECK_FALSE(load_scene_brick(c.first, [](const Grid& g) { return std::pair<Dims, Dims>{Dims{0, 0, 0}, g.dims}; }, &why));
    CHECK(why.find(c.second) != std::string::npos);
  }
  // Shadow rays leave the brick: every rank reads the whole volume (model 15)
  test::TempDir lit;
  why.clear();
  CHECK_FALSE(load_scene_brick(raw_scene(lit, kPoints, R"(, "shadows": true)"),
                               [](const Grid& g) { return std::pair<Dims, Dims>{Dims{0, 0, 0}, g.dims}; }, &why));
  CHECK(why.find("shadow rays or ambient occlusion") != std::string::npos);
}

namespace {

// Voxel i of a test volume as bytes of `bytes` each in `big` or little endian order: values
// that differ from voxel to voxel (a float type gets halves)
std::string voxel_bytes(std::uint64_t count, int bytes, bool is_float, bool big) {
  std::string out;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::int64_t v = std::int64_t((i * 37) % 251) - (bytes > 1 ? 100 : 0);
    char b[8] = {};
    if (is_float && bytes == 8) {
      const double d = double(v) + 0.5;
      std::memcpy(b, &d, 8);
    } else if (is_float) {
      const float f = float(v) + 0.5f;
      std::memcpy(b, &f, 4);
    } else if (bytes == 2) {
      const std::int16_t h = std::int16_t(v);
      std::memcpy(b, &h, 2);
    } else {
      b[0] = char(std::uint8_t(v));
    }
    if (big) std::reverse(b, b + bytes);  // (this machine is little endian: CI's and the tests')
    out.append(b, std::size_t(bytes));
  }
  return out;
}

std::string nrrd_header(const std::string& type, const std::string& endian, const std::string& extra) {
  return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: 26 22 18\nendian: " + endian + "\n" + extra;
}

// A NIfTI-1 file of 26 x 22 x 18 x `steps` int16 voxels, its sform rows `rows`, scl_slope
// and scl_inter as given
std::string nifti_bytes(const std::string& voxels, int steps, const float (&rows)[3][4], float slope, float inter) {
  std::string h(352, '\0');
  auto put = [&](std::size_t at, auto v) { std::memcpy(&h[at], &v, sizeof v); };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {std::int16_t(steps > 1 ? 4 : 3), 26, 22, 18, std::int16_t(steps), 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(40 + 2 * std::size_t(i), dim[i]);
  put(70, std::int16_t(4));
  put(72, std::int16_t(16));
  const float pixdim[4] = {1, std::abs(rows[0][0] + rows[0][1] + rows[0][2]), std::abs(rows[1][0] + rows[1][1] + rows[1][2]),
                           std::abs(rows[2][0] + rows[2][1] + rows[2][2])};
  for (int i = 0; i < 4; ++i) put(76 + 4 * std::size_t(i), pixdim[i]);
  put(108, 352.0f);
  put(112, slope);
  put(116, inter);
  put(254, std::int16_t(2));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put(280 + 16 * std::size_t(r) + 4 * std::size_t(c), rows[r][c]);
  std::memcpy(&h[344], "n+1\0", 4);
  return h + voxels;
}

// Every brick of `counts` bricks, read alone, against the whole read's voxels and grid
void check_boxes(const std::string& path, int time) {
  INFO(path);
  std::vector<std::string> warnings;
  const Volume whole = io::read_volume_file(path, &warnings, time);
  std::string why;
  const std::optional<io::VoxelSource> source = io::voxel_source(path, time, &why);
  REQUIRE_MESSAGE(source, why);
  CHECK(io::orientation(source->layout.grid.dims, source->layout.axes, source->layout.grid.origin, "").grid.dims ==
        whole.dims());
  // The bricks of a few grids, and narrow boxes (a file's rows read one a time where the rows
  // between them are more than 7 times those kept: volume_box.cpp)
  std::vector<Brick> boxes;
  for (int count : {1, 2, 3, 4, 8}) {
    const BrickGrid grid = bricks_for_count(whole.dims(), count);
    for (int index = 0; index < count; ++index) boxes.push_back(grid.brick(index, whole.dims()));
  }
  const Dims n = whole.dims();
  for (const auto& [first, dims] : {std::pair<Dims, Dims>{{0, 0, 0}, {1, n[1], n[2]}}, {{3, 2, 1}, {2, 5, 4}},
                                    {{n[0] - 1, n[1] - 3, 0}, {1, 3, 1}}, {{1, 0, 2}, {n[0] - 1, 1, 3}}}) {
    Brick b;
    b.first = first;
    b.dims = dims;
    boxes.push_back(b);
  }
  {
    for (const Brick& b : boxes) {
      const Volume box = io::read_source_box(*source, b.first, b.dims, nullptr);
      REQUIRE(box.dims() == b.dims);
      CHECK(box.type() == whole.type());
      CHECK(box.type() == source->kept);
      CHECK(box.spacing() == whole.spacing());
      CHECK(box.origin() == whole.grid().position(b.first[0], b.first[1], b.first[2]));
      for (std::uint64_t z = 0; z < b.dims[2]; ++z)
        for (std::uint64_t y = 0; y < b.dims[1]; ++y)
          for (std::uint64_t x = 0; x < b.dims[0]; ++x)
            REQUIRE(box.value(x, y, z) == whole.value(x + b.first[0], y + b.first[1], z + b.first[2]));
    }
  }
}

}  // namespace

TEST_CASE("a brick of a NRRD or NIfTI file read alone is that box of the whole read, on every orientation") {
  test::TempDir dir;
  const std::uint64_t n = 26 * 22 * 18;
  const std::string flipped = "space dimension: 3\nspace directions: (0,-2,0) (1.5,0,0) (0,0,-1)\nspace origin: (1,2,3)\n";
  // NRRD: attached raw, attached gzip with a byte skip, a data file with byte skip -1, each
  // type kind and byte order, the axes as they are, flipped and permuted
  dir.write("a.nrrd", nrrd_header("uint16", "little", "encoding: raw\n\n") + voxel_bytes(n, 2, false, false));
  dir.write("b.nrrd", nrrd_header("int16", "big", flipped + "encoding: raw\n\n") + voxel_bytes(n, 2, false, true));
  dir.write("c.nrrd", nrrd_header("double", "little", flipped + "encoding: gzip\nbyte skip: 5\n\n") +
                          test::gzip("12345" + voxel_bytes(n, 8, true, false)));
  dir.write("d.raw", "header bytes" + voxel_bytes(n, 4, true, true));
  dir.write("d.nhdr", nrrd_header("float", "big", "spacings: 0.5 1 2\nencoding: raw\nbyte skip: -1\ndata file: d.raw\n"));
  dir.write("e.nrrd", nrrd_header("uchar", "little", flipped + "encoding: gz\n\n") + test::gzip(voxel_bytes(n, 1, false, false)));
  for (const char* name : {"a.nrrd", "b.nrrd", "c.nrrd", "d.nhdr", "e.nrrd"}) check_boxes(dir.file(name), -1);
  // NIfTI: .nii and .nii.gz, scl_slope, permuted and flipped rows, a step of a series
  const float permuted[3][4] = {{-1.5f, 0, 0, 10}, {0, 0, 2, 0}, {0, 0.5f, 0, -5}};
  const float plain[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  dir.write("f.nii", nifti_bytes(voxel_bytes(n, 2, false, false), 1, permuted, 0.5f, 10));
  dir.write("g.nii.gz", test::gzip(nifti_bytes(voxel_bytes(3 * n, 2, false, false), 3, plain, 0, 0)));
  dir.write("h.nii", nifti_bytes(voxel_bytes(3 * n, 2, false, false), 3, permuted, 1, 0));
  check_boxes(dir.file("f.nii"), -1);
  for (int t : {0, 1, 2}) {
    check_boxes(dir.file("g.nii.gz"), t);
    check_boxes(dir.file("h.nii"), t);
  }

  // A scene over a NRRD reads only its brick
  const std::string scene = dir.write("s.json", R"({"volume": {"file": "b.nrrd"}, "transfer": {"points": [[-100, 0, 0, 0, 0], [150, 1, 1, 1, 1]]},
      "camera": {"width": 16, "height": 12}})");
  std::string why;
  const Dims first{2, 3, 1}, dims{5, 4, 6};
  const std::optional<Scene> b = load_scene_brick(scene, [&](const Grid&) { return std::pair<Dims, Dims>{first, dims}; }, &why);
  REQUIRE_MESSAGE(b, why);
  const Scene whole = load_scene(scene);
  CHECK(b->volume->dims() == dims);
  CHECK(b->brick_of->whole.dims == whole.volume->dims());
  CHECK(b->geometry().box_lo() == whole.volume->box_lo());
  CHECK(b->geometry().box_hi() == whole.volume->box_hi());
  CHECK(b->volume->value(1, 2, 3) == whole.volume->value(first[0] + 1, first[1] + 2, first[2] + 3));
  CHECK(b->camera.eye == whole.camera.eye);
  CHECK(std::find(b->inputs.begin(), b->inputs.end(), dir.file("b.nrrd")) != b->inputs.end());
}

TEST_CASE("a box of a DICOM series, decoded from only its slices, is that box of the whole read") {
  // tests/data/dicom (make_fixtures.sh): axial, flipped, coronal and sagittal series; int16,
  // uint16, 12 bits with a slope, uint8 of odd length, RLE and lossless JPEG
  const std::string data = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/dicom/";
  for (const char* name : {"ct_int16", "flipped", "coronal", "sagittal", "mr_uint16_reversed", "be_uint12_slope",
                           "uint8_odd", "rle", "jpeg_lossless"}) {
    INFO(std::string(name));
    const Volume whole = io::read_volume_file(data + name, nullptr);
    std::string why;
    const std::optional<io::BoxSource> source = io::box_source(data + name, -1, &why);
    REQUIRE_MESSAGE(source, why);
    CHECK(source->grid.dims == whole.dims());
    CHECK(source->grid.spacing == whole.spacing());
    CHECK(source->grid.origin == whole.origin());
    CHECK(source->files.size() >= 2);  // (the slices: an output must not replace one)
    const Dims& n = whole.dims();
    // Every box with its corners on the grid's first, middle and last voxels
    for (std::uint64_t x0 = 0; x0 < n[0]; x0 += std::max<std::uint64_t>(1, n[0] / 2))
      for (std::uint64_t y0 = 0; y0 < n[1]; y0 += std::max<std::uint64_t>(1, n[1] / 2))
        for (std::uint64_t z0 = 0; z0 < n[2]; z0 += std::max<std::uint64_t>(1, n[2] / 2)) {
          const Dims first{x0, y0, z0}, dims{n[0] - x0, n[1] - y0, std::min<std::uint64_t>(2, n[2] - z0)};
          const Volume box = source->read(first, dims, nullptr);
          REQUIRE(box.dims() == dims);
          CHECK(box.type() == source->kept);
          CHECK(box.origin() == whole.grid().position(x0, y0, z0));
          for (std::uint64_t z = 0; z < dims[2]; ++z)
            for (std::uint64_t y = 0; y < dims[1]; ++y)
              for (std::uint64_t x = 0; x < dims[0]; ++x)
                REQUIRE(box.value(x, y, z) == whole.value(x + x0, y + y0, z + z0));
        }
  }
}

TEST_CASE("a box of a bad DICOM series fails with the whole read's error") {
  // Every bad fixture (tests/data/dicom/bad): the headers' errors when the source is made, the
  // pixels' when a box crossing the slice is read; the same message as the whole read
  const std::string bad = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/dicom/bad/";
  auto error = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  int cases = 0;
  for (const auto& entry : std::filesystem::directory_iterator(bad)) {
    if (!entry.is_directory()) continue;
    const std::string dir = entry.path().string();
    INFO(dir);
    const std::string whole = error([&] { io::read_volume_file(dir, nullptr); });
    const std::string box = error([&] {
      std::string why;
      const std::optional<io::BoxSource> s = io::box_source(dir, -1, &why);
      REQUIRE_MESSAGE(s, why);
      s->read(Dims{0, 0, 0}, s->grid.dims, nullptr);
    });
    CHECK(whole != "no error");
    CHECK(box == whole);
    ++cases;
  }
  CHECK(cases >= 25);
}

TEST_CASE("a brick read of a bad NRRD or NIfTI file fails as the whole read does, or says why it reads whole") {
  test::TempDir dir;
  const std::uint64_t n = 26 * 22 * 18;
  const Dims first{0, 0, 0}, dims{4, 4, 4};
  auto box_error = [&](const std::string& name, int time = -1) {
    std::string why;
    const std::optional<io::VoxelSource> source = io::voxel_source(dir.file(name), time, &why);
    REQUIRE_MESSAGE(source, why);
    try {
      io::read_source_box(*source, first, dims, nullptr);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    FAIL("no error for " << name);
    return std::string();
  };
  // A raw file a byte short, or a byte long
  std::string voxels = voxel_bytes(n, 2, false, false);
  dir.write("short.nrrd", nrrd_header("short", "little", "encoding: raw\n\n") + voxels.substr(1));
  dir.write("long.nii", nifti_bytes(voxels + "x", 1, {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}, 0, 0));
  CHECK(box_error("short.nrrd").find("header declares") != std::string::npos);
  CHECK(box_error("long.nii").find("header declares") != std::string::npos);
  // gzip data that decode short, or long, of the voxels
  dir.write("gz-short.nrrd", nrrd_header("short", "little", "encoding: gzip\n\n") + test::gzip(voxels.substr(2)));
  dir.write("gz-long.nrrd", nrrd_header("short", "little", "encoding: gzip\n\n") + test::gzip(voxels + "xy"));
  CHECK(box_error("gz-short.nrrd").find("decode to") != std::string::npos);
  CHECK(box_error("gz-long.nrrd").find("decode to more") != std::string::npos);
  CHECK_THROWS_AS(io::read_volume_file(dir.file("gz-long.nrrd"), nullptr), InputError);
  // A NaN inside the box: an error naming its byte offset (voxel (1, 2, 3) of the file)
  std::string floats = voxel_bytes(n, 4, true, false);
  const std::uint64_t nan_voxel = (3 * 22 + 2) * 26 + 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&floats[nan_voxel * 4], &nan, 4);
  const std::string header = nrrd_header("float", "little", "encoding: raw\n\n");
  dir.write("nan.nrrd", header + floats);
  const std::string e = box_error("nan.nrrd");
  CHECK(e.find("non-finite value at byte offset " + std::to_string(header.size() + nan_voxel * 4)) != std::string::npos);
  // Files a brick cannot be read from alone say why (the whole read then applies)
  dir.write("skip.nrrd", nrrd_header("short", "little", "encoding: raw\nline skip: 1\n\n") + "line\n" + voxels);
  dir.write("m.mha", "ObjectType = Image\nNDims = 3\nDimSize = 13 11 9\nElementType = MET_SHORT\nElementDataFile = LOCAL\n" + voxels);
  for (const auto& c : std::vector<std::pair<std::string, std::string>>{{"skip.nrrd", "line skip"}, {"m.mha", "read whole"}}) {
    std::string why;
    CHECK_FALSE(io::voxel_source(dir.file(c.first), -1, &why));
    CHECK(why.find(c.second) != std::string::npos);
  }
  // A time step past the last: the whole read's error
  dir.write("series.nii", nifti_bytes(voxel_bytes(2 * n, 2, false, false), 2, {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}, 0, 0));
  std::string why;
  CHECK_THROWS_WITH_AS(io::voxel_source(dir.file("series.nii"), 2, &why), doctest::Contains("past the last"), InputError);
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("bricks each read alone, marched and composited in the order are the whole frame") {
  test::TempDir dir;
  for (const char* render : {R"(, "gradients": "on-the-fly")", R"(, "storage": "half", "shading": false)"}) {
    const std::string path = raw_scene(dir, kPoints, render);
    const Scene whole = load_scene(path);
    for (const DeviceInfo& d : test::devices_under_test()) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = 0;
      const RenderResult reference = make_opencl_renderer(o)->render(whole);
      const BrickGrid grid = bricks_for_count(whole.volume->dims(), 4);
      BrickMarcher marcher(o);
      std::vector<float> composited;
      for (int index : brick_order(grid, whole.volume->grid(), whole.camera)) {
        std::string why;
        std::optional<Scene> b = load_scene_brick(path, [&](const Grid& g) {
          const Brick x = grid.brick(index, g.dims);
          return std::pair<Dims, Dims>{x.first, x.dims};
        }, &why);
        REQUIRE(b);
        // The ranges and the gradient threshold the ranks agree: the whole volume's
        auto of = std::make_shared<BrickOf>(*b->brick_of);
        of->value_range = whole.volume->range();
        of->sample_range = sampled_volume(whole.volume, whole.render, false)->range();
        b->brick_of = of;
        b->render.gradient_threshold = whole.gradient_threshold();
        RenderStats stats;
        std::vector<float> state = marcher.march(*b, grid, index, stats);
        if (composited.empty()) composited = std::move(state);
        else composite_states(composited.data(), state.data(), composited.size() / kBrickStateFloats);
      }
      INFO(d.label(), ": ", std::string(render));
      CHECK(diff_images(marcher.finish(whole, composited).image, reference.image).max_abs <= 1e-5);
    }
  }
}
#endif

}  // TEST_SUITE
