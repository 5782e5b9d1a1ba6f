// The defaults of a scene that names no transfer function, camera or lights (docs/model.md
// section 16): the transfer function chosen from the volume, the camera framing the visible
// content from the patient frame's default view, a headlight, and a scene's own kept. Truth
// from closed forms: percentiles sorted here, label colours from the palette, the content's box
// projected by hand, and the same anatomy written in two frames rendered to the same image.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "support/cli.h"
#include "support/temp_dir.h"
#include "volcast/colormaps.h"
#include "volcast/defaults.h"
#include "volcast/image.h"
#include "volcast/scene.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("defaults") {

namespace {

// A hash of the voxel: values that differ from neighbour to neighbour, as a scan's noise does
std::uint32_t hash(std::uint64_t i, std::uint64_t j, std::uint64_t k) {
  std::uint32_t h = std::uint32_t(i * 73856093u) ^ std::uint32_t(j * 19349663u) ^ std::uint32_t(k * 83492791u);
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  return h ^ (h >> 15);
}

Grid grid(std::uint64_t n, double spacing = 1) {
  Grid g;
  g.dims = {n, n, n};
  g.spacing = {spacing, spacing, spacing};
  return g;
}

// The value at rank floor(q (n - 1)) of the sorted voxels
double percentile(const Volume& v, double q) {
  std::vector<double> values;
  const Dims n = v.dims();
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j)
      for (std::uint64_t i = 0; i < n[0]; ++i) values.push_back(v.value(i, j, k));
  std::sort(values.begin(), values.end());
  return values[std::size_t(std::floor(q * double(values.size() - 1)))];
}

bool has_note(const Scene& s, const std::string& start) {
  return std::any_of(s.notes.begin(), s.notes.end(), [&](const std::string& n) { return n.rfind(start, 0) == 0; });
}

// Five labels, 0 to 4, in slabs of 4 voxels along x (uniform regions, as an atlas has)
Volume five_labels() {
  Volume v(DataType::uint8, grid(20));
  for (std::uint64_t k = 0; k < 20; ++k)
    for (std::uint64_t j = 0; j < 20; ++j)
      for (std::uint64_t i = 0; i < 20; ++i) v.set_value(i, j, k, double(i / 4));
  return v;
}

}  // namespace

TEST_CASE("a volume of 5 distinct integer labels gets the labels palette, label 0 transparent") {
  const auto v = std::make_shared<const Volume>(five_labels());
  const Scene s = make_scene(v);
  REQUIRE(s.transfer.kind() == TransferFunction::Kind::labels);
  const Colormap& palette = find_colormap("labels");
  CHECK(s.transfer.labels().count(0) == 0);
  CHECK(s.transfer.lookup(0).a == 0);
  CHECK(s.transfer.labels().size() == 4);
  for (std::int64_t label = 1; label <= 4; ++label) {
    CAPTURE(label);
    const Rgba c = s.transfer.lookup(double(label));
    const Vec3d want = colormap_label_colour(palette, label);
    CHECK(c.r == want.x);
    CHECK(c.g == want.y);
    CHECK(c.b == want.z);
    CHECK(c.a == 1);
  }
  CHECK(has_note(s, "transfer: the labels palette, 4 labels opaque"));
}

TEST_CASE("the same 5 labels with noise on every voxel are no label map: an MRI, mri-default over the percentiles") {
  // (the labels times 50 plus noise of 0 to 9: 50 distinct values, hardly two neighbours equal)
  auto noisy = std::make_shared<Volume>(DataType::uint16, grid(20));
  for (std::uint64_t k = 0; k < 20; ++k)
    for (std::uint64_t j = 0; j < 20; ++j)
      for (std::uint64_t i = 0; i < 20; ++i) noisy->set_value(i, j, k, double(50 * (i / 4) + hash(i, j, k) % 10));
  const Scene s = make_scene(noisy);
  const VolumeSummary summary = summarize_volume(*noisy);
  CHECK(summary.equal_neighbours < 0.6);
  CHECK(classify_volume(*noisy, summary, "") == VolumeKind::mri);
  REQUIRE(s.transfer.kind() == TransferFunction::Kind::points);
  const double p2 = percentile(*noisy, 0.02), p998 = percentile(*noisy, 0.998);
  const TransferPreset& mri = find_preset("mri-default");
  const TransferFunction want = preset_transfer(mri, 0.5 * (p2 + p998), p998 - p2);
  REQUIRE(s.transfer.points().size() == want.points().size());
  CHECK(s.transfer.points().front().value == doctest::Approx(p2).epsilon(1e-12));
  CHECK(s.transfer.points().back().value == doctest::Approx(p998).epsilon(1e-12));
  for (std::size_t i = 0; i < want.points().size(); ++i) {
    CAPTURE(i);
    CHECK(s.transfer.points()[i].value == doctest::Approx(want.points()[i].value).epsilon(1e-12));
    CHECK(s.transfer.points()[i].rgba.a == want.points()[i].rgba.a);
  }
  CHECK(has_note(s, "transfer: the mri-default preset"));
}

