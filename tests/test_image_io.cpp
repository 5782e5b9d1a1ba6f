// EXR round trips, atomic writes, PNG previews and image comparison.
#include <doctest/doctest.h>

#include <png.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <vector>

#include "support/devices.h"
#include "support/processes.h"
#include "support/scenes.h"
#include "support/backends.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "io/srgb.h"
#include "volcast/image.h"

using namespace volcast;

TEST_SUITE("image io") {

using test::in_child;
using test::names_in;

namespace {

// An image whose pixels exercise the float range: HDR, tiny, negative zero, exact 1.
Image sample_image() {
  Image img(7, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) {
      float* p = img.pixel(x, y);
      p[0] = float(x) * 1.37f + float(y) * 1e-7f;
      p[1] = std::ldexp(1.0f, -x * 5 - y);
      p[2] = x == 0 ? -0.0f : 12345.678f / float(x + y);
      p[3] = float(x + y) / 10.0f;
    }
  img.metadata.strings["renderer"] = "test";
  img.metadata.strings["device"] = "none";
  img.metadata.numbers["step"] = 0.3;
  img.metadata.numbers["render_time_s"] = 1.0 / 3.0;
  return img;
}

}  // namespace

TEST_CASE("an EXR round trip keeps float pixels bit-exact and the metadata") {
  test::TempDir dir;
  const Image img = sample_image();
  const std::string path = dir.file("out.exr");
  write_exr(img, path);
  const Image back = read_exr(path);
  REQUIRE(back.width() == 7);
  REQUIRE(back.height() == 5);
  CHECK(std::memcmp(back.rgba().data(), img.rgba().data(), img.rgba().size() * sizeof(float)) == 0);
  CHECK(back.metadata.strings == img.metadata.strings);
  CHECK(back.metadata.numbers == img.metadata.numbers);
}

TEST_CASE("a half EXR keeps pixels to half precision") {
  test::TempDir dir;
  Image img(3, 2);
  for (std::size_t i = 0; i < img.rgba().size(); ++i) img.rgba()[i] = 0.1f * float(i);
  write_exr(img, dir.file("h.exr"), ExrPixelType::half);
  const Image back = read_exr(dir.file("h.exr"));
  for (std::size_t i = 0; i < img.rgba().size(); ++i)
    CHECK(back.rgba()[i] == doctest::Approx(img.rgba()[i]).epsilon(1e-3));
}

TEST_CASE("a failed EXR write leaves an existing file untouched and no temporary behind") {
  test::TempDir dir;
  const std::string path = dir.file("keep.exr");
  std::ofstream(path) << "precious";
  // An empty image cannot be written
  CHECK_THROWS_AS(write_exr(Image(), path), RuntimeError);
  CHECK(test::read_file(path) == "precious");
  // A directory that cannot be written (a file in the way): refused before writing
  CHECK_THROWS_WITH_AS(write_exr(sample_image(), dir.file("keep.exr/sub.exr")), doctest::Contains("Not a directory"),
                       InputError);
  CHECK(test::read_file(path) == "precious");
  // Only the one file is in the directory: no temporary left over
  const std::string listing = dir.file("listing");
  CHECK(std::system(("ls -A '" + dir.path() + "' > '" + listing + "'").c_str()) == 0);
  CHECK(test::read_file(listing) == "keep.exr\nlisting\n");
}

TEST_CASE("a successful EXR write replaces an existing file") {
  test::TempDir dir;
  const std::string path = dir.file("x.exr");
  std::ofstream(path) << "old";
  write_exr(sample_image(), path);
  CHECK(read_exr(path).width() == 7);
  struct stat st {};
  REQUIRE(stat(path.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) != 0600);  // the temporary's mkstemp mode does not leak out
}

TEST_CASE("reading a missing or corrupt EXR is an InputError naming the file") {
  test::TempDir dir;
  CHECK_THROWS_WITH_AS(read_exr(dir.file("none.exr")), doctest::Contains("none.exr"), InputError);
  dir.write("bad.exr", "this is not an exr");
  CHECK_THROWS_WITH_AS(read_exr(dir.file("bad.exr")), doctest::Contains("bad.exr"), InputError);
  // A truncated real file
  write_exr(sample_image(), dir.file("t.exr"));
  const std::string whole = test::read_file(dir.file("t.exr"));
  dir.write("trunc.exr", whole.substr(0, whole.size() / 2));
  CHECK_THROWS_AS(read_exr(dir.file("trunc.exr")), InputError);
}

namespace {

// `from` with its data window's far corner (box2i: xMin, yMin, xMax, yMax) moved to (max_x, max_y)
std::string patched_exr(const test::TempDir& dir, const std::string& from, std::int32_t max_x, std::int32_t max_y,
                        const std::string& name) {
  std::string bytes = test::read_file(from);
  const std::string key("dataWindow\0box2i\0", 17);
  const std::size_t at = bytes.find(key);
  REQUIRE(at != std::string::npos);
  std::memcpy(&bytes[at + key.size() + 4 + 8], &max_x, 4);
  std::memcpy(&bytes[at + key.size() + 4 + 12], &max_y, 4);
  return dir.write(name, bytes);
}

}  // namespace

TEST_CASE("an EXR claiming more pixels than its file holds is refused from its header and chunk table, unallocated") {
  test::TempDir dir;
  const std::string small = dir.file("small.exr");
  write_exr(Image(4, 4), small);
  const std::uint64_t small_size = test::read_file(small).size();
  // 20000 x 20000: 4e8 pixels, beyond the 2^28 volcast reads and writes, whatever the budget
  const std::string big = patched_exr(dir, small, 19999, 19999, "big.exr");
  CHECK_THROWS_WITH_AS(read_exr(big),
                       doctest::Contains(("cannot read EXR '" + big + "': it is 20000 x 20000 pixels; volcast reads and "
                                          "writes EXRs of 1 to 65536 pixels a side and at most 268435456 (2^28) pixels")
                                             .c_str()),
                       InputError);
  // 64 x 16000 (20 MB of image, within every limit) in 1000 chunks of 16 lines (ZIP): the
  // offset table and the chunks' 8-byte leaders alone take 16000 bytes, more than the file
  const std::string tall = patched_exr(dir, small, 63, 15999, "tall.exr");
  CHECK_THROWS_WITH_AS(read_exr(tall),
                       doctest::Contains(("the header declares 64 x 16000 pixels in 1000 chunks, whose offset table and "
                                          "chunk leaders alone take 16000 bytes, but the file holds " +
                                          std::to_string(small_size))
                                             .c_str()),
                       InputError);
  // 64 x 64 of noise (about 80 KB) claiming 64 x 2048: 128 chunks fit the file's size, but the
  // table's entries past the file's 4 real chunks point at pixel data, not chunks
  Image noise(64, 64);
  std::uint32_t x = 1;
  for (float& v : noise.rgba()) v = float((x = x * 1664525u + 1013904223u) >> 8);
  write_exr(noise, dir.file("noise.exr"));
  const std::string claims = patched_exr(dir, dir.file("noise.exr"), 63, 2047, "claims.exr");
  std::string msg;
  try {
    read_exr(claims);
  } catch (const InputError& e) {
    msg = e.what();
  }
  INFO(msg);
  CHECK(msg.find("cannot read EXR '" + claims + "': chunk ") != std::string::npos);
  CHECK(msg.find(" of 128 (lines ") != std::string::npos);
  CHECK(msg.find("of 64 x 2048 pixels)") != std::string::npos);
}

TEST_CASE("write_exr refuses what read_exr refuses: 70000 x 1 is an error and leaves no file; 65536 x 1 round-trips") {
  test::TempDir dir;
  const std::string path = dir.file("wide.exr");
  const std::string expected = "cannot write EXR '" + path +
                               "': it is 70000 x 1 pixels; volcast reads and writes EXRs of 1 to 65536 pixels a side";
  CHECK_THROWS_WITH_AS(write_exr(Image(70000, 1), path), doctest::Contains(expected.c_str()), InputError);
  const std::string listing = dir.file("listing");
  CHECK(std::system(("ls -A '" + dir.path() + "' > '" + listing + "'").c_str()) == 0);
  CHECK(test::read_file(listing) == "listing\n");  // neither the file nor a temporary
  // An existing file stays as it was
  std::ofstream(path) << "old";
  CHECK_THROWS_AS(write_exr(Image(70000, 1), path), InputError);
  CHECK(test::read_file(path) == "old");
  // The largest side both accept
  write_exr(Image(65536, 1), path);
  CHECK(read_exr(path).width() == 65536);
}

TEST_CASE("the PNG preview is 8-bit sRGB composited over the background") {
  test::TempDir dir;
  Image img(2, 1);
  // Pixel 0: transparent -> the background; pixel 1: opaque linear 0.5 -> sRGB 188
  float* p = img.pixel(1, 0);
  p[0] = p[1] = p[2] = 0.5f;
  p[3] = 1.0f;
  const std::string path = dir.file("p.png");
  write_png(img, path, Vec3d(1.0, 0.0, 0.0));
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  REQUIRE(png_image_begin_read_from_file(&png, path.c_str()));
  CHECK(png.width == 2);
  CHECK(png.height == 1);
  png.format = PNG_FORMAT_RGB;
  unsigned char rgb[6];
  REQUIRE(png_image_finish_read(&png, nullptr, rgb, 0, nullptr));
  CHECK(rgb[0] == 255);
  CHECK(rgb[1] == 0);
  CHECK(rgb[2] == 0);
  CHECK(rgb[3] == 188);  // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 187.5 -> 188
  CHECK(rgb[4] == 188);
}

TEST_CASE("image comparison reports max abs, RMSE and PSNR") {
  Image a(2, 1), b(2, 1);
  b.rgba()[0] = 0.5f;  // one channel of eight differs by 0.5
  const ImageDiff d = diff_images(a, b);
  CHECK(d.max_abs == 0.5);
  CHECK(d.rmse == doctest::Approx(std::sqrt(0.25 / 8)));
  CHECK(d.psnr == doctest::Approx(20 * std::log10(1 / std::sqrt(0.25 / 8))));
  CHECK(std::isinf(diff_images(a, a).psnr));
  CHECK_THROWS_AS(diff_images(a, Image(1, 2)), InputError);
}

TEST_CASE("half EXR output refuses a pixel above half's 65504 instead of writing infinity") {
  test::TempDir dir;
  Image img(2, 1);
  img.pixel(1, 0)[2] = 70000.0f;
  CHECK_THROWS_WITH_AS(write_exr(img, dir.file("h.exr"), ExrPixelType::half),
                       doctest::Contains("pixel (1, 0) has B = 70000"), InputError);
  CHECK_FALSE(test::file_exists(dir.file("h.exr")));
  img.pixel(1, 0)[2] = 65504.0f;
  CHECK_NOTHROW(write_exr(img, dir.file("h.exr"), ExrPixelType::half));
}


TEST_CASE("a PNG write that fails (a file size limit, a full filesystem) names the path and the system's reason") {
  test::TempDir dir;
  Image noise(256, 256);
  std::uint32_t x = 7;
  for (float& v : noise.rgba()) v = float((x = x * 1664525u + 1013904223u) >> 8) / 16777216.0f;
  // Writes `noise` to `path` in a child; the message comes back through a pipe
  auto failing_write = [&](const std::string& path, auto&& setup) {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    const int status = in_child([&] {
      ::close(fds[0]);
      if (!setup()) return 77;
      std::ofstream(path) << "old";
      std::string msg = "no error";
      try {
        write_png(noise, path);
      } catch (const Error& e) {
        msg = e.what();
      }
      // (nothing but the old file may remain: checked here, the mount being the child's own)
      if (names_in(path.substr(0, path.rfind('/'))) != std::vector<std::string>{path.substr(path.rfind('/') + 1)} ||
          test::read_file(path) != "old")
        msg += " [the directory or the old file changed]";
      [[maybe_unused]] ssize_t n = ::write(fds[1], msg.data(), msg.size());
      return 0;
    });
    ::close(fds[1]);
    std::string msg;
    char buf[1024];
    for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) msg.append(buf, std::size_t(n));
    ::close(fds[0]);
    REQUIRE(WIFEXITED(status));
    return std::make_pair(WEXITSTATUS(status), msg);
  };
  // A 4 KB file size limit (RLIMIT_FSIZE, any user): the write fails with EFBIG
  const std::string limited = dir.file("limited/p.png");
  REQUIRE(::mkdir(dir.file("limited").c_str(), 0755) == 0);
  // (pairs, not structured bindings: INFO captures them, which clang refuses for bindings)
  const std::pair<int, std::string> limited_write = failing_write(limited, [] {
    ::signal(SIGXFSZ, SIG_IGN);
    const struct rlimit four_kb {4096, 4096};
    return ::setrlimit(RLIMIT_FSIZE, &four_kb) == 0;
  });
  const int code = limited_write.first;
  const std::string msg = limited_write.second;
  CHECK(code == 0);
  INFO(msg);
  CHECK(msg.rfind("cannot write '" + limited + "': writing the temporary file '" + dir.file("limited/.p.png.tmp."), 0) == 0);
  CHECK(msg.find("': File too large") != std::string::npos);
  CHECK(msg.find("[the directory") == std::string::npos);
  // A full 64 KB tmpfs (ENOSPC), mounted in a mount namespace of the child's own where
  // permitted (root with CAP_SYS_ADMIN)
  const std::string mnt = dir.file("full");
  REQUIRE(::mkdir(mnt.c_str(), 0755) == 0);
  const std::pair<int, std::string> full_write = failing_write(mnt + "/p.png", [&] {
    return ::unshare(CLONE_NEWNS) == 0 && ::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) == 0 &&
           ::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=64k") == 0;
  });
  const int full_code = full_write.first;
  const std::string full_msg = full_write.second;
  if (full_code == 77) {
    MESSAGE("a tmpfs cannot be mounted here (not root, or no CAP_SYS_ADMIN): the full-filesystem case is skipped");
  } else {
    INFO(full_msg);
    CHECK(full_code == 0);
    CHECK(full_msg.rfind("cannot write '" + mnt + "/p.png': ", 0) == 0);
    CHECK(full_msg.find("No space left on device") != std::string::npos);
    CHECK(full_msg.find("[the directory") == std::string::npos);
  }
}

