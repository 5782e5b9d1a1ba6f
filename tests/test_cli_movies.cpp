// volcast render's movies: -o OUT.mp4 / .webm / .gif with --frames writes one movie of every
// frame, through ffmpeg (apps/volcast_movie.cpp); ffprobe counts its frames and its first frame
// is the batch's first PNG (within the codec's loss). Refused before rendering, nothing written:
// one frame, a shard, no ffmpeg, a bad --fps; a failing ffmpeg leaves no movie and an existing
// file as it was.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "support/cli.h"
#include "support/devices.h"
#include "support/temp_dir.h"

TEST_SUITE("cli") {

namespace {

using volcast::test::Run;
using volcast::test::run_cli;

const char* kScene = R"({"volume": {"generator": "marschner-lobb", "dims": [24, 24, 24]},
  "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.9]]},
  "camera": {"width": 40, "height": 30}, "render": {"background": [0.1, 0.1, 0.2]}})";

// The output of a shell command (stdout), and whether it exited 0
std::string shell(const std::string& cmd, bool* ok = nullptr) {
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  if (ok) *ok = status == 0;
  return out;
}

bool have(const char* program) { return std::system((std::string("command -v ") + program + " >/dev/null 2>&1").c_str()) == 0; }

}  // namespace

TEST_CASE("-o OUT.mp4, .webm or .gif with --frames writes one movie of every frame, in order") {
  if (!have("ffmpeg") || !have("ffprobe")) {
    volcast::test::missing("ffmpeg and ffprobe (Debian package ffmpeg)");
    return;
  }
  volcast::test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string in_dir = "cd '" + dir.path() + "' &&";
  for (const char* name : {"orbit.mp4", "orbit.webm", "orbit.gif"}) {
    INFO(name);
    const Run r = run_cli("render -q '" + scene + "' --frames orbit:6 -o " + name + " --png f.png --fps 12", in_dir);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    // -> one movie, no numbered files of it, and the PNGs beside it
    CHECK_FALSE(volcast::test::file_exists(dir.file(std::string(name).insert(5, "_0000"))));
    CHECK(volcast::test::file_exists(dir.file("f_0005.png")));
    bool ok = false;
    const std::string probe = shell("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                    "stream=nb_read_frames,width,height -of csv=p=0 '" + dir.file(name) + "'", &ok);
    INFO(probe);
    REQUIRE(ok);
    int w = 0, h = 0, frames = 0;
    REQUIRE(std::sscanf(probe.c_str(), "%d,%d,%d", &w, &h, &frames) == 3);
    CHECK(w == 40);
    CHECK(h == 30);
    CHECK(frames == 6);
    // -> its first frame is the batch's first (the PNG), within the codec's loss
    REQUIRE(shell("ffmpeg -v error -y -i '" + dir.file(name) + "' -frames:v 1 -f rawvideo -pix_fmt rgb24 '" +
                  dir.file("first.rgb") + "' && ffmpeg -v error -y -i '" + dir.file("f_0000.png") +
                  "' -f rawvideo -pix_fmt rgb24 '" + dir.file("png.rgb") + "' && echo ok") == "ok\n");
    const std::string a = volcast::test::read_file(dir.file("first.rgb")), b = volcast::test::read_file(dir.file("png.rgb"));
    REQUIRE(a.size() == b.size());
    REQUIRE(a.size() == 40u * 30u * 3u);
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += std::abs(double((unsigned char)a[i]) - double((unsigned char)b[i]));
    CHECK(sum / double(a.size()) < 8);  // (mean over the bytes: H.264 at crf 18, VP9, a 256-colour GIF)
  }
}

TEST_CASE("a movie that cannot be made is refused before rendering, and a failed one leaves nothing") {
  volcast::test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string in_dir = "cd '" + dir.path() + "' &&";
  std::ofstream(dir.file("keep.mp4")) << "precious";
  struct Case {
    std::string env, args, message;
  };
  const std::vector<Case> cases = {
      {"", "-o keep.mp4", "-o 'keep.mp4': a movie is a batch of frames: give --frames"},
      {"", "-o keep.mp4 --frames orbit:4 --shard 0/2", "a movie holds every frame in order"},
      {"PATH=/nonexistent VOLCAST_FFMPEG=", "-o keep.mp4 --frames orbit:2",
       "writing a movie needs the ffmpeg program, found neither at $VOLCAST_FFMPEG nor on PATH (Debian: apt-get install ffmpeg)"},
      {"VOLCAST_FFMPEG=/nonexistent/ffmpeg", "-o keep.mp4 --frames orbit:2", "VOLCAST_FFMPEG '/nonexistent/ffmpeg' is not an executable"},
      {"", "-o keep.mp4 --frames orbit:2 --fps 0", "--fps"},
      {"", "-o keep.mp4 --frames orbit:2 --fps 500", "--fps"},
      // (before or after it took the frames: ffmpeg's exit races the writes)
      {"VOLCAST_FFMPEG=/bin/false", "-o keep.mp4 --frames orbit:2", "ffmpeg failed"},
      {"", "--png m.mp4 --frames orbit:2", "--png 'm.mp4': writes PNG images, named .png, not .mp4: volcast writes a movie as -o"},
  };
  for (const Case& c : cases) {
    const Run r = run_cli("render -q '" + scene + "' " + c.args, in_dir + " " + c.env);
    INFO(c.env, " ", c.args, ": ", r.output);
    CHECK(r.exit_code != 0);
    CHECK(r.output.find(c.message) != std::string::npos);
    if (c.env == "VOLCAST_FFMPEG=/bin/false") CHECK(r.output.find("(exit status 1)") != std::string::npos);
    CHECK(volcast::test::read_file(dir.file("keep.mp4")) == "precious");
  }
  for (const char* f : {"m.mp4", "m_0000.mp4", "keep_0000.mp4"}) CHECK_FALSE(volcast::test::file_exists(dir.file(f)));
}

}  // TEST_SUITE
