// MetaImage (.mha/.mhd): files written here and by VTK read with exact grids and values;
// every bad header or data block is an InputError naming the file, the key and the line.
#include <doctest/doctest.h>
#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "support/in_place.h"
#include "support/readers.h"
#include "support/temp_dir.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("metaimage") {

namespace {

// Little- or big-endian bytes of a value
template <class T>
std::string bytes_of(T v, bool big) {
  std::string s(sizeof(T), '\0');
  std::memcpy(s.data(), &v, sizeof(T));
  const std::uint16_t one = 1;
  const bool host_little = *reinterpret_cast<const std::uint8_t*>(&one) == 1;
  if (big == host_little) std::reverse(s.begin(), s.end());
  return s;
}

using test::zlib_compress;

std::string error_of(const std::string& path) { return test::error_of(io::read_metaimage, path); }

// A valid 2 x 2 x 1 uint8 .mha header with `replace` substituted for the line starting
// with its key (or added before ElementDataFile when the key is new), then `data`.
std::string mha_with(const std::string& replace, const std::string& data = std::string(4, '\x07')) {
  std::vector<std::string> lines = {"ObjectType = Image", "NDims = 3", "DimSize = 2 2 1", "ElementType = MET_UCHAR",
                                    "ElementSpacing = 1 1 1", "BinaryData = True", "ElementDataFile = LOCAL"};
  if (!replace.empty()) {
    const std::string key = replace.substr(0, replace.find(' '));
    bool found = false;
    for (std::string& l : lines)
      if (l.rfind(key + " ", 0) == 0) {
        l = replace;
        found = true;
      }
    if (!found) lines.insert(lines.end() - 1, replace);
  }
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out + data;
}

}  // namespace

TEST_CASE("a flipped or permuted TransformMatrix reorders the voxels, each at its world position") {
  test::TempDir dir;
  // file voxel (i, j, k) = i + 10 j + 100 k over 3 x 2 x 2; TransformMatrix row a holds index
  // axis a's direction cosines (ITK's convention), ElementSpacing its length
  std::string data;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) data += char(i + 10 * j + 100 * k);
  const auto value = [](int i, int j, int k) { return i + 10 * j + 100 * k; };
  auto read = [&](const std::string& spacing, const std::string& matrix, std::vector<std::string>& warnings) {
    const std::string p = dir.write("o.mha", "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\nElementType = MET_UCHAR\n"
                                             "ElementSpacing = " + spacing + "\nOffset = 1 2 3\nTransformMatrix = " +
                                             matrix + "\nElementDataFile = LOCAL\n" + data);
    return io::read_metaimage(p, &warnings);
  };
  SUBCASE("axis 1 flipped") {
    std::vector<std::string> warnings;
    const Volume v = read("0.5 2 3", "1 0 0 0 -1 0 0 0 1", warnings);
    // -> y reversed: its origin moves to the far voxel, 2 - (2 - 1) x 2 = 0
    CHECK(v.dims() == Dims{3, 2, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(1, 0, 3));
    CHECK(v.value(2, 0, 1) == value(2, 1, 1));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0.5, 0, 0), Vec3d(0, -2, 0), Vec3d(0, 0, 3)}, Vec3d(1, 2, 3), value);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("line 7 (TransformMatrix): axes reordered to the world frame") != std::string::npos);
  }
  SUBCASE("axes permuted, one flipped") {
    std::vector<std::string> warnings;
    const Volume v = read("2 3 0.5", "0 1 0 0 0 -1 1 0 0", warnings);
    // -> index axis 0 (3 voxels) along +y, 1 (2) along -z, 2 (2) along +x: dims 2 x 3 x 2,
    //    z origin 3 - (2 - 1) x 3 = 0
    CHECK(v.dims() == Dims{2, 3, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(1, 2, 0));
    CHECK(v.value(1, 2, 0) == value(2, 1, 1));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0, 2, 0), Vec3d(0, 0, -3), Vec3d(0.5, 0, 0)}, Vec3d(1, 2, 3), value);
    CHECK(warnings.size() == 1);
  }
}

