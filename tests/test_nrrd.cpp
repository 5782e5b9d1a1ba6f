// NRRD volumes: files written here byte by byte, and fixtures written by Teem's own `unu`
// (tests/data/nrrd/make_fixtures.sh), load with exact dims, spacing, origin and values; every
// bad header or data block is an InputError naming the file and the problem.
#include <doctest/doctest.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "support/in_place.h"
#include "support/readers.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/volume.h"

using namespace volcast;

TEST_SUITE("nrrd") {

namespace {

// v as `bytes` bytes in little or big endian order
template <class T>
std::string bytes_of(T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::string s(b, sizeof(T));  // host (x86/ARM) order is little endian
  if (big) std::reverse(s.begin(), s.end());
  return s;
}

// v(i, j, k) = i + 10 j + 100 k over dims, x fastest, as T
template <class T>
std::string ramp(int nx, int ny, int nz, bool big, double scale = 1, double offset = 0) {
  std::string s;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) s += bytes_of(T(offset + scale * (i + 10 * j + 100 * k)), big);
  return s;
}

using test::gzip;

std::string error_of(const std::string& path) { return test::error_of(io::read_nrrd, path); }

const char* kHeader16 = "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 4 3 2\nencoding: raw\nendian: little\n";

}  // namespace

TEST_CASE("NRRD: an attached raw little-endian uint16 volume loads exactly, with default geometry") {
  test::TempDir dir;
  const std::string p = dir.write("a.nrrd", std::string(kHeader16) + "\n" + ramp<std::uint16_t>(4, 3, 2, false));
  std::vector<std::string> warnings;
  const Volume v = io::read_nrrd(p, &warnings);
  // -> uint16 kept as is, 4 x 3 x 2, spacing 1, origin 0, v(i,j,k) = i + 10 j + 100 k
  CHECK(v.type() == DataType::uint16);
  CHECK(v.dims() == Dims{4, 3, 2});
  CHECK(v.spacing() == Vec3d(1, 1, 1));
  CHECK(v.origin() == Vec3d(0, 0, 0));
  CHECK(v.value(0, 0, 0) == 0);
  CHECK(v.value(3, 0, 0) == 3);
  CHECK(v.value(1, 2, 0) == 21);
  CHECK(v.value(3, 2, 1) == 123);
  CHECK(warnings.empty());
}

TEST_CASE("NRRD: big endian, comments, key:=value pairs, CRLF lines and field spellings are read") {
  test::TempDir dir;
  const std::string header =
      "NRRD0005\r\n# a comment\r\nType: unsigned short\r\nDIMENSION: 3\r\nsizes: 4 3 2\r\nspacings: 0.5 1.5 2\r\n"
      "creator:=somebody: with colons\r\nencoding: raw\r\nendian: big\r\ncontent: ramp\r\nkinds: domain domain domain\r\n"
      "\r\n";
  const std::string p = dir.write("b.nrrd", header + ramp<std::uint16_t>(4, 3, 2, true, 100, 7));
  std::vector<std::string> warnings;
  const Volume v = io::read_nrrd(p, &warnings);
  // -> v = 7 + 100 (i + 10 j + 100 k), byte-swapped from big endian
  CHECK(v.type() == DataType::uint16);
  CHECK(v.spacing() == Vec3d(0.5, 1.5, 2));
  CHECK(v.value(0, 0, 0) == 7);
  CHECK(v.value(2, 1, 0) == 1207);
  CHECK(v.value(3, 2, 1) == 12307);
  CHECK(warnings.empty());
}

TEST_CASE("NRRD: gzip float data with spacings decode exactly") {
  test::TempDir dir;
  const std::string header =
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 2\nspacings: 0.25 0.5 4\nencoding: gzip\nendian: little\n\n";
  const std::string p = dir.write("c.nrrd", header + gzip(ramp<float>(4, 3, 2, false, 0.25, -3)));
  const Volume v = io::read_nrrd(p, nullptr);
  // -> v = -3 + 0.25 (i + 10 j + 100 k), exact in float
  CHECK(v.type() == DataType::float32);
  CHECK(v.spacing() == Vec3d(0.25, 0.5, 4));
  CHECK(v.value(0, 0, 0) == -3);
  CHECK(v.value(1, 1, 1) == -3 + 0.25 * 111);
  CHECK(v.value(3, 2, 1) == -3 + 0.25 * 123);
}

