// OME-Zarr in and out (io/zarr.h, README "volume files"): a volume written by volcast convert
// reads back equal for every type at sizes that end inside chunks, each pyramid level the
// 2 x 2 x 2 mean of the one before; hand-written stores (tests/support/zarr_store.h) read
// through every codec, separator and Zarr version, with missing chunks, big-endian types,
// a time axis, channels and levels; a box reads only the chunks it overlaps; bad stores and
// outputs fail naming the file and key path, and a failed convert writes nothing.
#include <doctest/doctest.h>

#include <signal.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "io/zarr.h"
#include "io/temporaries.h"
#include "support/cli.h"
#include "support/processes.h"
#include "support/temp_dir.h"
#include "support/zarr_store.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;
namespace fs = std::filesystem;

TEST_SUITE("zarr") {

namespace {

// A volume of `type` with values spread over the type's range
Volume patterned(DataType type, const Dims& dims) {
  Grid g;
  g.dims = dims;
  g.spacing = {0.5, 1.25, 2};
  g.origin = {3, -1, 0.25};
  Volume v(type, g);
  for (std::uint64_t k = 0; k < dims[2]; ++k)
    for (std::uint64_t j = 0; j < dims[1]; ++j)
      for (std::uint64_t i = 0; i < dims[0]; ++i) {
        const std::uint64_t h = (i * 7 + j * 13 + k * 29) % 251;
        double x = 0;
        switch (type) {
          case DataType::uint8: x = double(h); break;
          case DataType::uint16: x = double(h * 261); break;
          case DataType::int16: x = double(h * 261) - 32000; break;
          case DataType::float32: x = std::sin(double(i) * 0.3) * 100 + double(j) - 0.125 * double(k); break;
        }
        v.set_value(i, j, k, x);
      }
  return v;
}

// The test's own mean of 2 x 2 x 2 voxels of `v` at output voxel (x, y, z)
double mean8(const Volume& v, std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  double sum = 0;
  for (std::uint64_t k = 0; k < 2; ++k)
    for (std::uint64_t j = 0; j < 2; ++j)
      for (std::uint64_t i = 0; i < 2; ++i) sum += v.value(2 * x + i, 2 * y + j, 2 * z + k);
  return v.type() == DataType::float32 ? double(float(sum / 8)) : std::round(sum / 8);
}

// f(t, c, z, y, x): the value of a hand-written store's voxel
double f5(const std::vector<std::uint64_t>& a) {
  return double(1000 * a[0] + 300 * a[1] + 37 * a[2] + 11 * a[3] + a[4]);
}

// A t, c, z, y, x store of shape 2 x 3 x 5 x 7 x 9 in `store`
void five_d_store(const std::string& store, const std::string& codec, char separator, int zarr_format) {
  test::write_group(store, R"([{"name": "t", "type": "time"}, {"name": "c", "type": "channel"},
      {"name": "z", "type": "space", "unit": "micrometer"}, {"name": "y", "type": "space", "unit": "micrometer"},
      {"name": "x", "type": "space", "unit": "micrometer"}])", {"[1, 1, 0.5, 0.25, 2]"}, {"[0, 0, 10, 20, 30]"},
                    zarr_format);
  test::StoreArray a;
  a.shape = {2, 3, 5, 7, 9};
  a.chunks = {1, 2, 2, 3, 4};
  a.codec = codec;
  a.separator = separator;
  a.zarr_format = zarr_format;
  a.value = f5;
  test::write_array(store + "/0", a);
}

// A z, y, x store of one level in `store`
void three_d_store(const std::string& store, const test::StoreArray& a) {
  test::write_group(store, R"([{"name": "z", "type": "space"}, {"name": "y", "type": "space"},
      {"name": "x", "type": "space"}])", {"[1, 1, 1]"}, {"[0, 0, 0]"});
  test::write_array(store + "/0", a);
}

doctest::Contains has(const std::string& s) { return doctest::Contains(s.c_str()); }

double f3(const std::vector<std::uint64_t>& a) { return double(37 * a[0] + 11 * a[1] + a[2]); }

}  // namespace

