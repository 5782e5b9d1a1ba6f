// The volcast CLI's flags for how an image looks: --colormap, --view, --azimuth, --elevation,
// --zoom, --fit, --passes, and volcast diff --out. Truth from closed forms: a ray through a
// constant value has colour / alpha = the transfer function's colour there; cameras written out
// by hand; averages taken here of the passes rendered one by one.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "support/cli.h"
#include "support/temp_dir.h"
#include "volcast/colormaps.h"
#include "volcast/image.h"
#include "volcast/scene.h"
#include "volcast/views.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("cli") {

namespace {

using test::Run;
using test::run_cli;

// Values 0 to 160 along x (10 a world unit) on 17 x 3 x 3 voxels, seen along -z by an
// orthographic camera whose pixel column px looks down x = 0.25 + 0.5 px: every sample of a
// ray has that x's value, so its colour / alpha is the transfer function's colour at it (no
// lights: unshaded, where a scene without lights gets a headlight)
const char* kRamp = R"({"volume": {"generator": "linear", "dims": [17, 3, 3], "v0": 0, "v1": 160}, "lights": [],
  "camera": {"projection": "orthographic", "view_height": 2, "eye": [8, 1, 50], "center": [8, 1, 1],
             "up": [0, 1, 0], "width": 32, "height": 4}})";

double column_value(int px) { return 10 * (0.25 + 0.5 * px); }

// A command line refused, and what its error says
struct Refused {
  std::string args, message;
};

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string vec(const Vec3d& v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }

Image render(const test::TempDir& dir, const std::string& args, const std::string& out) {
  const Run r = run_cli("render -q --backend scalar " + args + " -o '" + dir.file(out) + "'");
  INFO(args, ": ", r.output);
  REQUIRE(r.exit_code == 0);
  return read_exr(dir.file(out));
}

// A 6 x 5 x 4 NRRD whose voxels differ everywhere (any turn of the view changes the image),
// in the patient frame `space`
std::string write_nrrd(const test::TempDir& dir, const std::string& name, const std::string& space) {
  std::string text = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 6 5 4\n" +
                     (space.empty() ? std::string("spacings: 1 1 1\n")
                                    : "space: " + space + "\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n") +
                     "encoding: raw\n\n";
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) text += char(10 + 40 * i + 7 * j + 3 * k > 255 ? 255 : 10 + 40 * i + 7 * j + 3 * k);
  return dir.write(name, text);
}

// A scene of `volume` with the camera at `dir` from the default camera's centre and distance
std::string camera_scene(const test::TempDir& dir, const std::string& name, const std::string& volume, const Vec3d& to_eye,
                         const Vec3d& up, const std::string& extra = "") {
  const Camera d = default_camera(read_volume(volume));
  const Vec3d eye = d.center + length(d.eye - d.center) * to_eye;
  return dir.write(name, "{\"volume\": {\"file\": \"" + volume + "\"}, \"camera\": {\"eye\": " + vec(eye) +
                             ", \"center\": " + vec(d.center) + ", \"up\": " + vec(up) +
                             ", \"width\": 24, \"height\": 20" + extra + "}}");
}

}  // namespace