TEST_CASE("NRRD: a detached header reads its data file after line skip and byte skip") {
  test::TempDir dir;
  // Two text lines, then 5 junk bytes, then the data
  dir.write("d.raw", "line one\nline two\nJUNK!" + ramp<std::int16_t>(4, 3, 2, true, -1));
  const std::string p = dir.write("d.nhdr",
                                  "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nencoding: raw\nendian: big\n"
                                  "data file: d.raw\nline skip: 2\nbyte skip: 5\n");
  std::vector<std::string> warnings;
  const Volume v = io::read_nrrd(p, &warnings);
  // -> int16 kept, v = -(i + 10 j + 100 k)
  CHECK(v.type() == DataType::int16);
  CHECK(v.value(0, 0, 0) == 0);
  CHECK(v.value(3, 2, 1) == -123);
  CHECK(warnings.empty());

  SUBCASE("byte skip -1 takes the last bytes of the file") {
    dir.write("e.raw", std::string(17, 'x') + ramp<std::int16_t>(4, 3, 2, false, 2));
    const std::string q = dir.write("e.nhdr",
                                    "NRRD0004\ntype: int16\ndimension: 3\nsizes: 4 3 2\nencoding: raw\nendian: little\n"
                                    "datafile: ./e.raw\nbyte skip: -1\n");
    const Volume w = io::read_nrrd(q, nullptr);
    CHECK(w.value(3, 2, 1) == 246);
  }
  SUBCASE("an absolute data file path works; one outside the header's directory warns") {
    test::TempDir other;
    const std::string data = other.write("f.raw", ramp<std::int16_t>(4, 3, 2, false));
    const std::string q = dir.write("f.nhdr",
                                    "NRRD0004\ntype: int16\ndimension: 3\nsizes: 4 3 2\nencoding: raw\nendian: little\n"
                                    "data file: " + data + "\n");
    std::vector<std::string> w;
    const Volume f = io::read_nrrd(q, &w);
    CHECK(f.value(3, 2, 1) == 123);
    REQUIRE(w.size() == 1);
    INFO(w[0]);
    CHECK(w[0].find("outside the header's directory") != std::string::npos);
    CHECK(w[0].find("f.nhdr") != std::string::npos);
  }
}

TEST_CASE("NRRD: int8 becomes int16 and double becomes float32, each with a warning") {
  test::TempDir dir;
  std::string i8;
  for (int i = 0; i < 8; ++i) i8 += char(std::int8_t(i * 10 - 40));
  const std::string p = dir.write("g.nrrd", "NRRD0004\ntype: signed char\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n" + i8);
  std::vector<std::string> warnings;
  const Volume v = io::read_nrrd(p, &warnings);
  // -> values -40 .. 30, no endian needed for one byte
  CHECK(v.type() == DataType::int16);
  CHECK(v.value(0, 0, 0) == -40);
  CHECK(v.value(1, 1, 1) == 30);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("int8") != std::string::npos);
  CHECK(warnings[0].find("int16") != std::string::npos);

  const std::string q = dir.write("h.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n"
                                            "endian: big\n\n" + ramp<double>(4, 3, 2, true, 0.5));
  warnings.clear();
  const Volume d = io::read_nrrd(q, &warnings);
  CHECK(d.type() == DataType::float32);
  CHECK(d.value(3, 2, 1) == 61.5);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("float64") != std::string::npos);
  CHECK(warnings[0].find("float32") != std::string::npos);
}

TEST_CASE("NRRD: axis-aligned space directions and space origin give spacing and origin") {
  test::TempDir dir;
  const std::string p = dir.write(
      "i.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n"
                "space directions: (0.5,0,0) (0, 2 ,0) (0,0,3.25)\nspace origin: (-1,2.5,100)\nencoding: raw\n\n" +
                    std::string("\x01\x02\x03\x04\x05\x06\x07\x08", 8));
  const Volume v = io::read_nrrd(p, nullptr);
  // -> spacing = the diagonal, origin as given, box_hi = origin + spacing
  CHECK(v.type() == DataType::uint8);
  CHECK(v.spacing() == Vec3d(0.5, 2, 3.25));
  CHECK(v.origin() == Vec3d(-1, 2.5, 100));
  CHECK(v.box_hi() == Vec3d(-0.5, 4.5, 103.25));
  CHECK(v.value(1, 1, 1) == 8);
}

