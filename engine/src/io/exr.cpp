// OpenEXR output and input of float RGBA images with volcast metadata attributes.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <ImfDoubleAttribute.h>
#include <ImfArray.h>
#include <half.h>
#include <openexr.h>

#include <cstdint>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "io/image_files.h"
#include "io/output_files.h"
#include "io/volume_io.h"
#include "volcast/error.h"
#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast {

namespace {
constexpr const char* kPrefix = "volcast:";

// The headers are validated by OpenEXRCore before the C++ library reads them: Imf's
// Header::readFrom allocates whatever size an attribute declares and parses typed
// attributes past their declared sizes (fuzz_exr: 1.6 GB from a 1.2 KB file), while Core
// checks every attribute against its size and the file's, and here allocates through a
// budget (a header needs little more than the file holds; the cap refuses the rest).
thread_local std::size_t t_core_budget = 0;

void* core_alloc(std::size_t bytes) {
  if (bytes > t_core_budget) return nullptr;
  void* p = std::malloc(bytes + 16);
  if (!p) return nullptr;
  t_core_budget -= bytes;
  std::memcpy(p, &bytes, sizeof bytes);
  return static_cast<char*>(p) + 16;
}

void core_free(void* ptr) {
  if (!ptr) return;
  char* p = static_cast<char*>(ptr) - 16;
  std::size_t bytes = 0;
  std::memcpy(&bytes, p, sizeof bytes);
  t_core_budget += bytes;
  std::free(p);
}

thread_local std::string t_core_error;

void core_error(exr_const_context_t, exr_result_t, const char* msg) {
  if (t_core_error.empty() && msg) t_core_error = msg;
}

[[noreturn]] void fail_core(const std::string& path, exr_result_t rc, const std::string& during) {
  throw InputError("cannot read EXR '" + path + "': " +
                   (t_core_error.empty() ? exr_get_default_error_message(rc) : t_core_error) + " (" + during + ")");
}

// The first part's chunks (line blocks or tiles) against the file's size, before a pixel is
// allocated: the offset table holds 8 bytes a chunk and each chunk at least its leader (a
// line block's y and size, 8 bytes; a tile's 20), and in a scanline file every chunk's
// offset and size must lie inside the file (an 11 KB file claiming 20000^2 pixels holds
// neither: OpenEXR read it whole, 7.8 GB, before finding the lines missing)
void check_chunks(exr_context_t ctx, const std::string& path, std::uint64_t file_size, const exr_attr_box2i_t& box) {
  std::int32_t chunks = 0, lines = 1;
  exr_storage_t storage = EXR_STORAGE_SCANLINE;
  exr_result_t rc = exr_get_chunk_count(ctx, 0, &chunks);
  if (rc == EXR_ERR_SUCCESS) rc = exr_get_storage(ctx, 0, &storage);
  if (rc != EXR_ERR_SUCCESS) fail_core(path, rc, "the chunk count");
  const std::uint64_t leader = storage == EXR_STORAGE_SCANLINE ? 8 : 20;
  const std::uint64_t least = std::uint64_t(chunks) * (8 + leader);
  const std::string size = std::to_string(std::int64_t(box.max.x) - box.min.x + 1) + " x " +
                           std::to_string(std::int64_t(box.max.y) - box.min.y + 1);
  if (least > file_size)
    throw InputError("cannot read EXR '" + path + "': the header declares " + size + " pixels in " +
                     std::to_string(chunks) + " chunks, whose offset table and chunk leaders alone take " +
                     std::to_string(least) + " bytes, but the file holds " + std::to_string(file_size) +
                     " (truncated, or a header claiming more than the file holds)");
  if (storage != EXR_STORAGE_SCANLINE) return;
  if ((rc = exr_get_scanlines_per_chunk(ctx, 0, &lines)) != EXR_ERR_SUCCESS) fail_core(path, rc, "the lines per chunk");
  for (std::int32_t c = 0; c < chunks; ++c) {
    const std::int64_t y = std::int64_t(box.min.y) + std::int64_t(c) * lines;
    const std::string which = "chunk " + std::to_string(c) + " of " + std::to_string(chunks) + " (lines " +
                              std::to_string(y) + " to " + std::to_string(std::min<std::int64_t>(y + lines - 1, box.max.y)) +
                              " of " + size + " pixels)";
    exr_chunk_info_t info{};
    t_core_error.clear();
    rc = exr_read_scanline_chunk_info(ctx, 0, int(y), &info);
    if (rc != EXR_ERR_SUCCESS)
      throw InputError("cannot read EXR '" + path + "': " + which + " is not in the file (" +
                       (t_core_error.empty() ? exr_get_default_error_message(rc) : t_core_error) +
                       "); expected every chunk the header declares inside the file");
    if (info.data_offset > file_size || info.packed_size > file_size - info.data_offset)
      throw InputError("cannot read EXR '" + path + "': " + which + " declares bytes " + std::to_string(info.data_offset) +
                       " to " + std::to_string(info.data_offset + info.packed_size) + ", past the end of the " +
                       std::to_string(file_size) + " bytes of the file");
  }
}

// The first part's data window of a header OpenEXRCore accepts under the cap, checked
// before anything is allocated for it: its size in 64 bits (a hostile header's corners
// overflow int) within the sizes volcast reads and writes and the memory budget (the 20
// bytes a pixel), and its chunks against the file's size
Imath::Box2i validated_data_window(const std::string& path, std::uint64_t file_size) {
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  init.error_handler_fn = core_error;
  init.alloc_fn = core_alloc;
  init.free_fn = core_free;
  init.flags = EXR_CONTEXT_FLAG_STRICT_HEADER;
  t_core_budget = std::size_t(std::min<std::uint64_t>(4 * file_size + (1u << 20), std::uint64_t(1) << 30));
  t_core_error.clear();
  exr_context_t ctx = nullptr;
  exr_attr_box2i_t box{};
  exr_result_t rc = exr_start_read(&ctx, path.c_str(), &init);
  if (rc == EXR_ERR_SUCCESS) rc = exr_get_data_window(ctx, 0, &box);
  try {
    if (rc != EXR_ERR_SUCCESS) fail_core(path, rc, "OpenEXRCore's header check");
    const std::int64_t w = std::int64_t(box.max.x) - box.min.x + 1, h = std::int64_t(box.max.y) - box.min.y + 1;
    if (w < 1 || h < 1 || w > io::kMaxExrSide || h > io::kMaxExrSide)
      throw InputError("cannot read EXR '" + path + "': the data window is " + std::to_string(w) + " x " +
                       std::to_string(h) + " pixels; volcast reads 1 to 65536 on each side");
    io::check_exr_size(w, h, path, "read");
    check_chunks(ctx, path, file_size, box);
    check_fits_in_memory(std::uint64_t(w * h) * 20,
                         "EXR '" + path + "' (" + std::to_string(w) + " x " + std::to_string(h) + " pixels)");
  } catch (...) {
    if (ctx) exr_finish(&ctx);
    throw;
  }
  exr_finish(&ctx);
  return Imath::Box2i(Imath::V2i(box.min.x, box.min.y), Imath::V2i(box.max.x, box.max.y));
}

}  // namespace

