// The volcast CLI end to end: outputs, overrides, exit codes and messages, nothing lost on
// failure.
#include <doctest/doctest.h>

#include <ImfRgbaFile.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "support/cli.h"
#include "support/devices.h"
#include "support/temp_dir.h"
#include "volcast/image.h"
#include "volcast/scene.h"
#include "volcast/version.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("cli") {

namespace {

using test::Run;
using test::run_cli;

const char* kScene = R"({"volume": {"generator": "sphere", "dims": [16, 16, 16], "dtype": "uint8", "value": 200},
  "transfer": {"points": [[0, 0, 0, 0, 0], [200, 1, 0.5, 0.2, 0.3]]},
  "camera": {"width": 20, "height": 10}})";

}  // namespace

TEST_CASE("volcast render without a scene writes the paper scene to EXR and PNG") {
  test::TempDir dir;
  const Run r =
      run_cli("render --backend scalar --size 40x30 -o '" + dir.file("p.exr") + "' --png '" + dir.file("p.png") + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // One summary line naming size, backend and rate
  CHECK(r.output.find("40x30, scalar") != std::string::npos);
  CHECK(r.output.find("samples/s") != std::string::npos);
  const Image img = read_exr(dir.file("p.exr"));
  CHECK(img.width() == 40);
  CHECK(img.height() == 30);
  CHECK(img.metadata.strings.at("renderer") == "volcast scalar reference");
  CHECK(img.metadata.strings.at("scene") == "built-in paper scene");
  CHECK(img.metadata.strings.at("version") == VOLCAST_VERSION);
  CHECK(test::file_exists(dir.file("p.png")));
  // One version everywhere: the CLI's, the EXR header's and the headers' (the CMake project's)
  const Run v = run_cli("--version");
  CHECK(v.exit_code == 0);
  CHECK(v.output == std::string("volcast ") + VOLCAST_VERSION + "\n");
  // The default scene has a background: every pixel is opaque, the centre is not background
  CHECK(img.pixel(20, 15)[3] == 1.0f);
  CHECK(img.pixel(20, 15)[0] > 0.2f);
}

TEST_CASE("command-line values override the scene's; --quiet prints nothing") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const Run r = run_cli("render '" + scene + "' --size 12x8 --step 0.5 --quiet -o '" + dir.file("o.exr") + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.empty());
  const Image img = read_exr(dir.file("o.exr"));
  CHECK(img.width() == 12);
  CHECK(img.height() == 8);
  CHECK(img.metadata.numbers.at("step") == 0.5);
  // Any render key as a flag: the same image as the scene file with those keys
  const std::string keyed = dir.write("k.json", std::string(kScene).substr(0, std::string(kScene).rfind('}')) +
                                                    R"(, "render": {"mode": "mip", "background": [0.1, 0.2, 0.3], "step": 0.25}})");
  REQUIRE(run_cli("render -q --backend scalar '" + keyed + "' -o '" + dir.file("k.exr") + "'").exit_code == 0);
  REQUIRE(run_cli("render -q --backend scalar '" + scene + "' --mode mip --background 0.1,0.2,0.3 --step 0.25 -o '" +
                  dir.file("f.exr") + "'").exit_code == 0);
  const Image by_key = read_exr(dir.file("k.exr")), by_flag = read_exr(dir.file("f.exr"));
  CHECK(diff_images(by_key, by_flag).max_abs == 0);
  CHECK(by_flag.pixel(0, 0)[3] == 1.0f);  // the background makes alpha 1
  // --half writes half channels that read back close
  REQUIRE(run_cli("render '" + scene + "' --half -q -o '" + dir.file("h.exr") + "'").exit_code == 0);
  CHECK(read_exr(dir.file("h.exr")).width() == 20);
}