TEST_CASE("a float volume without a constant region gets a white ramp over its 2nd to 99.8th percentile") {
  auto v = std::make_shared<Volume>(DataType::float32, grid(24, 0.5));
  for (std::uint64_t k = 0; k < 24; ++k)
    for (std::uint64_t j = 0; j < 24; ++j)
      for (std::uint64_t i = 0; i < 24; ++i)
        v->set_value(i, j, k, 0.1 * double(i + j + k) + 1e-6 * double(hash(i, j, k) % 100000));
  const Scene s = make_scene(v);
  const double p2 = percentile(*v, 0.02), p998 = percentile(*v, 0.998);
  const std::pair<double, double> range = v->range();
  REQUIRE(p2 > range.first);
  REQUIRE(p998 < range.second);
  REQUIRE(s.transfer.kind() == TransferFunction::Kind::points);
  REQUIRE(s.transfer.points().size() == 2);
  CHECK(s.transfer.points()[0].value == p2);
  CHECK(s.transfer.points()[0].rgba.a == 0);
  CHECK(s.transfer.points()[1].value == p998);
  CHECK(s.transfer.points()[1].rgba.a == doctest::Approx(0.1));
  CHECK(s.transfer.opacity_unit_distance() == 0.5);  // (the finest spacing)
  CHECK(volume_percentile(*v, 0.02) == p2);
  CHECK(has_note(s, "transfer: a white opacity ramp over"));
}

TEST_CASE("a CT in Hounsfield units keeps the ct-bone preset") {
  auto v = std::make_shared<Volume>(DataType::int16, grid(16));
  for (std::uint64_t k = 0; k < 16; ++k)
    for (std::uint64_t j = 0; j < 16; ++j)
      for (std::uint64_t i = 0; i < 16; ++i) v->set_value(i, j, k, -1024.0 + double(hash(i, j, k) % 2500));
  const Scene s = make_scene(v);
  const TransferPreset& bone = find_preset("ct-bone");
  const TransferFunction want = preset_transfer(bone, bone.level, bone.window);
  REQUIRE(s.transfer.points().size() == want.points().size());
  for (std::size_t i = 0; i < want.points().size(); ++i) CHECK(s.transfer.points()[i].value == want.points()[i].value);
  CHECK(has_note(s, "transfer: the ct-bone preset"));
}