TEST_CASE("the sRGB bytes found among the byte's steps are the formula's: at every step, beside it and anywhere") {
  // (the steps by bisection assume the formula is monotone: checked where it matters, the
  // doubles next to each step, and on a million values across [-0.1, 1.1])
  std::vector<double> xs = {0.0, -0.0, 1.0, 0.0031308, std::nextafter(0.0031308, 1.0), 1e-300, -1.0, 2.0,
                            std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int k = 0; k < 256; ++k) {
    // the byte's centre, (k +- 0.5) / 255 through the inverse curve, and the doubles around them
    for (double edge : {(k - 0.5) / 255.0, (k + 0.5) / 255.0}) {
      const double s = std::clamp(edge, 0.0, 1.0);
      double x = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
      for (int i = 0; i < 4; ++i) x = std::nextafter(x, -1.0);
      for (int i = 0; i < 9; ++i, x = std::nextafter(x, 2.0)) xs.push_back(x);
    }
  }
  std::mt19937_64 rng(36);
  std::uniform_real_distribution<double> any(-0.1, 1.1);
  for (int i = 0; i < 1000000; ++i) xs.push_back(any(rng));
  int wrong = 0;
  for (double x : xs)
    if (io::srgb8_of(x) != io::srgb8_formula(x) && ++wrong <= 5) FAIL_CHECK("sRGB of " << x);
  CHECK(wrong == 0);
  CHECK(io::srgb8_of(std::numeric_limits<double>::quiet_NaN()) == 0);
}

}  // TEST_SUITE