TEST_CASE("NRRD: flipped and permuted space directions reorder the voxels, each at its world position") {
  test::TempDir dir;
  const std::string data = ramp<std::uint8_t>(3, 2, 2, false);  // file voxel (i, j, k) = i + 10 j + 100 k
  const auto value = [](int i, int j, int k) { return i + 10 * j + 100 * k; };
  const Vec3d origin(1, 2, 3);
  auto read = [&](const std::string& directions, std::vector<std::string>& warnings) {
    const std::string p = dir.write("o.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nspace: right-anterior-superior\n"
                                              "sizes: 3 2 2\nspace directions: " + directions +
                                              "\nspace origin: (1,2,3)\nencoding: raw\n\n" + data);
    return io::read_nrrd(p, &warnings);
  };
  SUBCASE("axis 1 flipped") {
    std::vector<std::string> warnings;
    const Volume v = read("(0.5,0,0) (0,-2,0) (0,0,3)", warnings);
    // -> y reversed: its origin moves to the far voxel, 2 - (2 - 1) x 2 = 0
    CHECK(v.dims() == Dims{3, 2, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(1, 0, 3));
    CHECK(v.value(2, 0, 1) == value(2, 1, 1));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0.5, 0, 0), Vec3d(0, -2, 0), Vec3d(0, 0, 3)}, origin, value);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("field 'space directions'") != std::string::npos);
    CHECK(warnings[0].find("axes reordered to the world frame: index axis 0 runs along +x, index axis 1 runs along -y "
                           "(flipped), index axis 2 runs along +z") != std::string::npos);
  }
  SUBCASE("axes permuted, one flipped") {
    std::vector<std::string> warnings;
    const Volume v = read("(0,2,0) (0,0,-3) (0.5,0,0)", warnings);
    // -> index axis 0 (3 voxels) along +y, 1 (2) along -z, 2 (2) along +x: dims 2 x 3 x 2,
    //    z origin 3 - (2 - 1) x 3 = 0
    CHECK(v.dims() == Dims{2, 3, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(1, 2, 0));
    CHECK(v.value(1, 2, 0) == value(2, 1, 1));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0, 2, 0), Vec3d(0, 0, -3), Vec3d(0.5, 0, 0)}, origin, value);
    CHECK(warnings.size() == 1);
  }
}

TEST_CASE("NRRD: a 2D image is one slice") {
  test::TempDir dir;
  const std::string p = dir.write("j.nrrd", "NRRD0001\ntype: uint8\ndimension: 2\nsizes: 3 2\nspacings: 2 4\n"
                                            "encoding: raw\n\nabcdef");
  const Volume v = io::read_nrrd(p, nullptr);
  // -> dims 3 x 2 x 1, z spacing 1
  CHECK(v.dims() == Dims{3, 2, 1});
  CHECK(v.spacing() == Vec3d(2, 4, 1));
  CHECK(v.value(2, 1, 0) == 'f');
}