TEST_CASE("a file that says it is a label map, or has a colour table beside it, gets the palette") {
  test::TempDir dir;
  // Noise that would be an MRI, in a NIfTI whose intent_code says labels (1002)
  Volume noisy(DataType::uint8, grid(12));
  for (std::uint64_t k = 0; k < 12; ++k)
    for (std::uint64_t j = 0; j < 12; ++j)
      for (std::uint64_t i = 0; i < 12; ++i) noisy.set_value(i, j, k, double(hash(i, j, k) % 40));
  const std::string plain = dir.file("noise.nii"), told = dir.file("atlas.nii");
  write_volume(noisy, plain);
  write_volume(noisy, told);
  {
    std::fstream f(told, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(68);
    const char intent[2] = {char(1002 & 0xff), char(1002 >> 8)};  // (little-endian, as written)
    f.write(intent, 2);
  }
  CHECK_FALSE(file_says_labels(plain));
  CHECK(file_says_labels(told));
  CHECK(load_scene(plain).transfer.kind() == TransferFunction::Kind::points);
  const Scene atlas = load_scene(told);
  REQUIRE(atlas.transfer.kind() == TransferFunction::Kind::labels);
  CHECK(atlas.transfer.labels().size() == 39);  // (1 to 39; 0 transparent)
  CHECK(has_note(atlas, "transfer: the labels palette, 39 labels opaque and label 0 transparent (a label map: the NIfTI intent_code"));

  // mricron's .lut beside the plain one (noise.nii.lut: 768 bytes): a label map too, the note
  // naming the table (--lut renders its colours)
  dir.write("noise.nii.lut", std::string(768, '\0'));
  CHECK(colour_table_beside(plain) == dir.file("noise.nii.lut"));
  const Scene beside = load_scene(plain);
  REQUIRE(beside.transfer.kind() == TransferFunction::Kind::labels);
  CHECK(beside.transfer.labels().size() == 39);
  CHECK(beside.transfer.lookup(0).a == 0);
  CHECK(has_note(beside, "transfer: the labels palette, 39 labels opaque and label 0 transparent (a label map: a colour "
                         "table lies beside it, " + dir.file("noise.nii.lut")));
  // (mricron's .nii.txt lists names, not colours: no colour table, not a label map)
  dir.write("other.nii", test::read_file(plain));
  dir.write("other.nii.txt", "1 Precentral_L 2001\n2 Precentral_R 2002\n");
  CHECK(colour_table_beside(dir.file("other.nii")).empty());
  CHECK(load_scene(dir.file("other.nii")).transfer.kind() == TransferFunction::Kind::points);
}

TEST_CASE("content in one corner is framed: its box fills at least 70% of the frame's shorter side") {
  // 64^3 zeros, the content voxels 4 to 15 on each axis (values 1 to 2)
  auto v = std::make_shared<Volume>(DataType::float32, grid(64));
  for (std::uint64_t k = 4; k < 16; ++k)
    for (std::uint64_t j = 4; j < 16; ++j)
      for (std::uint64_t i = 4; i < 16; ++i) v->set_value(i, j, k, 1 + double(hash(i, j, k) % 1000) / 1000);
  const Scene s = make_scene(v);
  CHECK(has_note(s, "camera: from (1, 0.75, 0.6)"));
  // (and refitted to another aspect, as the CLI's --size does)
  Camera wide = s.camera;
  wide.width = 300, wide.height = 200;
  for (const Camera& c : {s.camera, frame_visible(wide, *v, s.transfer)}) {
    CAPTURE(c.width);
    const Vec3d u = c.u(), vv = c.v(), w = c.w();
    const double ty = std::tan(c.fov_y * M_PI / 360), tx = ty * double(c.width) / double(c.height);
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d p = Vec3d(corner & 1 ? 15 : 4, corner & 2 ? 15 : 4, corner & 4 ? 15 : 4) - c.eye;
      const double depth = -dot(p, w);
      REQUIRE(depth > 0);
      const double s2[2] = {dot(p, u) / (depth * tx), dot(p, vv) / (depth * ty)};  // -1 to 1 across the frame
      for (int a = 0; a < 2; ++a) {
        CHECK(std::abs(s2[a]) <= 1);
        lo[a] = std::min(lo[a], s2[a]);
        hi[a] = std::max(hi[a], s2[a]);
      }
    }
    // The extents in pixels, over the shorter side
    const double shorter = std::min(c.width, c.height);
    const double fill = std::max((hi[0] - lo[0]) / 2 * c.width, (hi[1] - lo[1]) / 2 * c.height) / shorter;
    CAPTURE(fill);
    CHECK(fill >= 0.7);
    // (the box's bounding sphere, the default before, filled less than half of it)
    CHECK(length(c.eye - c.center) < 0.5 * 32 * std::sqrt(3.0) / std::sin(15 * M_PI / 180));
  }
}

TEST_CASE("a scene without lights is lit by a headlight along the view, unless render.shading is false") {
  const auto v = std::make_shared<const Volume>(five_labels());
  const Scene s = make_scene(v);
  REQUIRE(s.lights.size() == 1);
  CHECK(s.lights[0].type == Light::Type::directional);
  const Vec3d along = normalize(s.camera.center - s.camera.eye);
  CHECK(length(s.lights[0].direction - along) < 1e-12);
  CHECK(s.shading_enabled());
  CHECK(has_note(s, "lights: a headlight"));
  const Scene off = make_scene(v, R"({"render": {"shading": false}})");
  CHECK_FALSE(off.shading_enabled());
  CHECK_FALSE(has_note(off, "lights:"));
}