TEST_CASE("a volume written as OME-Zarr reads back equal for every type, raw and zlib, its levels the 2x2x2 mean") {
  test::TempDir dir;
  for (DataType type : {DataType::uint8, DataType::uint16, DataType::int16, DataType::float32})
    for (bool raw : {false, true}) {
      const std::string type_name(to_string(type));
      CAPTURE(type_name);
      CAPTURE(raw);
      const Volume v = patterned(type, {131, 7, 70});  // (levels 131 x 7 x 70, 65 x 3 x 35, 32 x 1 x 17)
      const std::string path = dir.file(std::string(to_string(type)) + (raw ? "_raw" : "") + ".ome.zarr");
      io::ZarrWriteOptions o;
      o.chunk = 16;
      o.raw = raw;
      REQUIRE(io::write_zarr(v, path, {}, o) == std::vector<std::string>{path});
      CHECK(io::format_of(path) == "zarr");
      const Volume back = io::read_volume_file(path, nullptr);
      REQUIRE(back.type() == type);
      CHECK(back.dims() == v.dims());
      CHECK(back.spacing() == v.spacing());
      CHECK(back.origin() == v.origin());
      CHECK(std::memcmp(back.data(), v.data(), std::size_t(v.size_bytes())) == 0);
      // Raw chunks are the padded chunk's bytes; zlib's are smaller
      const auto chunk_size = fs::file_size(path + "/0/0/0/0");
      CHECK((raw ? chunk_size == 16 * 7 * 16 * bytes_per_voxel(type) : chunk_size < 16 * 7 * 16 * bytes_per_voxel(type)));
      Volume above = back;
      const Dims expected[3] = {{131, 7, 70}, {65, 3, 35}, {32, 1, 17}};
      for (int level = 1; level < 3; ++level) {
        CAPTURE(level);
        const Volume l = io::read_volume_file(path, nullptr, -1, io::ZarrPick{level, 0});
        REQUIRE(l.dims() == expected[level]);
        CHECK(l.spacing().x == doctest::Approx(above.spacing().x * 2));
        CHECK(l.origin().z == doctest::Approx(above.origin().z + 0.5 * above.spacing().z));
        for (std::uint64_t z = 0; z < l.dims()[2]; ++z)
          for (std::uint64_t y = 0; y < l.dims()[1]; ++y)
            for (std::uint64_t x = 0; x < l.dims()[0]; ++x)
              if (l.value(x, y, z) != doctest::Approx(mean8(above, x, y, z)).epsilon(1e-6)) {
                CHECK(l.value(x, y, z) == doctest::Approx(mean8(above, x, y, z)).epsilon(1e-6));
                x = y = z = 1u << 30;
              }
        above = l;
      }
      CHECK_THROWS_WITH_AS(io::read_volume_file(path, nullptr, -1, io::ZarrPick{3, 0}),
                           doctest::Contains("datasets: level 3 is past the last, 2"), InputError);
    }
  // The pyramid also stops before an axis would go below one voxel
  const Volume flat = patterned(DataType::uint8, {200, 3, 150});
  io::write_zarr(flat, dir.file("flat.ome.zarr"), {});
  CHECK(io::open_zarr(dir.file("flat.ome.zarr"), 1, nullptr).grid.dims == Dims{100, 1, 75});
  CHECK_THROWS_AS(io::open_zarr(dir.file("flat.ome.zarr"), 2, nullptr), InputError);
  // 64^3 chunks by default
  CHECK(io::open_zarr(dir.file("flat.ome.zarr"), 0, nullptr).array.chunks == std::vector<std::uint64_t>{64, 3, 64});
}