TEST_CASE("--colormap colours the value range (or --window/--level) with the published maps, opacity kept") {
  test::TempDir dir;
  const std::string scene = dir.write("ramp.json", kRamp);
  const Image plain = render(dir, "'" + scene + "'", "plain.exr");
  // matplotlib's viridis ends, as published (sRGB), decoded to linear
  const Colormap& viridis = find_colormap("viridis");
  auto linear = [](double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); };
  CHECK(viridis.colours.front().x == doctest::Approx(linear(0.267004)));
  CHECK(viridis.colours.back().y == doctest::Approx(linear(0.906157)));
  CHECK(find_colormap("cool-warm").colours[8].x == doctest::Approx(linear(0.865395)));  // its grey middle
  struct Case {
    std::string args;
    std::string name;
    double lo, hi;  // the range the map spans
  };
  const Case cases[] = {{"--colormap viridis", "viridis", 0, 160},
                        {"--colormap hot --window 80 --level 40", "hot", 0, 80},
                        {"--colormap cool-warm --level 100", "cool-warm", 20, 180},
                        {"--colormap grey", "grey", 0, 160},
                        {"--colormap bone", "bone", 0, 160},
                        {"--colormap inferno", "inferno", 0, 160}};
  for (const Case& c : cases) {
    const Image img = render(dir, "'" + scene + "' " + c.args, "c.exr");
    const Colormap& map = find_colormap(c.name);
    for (int px = 2; px < 32; px += 3) {
      const float* p = img.pixel(px, 1);
      const Vec3d want = colormap_colour(map, (column_value(px) - c.lo) / (c.hi - c.lo));
      INFO(c.args, ", column ", px, " value ", column_value(px));
      REQUIRE(p[3] > 0);
      CHECK(p[0] / p[3] == doctest::Approx(want.x).epsilon(1e-5));
      CHECK(p[1] / p[3] == doctest::Approx(want.y).epsilon(1e-5));
      CHECK(p[2] / p[3] == doctest::Approx(want.z).epsilon(1e-5));
      // the opacity is the scene's own (the default ramp's)
      CHECK(p[3] == doctest::Approx(plain.pixel(px, 1)[3]).epsilon(1e-6));
    }
  }
  // over a preset, the preset's opacity
  const Image preset = render(dir, "'" + scene + "' --preset mri-default", "p.exr");
  const Image both = render(dir, "'" + scene + "' --preset mri-default --colormap hot", "b.exr");
  for (int px = 2; px < 32; px += 5) CHECK(both.pixel(px, 2)[3] == doctest::Approx(preset.pixel(px, 2)[3]).epsilon(1e-6));
}

TEST_CASE("--colormap labels colours each label but 0 from the categorical palette; bad maps are refused") {
  test::TempDir dir;
  // label 7 inside a sphere, 0 outside
  const std::string labels = dir.write("labels.json", R"({"volume": {"generator": "sphere", "dims": [16, 16, 16],
      "dtype": "uint8", "value": 7}, "camera": {"width": 20, "height": 20}, "lights": []})");
  const Image img = render(dir, "'" + labels + "' --colormap labels", "l.exr");
  const Vec3d want = find_colormap("labels").colours[6];  // label L: colour (L - 1) mod 20
  const float* centre = img.pixel(10, 10);
  REQUIRE(centre[3] > 0.5f);
  CHECK(centre[0] / centre[3] == doctest::Approx(want.x).epsilon(1e-5));
  CHECK(centre[1] / centre[3] == doctest::Approx(want.y).epsilon(1e-5));
  CHECK(centre[2] / centre[3] == doctest::Approx(want.z).epsilon(1e-5));
  CHECK(img.pixel(0, 0)[3] == 0.0f);  // label 0: transparent
  // A label map stays one: a ramp over its labels' range (1 to 7: label 7 the map's end), the
  // label's opacity kept
  const std::string listed = dir.write("listed.json", R"({"volume": {"generator": "sphere", "dims": [16, 16, 16],
      "dtype": "uint8", "value": 7}, "transfer": {"labels": {"1": [1, 1, 1, 0.5], "7": [1, 1, 1, 0.25]}},
      "camera": {"width": 20, "height": 20}, "lights": []})");
  const Image own = render(dir, "'" + listed + "'", "own.exr");
  const Image hot = render(dir, "'" + listed + "' --colormap hot", "hot.exr");
  const Image tab = render(dir, "'" + listed + "' --colormap labels", "tab.exr");
  const float* h = hot.pixel(10, 10);
  REQUIRE(h[3] > 0.1f);
  CHECK(h[3] == own.pixel(10, 10)[3]);
  CHECK(h[0] / h[3] == doctest::Approx(1).epsilon(1e-5));  // hot's end: white
  CHECK(h[2] / h[3] == doctest::Approx(1).epsilon(1e-5));
  CHECK(tab.pixel(10, 10)[3] == own.pixel(10, 10)[3]);
  CHECK(tab.pixel(10, 10)[1] / tab.pixel(10, 10)[3] == doctest::Approx(want.y).epsilon(1e-5));
  const std::string ramp = dir.write("ramp.json", kRamp);
  const std::string out = " -o '" + dir.file("bad.exr") + "'";
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"'" + ramp + "' --colormap jet", "--colormap: unknown colour map 'jet', expected one of: grey, bone, hot, viridis, inferno, cool-warm, labels"},
      {"'" + ramp + "' --colormap labels", "--colormap labels: colours a label map's integer labels; the volume is float32"},
      {"'" + labels + "' --colormap labels --window 4", "--colormap labels: colours labels; --window and --level span a range"},
      {"'" + ramp + "' --colormap viridis --window -3", "--window: expected a number > 0"},
      {"'" + ramp + "' --window 30", "--window: moves and scales a preset or a colour map: give --preset NAME or --colormap NAME too"},
      {"'" + ramp + "' --colormap virdis", "--colormap: unknown colour map 'virdis'"},
  };
  for (const Case& c : cases) {
    const Run r = run_cli("render -q " + c.args + out);
    INFO(c.args, ": ", r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("volcast: error: " + c.message) != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("bad.exr")));
}

