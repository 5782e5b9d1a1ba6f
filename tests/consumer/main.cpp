// Renders the paper scene at 64 x 64 to the EXR named on the command line, and a second
// frame from another side with the same renderer (docs/api.md, "A first program").
#include <cstdio>

#include <volcast/volcast.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer OUT.exr\n");
    return 1;
  }
  try {
    volcast::Scene scene = volcast::default_scene();  // the paper's cube, sphere and core
    scene.camera.width = scene.camera.height = 64;

    std::string note;
    auto renderer = volcast::make_renderer(volcast::Backend::scalar, &note);
    volcast::RenderResult frame = renderer->render(scene);
    volcast::write_exr(frame.image, argv[1]);

    // A second frame: only the camera changes
    scene.camera.eye = scene.camera.center + (scene.camera.center - scene.camera.eye);
    frame = renderer->render(scene);
    std::printf("volcast %s: rendered with %s, %llu samples\n", VOLCAST_VERSION, note.c_str(),
                static_cast<unsigned long long>(frame.stats.samples));
    return 0;
  } catch (const volcast::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