TEST_CASE("hand-written stores read through every codec, both separators and Zarr v2 and v3") {
  test::TempDir dir;
  for (int format : {2, 3})
    for (const char* codec : {"raw", "zlib", "gzip", "zstd", "blosc"})
      for (char separator : {'.', '/'}) {
        if (format == 3 && std::string(codec) == "zlib") continue;  // (v3 has gzip, not zlib)
        CAPTURE(format);
        const std::string codec_name = codec;
        CAPTURE(codec_name);
        CAPTURE(separator);
        const std::string store = dir.file(std::string("s") + std::to_string(format) + codec + (separator == '/' ? "n" : "d") + ".zarr");
        five_d_store(store, codec, separator, format);
        std::vector<std::string> warnings;
        const Volume v = io::read_zarr(store, io::ZarrPick{0, 2}, 1, &warnings);
        REQUIRE(v.dims() == Dims{9, 7, 5});
        CHECK(v.type() == DataType::uint16);
        CHECK(v.spacing() == Vec3d(2, 0.25, 0.5));
        CHECK(v.origin() == Vec3d(30, 20, 10));
        bool all = true;
        for (std::uint64_t z = 0; z < 5; ++z)
          for (std::uint64_t y = 0; y < 7; ++y)
            for (std::uint64_t x = 0; x < 9; ++x) all = all && v.value(x, y, z) == f5({1, 2, z, y, x});
        CHECK(all);
        CHECK(io::volume_time_steps(store) == 2);
      }
}

TEST_CASE("missing chunks hold fill_value; big-endian and other dtypes convert as the other readers do") {
  test::TempDir dir;
  struct Case {
    const char* dtype;
    DataType kept;
    double offset;
  };
  for (const Case& c : {Case{">i2", DataType::int16, -200}, Case{"|u1", DataType::uint8, 0}, Case{"<f4", DataType::float32, -0.5},
                        Case{">f8", DataType::float32, -0.5}, Case{"<i4", DataType::float32, -100000},
                        Case{"|i1", DataType::int16, -120}, Case{">u2", DataType::uint16, 0}}) {
    const std::string dtype = c.dtype;
    CAPTURE(dtype);
    const std::string store = dir.file(std::string("m") + c.dtype + ".zarr");
    test::StoreArray a;
    a.shape = {4, 5, 6};
    a.chunks = {2, 2, 2};
    a.dtype = c.dtype;
    a.fill = c.dtype[1] == 'u' ? 7 : -7;
    a.value = [&](const std::vector<std::uint64_t>& i) { return std::floor(f3(i) * (std::string(c.dtype) == "|i1" ? 0.5 : 1)) + c.offset; };
    three_d_store(store, a);
    fs::remove(store + "/0/0.0.0");
    std::vector<std::string> warnings;
    const Volume v = io::read_volume_file(store, &warnings);
    REQUIRE(v.type() == c.kept);
    bool all = true;
    for (std::uint64_t z = 0; z < 4; ++z)
      for (std::uint64_t y = 0; y < 5; ++y)
        for (std::uint64_t x = 0; x < 6; ++x)
          all = all && v.value(x, y, z) == (z < 2 && y < 2 && x < 2 ? a.fill : a.value({z, y, x}));
    CHECK(all);
    const bool converted = c.kept == DataType::float32 ? std::string(c.dtype) != "<f4" : std::string(c.dtype) == "|i1";
    CHECK(warnings.size() == (converted ? 1u : 0u));
  }
  // Space axes of different units: one warning naming them
  {
    const std::string mixed = dir.file("units.zarr");
    test::StoreArray m;
    m.shape = {2, 2, 2};
    m.chunks = {2, 2, 2};
    m.value = f3;
    test::write_group(mixed, R"([{"name": "z", "type": "space", "unit": "micrometer"}, {"name": "y", "type": "space"},
        {"name": "x", "type": "space", "unit": "nanometer"}])", {"[1, 1, 1]"}, {"[0, 0, 0]"});
    test::write_array(mixed + "/0", m);
    std::vector<std::string> warnings;
    io::read_volume_file(mixed, &warnings);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("axes: the space axes have different units (micrometer, nanometer)") != std::string::npos);
  }
  // Every chunk missing (here: chunks under nested keys the metadata does not declare) is
  // the fill value everywhere, with a warning saying so
  test::StoreArray nested;
  nested.shape = {3, 3, 3};
  nested.chunks = {2, 2, 2};
  nested.separator = '/';
  nested.fill = 5;
  nested.value = f3;
  const std::string store = dir.file("nested.zarr");
  three_d_store(store, nested);
  std::string meta = test::read_file(store + "/0/.zarray");
  const std::string declared = "\"dimension_separator\": \"/\"";
  meta.replace(meta.find(declared), declared.size(), "\"dimension_separator\": \".\"");
  std::ofstream(store + "/0/.zarray") << meta;
  std::vector<std::string> warnings;
  const Volume v = io::read_volume_file(store, &warnings);
  CHECK(v.value(2, 1, 0) == 5);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("none of its 8 chunk files exists (the first is '" + store + "/0/0.0.0')") != std::string::npos);
}