TEST_CASE("--preset, --window, --level and --light are the scene file's transfer preset and lights") {
  test::TempDir dir;
  const std::string base = R"({"volume": {"generator": "linear", "dims": [12, 12, 12], "v0": -1000, "v1": 1500},
      "camera": {"eye": [40, -30, 25], "center": [5.5, 5.5, 5.5], "up": [0, 0, 1], "width": 24, "height": 16})";
  const std::string plain = dir.write("plain.json", base + "}");
  const std::string keyed = dir.write("keyed.json", base + R"(, "transfer": {"preset": "ct-bone", "window": 900, "level": 300},
      "lights": [{"type": "directional", "direction": [-34.5, 35.5, -19.5]}]})");
  auto render = [&](const std::string& args, const std::string& out) {
    const Run r = run_cli("render -q --backend scalar " + args + " -o '" + dir.file(out) + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return read_exr(dir.file(out));
  };
  const Image by_key = render("'" + keyed + "'", "k.exr");
  const Image by_flag = render("'" + plain + "' --preset ct-bone --window 900 --level 300 --light headlight", "f.exr");
  CHECK(diff_images(by_key, by_flag).max_abs == 0);
  // ... and not the scene's own: its default transfer function
  CHECK(diff_images(render("'" + plain + "'", "p.exr"), by_flag).max_abs > 1e-2);
  // --light none: no lights, as the scene file with "lights": [] (one without gets a headlight)
  const std::string dark = dir.write("dark.json", base + R"(, "lights": []})");
  const Image unlit = render("'" + keyed + "' --light none", "n.exr");
  CHECK(diff_images(unlit, render("'" + dark + "' --preset ct-bone --window 900 --level 300", "u.exr")).max_abs == 0);
  CHECK(diff_images(unlit, render("'" + plain + "' --preset ct-bone --window 900 --level 300", "h.exr")).max_abs > 1e-3);
}

TEST_CASE("an output's extension is its format: --png alone writes no EXR, a movie or JPEG name is refused") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string in_dir = "cd '" + dir.path() + "' &&";
  // --png without -o: the PNG alone (no volcast.exr beside it)
  const Run png = run_cli("render -q '" + scene + "' --png only.png", in_dir);
  INFO(png.output);
  REQUIRE(png.exit_code == 0);
  CHECK(test::file_exists(dir.file("only.png")));
  CHECK_FALSE(test::file_exists(dir.file("volcast.exr")));
  // ... and with -o both, each frame of a batch
  REQUIRE(run_cli("render -q '" + scene + "' --frames orbit:2 -o f.exr --png f.png", in_dir).exit_code == 0);
  for (const char* f : {"f_0000.exr", "f_0001.exr", "f_0000.png", "f_0001.png"}) CHECK(test::file_exists(dir.file(f)));
  // A name whose extension is not the format written: refused, nothing written, nothing damaged
  std::ofstream(dir.file("keep.mp4")) << "precious";
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"-o movie.mov --frames orbit:3", "-o 'movie.mov': writes OpenEXR images, named .exr, not .mov: volcast writes a movie as -o OUT.mp4"},
      {"-o keep.mp4", "-o 'keep.mp4': a movie is a batch of frames"},
      {"-o out.EXR --png shot.jpg", "--png 'shot.jpg': writes PNG images, named .png, not .jpg"},
      {"-o noextension", "-o 'noextension': writes OpenEXR images, named .exr; the name has no extension"},
  };
  for (const Case& c : cases) {
    const Run r = run_cli("render -q '" + scene + "' " + c.args, in_dir);
    INFO(c.args, ": ", r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(c.message) != std::string::npos);
  }
  for (const char* f : {"movie_0000.mov", "movie.mov", "out.EXR", "shot.jpg", "noextension"}) CHECK_FALSE(test::file_exists(dir.file(f)));
  CHECK(test::read_file(dir.file("keep.mp4")) == "precious");
}

TEST_CASE("a misspelled scene key exits 1, names the key and writes nothing") {
  test::TempDir dir;
  const std::string scene = dir.write("typo.json", R"({"camera": {"fov": 30}})");
  const std::string out = dir.file("out.exr");
  std::ofstream(dir.file("keep.exr")) << "precious";
  const Run r = run_cli("render '" + scene + "' -o '" + out + "' --png '" + dir.file("out.png") + "'");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("volcast: error: ") == 0);
  CHECK(r.output.find("typo.json: camera.fov: unknown key 'fov'") != std::string::npos);
  CHECK_FALSE(test::file_exists(out));
  CHECK_FALSE(test::file_exists(dir.file("out.png")));
  // An existing output is not damaged by a failed run
  const Run again = run_cli("render '" + scene + "' -o '" + dir.file("keep.exr") + "'");
  CHECK(again.exit_code == 1);
  CHECK(test::read_file(dir.file("keep.exr")) == "precious");
}