TEST_CASE("--lut reads mricron's .lut, ITK-SNAP's and 3D Slicer's colour tables as a label map") {
  test::TempDir dir;
  const std::string labels = dir.write("labels.json", R"({"volume": {"generator": "sphere", "dims": [16, 16, 16],
      "dtype": "uint8", "value": 7}, "camera": {"width": 20, "height": 20}, "lights": []})");
  std::string lut(768, '\0');
  lut[7] = char(255), lut[256 + 7] = char(0), lut[512 + 7] = char(51);  // label 7: (255, 0, 51)
  auto linear = [](double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); };
  struct Case {
    std::string file, text;
    Vec3d want;
  };
  const Case cases[] = {
      {"aal.lut", lut, {1, 0, linear(51 / 255.0)}},
      {"snap.txt", "# ITK-SNAP Label Description File\n#  IDX  -R-  -G-  -B-  -A--  VIS MSH  LABEL\n"
                   "    0     0    0    0        0  0  0    \"Clear Label\"\n"
                   "    7     0  255    0        1  1  1    \"Seven # not a comment\"\n", {0, 1, 0}},
      {"slicer.ctbl", "# Color table file\n0 Background 0 0 0 0\n7 seven 0 0 255 255\n", {0, 0, 1}},
  };
  double opaque = 0;
  for (const Case& c : cases) {
    dir.write(c.file, c.text);
    const Image img = render(dir, "'" + labels + "' --lut '" + dir.file(c.file) + "'", "l.exr");
    const float* p = img.pixel(10, 10);
    INFO(c.file);
    REQUIRE(p[3] > 0.5f);
    if (opaque == 0) opaque = p[3];
    CHECK(p[3] == doctest::Approx(opaque));  // every table's label 7 opaque
    CHECK(p[0] / p[3] == doctest::Approx(c.want.x).epsilon(1e-5));
    CHECK(p[1] / p[3] == doctest::Approx(c.want.y).epsilon(1e-5));
    CHECK(p[2] / p[3] == doctest::Approx(c.want.z).epsilon(1e-5));
    CHECK(img.pixel(0, 0)[3] == 0.0f);
  }
  // ITK-SNAP's VIS 0 hides the label
  dir.write("hidden.txt", "7 0 255 0 1 0 0 \"Seven\"\n");
  CHECK(render(dir, "'" + labels + "' --lut '" + dir.file("hidden.txt") + "'", "h.exr").pixel(10, 10)[3] == 0.0f);
  const std::string ramp = dir.write("ramp.json", kRamp);
  dir.write("short.lut", std::string(700, '\1'));
  dir.write("bad.txt", "1 255 0 0\nseven 1 2 3\n");
  dir.write("range.txt", "1 300 0 0\n");
  const std::string out = " -o '" + dir.file("bad.exr") + "'";
  for (const Refused& c : std::vector<Refused>{
           {"'" + labels + "' --lut '" + dir.file("short.lut") + "'", "short.lut: not a colour table: mricron's .lut is 768 bytes"},
           {"'" + labels + "' --lut '" + dir.file("bad.txt") + "'", "bad.txt: line 2: expected a label (an integer) first, got 'seven'"},
           {"'" + labels + "' --lut '" + dir.file("range.txt") + "'", "range.txt: line 1: colour r = 300: expected 0 to 255"},
           {"'" + labels + "' --lut '" + dir.file("missing.lut") + "'", "missing.lut: cannot read the colour table"},
           {"'" + labels + "' --lut '" + dir.file("aal.lut") + "' --colormap hot", "give it without --colormap"},
           {"'" + ramp + "' --lut '" + dir.file("aal.lut") + "'", "--lut (transfer"}}) {
    const Run r = run_cli("render -q " + c.args + out);
    INFO(c.args, ": ", r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("volcast: error: ") != std::string::npos);
    CHECK(r.output.find(c.message) != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("bad.exr")));
}

