// libFuzzer target for one reader: the input is written to a file named with the
// format's extension (VOLCAST_FUZZ_EXTENSION) and read; every input error is an
// InputError, anything else (a crash, a sanitizer report, an unexpected exception, a hang,
// an allocation beyond the memory budget) is a finding. The scene JSON target reads the
// input as a scene instead (VOLCAST_FUZZ_SCENE); the render target (VOLCAST_FUZZ_RENDER)
// also renders every scene it accepts, tiny, on the scalar renderer and on the OpenCL
// renderer (the first device; with VOLCAST_REQUIRE_DEVICE=1 a missing device aborts), where
// a non-finite image (the final guard's RuntimeError) or any other error than InputError is
// a finding;
// the EXR target (VOLCAST_FUZZ_EXR) reads the input as an EXR image; the OME-Zarr target
// (VOLCAST_FUZZ_ZARR) writes the input up to its first NUL byte as a store's .zattrs and the
// rest (if any; else a fixed valid one) as its level 0's .zarray beside a fixed chunk, opens
// the store and reads it whole where it has at most 4096 chunks (more are legitimate, and only
// cost the reader's loop).
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/volume_io.h"
#include "io/zarr.h"
#include "volcast/error.h"
#include "volcast/generators.h"
#include "volcast/image.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

namespace {

#ifdef VOLCAST_FUZZ_RENDER
// One OpenCL renderer for the whole run (its programs are cached per option set, so an
// input pays a kernel build only for a combination of settings not seen before); null
// without a device unless VOLCAST_REQUIRE_DEVICE=1 asks for one
volcast::Renderer* opencl_renderer() {
  static std::unique_ptr<volcast::Renderer> renderer = [] {
    try {
      volcast::OpenClOptions options;
      options.tile_size = 8;
      return volcast::make_opencl_renderer(options);
    } catch (const volcast::RuntimeError& e) {
      const char* require = std::getenv("VOLCAST_REQUIRE_DEVICE");
      if (require && std::string(require) == "1") {
        std::fprintf(stderr, "fuzz_render: VOLCAST_REQUIRE_DEVICE=1 and no OpenCL device: %s\n", e.what());
        std::abort();
      }
      return std::unique_ptr<volcast::Renderer>();
    }
  }();
  return renderer.get();
}
#endif

std::string scratch_file() {
  static std::string path = [] {
    char dir[] = "/tmp/volcast-fuzz-XXXXXX";
    if (!::mkdtemp(dir)) std::abort();
#ifdef VOLCAST_FUZZ_EXTENSION
    return std::string(dir) + "/input" + VOLCAST_FUZZ_EXTENSION;
#else
    return std::string(dir) + "/input.json";
#endif
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Volumes the inputs declare are refused beyond 16 MB instead of allocated; generated ones
  // (the scene target) beyond 1 MB, since generating 16 MB takes seconds under the sanitizers
#if defined(VOLCAST_FUZZ_SCENE) || defined(VOLCAST_FUZZ_RENDER)
  ::setenv("VOLCAST_MAX_MEMORY_BYTES", "1048576", 1);
#else
  ::setenv("VOLCAST_MAX_MEMORY_BYTES", "16777216", 1);
#endif
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch_file();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  std::vector<std::string> warnings;
  try {
#if defined(VOLCAST_FUZZ_SCENE) || defined(VOLCAST_FUZZ_RENDER)
    // A scene without a volume would generate the default 256^3 paper volume for every
    // input (seconds under the sanitizers: libFuzzer timeouts that say nothing about the
    // parser); those get a small paper volume through make_scene instead
    const std::string text(reinterpret_cast<const char*>(data), size);
    const nlohmann::json root = nlohmann::json::parse(text, nullptr, false);
    volcast::Scene scene;
    if (root.is_object() && !root.contains("volume")) {
      static const auto small_paper = [] {
        volcast::GeneratorParams p;
        p.grid.dims = {8, 8, 8};
        return std::make_shared<const volcast::Volume>(volcast::generate(p));
      }();
      scene = volcast::make_scene(small_paper, text, "fuzz.json");
    } else {
      scene = volcast::parse_scene(text, "fuzz.json", "/tmp");
    }
#ifdef VOLCAST_FUZZ_RENDER
    // Tiny and bounded, so each input renders in milliseconds: at most 6 x 6 pixels, 64
    // segments per primary ray, 16 per shadow or occlusion ray, one Whitted bounce, 8
    // occlusion directions
    const volcast::Vec3d extent = scene.volume->box_hi() - scene.volume->box_lo();
    const double diagonal = std::max(length(extent), 1e-300);
    scene.camera.width = std::min(scene.camera.width, 6);
    scene.camera.height = std::min(scene.camera.height, 6);
    scene.render.step = std::max(scene.render.step, diagonal / 64);
    scene.render.shadow_step = std::max(scene.shadow_step(), diagonal / 16);
    scene.render.max_depth = std::min(scene.render.max_depth, 1);
    if (scene.render.ambient_occlusion)
      scene.render.ambient_occlusion->directions = std::min(scene.render.ambient_occlusion->directions, 8);
    scene.render.threads = 1;
    // Each renderer on its own: an input the scalar renderer refuses may still reach the
    // kernel's own checks
    try {
      (void)volcast::make_scalar_renderer()->render(scene);
    } catch (const volcast::InputError&) {
    }
    if (volcast::Renderer* opencl = opencl_renderer()) (void)opencl->render(scene);
#endif
#elif defined(VOLCAST_FUZZ_ZARR)
    const std::string text(reinterpret_cast<const char*>(data), size);
    const std::size_t nul = text.find('\0');
    const std::string store = path.substr(0, path.find_last_of('/')) + "/input.ome.zarr";
    static const bool made = [&] {
      ::mkdir(store.c_str(), 0700);
      ::mkdir((store + "/0").c_str(), 0700);
      std::ofstream(store + "/0/0.0.0", std::ios::binary) << std::string(16, '\x07');
      return true;
    }();
    (void)made;
    std::ofstream(store + "/.zattrs", std::ios::binary | std::ios::trunc) << text.substr(0, nul);
    std::ofstream(store + "/0/.zarray", std::ios::binary | std::ios::trunc)
        << (nul == std::string::npos ? std::string(R"({"zarr_format": 2, "shape": [2, 2, 2], "chunks": [2, 2, 2],
            "dtype": "<u2", "compressor": null, "fill_value": 0, "order": "C", "filters": null})")
                                     : text.substr(nul + 1));
    const volcast::io::ZarrImage image = volcast::io::open_zarr(store, 0, &warnings);
    double chunks = 1;
    for (std::size_t d = 0; d < image.array.shape.size(); ++d)
      chunks *= std::ceil(double(image.array.shape[d]) / double(image.array.chunks[d]));
    if (chunks <= 4096) volcast::io::read_volume_file(store, &warnings);
#elif defined(VOLCAST_FUZZ_EXR)
    (void)volcast::read_exr(path);
#else
    volcast::io::read_volume_file(path, &warnings);
#endif
  } catch (const volcast::InputError&) {
  }
  return 0;
}