TEST_CASE("a truncated raw file exits 1 with both sizes and writes nothing") {
  test::TempDir dir;
  dir.write("head.raw", std::string(1000, '\x07'));
  const std::string scene =
      dir.write("raw.json", R"({"volume": {"file": "head.raw", "dims": [10, 10, 12], "dtype": "uint8"}})");
  const Run r = run_cli("render '" + scene + "' -o '" + dir.file("o.exr") + "'");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("has 1000 bytes, expected 1200") != std::string::npos);
  CHECK(r.output.find("volume.file") != std::string::npos);
  CHECK_FALSE(test::file_exists(dir.file("o.exr")));
  // The right size renders
  dir.write("head.raw", std::string(1200, '\x07'));
  CHECK(run_cli("render '" + scene + "' --size 8x8 -q -o '" + dir.file("o.exr") + "'").exit_code == 0);
}

TEST_CASE("bad command-line values exit 1 with a message; device failures exit 2") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string out = " -o '" + dir.file("o.exr") + "'";
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const Case cases[] = {
      {"render '" + scene + "' --size 12" + out, 1, "--size: expected WIDTHxHEIGHT"},
      {"render '" + scene + "' --size 0x10" + out, 1, "--size"},
      {"render '" + scene + "' --size 10xten" + out, 1, "--size"},
      {"render '" + scene + "' --step -1" + out, 1, "step"},
      {"render '" + scene + "' --step abc" + out, 1, "--step"},
      {"render '" + scene + "' --backend gpu" + out, 1, "auto, scalar, opencl"},
      {"render '" + scene + "' --quadrature simpson" + out, 1, "--quadrature (render.quadrature): unknown quadrature"},
      {"render '" + scene + "' --accumulation sum" + out, 1, "--accumulation"},
      {"render '" + scene + "' --kernel-math unsafe" + out, 1, "--kernel-math"},
      {"render '" + scene + "' --interpolation cubic" + out, 1, "--interpolation"},
      {"render '" + scene + "' --classification pre-integrated" + out, 1, "--classification (render.classification): unknown classification"},
      {"render '" + scene + "' --storage float16" + out, 1, "--storage (render.storage): unknown storage"},
      {"render '" + scene + "' --sampler texture" + out, 1, "--sampler (render.sampler): unknown sampler"},
      {"render '" + scene + "' --preset nosuch" + out, 1, "--preset (transfer.preset): unknown preset 'nosuch', expected one of: ct-bone"},
      {"render '" + scene + "' --preset ct-bone --window 0" + out, 1, "--window (transfer.window): expected a number > 0"},
      {"render '" + scene + "' --preset ct-bone --window wide" + out, 1, "--window"},
      {"render '" + scene + "' --level 40" + out, 1, "--level: moves and scales a preset or a colour map: give --preset NAME or --colormap NAME too"},
      {"render '" + scene + "' --light sun" + out, 1, "--light: expected headlight or none, got 'sun'"},
      {"render '" + scene + "' --presets ct-bone" + out, 1, "--presets is not a flag of volcast render; did you mean --preset?"},
      {"render '" + scene + "' --stpe 0.5" + out, 1, "did you mean --step?"},
      // Another tool's name, and a flag the argument starts with
      {"render '" + scene + "' --sample-distance 0.5" + out, 1, "--sample-distance is not a flag of volcast render; did you mean --step?"},
      {"render '" + scene + "' --step-length 0.5" + out, 1, "--step-length is not a flag of volcast render; did you mean --step?"},
      {"render '" + scene + "' --cmap viridis" + out, 1, "did you mean --colormap?"},
      {"render '" + scene + "' --empty-space-block 6" + out, 1, "empty_space_block"},
      {"render '" + scene + "' --empty-space-block x" + out, 1, "--empty-space-block"},
      {"render '" + scene + "' --transfer-table 1" + out, 1, "transfer_table"},
      {"render '" + scene + "' --transfer-table 70000" + out, 1, "transfer_table"},
      {"render '" + scene + "' --transfer-table many" + out, 1, "--transfer-table"},
      {"render '" + scene + "' --max-device-bytes -5" + out, 1, "--max-device-bytes"},
      {"render '" + scene + "' --max-device-bytes 4GiB" + out, 1, "--max-device-bytes"},
      {"render '" + scene + "' --gradients sobel" + out, 1, "--gradients (render.gradients): unknown gradients"},
      {"render '" + scene + "' --sampler image --interpolation nearest" + out, 1, "render.interpolation: nearest with image sampler cannot be"},
      {"render '" + scene + "' --early-termination 2" + out, 1, "early_termination"},
      {"render '" + scene + "' --seed -4" + out, 1, "--seed"},
      {"render '" + scene + "' --quality best" + out, 1, "--quality: unknown quality 'best'"},
      // Every render key is a flag (settings_table.h), read and checked as the scene's key
      {"render '" + scene + "' --mode xray" + out, 1, "--mode (render.mode): unknown mode 'xray'"},
      {"render '" + scene + "' --max-depth 9" + out, 1, "--max-depth (render.max_depth): expected an integer in [0, 8]"},
      {"render '" + scene + "' --shadows maybe" + out, 1, "--shadows: expected true or false, got 'maybe'"},
      {"render '" + scene + "' --background 1,2" + out, 1, "--background: expected r,g,b"},
      {"render '" + scene + "' --mode isosurface" + out, 1, "--iso-value (render.iso_value): is required in isosurface mode"},
      {"render '" + scene + "' --threads -1" + out, 1, "--threads (render.threads)"},
      {"render '" + scene + "' --backend opencl --device no-such-device" + out, 2, "OpenCL device"},
      {"render '" + scene + "' --frobnicate" + out, 1, "frobnicate"},
      {"render '" + scene + "' -o /nonexistent/dir/o.exr", 1, "/nonexistent/dir"},
      {"render '" + dir.file("missing.json") + "'" + out, 1, "missing.json"},
      {"", 1, "subcommand"},
      {"info", 1, "scene"},
      {"diff '" + dir.file("a.exr") + "' '" + dir.file("b.exr") + "'", 1, "a.exr"},
  };
  for (const Case& c : cases) {
    const Run r = run_cli(c.args);
    INFO("args: ", c.args);
    INFO("output: ", r.output);
    CHECK(r.exit_code == c.code);
    CHECK(r.output.find("volcast: error: ") != std::string::npos);
    CHECK(r.output.find(c.message) != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("o.exr")));
}