TEST_CASE("a volume file's patient frame: NIfTI RAS, DICOM LPS, NRRD's space, else none") {
  test::TempDir dir;
  const std::string data = std::string(VOLCAST_SOURCE_DIR) + "/tests/data";
  CHECK(volume_file_frame(data + "/dicom/ct_int16").axes == "LPS");
  CHECK(volume_file_frame(data + "/nifti/nibabel_int16_scaled.nii").axes == "RAS");
  CHECK(volume_file_frame(data + "/nifti/nibabel_float32_be.nii.gz").axes == "RAS");
  CHECK(volume_file_frame(write_nrrd(dir, "lps.nrrd", "left-posterior-superior")).axes == "LPS");
  CHECK(volume_file_frame(write_nrrd(dir, "ras.nrrd", "RAS")).axes == "RAS");
  CHECK_FALSE(volume_file_frame(write_nrrd(dir, "plain.nrrd", "")).known());
  CHECK_FALSE(volume_file_frame(dir.file("missing.nii")).known());
  // The directions: LPS's anterior is -y, its left +x; without a frame the axes are RAS
  CHECK(anatomical_direction({"LPS"}, 'A') == Vec3d(0, -1, 0));
  CHECK(anatomical_direction({"LPS"}, 'L') == Vec3d(1, 0, 0));
  CHECK(anatomical_direction({"RAS"}, 'L') == Vec3d(-1, 0, 0));
  CHECK(anatomical_direction({""}, 'I') == Vec3d(0, 0, -1));
}

// The scene of `volume` seen as the default camera before patient frames saw it (from (1, 0.75,
// 0.6) at the distance framing the box's bounding sphere), a camera the flags then turn: a
// volume file's own default camera frames its content again after them
std::string framed_scene(const test::TempDir& dir, const std::string& name, const std::string& volume) {
  return camera_scene(dir, name, volume, normalize(Vec3d(1, 0.75, 0.6)), {0, 0, 1});
}