TEST_CASE("a big-endian uint16 .mha with inline data reads exact dims, spacing, origin and values") {
  test::TempDir dir;
  // value(i, j, k) = 256 i + 10 j + 1000 k + 1: every voxel's high byte differs from its low byte
  std::string data;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) data += bytes_of<std::uint16_t>(std::uint16_t(256 * i + 10 * j + 1000 * k + 1), true);
  const std::string path = dir.write("v.mha",
                                     "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = True\n"
                                     "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n"
                                     "Offset = 1 -2.5 3\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\n"
                                     "ElementSpacing = 0.5 1 2\nDimSize = 4 3 2\nElementType = MET_USHORT\n"
                                     "ElementDataFile = LOCAL\n" + data);
  std::vector<std::string> warnings;
  const Volume v = io::read_metaimage(path, &warnings);
  CHECK(warnings.empty());
  CHECK(v.type() == DataType::uint16);
  CHECK(v.dims() == Dims{4, 3, 2});
  CHECK(v.spacing() == Vec3d(0.5, 1, 2));
  CHECK(v.origin() == Vec3d(1, -2.5, 3));
  // -> value(3, 2, 1) = 768 + 20 + 1000 + 1
  CHECK(v.value(3, 2, 1) == 1789);
  CHECK(v.value(0, 0, 0) == 1);
  CHECK(v.value(1, 0, 0) == 257);
}

TEST_CASE("a .mhd with a separate raw file skips HeaderSize bytes, or keeps the last bytes with HeaderSize -1") {
  test::TempDir dir;
  std::string data;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) data += bytes_of<std::int16_t>(std::int16_t(-100 * i + 10 * j + k), false);
  dir.write("v.raw", "JUNKJUNK" + data);
  const std::string header = "NDims = 3\nDimSize = 3 2 2\nElementType = MET_SHORT\nElementSize = 2 3 4\n"
                             "Origin = -1 0 1\nBinaryData = True\nElementByteOrderMSB = False\n";
  for (const char* hs : {"8", "-1"}) {
    INFO("HeaderSize = ", hs);
    const std::string path = dir.write("v.mhd", header + "HeaderSize = " + hs + "\nElementDataFile = v.raw\n");
    const Volume v = io::read_metaimage(path, nullptr);
    CHECK(v.type() == DataType::int16);
    CHECK(v.dims() == Dims{3, 2, 2});
    // -> ElementSize stands in for the missing ElementSpacing; Origin is Offset's alias
    CHECK(v.spacing() == Vec3d(2, 3, 4));
    CHECK(v.origin() == Vec3d(-1, 0, 1));
    CHECK(v.value(2, 1, 1) == -200 + 10 + 1);
    CHECK(v.value(0, 0, 0) == 0);
  }
}

TEST_CASE("a zlib-compressed float32 .mha with CompressedDataSize reads exact values") {
  test::TempDir dir;
  std::string raw;
  for (int i = 0; i < 5 * 4 * 3; ++i) raw += bytes_of<float>(0.25f * float(i) - 3.0f, false);
  const std::string z = zlib_compress(raw);
  const std::string path = dir.write("c.mha", "ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\n"
                                              "ElementType = MET_FLOAT\nBinaryData = True\nCompressedData = True\n"
                                              "CompressedDataSize = " + std::to_string(z.size()) +
                                              "\nElementDataFile = LOCAL\n" + z);
  const Volume v = io::read_metaimage(path, nullptr);
  CHECK(v.type() == DataType::float32);
  CHECK(v.dims() == Dims{5, 4, 3});
  CHECK(v.spacing() == Vec3d(1, 1, 1));
  CHECK(v.origin() == Vec3d(0, 0, 0));
  // -> voxel index 4 + 5 * (3 + 4 * 2) = 59: 0.25 * 59 - 3
  CHECK(v.value(4, 3, 2) == 11.75);
  CHECK(v.value(1, 0, 0) == -2.75);
}

TEST_CASE("a 2D MetaImage is one slice, and int32 voxels become float32 with a warning") {
  test::TempDir dir;
  std::string data;
  for (int i = 0; i < 6; ++i) data += bytes_of<std::int32_t>(100000 * i - 7, false);
  const std::string path = dir.write("s.mha", "NDims = 2\nDimSize = 3 2\nElementSpacing = 0.5 0.25\nOffset = 4 5\n"
                                              "ElementType = MET_INT\nBinaryData = True\nElementDataFile = LOCAL\n" +
                                                  data);
  std::vector<std::string> warnings;
  const Volume v = io::read_metaimage(path, &warnings);
  CHECK(v.type() == DataType::float32);
  CHECK(v.dims() == Dims{3, 2, 1});
  CHECK(v.spacing() == Vec3d(0.5, 0.25, 1));
  CHECK(v.origin() == Vec3d(4, 5, 0));
  CHECK(v.value(2, 1, 0) == 499993);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("int32") != std::string::npos);
}