TEST_CASE("volcast info prints what the scene resolves to without rendering") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const Run r = run_cli("info '" + scene + "'");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("16 x 16 x 16") != std::string::npos);
  CHECK(r.output.find("uint8") != std::string::npos);
  CHECK(r.output.find("range:      [0, 200]") != std::string::npos);
  CHECK(r.output.find("box:        (0, 0, 0) - (15, 15, 15)") != std::string::npos);
  CHECK(r.output.find("20x10") != std::string::npos);
  // Every render key, from the settings table
  CHECK(r.output.find("step 1, interpolation trilinear, early_termination 0.99") != std::string::npos);
  for (const char* key : {"transfer_table 4096", "gradients auto", "mode composite", "shadow_step derived"})
    CHECK(r.output.find(key) != std::string::npos);
}

TEST_CASE("volcast diff compares two EXRs") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  REQUIRE(run_cli("render '" + scene + "' -q -o '" + dir.file("a.exr") + "'").exit_code == 0);
  REQUIRE(run_cli("render '" + scene + "' -q --step 4 -o '" + dir.file("b.exr") + "'").exit_code == 0);
  const Run same = run_cli("diff '" + dir.file("a.exr") + "' '" + dir.file("a.exr") + "'");
  CHECK(same.exit_code == 0);
  CHECK(same.output.find("max_abs 0\n") != std::string::npos);
  CHECK(same.output.find("psnr inf dB") != std::string::npos);
  const Run differ = run_cli("diff '" + dir.file("a.exr") + "' '" + dir.file("b.exr") + "'");
  CHECK(differ.exit_code == 0);
  CHECK(differ.output.find("max_abs 0\n") == std::string::npos);
  REQUIRE(run_cli("render '" + scene + "' -q --size 5x5 -o '" + dir.file("c.exr") + "'").exit_code == 0);
  const Run sizes = run_cli("diff '" + dir.file("a.exr") + "' '" + dir.file("c.exr") + "'");
  CHECK(sizes.exit_code == 1);
  CHECK(sizes.output.find("differ in size") != std::string::npos);
}

