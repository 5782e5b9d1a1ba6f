// EXR round trips, atomic writes, PNG previews and image comparison.
#include <doctest/doctest.h>

#include <png.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "support/devices.h"
#include "support/scenes.h"
#include "support/backends.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/image.h"

using namespace volcast;

TEST_SUITE("image io") {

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

}  // TEST_SUITE
