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

// The first part's data window of a header OpenEXRCore accepts under the cap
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
  if (ctx) exr_finish(&ctx);
  if (rc != EXR_ERR_SUCCESS)
    throw InputError("cannot read EXR '" + path + "': " + (t_core_error.empty() ? exr_get_default_error_message(rc)
                                                                                 : t_core_error) +
                     " (OpenEXRCore's header check)");
  return Imath::Box2i(Imath::V2i(box.min.x, box.min.y), Imath::V2i(box.max.x, box.max.y));
}

}  // namespace

namespace {
constexpr const char* kChannels[4] = {"R", "G", "B", "A"};
}  // namespace

namespace io {

void write_exr_file(const Image& image, const std::string& path, const std::string& temp, ExrPixelType type) {
  if (image.width() < 1 || image.height() < 1) throw RuntimeError("cannot write '" + path + "': the image is empty");
    try {
      Imf::Header header(image.width(), image.height());
      const Imf::PixelType pixel_type = type == ExrPixelType::half ? Imf::HALF : Imf::FLOAT;
      for (const char* c : kChannels) header.channels().insert(c, Imf::Channel(pixel_type));
      header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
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
    // The data window's size in 64 bits (a hostile header's corners overflow int), checked
    // against the budget before the 20 bytes a pixel are allocated
    const std::int64_t w64 = std::int64_t(dw.max.x) - dw.min.x + 1, h64 = std::int64_t(dw.max.y) - dw.min.y + 1;
    if (w64 < 1 || h64 < 1 || w64 > 65536 || h64 > 65536)
      throw InputError("cannot read EXR '" + path + "': the data window is " + std::to_string(w64) + " x " +
                       std::to_string(h64) + " pixels; volcast reads 1 to 65536 on each side");
    check_fits_in_memory(std::uint64_t(w64 * h64) * 20, "EXR '" + path + "' (" + std::to_string(w64) + " x " +
                                                            std::to_string(h64) + " pixels)");
    const int width = int(w64), height = int(h64);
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