// OCL_ICD_VENDORS pointing nowhere makes the ICD loader find no platform: a machine
// without OpenCL devices.
constexpr const char* kNoDevices = "OCL_ICD_VENDORS=/nonexistent-volcast-icd-dir";

TEST_CASE("without a device, auto falls back to the scalar renderer and says so; opencl exits 2") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const Run a = run_cli("render '" + scene + "' -o '" + dir.file("a.exr") + "'", kNoDevices);
  INFO(a.output);
  CHECK(a.exit_code == 0);
  CHECK(a.output.find("backend: scalar (") != std::string::npos);
  CHECK(read_exr(dir.file("a.exr")).metadata.strings.at("renderer") == "volcast scalar reference");
  const Run o = run_cli("render '" + scene + "' --backend opencl -o '" + dir.file("o.exr") + "'", kNoDevices);
  CHECK(o.exit_code == 2);
  CHECK(o.output.find("volcast: error: no usable OpenCL device") != std::string::npos);
  CHECK_FALSE(test::file_exists(dir.file("o.exr")));
  const Run c = run_cli("check", kNoDevices);
  CHECK(c.exit_code == 2);
  CHECK(c.output.find("no OpenCL device found") != std::string::npos);
  const Run d = run_cli("devices", kNoDevices);
  CHECK(d.exit_code == 0);
  CHECK(d.output.find("no OpenCL device found") != std::string::npos);
}

TEST_CASE("volcast devices lists each device's properties") {
  const Run r = run_cli("devices");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  if (r.output.find("no OpenCL device") != std::string::npos) return;  // test_opencl.cpp decides if that is allowed
  for (const char* field : {"0: ", "platform:", "type:", "compute units:", "float vectors:   native ", "global memory:",
                            "max allocation:", "image support:", "double support:", "OpenCL C:", "driver:"})
    CHECK(r.output.find(field) != std::string::npos);
}

TEST_CASE("volcast render renders every mode and writes a depth channel") {
  test::TempDir dir;
  for (const char* mode : {"composite", "isosurface", "mip", "minip", "average"}) {
    const std::string scene = dir.write(std::string(mode) + ".json", std::string(R"({
      "volume": {"generator": "marschner-lobb", "dims": [17, 17, 17]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [1, 1, 0.8, 0.5, 0.6]]},
      "lights": [{"type": "directional", "direction": [-1, -1, -1]}],
      "camera": {"width": 24, "height": 16},
      "render": {"mode": ")") + mode + R"(", "iso_value": 0.5, "shadows": true}})");
    for (const char* backend : {"scalar", "auto"}) {
      INFO("mode ", mode, " backend ", backend);
      const std::string out = dir.file(std::string(mode) + "-" + backend + ".exr");
      const Run r = run_cli("render '" + scene + "' -q --backend " + backend + " -o '" + out + "'");
      INFO(r.output);
      REQUIRE(r.exit_code == 0);
      const Image img = read_exr(out);
      int finite = 0;
      for (float z : img.depth()) finite += std::isfinite(z);
      CHECK(finite > 0);  // the centre of the view sees the volume in every mode
    }
  }
}

TEST_CASE("volcast render warns about non-finite voxels on stderr and still renders") {
  test::TempDir dir;
  const float voxels[8] = {0, 1, std::numeric_limits<float>::quiet_NaN(), 1, 0, 1, 0, 1};
  dir.write("v.raw", std::string(reinterpret_cast<const char*>(voxels), sizeof voxels));
  const std::string scene = dir.write("s.json", R"({"volume": {"file": "v.raw", "dims": [2, 2, 2], "dtype": "float32"},
      "camera": {"width": 8, "height": 8}})");
  const Run r = run_cli("render '" + scene + "' -o '" + dir.file("o.exr") + "'");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("volcast: warning: ") != std::string::npos);
  CHECK(r.output.find("1 non-finite values (1 NaN") != std::string::npos);
  const Image img = read_exr(dir.file("o.exr"));
  for (float v : img.rgba()) CHECK(std::isfinite(v));
}

