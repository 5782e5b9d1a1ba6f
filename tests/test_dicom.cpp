// DICOM series: series written by pydicom (and DCMTK's JPEG encoders) and Debian's real CT
// read with exact grids and values; every bad series is an InputError naming the file or
// the directory and the tag. Fixtures: tests/data/dicom/make_fixtures.sh.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "support/devices.h"
#include "support/in_place.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("dicom") {

namespace {

const std::string kData = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/dicom/";
// Debian's python3-pydicom (.ci/setup installs it)
const std::string kPydicom = "/usr/lib/python3/dist-packages/pydicom/data/test_files/";

// The InputError message of reading `path`, or "no error".
std::string error_of(const std::string& path) {
  try {
    std::vector<std::string> warnings;
    io::read_dicom_series(path, &warnings);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// A copy of `file` alone in `dir` (pydicom's test files share one directory and one series)
std::string alone(const test::TempDir& dir, const std::string& file) {
  const std::string sub = dir.file(std::filesystem::path(file).filename().string());
  std::filesystem::create_directory(sub);
  std::filesystem::copy_file(file, sub + "/slice");
  return sub;
}

// expected/NAME.txt: dims, then the voxels as pydicom reads them
void check_against_pydicom(const Volume& v, const std::string& name) {
  std::ifstream in(kData + "expected/" + name + ".txt");
  Dims dims{};
  in >> dims[0] >> dims[1] >> dims[2];
  REQUIRE(v.dims() == dims);
  int mismatches = 0;
  for (std::uint64_t k = 0; k < dims[2]; ++k)
    for (std::uint64_t j = 0; j < dims[1]; ++j)
      for (std::uint64_t i = 0; i < dims[0]; ++i) {
        double expected = 0;
        REQUIRE(bool(in >> expected));
        if (v.value(i, j, k) != expected && ++mismatches <= 5)
          CHECK_MESSAGE(false, "voxel (", i, ", ", j, ", ", k, "): ", v.value(i, j, k), ", pydicom ", expected);
      }
  CHECK(mismatches == 0);
}

}  // namespace

TEST_CASE("DICOM series written by pydicom and DCMTK read with exact grids and values") {
  // tests/data/dicom/make_fixtures.sh: 4 x 3 pixels, PixelSpacing 0.5\0.25 (rows 0.5 mm
  // apart, so y 0.5 and x 0.25), the first slice at (-5.5, 7.25, z0)
  struct Fixture {
    const char* dir;
    DataType type;
    Dims dims;
    double dz, z0;
    std::function<double(double, double, double)> value;  // of column i, row j, slice k
  };
  const auto ct = [](double i, double j, double k) { return 300 * k + 10 * j + i - 200 - 1024; };
  const std::vector<Fixture> fixtures = {
      {"ct_int16", DataType::int16, {4, 3, 5}, 2.5, 10, ct},
      {"rle", DataType::int16, {4, 3, 5}, 2.5, 10, ct},
      {"jpeg_lossless", DataType::int16, {4, 3, 5}, 2.5, 10, ct},
      {"jpegls", DataType::int16, {4, 3, 5}, 2.5, 10, ct},
      {"single_slice", DataType::int16, {4, 3, 1}, 3, 10, ct},  // -> dz from SliceThickness
      // -> 40000 and up do not fit int16: uint16
      {"mr_uint16_reversed", DataType::uint16, {4, 3, 5}, 3, -20,
       [](double i, double j, double k) { return 40000 + 1000 * k + 10 * j + i; }},
      // -> slope 0.5 makes halves: float32; the 4 junk bits above the 12 stored are masked
      {"be_uint12_slope", DataType::float32, {4, 3, 3}, 1.5, 0,
       [](double i, double j, double k) { return 0.5 * (100 * k + 10 * j + i + 1) - 10; }},
      // -> 32 bits, big endian: beyond int16 and uint16, exact in float32
      {"be_int32", DataType::float32, {4, 3, 2}, 3, 0,
       [](double i, double j, double k) { return 70000 * k - 20000 * j + i + 100; }},
      // -> 12-bit two's complement sign-extended
      {"int12_signed", DataType::int16, {4, 3, 3}, 2, 5,
       [](double i, double j, double k) { return 500 * k + 10 * j + i - 1000; }},
      // -> 2 x stored + 1 stays within 0..255: uint8
      {"uint8_odd", DataType::uint8, {3, 3, 2}, 4, 0,
       [](double i, double j, double k) { return 2 * (50 * k + 3 * j + i) + 1; }},
  };
  for (const Fixture& fx : fixtures) {
    INFO(std::string(fx.dir));
    std::vector<std::string> warnings;
    const Volume v = io::read_dicom_series(kData + fx.dir, &warnings);
    CHECK(warnings.empty());
    CHECK(v.type() == fx.type);
    REQUIRE(v.dims() == fx.dims);
    CHECK(v.spacing() == Vec3d(0.25, 0.5, fx.dz));
    CHECK(v.origin() == Vec3d(-5.5, 7.25, fx.z0));
    for (std::uint64_t k = 0; k < fx.dims[2]; ++k)
      for (std::uint64_t j = 0; j < fx.dims[1]; ++j)
        for (std::uint64_t i = 0; i < fx.dims[0]; ++i)
          CHECK(v.value(i, j, k) == fx.value(double(i), double(j), double(k)));
  }
}

TEST_CASE("flipped, coronal and sagittal DICOM series are reordered into the patient frame, voxels in place") {
  // tests/data/dicom/make_fixtures.sh: slice k's pixel (column i, row j) is ct_int16's value
  // 300 k + 10 j + i - 1224, at p + 2.5 k n + 0.25 i r + 0.5 j c (LPS, as the file gives it)
  struct Fixture {
    const char* dir;
    Vec3d r, c, n;     // row and column cosines, slice step direction
    Dims dims;         // -> the world-ordered grid
    Vec3d spacing, origin;
  };
  const Vec3d p(-5.5, 7.25, 10);
  const std::vector<Fixture> fixtures = {
      // -> rows along -x: x reversed, its origin at the far column -5.5 - 3 x 0.25
      {"flipped", {-1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {4, 3, 3}, {0.25, 0.5, 2.5}, {-6.25, 7.25, 10}},
      // -> slices along y, rows down z: y and z swapped, z reversed (origin 10 - 2 x 0.5)
      {"coronal", {1, 0, 0}, {0, 0, -1}, {0, 1, 0}, {4, 3, 3}, {0.25, 2.5, 0.5}, {-5.5, 7.25, 9}},
      // -> columns along y, rows down z, slices along x
      {"sagittal", {0, 1, 0}, {0, 0, -1}, {1, 0, 0}, {3, 4, 3}, {2.5, 0.25, 0.5}, {-5.5, 7.25, 9}},
  };
  for (const Fixture& fx : fixtures) {
    INFO(std::string(fx.dir));
    std::vector<std::string> warnings;
    const Volume v = io::read_dicom_series(kData + fx.dir, &warnings);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("axes reordered to the world frame") != std::string::npos);
    CHECK(v.type() == DataType::int16);
    REQUIRE(v.dims() == fx.dims);
    CHECK(v.spacing() == fx.spacing);
    CHECK(v.origin() == fx.origin);
    // -> every pixel of every file is found at its own world position
    test::check_voxels_in_place(v, {4, 3, 3}, {0.25 * fx.r, 0.5 * fx.c, 2.5 * fx.n}, p,
                                [](int i, int j, int k) { return 300 * k + 10 * j + i - 1224; });
  }
}

TEST_CASE("a directory, a .dcm name or a file with the DICOM preamble is DICOM; a file reads its series") {
  CHECK(io::format_of(kData + "ct_int16") == "dicom");
  CHECK(io::format_of(kData + "ct_int16/IM_0002") == "dicom");  // by content: "DICM" at byte 128
  CHECK(io::format_of("/nowhere/slice.DCM") == "dicom");
  CHECK(io::format_of(kData + "ct_int16/README.txt") == "");
  // -> IM_0002 is one of the five slices: the whole series, through read_volume_file
  const Volume v = io::read_volume_file(kData + "ct_int16/IM_0002", nullptr);
  CHECK(v.dims() == Dims{4, 3, 5});
  CHECK(v.value(3, 2, 4) == 300 * 4 + 10 * 2 + 3 - 200 - 1024);
  // -> a file of a mixed directory reads its own series only: s3 and s4 of five
  const Volume other = io::read_dicom_series(kData + "bad/mixed_series/s4", nullptr);
  CHECK(other.dims() == Dims{4, 3, 2});
  CHECK(other.origin() == Vec3d(-5.5, 7.25, 17.5));
  CHECK(io::read_dicom_series(kData + "bad/mixed_series/s0", nullptr).dims() == Dims{4, 3, 3});
}

// A copy of ct_int16's slices in `sub`, and `damaged` there: the first `keep` bytes of `source`
std::string series_beside(const test::TempDir& dir, const std::string& sub, const std::string& source,
                          const std::string& damaged, std::size_t keep) {
  const std::string at = dir.file(sub);
  std::filesystem::create_directory(at);
  for (const char* f : {"IM_0001", "IM_0002", "IM_0003", "IM_0004", "IM_0005"})
    std::filesystem::copy_file(kData + "ct_int16/" + f, at + "/" + f);
  std::ifstream in(source, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(at + "/" + damaged, std::ios::binary) << bytes.substr(0, keep);
  return at;
}

TEST_CASE("a file stands for its series beside damaged files of other series, not beside a damaged slice of its own") {
  test::TempDir dir;
  // -> a truncated file of another series (its pixel data cut) is skipped, and said
  const std::string other = series_beside(dir, "other", kData + "bad/mixed_series/s4", "ZZ_OTHER", 800);
  std::vector<std::string> warnings;
  const Volume v = io::read_dicom_series(other + "/IM_0002", &warnings);
  CHECK(v.dims() == Dims{4, 3, 5});
  CHECK(v.value(3, 2, 4) == 300 * 4 + 10 * 2 + 3 - 200 - 1024);
  REQUIRE(warnings.size() == 1);
  INFO(warnings[0]);
  CHECK(warnings[0].find("skipped 'ZZ_OTHER', which cannot be read") != std::string::npos);
  CHECK(warnings[0].find("is of series") != std::string::npos);
  // -> the directory itself stands for every file in it: the damaged one is an error
  CHECK(error_of(other).find("ZZ_OTHER") != std::string::npos);
  // -> a truncated slice of the file's own series is an error, never a slice dropped
  const std::string same = series_beside(dir, "same", kData + "ct_int16/IM_0003", "ZZ_SAME", 800);
  const std::string lost = error_of(same + "/IM_0002");
  INFO(lost);
  CHECK(lost.find("ZZ_SAME") != std::string::npos);
  // -> so too pydicom's folder: its CT_small.dcm (one slice) reads beside MR_truncated.dcm,
  // truncated files of other series and a deflated file, each named in a warning
  if (test::file_exists(kPydicom + "CT_small.dcm")) {
    std::vector<std::string> skipped;
    CHECK(io::read_dicom_series(kPydicom + "CT_small.dcm", &skipped).dims() == Dims{128, 128, 1});
    std::string all;
    for (const std::string& w : skipped) all += w + "\n";
    INFO(all);
    CHECK(all.find("skipped 'MR_truncated.dcm'") != std::string::npos);
    CHECK(all.find("skipped 'image_dfl.dcm'") != std::string::npos);
  }
}

TEST_CASE("a scene's volume file may be a DICOM directory; with raw keys a directory stays an error") {
  const Scene s = parse_scene(R"({"volume": {"file": "ct_int16"}})", "s.json", kData);
  CHECK(s.volume->dims() == Dims{4, 3, 5});
  CHECK(s.volume_source == kData + "ct_int16");
  // -> the default scene of a volume file: a trailing slash still names the directory
  CHECK(load_scene(kData + "ct_int16/").volume->origin() == Vec3d(-5.5, 7.25, 10));
  try {
    parse_scene(R"({"volume": {"file": "ct_int16", "dims": [4, 3, 5], "dtype": "int16"}})", "s.json", kData);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("not a regular file") != std::string::npos);
  }
}

TEST_CASE("Debian's CT5N series reads in Hounsfield units exactly as pydicom reads it, where installed") {
  const std::string ct5n = kPydicom + "dicomdirtests/98892001/CT5N";
  if (!test::file_exists(ct5n + "/2062")) {
    test::missing(ct5n + " (Debian package python3-pydicom)");
    return;
  }
  std::vector<std::string> warnings;
  const Volume v = io::read_dicom_series(ct5n, &warnings);
  CHECK(warnings.empty());
  // -> 5 slices 16 x 16, 0.488281 mm pixels, 2.5 mm apart from z = -1.2375 (RescaleSlope 1,
  // RescaleIntercept -1024: int16)
  CHECK(v.type() == DataType::int16);
  CHECK(v.dims() == Dims{16, 16, 5});
  CHECK(v.spacing()[0] == 0.488281);
  CHECK(v.spacing()[1] == 0.488281);
  CHECK(v.spacing()[2] == doctest::Approx(2.5).epsilon(1e-12));
  CHECK(v.origin() == Vec3d(-72.199997, -143, -1.2375));
  CHECK(v.range() == std::pair<double, double>(-888, 85));
  check_against_pydicom(v, "ct5n");
}

TEST_CASE("Debian's CT2 misses slices, CT2N mixes orientations, 98892001 holds only subdirectories") {
  const std::string dirs = kPydicom + "dicomdirtests/";
  if (!test::file_exists(dirs + "77654033/CT2/17106")) {
    test::missing(dirs + " (Debian package python3-pydicom)");
    return;
  }
  struct Case {
    std::string path;
    std::vector<const char*> parts;
  };
  const std::vector<Case> cases = {
      // -> z = -99.48, then 103.02, 104.27, 105.52: one gap of 202.5 mm, the others 1.25
      {dirs + "77654033/CT2", {"not evenly spaced (missing slices?)", "17106' (at -99.480003 mm)",
                               "is 202.5 mm", "spacing is 1.25 mm", "4 slices"}},
      {dirs + "98892001/CT2N", {"differ in ImageOrientationPatient (0020,0037)", "0\\-1\\0\\0\\0\\-1"}},
      {dirs + "98892001", {"no DICOM images in", "it holds no files", "subdirectories are not searched",
                           "CT2N, CT5N"}},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of(c.path);
    INFO("message: ", msg);
    CHECK(msg.find("'" + c.path) != std::string::npos);
    for (const char* p : c.parts) CHECK(msg.find(p) != std::string::npos);
  }
}

TEST_CASE("pydicom's MR_small reads the same in every encoding DCMTK decodes; J2K and a truncated copy are errors") {
  if (!test::file_exists(kPydicom + "MR_small.dcm")) {
    test::missing("pydicom's test files (Debian package python3-pydicom)");
    return;
  }
  test::TempDir dir;
  for (const char* name : {"MR_small.dcm", "MR_small_implicit.dcm", "MR_small_bigendian.dcm", "MR_small_expb.dcm",
                           "MR_small_padded.dcm", "MR_small_RLE.dcm", "MR_small_jpeg_ls_lossless.dcm"}) {
    INFO(std::string(name));
    std::vector<std::string> warnings;
    const Volume v = io::read_dicom_series(alone(dir, kPydicom + name), &warnings);
    // -> MR_small_padded holds 128 bytes more pixel data than its 64 x 64 x 2: ignored, said
    CHECK(warnings.size() == (std::string(name) == "MR_small_padded.dcm" ? 1u : 0u));
    // -> one 64 x 64 slice of 0.3125 mm pixels, SliceThickness 0.8; signed 16 bits, no rescale
    CHECK(v.type() == DataType::int16);
    CHECK(v.spacing() == Vec3d(0.3125, 0.3125, 0.8));
    CHECK(v.origin() == Vec3d(-83.9063, -91.2, 6.6406));
    check_against_pydicom(v, "mr_small");
  }
  const std::string j2k = error_of(alone(dir, kPydicom + "MR_small_jp2klossless.dcm"));
  CHECK(j2k.find("transfer syntax 1.2.840.10008.1.2.4.90 (JPEG 2000 (Lossless only)) is not supported") !=
        std::string::npos);
  const std::string truncated = error_of(alone(dir, kPydicom + "MR_truncated.dcm"));
  INFO(truncated);
  CHECK(truncated.find("PixelData (7fe0,0010), are truncated: the file ends after 8130 of the 8192 bytes") !=
        std::string::npos);
}

TEST_CASE("bad DICOM series are errors naming the file or the directory and the tag") {
  struct Case {
    const char* dir;
    const char* file;  // the file the message names ("" for the directory)
    std::vector<const char*> parts;
  };
  const std::vector<Case> cases = {
      {"mixed_series", "", {"mixed series, 2 different SeriesInstanceUID (0020,000e)", "3 slices, e.g.",
                            "2 slices, e.g.", "s3'", "one of its files to read that series"}},
      {"missing_slice", "", {"not evenly spaced (missing slices?)", "s1' (at 12.5 mm) and", "s3' (at 17.5 mm) is 5 mm",
                             "spacing is 2.5 mm", "4 slices from 10 to 20 mm"}},
      {"duplicate_position", "", {"s1' (at 12.5 mm) and", "s2' (at 12.5 mm) are at the same position"}},
      {"sheared", "", {"s1' is shifted in-plane by (0, 0.8) mm", "tilted gantry"}},
      {"oblique", "s0", {"ImageOrientationPatient (0020,0037) is 0.866025\\0.5\\0\\-0.5\\0.866025\\0", "oblique",
                         "until volumes carry a transform"}},
      {"rows_differ", "", {"the slices differ in Rows (0028,0010)", "s0' has 3", "s1' has 2"}},
      {"spacing_differ", "", {"differ in PixelSpacing (0028,0030)", "has 0.5\\0.25", "has 0.5\\0.3"}},
      {"bits_differ", "", {"differ in BitsAllocated (0028,0100)", "has 16", "has 8"}},
      {"orientation_differ", "", {"differ in ImageOrientationPatient (0020,0037)", "0.999\\0.0447"}},
      {"no_position", "s1", {"ImagePositionPatient (0020,0032) is missing"}},
      {"no_spacing", "s0", {"PixelSpacing (0028,0030) is missing"}},
      {"no_orientation", "s2", {"ImageOrientationPatient (0020,0037) is missing"}},
      {"spacing_one_value", "s0", {"PixelSpacing (0028,0030) has 1 values, expected 2"}},
      {"spacing_zero", "s0", {"PixelSpacing (0028,0030) is 0.5\\0", "> 0"}},
      {"slope_zero", "s1", {"RescaleSlope (0028,1053) is 0"}},
      {"rgb", "s0", {"SamplesPerPixel (0028,0002) is 3", "not colour"}},
      {"bits12", "s0", {"BitsAllocated (0028,0100) is 12", "expected 8, 16 or 32"}},
      {"columns_zero", "s0", {"Columns (0028,0011) is 0: expected at least 1"}},
      {"bits_stored", "s0", {"BitsStored (0028,0101) is 17: expected 1 to BitsAllocated (16)"}},
      {"pixel_representation", "s0", {"PixelRepresentation (0028,0103) is 2: expected 0 (unsigned) or 1 (signed)"}},
      {"not_a_number", "s1", {"RescaleIntercept (0028,1052): expected one number, got '-1024x'"}},
      {"high_bit", "s0", {"HighBit (0028,0102) is 16", "expected BitsStored - 1 (11)"}},
      {"multiframe", "s0", {"NumberOfFrames (0028,0008) is 2", "multi-frame images are not supported"}},
      {"modality_lut", "s0", {"ModalityLUTSequence (0028,3000) is not supported"}},
      {"short_pixel_data", "s1", {"PixelData (7fe0,0010), hold 20 bytes, fewer than Rows x Columns x BitsAllocated / 8 = 24"}},
      {"truncated", "s1", {"PixelData (7fe0,0010), are truncated", "ends after 10 of the 24 bytes declared"}},
      {"jpeg2000", "s0", {"transfer syntax 1.2.840.10008.1.2.4.90 (JPEG 2000 (Lossless only)) is not supported",
                          "RLE, JPEG and JPEG-LS"}},
      {"corrupt", "s2", {"cannot parse it (DCMTK: "}},
      {"not_dicom", "", {"no DICOM images in", "none of its 2 files is one"}},
  };
  // The deflated syntax is refused (fuzz_dicom found DCMTK allocating what an inflated element declares)
  const std::string deflated = error_of(kData + "deflated");
  CHECK(deflated.find("transfer syntax 1.2.840.10008.1.2.1.99 (Deflated Explicit VR Little Endian) is not supported") !=
        std::string::npos);
  for (const Case& c : cases) {
    const std::string dir = kData + "bad/" + c.dir;
    const std::string msg = error_of(dir);
    INFO(std::string(c.dir), ": ", msg);
    CHECK(msg.find(*c.file ? "DICOM file '" + dir + "/" + c.file + "'" : "'" + dir + "'") != std::string::npos);
    for (const char* p : c.parts) CHECK(msg.find(p) != std::string::npos);
  }

  // Paths: missing, an empty directory, a file that is not DICOM, a DICOM file without pixels
  test::TempDir tmp;
  std::filesystem::create_directory(tmp.file("empty"));
  const std::string not_dicom = tmp.write("notes.dcm", "not DICOM");
  const struct {
    std::string path;
    std::vector<const char*> parts;
  } paths[] = {
      {tmp.file("missing"), {"cannot open DICOM series", "No such file or directory"}},
      {tmp.file("empty"), {"no DICOM images in", "it holds no files)"}},
      {not_dicom, {"not a DICOM file (no 'DICM' at byte 128)"}},
      {kData + "ct_int16/DICOMDIR", {"not an image (it has no PixelData (7fe0,0010))"}},
  };
  for (const auto& p : paths) {
    const std::string msg = error_of(p.path);
    INFO(p.path, ": ", msg);
    CHECK(msg.find("'" + p.path + "'") != std::string::npos);
    for (const char* part : p.parts) CHECK(msg.find(part) != std::string::npos);
  }
  // Through read_volume_file a .dcm that is not DICOM is the DICOM reader's error too
  try {
    io::read_volume_file(not_dicom, nullptr);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("not a DICOM file") != std::string::npos);
  }
}

TEST_CASE("a DICOM series larger than the memory budget is refused before its voxels are allocated") {
  const std::string ct5n = kPydicom + "dicomdirtests/98892001/CT5N";
  if (!test::file_exists(ct5n + "/2062")) {
    test::missing(ct5n + " (Debian package python3-pydicom)");
    return;
  }
  // -> each slice file (3936 bytes) fits 5000 bytes; 16 x 16 x 5 voxels of float32 plus the
  // int16 copy they narrow into (7680 bytes) do not
  setenv("VOLCAST_MAX_MEMORY_BYTES", "5000", 1);
  const std::string msg = error_of(ct5n);
  unsetenv("VOLCAST_MAX_MEMORY_BYTES");
  INFO(msg);
  CHECK(msg.find("DICOM series '" + ct5n + "': needs 7680 bytes") != std::string::npos);
  CHECK(msg.find("5000 bytes (") != std::string::npos);
}

}  // TEST_SUITE
