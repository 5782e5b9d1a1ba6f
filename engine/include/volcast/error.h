// Error types thrown by the volcast engine.
//
// InputError: the user's input (a scene file, a number, a volume file) is wrong; the CLI
// exits 1. RuntimeError: the input is fine but the machine failed us (device, I/O,
// memory); the CLI exits 2. Both derive from volcast::Error.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace volcast {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InputError : public Error {
 public:
  using Error::Error;
};

// An input file that does not exist (the system's ENOENT): the InputError of a path a user
// gave, naming it (Python raises it as volcast.FileNotFoundError, a FileNotFoundError too)
class FileNotFound : public InputError {
 public:
  FileNotFound(const std::string& message, std::string path) : InputError(message), path_(std::move(path)) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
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