TEST_CASE("a scene's volume.time, volume.channel and volume.level pick a store's step, channel and level") {
  test::TempDir dir;
  const std::string store = dir.file("img.ome.zarr");
  five_d_store(store, "zstd", '/', 2);
  // A second level: 1 x 3 x 4 (z, y, x), scale twice the first
  test::write_group(store, R"([{"name": "t", "type": "time"}, {"name": "c", "type": "channel"},
      {"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}])",
                    {"[1, 1, 0.5, 0.25, 2]", "[1, 1, 1, 0.5, 4]"}, {"[0, 0, 10, 20, 30]", "[0, 0, 10.25, 20.125, 31]"});
  test::StoreArray l1;
  l1.shape = {2, 3, 2, 3, 4};
  l1.chunks = {1, 1, 2, 3, 4};
  l1.codec = "blosc";
  l1.value = [](const std::vector<std::uint64_t>& a) { return 5000 + f5(a); };
  test::write_array(store + "/1", l1);
  const Scene s = parse_scene(R"({"volume": {"file": "img.ome.zarr", "time": 1, "channel": 2, "level": 1}})", "scene.json",
                              dir.path());
  REQUIRE(s.volume->dims() == Dims{4, 3, 2});
  CHECK(s.volume->spacing() == Vec3d(4, 0.5, 1));
  CHECK(s.volume->origin() == Vec3d(31, 20.125, 10.25));
  CHECK(s.volume->value(3, 2, 1) == 5000 + f5({1, 2, 1, 2, 3}));
  CHECK(s.time_steps() == 2);
  CHECK(s.time == 1);
  Scene step0 = s;
  set_time(step0, 0);
  CHECK(step0.volume->value(3, 2, 1) == 5000 + f5({0, 2, 1, 2, 3}));
  CHECK_THROWS_WITH_AS(parse_scene(R"({"volume": {"file": "img.ome.zarr", "level": 2}})", "scene.json", dir.path()),
                       doctest::Contains("multiscales[0].datasets: level 2 is past the last, 1"), InputError);
  CHECK_THROWS_WITH_AS(parse_scene(R"({"volume": {"file": "img.ome.zarr", "channel": 3}})", "scene.json", dir.path()),
                       doctest::Contains("channel 3 is past the last, 2"), InputError);
  CHECK_THROWS_WITH_AS(parse_scene(R"({"volume": {"file": "img.ome.zarr", "time": 2}})", "scene.json", dir.path()),
                       doctest::Contains("volume.time: time step 2 is past the last, 1"), InputError);
  CHECK_THROWS_WITH_AS(parse_scene(R"({"volume": {"file": "img.ome.zarr", "level": "x"}})", "scene.json", dir.path()),
                       doctest::Contains("volume.level"), InputError);
  // Only a store has levels
  const Volume plain = patterned(DataType::uint8, {4, 4, 4});
  io::write_volume_file(plain, dir.file("p.nrrd"));
  CHECK_THROWS_WITH_AS(parse_scene(R"({"volume": {"file": "p.nrrd", "level": 1}})", "scene.json", dir.path()),
                       doctest::Contains("level"), InputError);
}

TEST_CASE("a box of a store equals the crop of the whole read and reads only the chunks it overlaps") {
  test::TempDir dir;
  const std::string path = dir.file("box.ome.zarr");
  const Volume v = patterned(DataType::float32, {45, 38, 41});
  io::ZarrWriteOptions o;
  o.chunk = 16;
  io::write_zarr(v, path, {}, o);
  std::string why;
  std::optional<io::BoxSource> source = io::box_source(path, -1, &why);
  REQUIRE(source);
  CHECK(source->grid.dims == v.dims());
  CHECK(source->kept == DataType::float32);
  const Dims first{17, 3, 20}, dims{20, 12, 9};  // (chunks x 1 of 0-2, y 0, z 1)
  auto check_box = [&](const Volume& box) {
    REQUIRE(box.dims() == dims);
    CHECK(box.origin() == v.grid().position(first[0], first[1], first[2]));
    bool all = true;
    for (std::uint64_t z = 0; z < dims[2]; ++z)
      for (std::uint64_t y = 0; y < dims[1]; ++y)
        for (std::uint64_t x = 0; x < dims[0]; ++x)
          all = all && box.value(x, y, z) == v.value(first[0] + x, first[1] + y, first[2] + z);
    CHECK(all);
  };
  check_box(source->read(first, dims, nullptr));
  // A chunk outside the box made unreadable: the whole read fails, the box read does not
  std::ofstream(path + "/0/0/2/0", std::ios::binary) << "not a zlib stream";
  CHECK_THROWS_WITH_AS(io::read_volume_file(path, nullptr), doctest::Contains("0/0/2/0"), InputError);
  check_box(source->read(first, dims, nullptr));
  check_box(io::box_source(path, -1, &why)->read(first, dims, nullptr));
  // A rank's brick of a scene over the store (load_scene_brick, as mpirun's ranks read it)
  const std::string scene = dir.write("brick.json", R"({"volume": {"file": "box.ome.zarr"}, "camera": {"width": 8, "height": 8},
      "transfer": {"points": [[-100, 0, 0, 0, 0], [200, 1, 1, 1, 1]]}})");
  const std::optional<Scene> brick = load_scene_brick(scene, [&](const Grid&) { return std::make_pair(first, dims); }, &why);
  REQUIRE_MESSAGE(brick, why);
  check_box(*brick->volume);
  CHECK(brick->brick_of->whole.dims == v.dims());
}