TEST_CASE("a data file outside the header's directory is read with a warning") {
  test::TempDir dir;
  const std::string sub = dir.file("sub");
  REQUIRE(std::system(("mkdir '" + sub + "'").c_str()) == 0);
  dir.write("outside.raw", std::string(4, '\x05'));
  const std::string path = dir.write("sub/v.mhd", mha_with("ElementDataFile = ../outside.raw", ""));
  std::vector<std::string> warnings;
  const Volume v = io::read_metaimage(path, &warnings);
  CHECK(v.value(1, 1, 0) == 5);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("outside the header's directory") != std::string::npos);
}

TEST_CASE("MetaImage fixtures written by VTK's vtkMetaImageWriter read exactly") {
  // tests/data/metaimage/make_fixtures.sh: uint16 4 x 3 x 2, value = 100 i + 10 j + k + 1000,
  // spacing (0.5, 1, 2), origin (1, -2, 3)
  for (const char* name : {"vtk_plain.mhd", "vtk_compressed.mha"}) {
    INFO(name);
    std::vector<std::string> warnings;
    const Volume v = io::read_metaimage(std::string(VOLCAST_SOURCE_DIR) + "/tests/data/metaimage/" + name, &warnings);
    CHECK(warnings.empty());
    CHECK(v.type() == DataType::uint16);
    CHECK(v.dims() == Dims{4, 3, 2});
    CHECK(v.spacing() == Vec3d(0.5, 1, 2));
    CHECK(v.origin() == Vec3d(1, -2, 3));
    for (std::uint64_t k = 0; k < 2; ++k)
      for (std::uint64_t j = 0; j < 3; ++j)
        for (std::uint64_t i = 0; i < 4; ++i) CHECK(v.value(i, j, k) == double(100 * i + 10 * j + k + 1000));
  }
}

TEST_CASE("read_volume_file dispatches .mha and .mhd to the MetaImage reader") {
  const Volume v = io::read_volume_file(std::string(VOLCAST_SOURCE_DIR) + "/tests/data/metaimage/vtk_plain.mhd", nullptr);
  CHECK(v.dims() == Dims{4, 3, 2});
}