TEST_CASE("a scene that sets transfer, camera and lights keeps them, and no note says otherwise") {
  const auto v = std::make_shared<const Volume>(five_labels());
  const Scene s = make_scene(v, R"({"transfer": {"points": [[0, 1, 0, 0, 0], [4, 0, 1, 0, 0.5]]},
    "camera": {"eye": [30, 2, 3], "center": [1, 2, 3], "up": [0, 1, 0], "width": 40, "height": 30},
    "lights": [{"type": "point", "position": [9, 9, 9]}]})");
  REQUIRE(s.transfer.kind() == TransferFunction::Kind::points);
  CHECK(s.transfer.points().size() == 2);
  CHECK(s.transfer.points()[1].rgba.a == 0.5);
  CHECK(s.camera.eye == Vec3d(30, 2, 3));
  CHECK(s.camera.center == Vec3d(1, 2, 3));
  CHECK(s.camera.up == Vec3d(0, 1, 0));
  REQUIRE(s.lights.size() == 1);
  CHECK(s.lights[0].type == Light::Type::point);
  CHECK(s.lights[0].position == Vec3d(9, 9, 9));
  CHECK(s.notes.empty());
  // No lights asked for: none, unshaded
  const Scene dark = make_scene(v, R"({"lights": []})");
  CHECK(dark.lights.empty());
  CHECK_FALSE(dark.shading_enabled());
}

TEST_CASE("the same anatomy written in RAS and in LPS renders the same default image") {
  // A 24^3 head-like ball with a lump toward the patient's left-anterior-superior, as two NRRD
  // files: one in RAS (file axis 0 toward the right, 1 anterior), one in LPS (0 toward the left,
  // 1 posterior) with its voxels laid out so that each lies at the same place of the patient
  const int n = 24;
  std::string ras_data, lps_data(std::size_t(n * n * n), '\0');
  auto value = [&](int i, int j, int k) {  // i: toward the right, j: anterior, k: superior
    const double x = i - 11.5, y = j - 11.5, z = k - 11.5;
    const bool head = x * x + y * y + z * z < 90;
    const bool lump = (x + 6) * (x + 6) + (y - 6) * (y - 6) + (z - 5) * (z - 5) < 12;  // (left: -x)
    return std::uint8_t(head ? 100 + (i * 7 + j * 3 + k) % 20 : lump ? 200 : 0);
  };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        ras_data.push_back(char(value(i, j, k)));
        // LPS file voxel (a, b, k) lies at L = a, P = b: the patient's right index n-1-a, anterior n-1-b
        lps_data[std::size_t(i + n * (j + n * k))] = char(value(n - 1 - i, n - 1 - j, k));
      }
  test::TempDir dir;
  const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 24 24 24\nencoding: raw\n";
  const std::string ras = dir.write("ras.nrrd", head + "space: right-anterior-superior\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
                                                       "space origin: (-11.5,-11.5,-11.5)\n\n" + ras_data);
  const std::string lps = dir.write("lps.nrrd", head + "space: left-posterior-superior\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
                                                       "space origin: (-11.5,-11.5,-11.5)\n\n" + lps_data);
  auto render = [&](const std::string& file, const std::string& extra, const std::string& out) {
    const test::Run r = test::run_cli("render --backend scalar '" + file + "' --size 40x40 " + extra + " -o '" +
                                      dir.file(out) + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return read_exr(dir.file(out));
  };
  const Image a = render(ras, "", "ras.exr"), b = render(lps, "", "lps.exr");
  const ImageDiff same = diff_images(a, b);
  CAPTURE(same.max_abs);
  CHECK(same.max_abs < 1e-4);
  // (the LPS file seen from the RAS default's world direction, as before patient frames: not the
  // same view; the check above could fail)
  const Scene l = load_scene(lps);
  CHECK(l.notes.size() >= 2);
  const Image wrong = render(lps, "--azimuth 180", "wrong.exr");
  CHECK(diff_images(a, wrong).max_abs > 0.05);
  const test::Run info = test::run_cli("info '" + lps + "'");
  CHECK(info.output.find("frame:      LPS") != std::string::npos);
  CHECK(info.output.find("camera: from the anterior-left-superior (the file's patient frame, LPS)") != std::string::npos);
}

}  // TEST_SUITE