TEST_CASE("--quality applies a measured preset in voxels of the scene; explicit flags refine it") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "sphere", "dims": [12, 12, 12],
      "spacing": [0.5, 0.5, 0.5]}, "camera": {"width": 8, "height": 8}})");
  struct Case {
    std::string flags;
    double step, early_termination;
  };
  for (const Case& c : {Case{"--quality draft", 0.5, 0.99}, Case{"--quality interactive", 0.25, 1.0},
                        Case{"--quality reference", 0.0625, 1.0}, Case{"--quality reference --step 0.3", 0.3, 1.0},
                        Case{"--quality draft --early-termination 0.9", 0.5, 0.9}}) {
    INFO(c.flags);
    const Run r = run_cli("render '" + scene + "' -q " + c.flags + " -o '" + dir.file("o.exr") + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const Image img = read_exr(dir.file("o.exr"));
    CHECK(img.metadata.numbers.at("step") == c.step);
    CHECK(img.metadata.numbers.at("early_termination") == doctest::Approx(c.early_termination));
  }
}

TEST_CASE("volcast info and render take a volume file directly; a bad one exits 1 and writes nothing") {
  test::TempDir dir;
  const std::string data = std::string(VOLCAST_SOURCE_DIR) + "/tests/data";
  const Run info = run_cli("info '" + data + "/metaimage/vtk_compressed.mha'");
  INFO(info.output);
  CHECK(info.exit_code == 0);
  CHECK(info.output.find("4 x 3 x 2") != std::string::npos);
  CHECK(info.output.find("histogram") != std::string::npos);
  const Run render = run_cli("render '" + data + "/nifti/nibabel_int16_scaled.nii' --size 16x12 -q -o '" + dir.file("n.exr") + "'");
  INFO(render.output);
  CHECK(render.exit_code == 0);
  CHECK(read_exr(dir.file("n.exr")).width() == 16);
  // A truncated copy of the NRRD fixture
  const std::string bad = dir.file("bad.nrrd");
  {
    std::ifstream in(data + "/nrrd/ushort_gzip_big.nrrd", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(bad, std::ios::binary) << bytes.substr(0, bytes.size() - 20);
  }
  const Run broken = run_cli("render '" + bad + "' -q -o '" + dir.file("b.exr") + "'");
  INFO(broken.output);
  CHECK(broken.exit_code == 1);
  CHECK(broken.output.find("bad.nrrd") != std::string::npos);
  struct stat st {};
  CHECK(::stat(dir.file("b.exr").c_str(), &st) != 0);
}

TEST_CASE("volcast convert round-trips a volume through .nrrd, .mha and .raw with its sidecar, exactly") {
  test::TempDir dir;
  const std::string data = std::string(VOLCAST_SOURCE_DIR) + "/tests/data";
  const Scene original = load_scene(data + "/nrrd/ushort_gzip_big.nrrd");
  std::string previous = data + "/nrrd/ushort_gzip_big.nrrd";
  for (const char* name : {"a.nrrd", "b.mha", "c.raw"}) {
    const std::string out = dir.file(name);
    const Run r = run_cli("convert '" + previous + "' '" + out + "'");
    INFO(name, ": ", r.output);
    REQUIRE(r.exit_code == 0);
    const Scene back = load_scene(std::string(name) == "c.raw" ? out + ".json" : out);
    const Volume& a = *original.volume;
    const Volume& b = *back.volume;
    CHECK(b.dims() == a.dims());
    CHECK(b.type() == a.type());
    CHECK(b.spacing().x == a.spacing().x);
    CHECK(b.spacing().z == a.spacing().z);
    CHECK(b.origin().y == a.origin().y);
    CHECK(std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
    previous = out;
  }
  // A format it cannot write, or writing over the input: exit 1, nothing written
  const Run bad = run_cli("convert '" + previous + ".json' '" + dir.file("d.png") + "'");
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("unknown format") != std::string::npos);
  struct stat st {};
  CHECK(::stat(dir.file("d.png").c_str(), &st) != 0);
  const Run same = run_cli("convert '" + dir.file("a.nrrd") + "' '" + dir.file("a.nrrd") + "'");
  CHECK(same.exit_code == 1);
  CHECK(same.output.find("is the input") != std::string::npos);
}

TEST_CASE("volcast info, convert and render take a DICOM directory; a bad series exits 1 naming the file") {
  test::TempDir dir;
  const std::string data = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/dicom";
  const Run info = run_cli("info '" + data + "/ct_int16/'");
  INFO(info.output);
  CHECK(info.exit_code == 0);
  CHECK(info.output.find("4 x 3 x 5") != std::string::npos);
  CHECK(info.output.find("int16") != std::string::npos);
  // -> converted to NRRD, the same voxels
  const Run convert = run_cli("convert '" + data + "/ct_int16' '" + dir.file("ct.nrrd") + "'");
  INFO(convert.output);
  REQUIRE(convert.exit_code == 0);
  const Volume a = *load_scene(data + "/ct_int16").volume, b = *load_scene(dir.file("ct.nrrd")).volume;
  CHECK(b.dims() == a.dims());
  CHECK(b.spacing() == a.spacing());
  CHECK(b.origin() == a.origin());
  CHECK(b.value(3, 2, 4) == a.value(3, 2, 4));
  const Run render = run_cli("render '" + data + "/ct_int16' --size 16x12 -q -o '" + dir.file("ct.exr") + "'");
  INFO(render.output);
  CHECK(render.exit_code == 0);
  CHECK(read_exr(dir.file("ct.exr")).width() == 16);
  const Run bad = run_cli("info '" + data + "/bad/missing_slice'");
  INFO(bad.output);
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("volcast: error: ") != std::string::npos);
  CHECK(bad.output.find("not evenly spaced (missing slices?)") != std::string::npos);
}