TEST_CASE("bad stores are errors naming the file, the key path and what was expected") {
  test::TempDir dir;
  test::StoreArray a;
  a.shape = {4, 5, 6};
  a.chunks = {2, 2, 2};
  a.value = f3;
  struct Bad {
    const char* name;
    std::string file;     // the metadata file to rewrite ("" keeps it)
    std::string text;     // its new text
    std::string expected; // in the message, after the file's path
  };
  const std::string zarray = R"({"zarr_format": 2, "shape": [4, 5, 6], "chunks": [2, 2, 2], "dtype": "<u2", )";
  const std::string tail = R"("fill_value": 0, "order": "C", "filters": null})";
  const std::vector<Bad> bads = {
      {"bad JSON", ".zattrs", "{\"multiscales\": [", "invalid JSON at byte"},
      {"no multiscales", ".zattrs", "{}", "multiscales: is missing"},
      {"missing dtype", "0/.zarray", R"({"zarr_format": 2, "shape": [4, 5, 6], "chunks": [2, 2, 2], "compressor": null, )" + tail,
       "dtype: is missing"},
      {"unknown codec", "0/.zarray", zarray + R"("compressor": {"id": "lz4"}, )" + tail,
       "compressor.id: the codec 'lz4' is not read"},
      {"a filter", "0/.zarray", zarray + R"("compressor": null, "fill_value": 0, "order": "C", "filters": [{"id": "delta"}]})",
       "filters: the filter \"delta\" is not read"},
      {"unsupported dtype", "0/.zarray", R"({"zarr_format": 2, "shape": [4, 5, 6], "chunks": [2, 2, 2], "dtype": "<f2", "compressor": null, )" + tail,
       "dtype: unsupported dtype '<f2'"},
      {"a fill value the dtype cannot hold", "0/.zarray", zarray + R"("compressor": null, "fill_value": -1, "order": "C", "filters": null})",
       "fill_value: expected an integer the dtype <u2 holds, in [0, 65536), got -1"},
      {"Fortran order", "0/.zarray", zarray + R"("compressor": null, "fill_value": 0, "order": "F", "filters": null})",
       "order: 'F' is not read"},
      {"chunks of the wrong rank", "0/.zarray", R"({"zarr_format": 2, "shape": [4, 5, 6], "chunks": [2, 2], "dtype": "<u2", "compressor": null, )" + tail,
       "chunks: expected 3 integers"},
      {"a shape of other axes", "0/.zarray", R"({"zarr_format": 2, "shape": [4, 5], "chunks": [2, 2], "dtype": "<u2", "compressor": null, )" + tail,
       "shape: has 2 axes, the multiscales name 3"},
      {"an unknown axis type", ".zattrs", R"({"multiscales": [{"axes": [{"name": "z", "type": "space"}, {"name": "q", "type": "quux"},
       {"name": "x", "type": "space"}], "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [1, 1, 1]}]}]}]})",
       "multiscales[0].axes[1].type: expected space, time or channel, got 'quux'"},
      {"a zero scale", ".zattrs", R"({"multiscales": [{"axes": [{"name": "z", "type": "space"}, {"name": "y", "type": "space"},
       {"name": "x", "type": "space"}], "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [1, 0, 1]}]}]}]})",
       "coordinateTransformations[0].scale[1]: a space axis's scale must be > 0"},
  };
  for (const Bad& b : bads) {
    CAPTURE(b.name);
    const std::string store = dir.file(std::string(b.name) + ".zarr");
    three_d_store(store, a);
    std::ofstream(store + "/" + b.file) << b.text;
    CHECK_THROWS_WITH_AS(io::read_volume_file(store, nullptr), has(store + "/" + b.file + ": "), InputError);
    CHECK_THROWS_WITH_AS(io::read_volume_file(store, nullptr), has(b.expected), InputError);
  }
  // A chunk of the wrong size on disk, a corrupt compressed one
  const std::string store = dir.file("short.zarr");
  three_d_store(store, a);
  std::ofstream(store + "/0/1.0.2", std::ios::binary) << "abc";
  CHECK_THROWS_WITH_AS(io::read_volume_file(store, nullptr),
                       has("the chunk '" + store + "/0/1.0.2' of OME-Zarr '" + store + "' level 0: holds 3 bytes, "
                                         "a chunk of this array holds 16"),
                       InputError);
  test::StoreArray z = a;
  z.codec = "zstd";
  three_d_store(dir.file("z.zarr"), z);
  std::ofstream(dir.file("z.zarr/0/0.0.0"), std::ios::binary) << "abc";
  CHECK_THROWS_WITH_AS(io::read_volume_file(dir.file("z.zarr"), nullptr), doctest::Contains("0.0.0' of OME-Zarr"), InputError);
  // v3: an unread codec, by name
  test::StoreArray v3 = a;
  v3.zarr_format = 3;
  const std::string s3 = dir.file("v3.zarr");
  test::write_group(s3, R"([{"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}])",
                    {"[1, 1, 1]"}, {"[0, 0, 0]"}, 3);
  test::write_array(s3 + "/0", v3);
  CHECK(io::read_volume_file(s3, nullptr).value(5, 4, 3) == f3({3, 4, 5}));
  std::string meta = test::read_file(s3 + "/0/zarr.json");
  meta.replace(meta.find("\"bytes\""), 7, "\"sharding_indexed\"");
  std::ofstream(s3 + "/0/zarr.json") << meta;
  CHECK_THROWS_WITH_AS(io::read_volume_file(s3, nullptr),
                       has(s3 + "/0/zarr.json: codecs[0].name: the codec 'sharding_indexed' is not read"),
                       InputError);
  CHECK_THROWS_AS(io::read_volume_file(dir.file("none.ome.zarr"), nullptr), FileNotFound);
}