TEST_CASE("--view puts the eye on that side in the file's patient frame, at the camera's distance") {
  test::TempDir dir;
  const std::string lps = write_nrrd(dir, "lps.nrrd", "left-posterior-superior");
  const std::string ras = write_nrrd(dir, "ras.nrrd", "right-anterior-superior");
  const std::string none = write_nrrd(dir, "none.nrrd", "");
  struct Case {
    std::string volume, view;
    Vec3d to_eye, up;
  };
  const Case cases[] = {
      {lps, "anterior", {0, -1, 0}, {0, 0, 1}}, {lps, "posterior", {0, 1, 0}, {0, 0, 1}},
      {lps, "left", {1, 0, 0}, {0, 0, 1}},      {lps, "right", {-1, 0, 0}, {0, 0, 1}},
      {lps, "superior", {0, 0, 1}, {0, -1, 0}}, {lps, "inferior", {0, 0, -1}, {0, -1, 0}},
      {ras, "anterior", {0, 1, 0}, {0, 0, 1}},  {ras, "left", {-1, 0, 0}, {0, 0, 1}},
      {none, "anterior", {0, 1, 0}, {0, 0, 1}},
  };
  for (const Case& c : cases) {
    INFO(c.volume, " --view ", c.view);
    const Image by_flag = render(dir, "'" + framed_scene(dir, "b.json", c.volume) + "' --background 0.1,0.2,0.3 --view " + c.view,
                                 "f.exr");
    const Image by_hand =
        render(dir, "'" + camera_scene(dir, "c.json", c.volume, c.to_eye, c.up) + "' --background 0.1,0.2,0.3", "h.exr");
    CHECK(diff_images(by_flag, by_hand).max_abs <= 1e-6);
  }
  // info names the frame; so does render's note; the same view from another side differs
  CHECK(run_cli("info '" + lps + "'").output.find("frame:      LPS (the file's patient frame") != std::string::npos);
  CHECK(run_cli("info '" + none + "'").output.find("frame:      none (render --view takes the grid's axes as RAS; the default view from (1, 0.75, 0.6)") !=
        std::string::npos);
  const Run r = run_cli("render --backend scalar '" + lps + "' --size 8x8 --view left -o '" + dir.file("n.exr") + "'");
  CHECK(r.output.find("view: left in the file's patient frame (LPS)") != std::string::npos);
  const Run g = run_cli("render --backend scalar '" + none + "' --size 8x8 --view left -o '" + dir.file("n.exr") + "'");
  CHECK(g.output.find("view: left in the grid's axes taken as RAS") != std::string::npos);
  CHECK(diff_images(render(dir, "'" + lps + "' --size 24x20 --view left", "l.exr"),
                    render(dir, "'" + lps + "' --size 24x20 --view right", "r.exr"))
            .max_abs > 1e-3);
}

TEST_CASE("one anatomy as a NIfTI (RAS) and an LPS file gives one image from each --view") {
  test::TempDir dir;
  // The NRRD's voxels as a RAS NIfTI, and the same voxels in LPS: directions -x and -y from an
  // origin at the RAS origin's LPS coordinates (the reader reorders the flipped axes)
  const std::string ras = write_nrrd(dir, "ras.nrrd", "RAS");
  write_volume(read_volume(ras), dir.file("head.nii"));
  std::string lps = test::read_file(ras);
  const std::string from = "space: RAS\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n";
  REQUIRE(lps.find(from) != std::string::npos);
  lps.replace(lps.find(from), from.size(),
              "space: LPS\nspace directions: (-1,0,0) (0,-1,0) (0,0,1)\nspace origin: (0,0,0)\n");
  dir.write("head_lps.nrrd", lps);
  const std::string common = " --size 24x20 --background 0.1,0.2,0.3";
  for (const char* view : {"anterior", "left", "superior", "inferior"}) {
    INFO("--view ", view);
    const Image a = render(dir, "'" + dir.file("head.nii") + "' --view " + view + common, "a.exr");
    const Image b = render(dir, "'" + dir.file("head_lps.nrrd") + "' --view " + view + common, "b.exr");
    CHECK(diff_images(a, b).max_abs <= 1e-4);
  }
  // ... where the same world direction is another side of the head
  CHECK(diff_images(render(dir, "'" + dir.file("head.nii") + "' --view anterior" + common, "a.exr"),
                    render(dir, "'" + dir.file("head_lps.nrrd") + "' --view posterior" + common, "b.exr"))
            .max_abs > 1e-2);
}