namespace {
constexpr const char* kChannels[4] = {"R", "G", "B", "A"};
}  // namespace

namespace io {

void check_exr_size(std::int64_t width, std::int64_t height, const std::string& path, const char* verb) {
  if (width < 1 || height < 1 || width > kMaxExrSide || height > kMaxExrSide || width * height > kMaxExrPixels)
    throw InputError(std::string("cannot ") + verb + " EXR '" + path + "': it is " + std::to_string(width) + " x " +
                     std::to_string(height) + " pixels; volcast reads and writes EXRs of 1 to " +
                     std::to_string(kMaxExrSide) + " pixels a side and at most " + std::to_string(kMaxExrPixels) +
                     " (2^28) pixels");
}

void write_exr_file(const Image& image, const std::string& path, const std::string& temp, ExrPixelType type) {
  if (image.width() < 1 || image.height() < 1) throw RuntimeError("cannot write '" + path + "': the image is empty");
  // What read_exr would refuse is not written (the temporary is removed, the target untouched)
  check_exr_size(image.width(), image.height(), path, "write");
    try {
      Imf::Header header(image.width(), image.height());
      const Imf::PixelType pixel_type = type == ExrPixelType::half ? Imf::HALF : Imf::FLOAT;
      for (const char* c : kChannels) header.channels().insert(c, Imf::Channel(pixel_type));
      header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
      const bool error = !image.error().empty();
      if (error) header.channels().insert("error", Imf::Channel(Imf::FLOAT));
      for (const auto& [key, value] : image.metadata.strings)
        header.insert(kPrefix + key, Imf::StringAttribute(value));
      for (const auto& [key, value] : image.metadata.numbers)
        header.insert(kPrefix + key, Imf::DoubleAttribute(value));

      // Interleaved RGBA: x stride 4 floats, y stride one row
      const std::size_t xs = 4 * sizeof(float), ys = xs * std::size_t(image.width());
      Imf::FrameBuffer frame;
      std::vector<half> halves;
      if (type == ExrPixelType::half) {
        // Half holds at most 65504: a brighter pixel would be written as infinity
        const std::vector<float>& v = image.rgba();
        for (std::size_t i = 0; i < v.size(); ++i)
          if (!(std::abs(v[i]) <= 65504.0f)) {
            const std::size_t p = i / 4, w = std::size_t(image.width());
            throw InputError("cannot write '" + path + "' in half floats: pixel (" + std::to_string(p % w) + ", " +
                             std::to_string(p / w) + ") has " + std::string(1, "RGBA"[i % 4]) + " = " +
                             std::to_string(v[i]) + ", beyond half's largest finite value 65504; write 32-bit float "
                             "(without --half), or scale the colours down");
          }
        halves.assign(image.rgba().begin(), image.rgba().end());
        const std::size_t hxs = 4 * sizeof(half), hys = hxs * std::size_t(image.width());
        for (int c = 0; c < 4; ++c)
          frame.insert(kChannels[c], Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data() + c), hxs, hys));
      } else {
        char* base = const_cast<char*>(reinterpret_cast<const char*>(image.rgba().data()));
        for (int c = 0; c < 4; ++c)
          frame.insert(kChannels[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys));
      }
      frame.insert("Z", Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(image.depth().data())),
                                   sizeof(float), sizeof(float) * std::size_t(image.width())));
      if (error)
        frame.insert("error", Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(image.error().data())),
                                         sizeof(float), sizeof(float) * std::size_t(image.width())));
      // Compressed on every core: OpenEXR's pool compresses the line blocks in parallel (a
      // 512^2 frame's ZIP took 111 ms on one core of the 2-core EPYC, as long as its render)
      static std::once_flag pool;
      std::call_once(pool, [] { Imf::setGlobalThreadCount(int(std::max(1u, std::thread::hardware_concurrency()))); });
      Imf::OutputFile file(temp.c_str(), header, Imf::globalThreadCount());
      file.setFrameBuffer(frame);
      file.writePixels(image.height());
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw RuntimeError("cannot write '" + path + "': " + e.what());
    }
}

}  // namespace io

