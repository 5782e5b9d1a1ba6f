// Backend names and selection.
#include "volcast/renderer.h"

#include <string>

#include "volcast/error.h"

namespace volcast {

std::string_view to_string(Backend backend) {
  switch (backend) {
    case Backend::automatic: return "auto";
    case Backend::scalar: return "scalar";
    case Backend::opencl: return "opencl";
  }
  return "?";
}

Backend parse_backend(std::string_view name) {
  for (Backend b : {Backend::automatic, Backend::scalar, Backend::opencl})
    if (name == to_string(b)) return b;
  throw InputError("unknown backend '" + std::string(name) + "', expected one of: auto, scalar, opencl");
}

std::unique_ptr<Renderer> make_renderer(Backend backend, std::string* note) {
  switch (backend) {
    case Backend::opencl:
      throw RuntimeError("the OpenCL backend is not part of this build yet; use --backend scalar");
    case Backend::automatic:
      if (note) *note = "backend: scalar (this build has no OpenCL backend)";
      return make_scalar_renderer();
    case Backend::scalar:
      if (note) *note = "backend: scalar";
      return make_scalar_renderer();
  }
  return make_scalar_renderer();
}

}  // namespace volcast