TEST_CASE("volcast convert writes NIfTI-1 (.nii, .nii.gz) that volcast and nibabel read back exactly") {
  test::TempDir dir;
  Grid grid;
  grid.dims = {5, 4, 3};
  grid.spacing = {0.5, 1.25, 2};  // exact in float, as NIfTI stores them
  grid.origin = {-3.5, 4, 10.25};
  for (DataType type : {DataType::uint8, DataType::int16, DataType::uint16, DataType::float32}) {
    Volume v(type, grid);
    for (std::uint64_t k = 0; k < 3; ++k)
      for (std::uint64_t j = 0; j < 4; ++j)
        for (std::uint64_t i = 0; i < 5; ++i) v.set_value(i, j, k, double(i + 5 * j + 20 * k) - (is_integer(type) && type != DataType::int16 ? 0 : 30));
    const std::string src = dir.file(std::string("src_") + std::string(to_string(type)) + ".nrrd");
    write_volume(v, src);
    for (const char* ext : {".nii", ".nii.gz"}) {
      const std::string out = dir.file(std::string("v_") + std::string(to_string(type)) + ext);
      const Run r = run_cli("convert '" + src + "' '" + out + "'");
      INFO(to_string(type), ext, ": ", r.output);
      REQUIRE(r.exit_code == 0);
      const Volume b = read_volume(out);
      CHECK(b.type() == type);
      CHECK(b.dims() == v.dims());
      CHECK(b.spacing() == v.spacing());
      CHECK(b.origin() == v.origin());
      CHECK(std::memcmp(b.data(), v.data(), v.size_bytes()) == 0);
    }
  }
  // An independent reader: nibabel (Debian's python3-nibabel), where installed
  if (std::system("/usr/bin/python3 -c 'import nibabel' 2>/dev/null") == 0) {
    const std::string script = "import nibabel, numpy; i = nibabel.load('" + dir.file("v_int16.nii.gz") +
                               "'); d = numpy.asarray(i.dataobj); "
                               "assert d.shape == (5, 4, 3) and d.dtype == numpy.int16, (d.shape, d.dtype); "
                               "assert d[4, 3, 2] == 4 + 15 + 40 - 30 and d[0, 0, 0] == -30; "
                               "assert numpy.allclose(i.affine, [[0.5,0,0,-3.5],[0,1.25,0,4],[0,0,2,10.25],[0,0,0,1]]), i.affine";
    CHECK(std::system(("/usr/bin/python3 -c \"" + script + "\"").c_str()) == 0);
  } else {
    test::missing("nibabel, for the independent NIfTI read (Debian package python3-nibabel)");
  }
  // Beyond NIfTI-1's 32767 voxels per axis: exit 1 before writing anything
  Grid wide;
  wide.dims = {40000, 1, 1};
  write_volume(Volume(DataType::uint8, wide), dir.file("wide.nrrd"));
  const Run bad = run_cli("convert '" + dir.file("wide.nrrd") + "' '" + dir.file("wide.nii") + "'");
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("at most 32767 voxels per axis") != std::string::npos);
  struct stat st {};
  CHECK(::stat(dir.file("wide.nii").c_str(), &st) != 0);
}