TEST_CASE("NRRD: fixtures written by Teem's unu load with their known values") {
  const std::string base = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/nrrd/";
  SUBCASE("ushort_gzip_big.nrrd: attached, gzip, big endian, spacings") {
    std::vector<std::string> warnings;
    const Volume v = io::read_volume_file(base + "ushort_gzip_big.nrrd", &warnings);
    // -> v = 1000 + i + 10 j + 100 k on 4 x 3 x 2, spacing (0.5, 1, 2)
    CHECK(v.type() == DataType::uint16);
    CHECK(v.dims() == Dims{4, 3, 2});
    CHECK(v.spacing() == Vec3d(0.5, 1, 2));
    CHECK(v.origin() == Vec3d(0, 0, 0));
    for (std::uint64_t k = 0; k < 2; ++k)
      for (std::uint64_t j = 0; j < 3; ++j)
        for (std::uint64_t i = 0; i < 4; ++i) CHECK(v.value(i, j, k) == double(1000 + i + 10 * j + 100 * k));
    CHECK(warnings.empty());
  }
  SUBCASE("float_ras.nhdr: detached gzip data, RAS space directions and origin") {
    std::vector<std::string> warnings;
    const Volume v = io::read_volume_file(base + "float_ras.nhdr", &warnings);
    // -> v = 0.5 i - 1.25 j + 3 k on 3 x 2 x 2, spacing (0.5, 0.25, 2), origin (1, 2, 3)
    CHECK(v.type() == DataType::float32);
    CHECK(v.dims() == Dims{3, 2, 2});
    CHECK(v.spacing() == Vec3d(0.5, 0.25, 2));
    CHECK(v.origin() == Vec3d(1, 2, 3));
    for (std::uint64_t k = 0; k < 2; ++k)
      for (std::uint64_t j = 0; j < 2; ++j)
        for (std::uint64_t i = 0; i < 3; ++i) CHECK(v.value(i, j, k) == 0.5 * double(i) - 1.25 * double(j) + 3.0 * double(k));
    CHECK(warnings.empty());
  }
}

