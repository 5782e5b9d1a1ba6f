// Error types thrown by the volcast engine.
//
// InputError: the user's input (a scene file, a number, a volume file) is wrong; the CLI
// exits 1. RuntimeError: the input is fine but the machine failed us (device, I/O,
// memory); the CLI exits 2. Both derive from volcast::Error.
#pragma once

#include <stdexcept>
#include <string>

namespace volcast {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InputError : public Error {
 public:
  using Error::Error;
};

class RuntimeError : public Error {
 public:
  using Error::Error;
};

}  // namespace volcast

namespace volcast {

// A render stopped by Renderer::cancel().
class Cancelled : public Error {
 public:
  using Error::Error;
};

}  // namespace volcast