TEST_CASE("--azimuth and --elevation turn the eye about the centre; --zoom narrows the field; --fit frames") {
  test::TempDir dir;
  const std::string lps = write_nrrd(dir, "lps.nrrd", "left-posterior-superior");
  auto same = [&](const std::string& a, const std::string& b) {
    return diff_images(render(dir, a, "a.exr"), render(dir, b, "b.exr")).max_abs;
  };
  const std::string v = "'" + framed_scene(dir, "base.json", lps) + "' --background 0.1,0.2,0.3 ";
  // From the front the image's right is the patient's left: 90 degrees of azimuth is --view left
  CHECK(same(v + "--view anterior --azimuth 90", v + "--view left") <= 1e-6);
  CHECK(same(v + "--view anterior --azimuth -90", v + "--view right") <= 1e-6);
  // Elevation 90 from the front: the eye above, the top of the image toward the back (posterior)
  CHECK(same(v + "--view anterior --elevation 90",
             "'" + camera_scene(dir, "e.json", lps, {0, 0, 1}, {0, 1, 0}) + "' --background 0.1,0.2,0.3") <= 1e-6);
  // --zoom 2: tan(fov_y / 2) halved
  const double fov = 2 * std::atan(std::tan(15 * M_PI / 180) / 2) * 180 / M_PI;
  CHECK(same(v + "--view left --zoom 2",
             "'" + camera_scene(dir, "z.json", lps, {1, 0, 0}, {0, 0, 1}, ", \"fov_y\": " + num(fov)) +
                 "' --background 0.1,0.2,0.3") <= 1e-6);
  // --fit: an opaque sphere of radius 3 in a 33^3 box framed by its box: it spans the frame
  // (1 / 1.05 of the shorter side, to the margin), where a camera framing the box's bounding
  // sphere (view_height its diameter, 32 sqrt 3) shows it small
  const std::string ball = dir.write("ball.json", R"({"volume": {"generator": "sphere", "dims": [33, 33, 33],
      "dtype": "uint8", "value": 200, "center": [16, 16, 16], "radius": 3},
      "transfer": {"points": [[0, 1, 1, 1, 0], [100, 1, 1, 1, 0], [101, 1, 1, 1, 1]]},
      "camera": {"projection": "orthographic", "width": 40, "height": 40, "eye": [80, 64, 54], "center": [16, 16, 16],
                 "view_height": 55.42562584220407}})");
  auto covered = [](const Image& img) {
    int lo = img.width(), hi = -1;
    for (int x = 0; x < img.width(); ++x)
      if (img.pixel(x, img.height() / 2)[3] > 0.5f) lo = std::min(lo, x), hi = std::max(hi, x);
    return hi - lo + 1;
  };
  const int plain = covered(render(dir, "'" + ball + "' --view anterior", "p.exr"));
  const Image fit = render(dir, "'" + ball + "' --view anterior --fit", "f.exr");
  const int fitted = covered(fit);
  CHECK(plain < 12);
  CHECK(fitted >= 26);  // the sphere's 7 voxels of the fitted box's 8 units (a voxel each side), over 1.05
  CHECK(fit.pixel(0, 20)[3] == 0.0f);  // inside the frame
  CHECK(fit.pixel(39, 20)[3] == 0.0f);
  // Bad values: exit 1, nothing written
  const std::string out = " -o '" + dir.file("bad.exr") + "'";
  for (const Refused& c : std::vector<Refused>{
           {"--view front", "--view: unknown view 'front', expected one of: anterior, posterior, left, right"},
           {"--zoom 0", "--zoom: expected a factor from 0.01 to 100"},
           {"--zoom 1000", "--zoom: expected a factor from 0.01 to 100"},
           {"--azimuth east", "--azimuth"},
           {"--elevation nan", "expected finite degrees"}}) {
    const Run r = run_cli("render -q " + v + c.args + out);
    INFO(c.args, ": ", r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(c.message) != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("bad.exr")));
}