TEST_CASE("NRRD: every bad header or data block is an InputError naming the file and the problem") {
  test::TempDir dir;
  const std::string good = ramp<std::uint16_t>(4, 3, 2, false);  // 48 bytes
  const std::string h = kHeader16;
  struct Case {
    const char* name;
    std::string content;
    std::vector<std::string> parts;
  };
  // Replaces the first `from` in the good header by `to`
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string s = h;
    const auto at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
  };
  const std::vector<Case> cases = {
      {"truncated data", h + "\n" + good.substr(0, 47), {"47 bytes", "48"}},
      {"longer data", h + "\n" + good + "x", {"49 bytes", "48"}},
      {"missing type", edit("type: uint16\n", "") + "\n" + good, {"no 'type' field"}},
      {"missing sizes", edit("sizes: 4 3 2\n", "") + "\n" + good, {"no 'sizes' field"}},
      {"missing encoding", edit("encoding: raw\n", "") + "\n" + good, {"no 'encoding' field"}},
      {"missing endian", edit("endian: little\n", "") + "\n" + good, {"no 'endian' field", "uint16"}},
      {"duplicated field", h + "sizes: 4 3 2\n\n" + good, {"line 7", "field 'sizes'", "duplicated", "line 4"}},
      {"unknown type", edit("uint16", "complex") + "\n" + good, {"line 2", "field 'type'", "'complex'"}},
      {"unknown encoding", edit("encoding: raw", "encoding: zstd") + "\n" + good, {"field 'encoding'", "unknown encoding 'zstd'", "raw or gzip"}},
      {"unsupported encoding", edit("encoding: raw", "encoding: bzip2") + "\n" + good, {"'bzip2' is not supported"}},
      {"bad endian", edit("endian: little", "endian: middle") + "\n" + good, {"line 6", "field 'endian'", "'middle'", "little or big"}},
      {"dimension 4", edit("dimension: 3", "dimension: 4") + "\n" + good, {"field 'dimension'", "dimension 4"}},
      {"sizes 0", edit("4 3 2", "4 0 2") + "\n" + good, {"line 4", "field 'sizes'", ">= 1"}},
      {"sizes -1", edit("4 3 2", "4 -1 2") + "\n" + good, {"field 'sizes'", "'-1'", "non-negative integer"}},
      {"sizes x", edit("4 3 2", "4 x 2") + "\n" + good, {"field 'sizes'", "'x'"}},
      {"too few sizes", edit("4 3 2", "4 3") + "\n" + good, {"field 'sizes'", "expected 3 sizes"}},
      {"overflowing sizes", edit("4 3 2", "4294967296 4294967296 2") + "\n" + good, {"field 'sizes'", "overflow"}},
      {"huge sizes", edit("4 3 2", "100000 100000 100000") + "\n" + good, {"field 'sizes'", "bytes", "available"}},
      {"zero spacing", h + "spacings: 1 0 1\n\n" + good, {"field 'spacings'", "> 0"}},
      {"nan spacing", h + "spacings: 1 nan 1\n\n" + good, {"field 'spacings'", "nan"}},
      {"spacings and space directions", h + "spacings: 1 1 1\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n\n" + good,
       {"'spacings'", "'space directions'", "only one"}},
      {"rotated space directions", h + "space directions: (1,0,0) (0,0.7,0.7) (0,0,1)\n\n" + good,
       {"field 'space directions'", "rotated", "transform"}},
      {"two axes along x", h + "space directions: (1,0,0) (-2,0,0) (0,0,1)\n\n" + good,
       {"field 'space directions'", "index axes 0 and 1", "both run along x", "transform"}},
      {"bad space origin", h + "space origin: 1 2 3\n\n" + good, {"field 'space origin'", "vector"}},
      {"corrupt gzip", edit("encoding: raw", "encoding: gzip") + "\n" + std::string("\x1f\x8b\x08\x00garbage garbage", 19),
       {"corrupt compressed data"}},
      {"short gzip", edit("encoding: raw", "encoding: gzip") + "\n" + gzip(good.substr(0, 40)), {"40", "48"}},
      {"data file missing", h + "data file: nowhere.raw\n", {"field 'data file'", "nowhere.raw", "cannot open"}},
      {"no blank line", h, {"empty line", "data file"}},
      {"magic wrong", "NRRD0009\n" + h.substr(9) + "\n" + good, {"line 1", "NRRD0001 to NRRD0005", "NRRD0009"}},
      {"not NRRD", "P5\n4 3\n255\n", {"not a NRRD file"}},
      {"line without colon", h + "sizes 4 3 2\n\n" + good, {"line 7", "field: value"}},
      {"byte skip past end", h + "byte skip: 100\n\n" + good, {"field 'byte skip'", "byte skip 100", "passes the end"}},
      {"line skip past end", h + "line skip: 3\n\nno newline here", {"field 'line skip'", "after 0 lines"}},
      {"negative byte skip", h + "byte skip: -2\n\n" + good, {"field 'byte skip'", "'-2'"}},
      {"byte skip -1 with gzip", edit("encoding: raw", "encoding: gzip") + "byte skip: -1\n\n" + gzip(good),
       {"field 'byte skip'", "needs raw encoding"}},
      {"empty field value", h + "spacings:\n\n" + good, {"field 'spacings'", "expected 3 spacings"}},
      {"data split across files", h + "data file: LIST\n", {"field 'data file'", "several files"}},
      {"kinds not spatial", h + "kinds: RGB-color domain domain\n\n" + good, {"field 'kinds'", "RGB-color"}},
  };
  for (const Case& c : cases) {
    const std::string p = dir.write("bad.nrrd", c.content);
    const std::string msg = error_of(p);
    INFO("case: ", c.name);
    INFO("message: ", msg);
    CHECK(msg.find("volume file '" + p + "'") != std::string::npos);
    for (const std::string& part : c.parts) CHECK(msg.find(part) != std::string::npos);
  }

  SUBCASE("the header is a directory") {
    std::filesystem::create_directory(dir.file("dir.nrrd"));
    const std::string msg = error_of(dir.file("dir.nrrd"));
    INFO(msg);
    CHECK(msg.find("dir.nrrd") != std::string::npos);
    CHECK(msg.find("not a regular file") != std::string::npos);
  }
}

TEST_CASE("NRRD: an unknown field warns; with gzip the byte skip applies to the decompressed data, as in Teem") {
  test::TempDir dir;
  const std::string p = dir.write("k.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 1\nencoding: gz\n"
                                            "byte skip: 3\nspacingz: 1 1 1\n\n" + gzip("xyz\x0a\x0b\x0c\x0d"));
  std::vector<std::string> warnings;
  const Volume v = io::read_nrrd(p, &warnings);
  // -> the first 3 decoded bytes are skipped: values 10, 11, 12, 13
  CHECK(v.value(0, 0, 0) == 10);
  CHECK(v.value(1, 1, 0) == 13);
  REQUIRE(warnings.size() == 1);
  INFO(warnings[0]);
  CHECK(warnings[0].find("line 7") != std::string::npos);
  CHECK(warnings[0].find("'spacingz': unknown field") != std::string::npos);
}

}  // TEST_SUITE