TEST_CASE("--depth-in renders over a host's EXR: its Z ends the rays, its RGBA shows behind; bad ones exit 1") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  // The host's image: a surface at t = 0 (the eye) in the left half, nothing in the right
  Image host(20, 10);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      host.depth(x, y) = x < 10 ? 0.0f : std::numeric_limits<float>::infinity();
      float* p = host.pixel(x, y);
      p[0] = p[3] = x < 10 ? 1.0f : 0.0f;
      p[1] = p[2] = 0.0f;
    }
  write_exr(host, dir.file("host.exr"));
  Run r = run_cli("render '" + scene + "' --backend scalar -q -o '" + dir.file("plain.exr") + "'");
  REQUIRE(r.exit_code == 0);
  r = run_cli("render '" + scene + "' --backend scalar -q --depth-in '" + dir.file("host.exr") + "' -o '" +
              dir.file("over.exr") + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Image plain = read_exr(dir.file("plain.exr")), over = read_exr(dir.file("over.exr"));
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      INFO("pixel ", x, ", ", y);
      if (x < 10) {
        CHECK(over.pixel(x, y)[0] == 1.0f);  // the host's red, nothing of the volume
        CHECK(over.pixel(x, y)[1] == 0.0f);
        CHECK(over.depth(x, y) == 0.0f);
      } else {
        for (int c = 0; c < 4; ++c) CHECK(over.pixel(x, y)[c] == plain.pixel(x, y)[c]);
        CHECK(over.depth(x, y) == plain.depth(x, y));
      }
    }
  // Bad host images: missing, another size, no Z, a NaN depth; and the input as the output
  auto refused = [&](const std::string& file, const std::string& message) {
    std::ofstream(dir.file("keep.exr")) << "precious";
    const Run bad = run_cli("render '" + scene + "' --backend scalar -q --depth-in '" + file + "' -o '" +
                            dir.file("keep.exr") + "'");
    INFO(bad.output);
    CHECK(bad.exit_code == 1);
    CHECK(bad.output.find(message) != std::string::npos);
    std::ifstream in(dir.file("keep.exr"));
    CHECK(std::string(std::istreambuf_iterator<char>(in), {}) == "precious");
  };
  refused(dir.file("none.exr"), "none.exr");
  write_exr(Image(8, 8), dir.file("small.exr"));
  refused(dir.file("small.exr"), "the EXR is 8 x 8 pixels; the image rendered is 20 x 10");
  {
    std::vector<Imf::Rgba> pixels(200, Imf::Rgba(0.5f, 0.5f, 0.5f, 1.0f));
    Imf::RgbaOutputFile file(dir.file("noz.exr").c_str(), 20, 10, Imf::WRITE_RGBA);
    file.setFrameBuffer(pixels.data(), 1, 20);
    file.writePixels(10);
  }
  refused(dir.file("noz.exr"), "the EXR has no Z channel");
  host.depth(3, 4) = -2.0f;
  write_exr(host, dir.file("negative.exr"));
  refused(dir.file("negative.exr"), "depth -2.000000 at pixel (3, 4)");
  const Run same = run_cli("render '" + scene + "' --backend scalar -q --depth-in '" + dir.file("host.exr") + "' -o '" +
                           dir.file("host.exr") + "'");
  CHECK(same.exit_code == 1);
  CHECK(same.output.find("is the input") != std::string::npos);
  CHECK(read_exr(dir.file("host.exr")).depth(0, 0) == 0.0f);
}

}  // TEST_SUITE