TEST_CASE("--passes N averages the frame and N jittered passes (seeds 1 to N), as volcast view does") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "marschner-lobb", "dims": [12, 12, 12]},
      "transfer": {"points": [[0, 1, 0.5, 0.2, 0], [1, 0.2, 0.5, 1, 0.6]]}, "render": {"step": 1.7},
      "camera": {"width": 16, "height": 12}})");
  const Image averaged = render(dir, "'" + scene + "' --passes 3", "avg.exr");
  std::vector<Image> passes{render(dir, "'" + scene + "'", "p0.exr")};
  for (int k = 1; k <= 3; ++k)
    passes.push_back(render(dir, "'" + scene + "' --quadrature jittered --seed " + std::to_string(k), "p.exr"));
  double worst = 0, spread = 0;
  for (std::size_t i = 0; i < averaged.rgba().size(); ++i) {
    double mean = 0;
    for (const Image& p : passes) mean += p.rgba()[i];
    mean /= double(passes.size());
    worst = std::max(worst, std::abs(mean - averaged.rgba()[i]));
    spread = std::max(spread, std::abs(double(passes[1].rgba()[i]) - passes[0].rgba()[i]));
  }
  CHECK(spread > 1e-3);     // the passes differ: the average is not any one of them
  CHECK(worst <= 1e-6);     // float rounding of the mean
  CHECK(averaged.metadata.numbers.at("passes") == 3);
  CHECK(averaged.depth() == passes[0].depth());  // Z: the first frame's
  CHECK(passes[0].metadata.numbers.count("passes") == 0);
  // Refused: out of range, or where a jittered pass cannot render
  const std::string out = " -o '" + dir.file("bad.exr") + "'";
  for (const Refused& c : std::vector<Refused>{
           {"--passes 300", "--passes"}, {"--passes -1", "--passes"}, {"--passes many", "--passes"},
           {"--passes 2 --classification preintegrated", "2 jittered passes (render.quadrature jittered) of this scene"}}) {
    const Run r = run_cli("render -q '" + scene + "' " + c.args + out);
    INFO(c.args, ": ", r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(c.message) != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("bad.exr")));
}

TEST_CASE("volcast diff --out writes |A - B|; a PNG is named as a PNG") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kRamp);
  const Image a = render(dir, "'" + scene + "'", "a.exr");
  const Image b = render(dir, "'" + scene + "' --colormap hot", "b.exr");
  const Run r = run_cli("diff '" + dir.file("a.exr") + "' '" + dir.file("b.exr") + "' --out '" + dir.file("d.exr") + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Image d = read_exr(dir.file("d.exr"));
  REQUIRE(d.width() == a.width());
  double largest = 0;
  for (std::size_t i = 0; i < d.rgba().size(); ++i) {
    CHECK(d.rgba()[i] == std::abs(a.rgba()[i] - b.rgba()[i]));
    largest = std::max(largest, double(d.rgba()[i]));
  }
  CHECK(largest > 0.01);
  CHECK(largest == doctest::Approx(diff_images(a, b).max_abs));
  for (std::size_t i = 0; i < d.depth().size(); ++i) CHECK(d.depth()[i] == 0.0f);  // one geometry: the same Z
  // A PNG, a bad --out: exit 1 naming the problem, nothing written
  REQUIRE(run_cli("render -q '" + scene + "' --png '" + dir.file("a.png") + "'").exit_code == 0);
  for (const Refused& c : std::vector<Refused>{
           {"'" + dir.file("a.png") + "' '" + dir.file("a.exr") + "' --out '" + dir.file("x.exr") + "'",
            "a.png: a PNG image; volcast diff compares OpenEXR images"},
           {"'" + dir.file("a.exr") + "' '" + dir.file("b.exr") + "' --out '" + dir.file("x.png") + "'",
            "--out '" + dir.file("x.png") + "': writes the difference as an OpenEXR image, named .exr"},
           {"'" + dir.file("a.exr") + "' '" + dir.file("b.exr") + "' --out '" + dir.file("a.exr") + "'", "a.exr"}}) {
    const Run bad = run_cli("diff " + c.args);
    INFO(c.args, ": ", bad.output);
    CHECK(bad.exit_code == 1);
    CHECK(bad.output.find("volcast: error: ") != std::string::npos);
    CHECK(bad.output.find(c.message) != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("x.exr")));
  CHECK_FALSE(test::file_exists(dir.file("x.png")));
  CHECK(diff_images(read_exr(dir.file("a.exr")), a).max_abs == 0);  // the input, untouched
}

}  // TEST_SUITE