TEST_CASE("volcast convert writes OME-Zarr under the output rules and writes nothing when it fails") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", R"({"volume": {"generator": "sphere", "dims": [70, 20, 9], "dtype": "uint16"}})");
  const std::string out = dir.file("out.ome.zarr");
  test::Run r = test::run_cli("convert '" + scene + "' '" + out + "'");
  REQUIRE(r.exit_code == 0);
  CHECK(io::open_zarr(out, 1, nullptr).grid.dims == Dims{35, 10, 4});
  r = test::run_cli("info '" + out + "'");
  CHECK(r.output.find("levels:     0: 70 x 20 x 9, 1: 35 x 10 x 4 (OME-Zarr); level 0 of 2 shown below") != std::string::npos);
  // A failed read: the existing store stays as it was, no temporary is left
  const std::string before = test::read_file(out + "/0/0/0/0");
  dir.write("bad.json", R"({"volume": {"generator": "sphere", "dims": [0, 20, 9]}})");
  r = test::run_cli("convert '" + dir.file("bad.json") + "' '" + out + "'");
  CHECK(r.exit_code != 0);
  CHECK(test::read_file(out + "/0/0/0/0") == before);
  // Replaced by a successful one
  dir.write("s2.json", R"({"volume": {"generator": "sphere", "dims": [30, 20, 9], "dtype": "uint16"}})");
  r = test::run_cli("convert '" + dir.file("s2.json") + "' '" + out + "'");
  CHECK(r.exit_code == 0);
  CHECK(io::open_zarr(out, 0, nullptr).grid.dims == Dims{30, 20, 9});
  // Refused: a regular file, a directory that is not a store, the input itself
  const std::string file = dir.write("f.ome.zarr", "keep");
  r = test::run_cli("convert '" + scene + "' '" + file + "'");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("exists and is not a directory") != std::string::npos);
  CHECK(test::read_file(file) == "keep");
  fs::create_directory(dir.file("plain.zarr"));
  dir.write("plain.zarr/notes.txt", "mine");
  r = test::run_cli("convert '" + scene + "' '" + dir.file("plain.zarr") + "'");
  CHECK(r.output.find("is a directory that is not a Zarr store") != std::string::npos);
  CHECK(test::read_file(dir.file("plain.zarr/notes.txt")) == "mine");
  r = test::run_cli("convert '" + out + "' '" + out + "'");
  CHECK(r.output.find("is (or holds) the input") != std::string::npos);
  // A store read and written as NRRD gives the voxels back
  r = test::run_cli("convert '" + out + "' '" + dir.file("back.nrrd") + "'");
  CHECK(r.exit_code == 0);
  CHECK(io::read_volume_file(dir.file("back.nrrd"), nullptr).dims() == Dims{30, 20, 9});
  for (const auto& e : fs::directory_iterator(dir.path()))
    CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
}

}  // TEST_SUITE

TEST_SUITE("zarr") {

TEST_CASE("SIGTERM while a store is written removes its temporary directory with everything in it") {
  test::TempDir dir;
  dir.write("keep.txt", "mine");
  const int status = test::in_child([&] {
    const std::string temp = io::create_temporary_directory(dir.path(), "out.ome.zarr", dir.file("out.ome.zarr"));
    // A store's depth: level / z / y / x chunks, more entries than one getdents64 buffer holds
    for (int z = 0; z < 3; ++z)
      for (int y = 0; y < 40; ++y) {
        const std::string row = temp + "/0/" + std::to_string(z) + "/" + std::to_string(y);
        fs::create_directories(row);
        for (int x = 0; x < 5; ++x) std::ofstream(row + "/" + std::to_string(x)) << "chunk";
      }
    std::ofstream(temp + "/.zattrs") << "{}";
    if (io::registered_temporaries() != 1) return 3;
    ::raise(SIGTERM);
    return 0;
  });
  CHECK(WIFSIGNALED(status));
  if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == SIGTERM);
  CHECK(test::names_in(dir.path()) == std::vector<std::string>{"keep.txt"});
}

}  // TEST_SUITE