TEST_CASE("bad MetaImage headers and data are errors naming the file, the key and the line") {
  test::TempDir dir;
  dir.write("four.raw", std::string(4, '\x01'));
  REQUIRE(std::system(("mkdir '" + dir.file("adir") + "'").c_str()) == 0);
  struct Case {
    std::string content;
    std::vector<const char*> parts;
  };
  const std::string z4 = zlib_compress(std::string(4, '\x02'));
  const std::vector<Case> cases = {
      {mha_with("NDims = 4"), {"line 2 (NDims)", "expected 3"}},
      {mha_with("NDims = three"), {"line 2 (NDims)", "non-negative integer"}},
      {mha_with("DimSize = 2 2"), {"line 3 (DimSize)", "expected 3 sizes"}},
      {mha_with("DimSize = 2 0 1"), {"line 3 (DimSize)", ">= 1"}},
      {mha_with("DimSize = 2 -2 1"), {"line 3 (DimSize)", "non-negative integer"}},
      {mha_with("ElementType = MET_FLOAT_ARRAY"), {"line 4 (ElementType)", "unsupported element type", "MET_USHORT"}},
      {mha_with("ElementSpacing = 1 0 1"), {"line 5 (ElementSpacing)", "> 0"}},
      {mha_with("ElementSpacing = 1 x 1"), {"line 5 (ElementSpacing)", "expected a number"}},
      {mha_with("ElementSpacing = 1 1"), {"line 5 (ElementSpacing)", "expected 3 numbers"}},
      {mha_with("ObjectType = Mesh"), {"line 1 (ObjectType)", "expected Image"}},
      {mha_with("BinaryData = False"), {"line 6 (BinaryData)", "ASCII"}},
      {mha_with("BinaryData = maybe"), {"line 6 (BinaryData)", "True or False"}},
      {mha_with("ElementNumberOfChannels = 3"), {"line 7 (ElementNumberOfChannels)", "only 1 channel"}},
      {mha_with("TransformMatrix = 0.8 0.6 0 -0.6 0.8 0 0 0 1"),
       {"line 7 (TransformMatrix)", "index axis 0 direction (0.8, 0.6, 0) is rotated or sheared",
        "until volumes carry a transform"}},
      {mha_with("Rotation = 1 0 0 1 0 0 0 0 1"), {"line 7 (Rotation)", "index axes 0 and 1", "both run along x"}},
      {mha_with("TransformMatrix = 0 1 0 1 0 0 0 0 1"), {"no error"}},
      {mha_with("TransformMatrix = 1 0 0 0 1 0 0 0 -1"), {"no error"}},
      {mha_with("Offset = 1 2 3") , {"no error"}},
      {"NDims = 3\nOffset = 1 2 3\nOrigin = 1 2 4\nDimSize = 1 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nx",
       {"line 3 (Origin)", "contradicts Offset on line 2"}},
      {"NDims = 3\nDimSize = 1 1 1\nDimSize = 1 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nx",
       {"line 3", "DimSize is given twice (first on line 2)"}},
      {"NDims = 3\nBinaryDataByteOrderMSB = True\nElementByteOrderMSB = False\nDimSize = 1 1 1\n"
       "ElementType = MET_UCHAR\nElementDataFile = LOCAL\nx",
       {"line 3 (ElementByteOrderMSB)", "contradicts BinaryDataByteOrderMSB on line 2"}},
      {"NDims = 3\nDimSize = 2 2 1\nElementType = MET_UCHAR\n", {"no ElementDataFile key"}},
      {"DimSize = 2 2 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n....", {"no NDims key"}},
      {"NDims = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n....", {"no DimSize key"}},
      {"NDims = 3\nDimSize = 2 2 1\nElementDataFile = LOCAL\n....", {"no ElementType key"}},
      {"NDims = 3\nthis line has no equals sign\n", {"line 2", "expected 'Key = Value'"}},
      {mha_with("", std::string(3, '\0')), {"line 7 (ElementDataFile)", "hold 3 bytes", "declares 4"}},
      {mha_with("", std::string(5, '\0')), {"line 7 (ElementDataFile)", "hold 5 bytes", "declares 4"}},
      {mha_with("CompressedData = True", "not zlib data"), {"line 8 (ElementDataFile)", "corrupt compressed data"}},
      {mha_with("CompressedData = True", z4.substr(0, z4.size() - 5)), {"(ElementDataFile)", "compressed data end"}},
      {mha_with("CompressedData = True\nCompressedDataSize = 99", z4), {"line 8 (CompressedDataSize)", "declares 99 compressed bytes"}},
      {mha_with("CompressedDataSize = 4"), {"line 7 (CompressedDataSize)", "CompressedData is not True"}},
      {mha_with("HeaderSize = 10"), {"line 7 (HeaderSize)", "skips 10 bytes", "only 4"}},
      {mha_with("HeaderSize = -1", std::string(9, '\x03')), {"no error"}},
      {mha_with("HeaderSize = -1", std::string(3, '\x03')), {"(ElementDataFile)", "fewer than the 4"}},
      {mha_with("ElementDataFile = LIST", ""), {"line 7 (ElementDataFile)", "LIST", "not supported"}},
      {mha_with("ElementDataFile = slice%03d.raw 1 4 1", ""), {"line 7 (ElementDataFile)", "patterns are not supported"}},
      {mha_with("ElementDataFile = missing.raw", ""), {"line 7 (ElementDataFile)", "cannot open", "missing.raw"}},
      {mha_with("ElementDataFile = adir", ""), {"line 7 (ElementDataFile)", "not a regular file"}},
      {mha_with("ElementDataFile = four.raw", ""), {"no error"}},
      {mha_with("ElementDataFile =", ""), {"line 7 (ElementDataFile)", "no file name"}},
  };
  for (const Case& c : cases) {
    const std::string path = dir.write("bad.mha", c.content);
    const std::string msg = error_of(path);
    INFO("header: ", c.content.substr(0, 300));
    INFO("message: ", msg);
    if (std::string(c.parts[0]) == "no error") {
      CHECK(msg == "no error");
      continue;
    }
    CHECK(msg.find(path) != std::string::npos);
    for (const char* p : c.parts) CHECK(msg.find(p) != std::string::npos);
  }
}

TEST_CASE("a data file beside its header is not reported outside it when the path has a ./") {
  test::TempDir dir;
  ::mkdir(dir.file("sub").c_str(), 0755);
  {
    std::ofstream(dir.file("sub/c.mhd")) << "ObjectType = Image\nNDims = 3\nDimSize = 2 1 1\nElementType = MET_UCHAR\n"
                                             "ElementDataFile = d.raw\n";
    std::ofstream(dir.file("sub/d.raw"), std::ios::binary) << "ab";
  }
  std::vector<std::string> warnings;
  const Volume v = io::read_metaimage(dir.path() + "/./sub/c.mhd", &warnings);
  CHECK(v.dims() == Dims{2, 1, 1});
  CHECK(warnings.empty());
}

}  // TEST_SUITE