void write_exr(const Image& image, const std::string& path, ExrPixelType type) {
  io::write_output(path, "output", [&](const std::string& temp) { io::write_exr_file(image, path, temp, type); });
}

Image read_exr(const std::string& path) {
  const std::uint64_t file_size = io::check_input_file(path, "EXR file");
  try {
    // The header alone first (OpenEXR's InputFile would read the offset tables and then the
    // pixels of whatever size it declares): its data window is checked before anything else
    const Imath::Box2i dw = validated_data_window(path, file_size);
    const int width = dw.max.x - dw.min.x + 1, height = dw.max.y - dw.min.y + 1;
    Imf::InputFile file(path.c_str());
    if (!(file.header().dataWindow() == dw)) throw InputError("cannot read EXR '" + path + "': its header changed");
    Image image(width, height);
    const std::size_t xs = 4 * sizeof(float), ys = xs * std::size_t(width);
    // Slices are addressed relative to the data window's origin
    char* base = reinterpret_cast<char*>(image.rgba().data()) -
                 (std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(xs) + std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(ys));
    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c)
      frame.insert(kChannels[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys, 1, 1, c == 3 ? 1.0 : 0.0));
    char* zbase = reinterpret_cast<char*>(image.depth().data()) -
                  (std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(sizeof(float)) +
                   std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(sizeof(float) * std::size_t(width)));
    frame.insert("Z", Imf::Slice(Imf::FLOAT, zbase, sizeof(float), sizeof(float) * std::size_t(width), 1, 1,
                                 double(std::numeric_limits<float>::infinity())));
    if (file.header().channels().findChannel("error")) {  // (the per-pixel error estimate)
      image.error().assign(std::size_t(width) * std::size_t(height), 0.0f);
      char* ebase = reinterpret_cast<char*>(image.error().data()) -
                    (std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(sizeof(float)) +
                     std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(sizeof(float) * std::size_t(width)));
      frame.insert("error", Imf::Slice(Imf::FLOAT, ebase, sizeof(float), sizeof(float) * std::size_t(width)));
    }
    file.setFrameBuffer(frame);
    file.readPixels(dw.min.y, dw.max.y);
    const std::string prefix = kPrefix;
    for (auto it = file.header().begin(); it != file.header().end(); ++it) {
      const std::string name = it.name();
      if (name.rfind(prefix, 0) != 0) continue;
      const std::string key = name.substr(prefix.size());
      if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) image.metadata.strings[key] = s->value();
      else if (auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&it.attribute())) image.metadata.numbers[key] = d->value();
    }
    return image;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError("cannot read EXR '" + path + "': " + e.what());
  }
}

HostLayer read_host_layer(const std::string& path, int width, int height) {
  const Image image = read_exr(path);  // checks the file, its size against the budget, its pixels
  bool depth = false, colour = true;
  try {
    Imf::InputFile file(path.c_str());
    depth = file.header().channels().findChannel("Z") != nullptr;
    for (const char* c : {"R", "G", "B"}) colour = colour && file.header().channels().findChannel(c) != nullptr;
  } catch (const std::exception& e) {
    throw InputError("cannot read EXR '" + path + "': " + e.what());
  }
  if (!depth)
    throw InputError("--depth-in '" + path + "': the EXR has no Z channel; the host's depth is read from Z (t along " +
                     "the primary ray, docs/model.md section 10)");
  if (image.width() != width || image.height() != height)
    throw InputError("--depth-in '" + path + "': the EXR is " + std::to_string(image.width()) + " x " +
                     std::to_string(image.height()) + " pixels; the image rendered is " + std::to_string(width) + " x " +
                     std::to_string(height));
  HostLayer layer;
  layer.depth = image.depth();
  if (colour) layer.rgba = image.rgba();
  layer.validate(width, height, "--depth-in '" + path + "'");
  return layer;
}

}  // namespace volcast
