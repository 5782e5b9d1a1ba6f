// The OpenCL C++ bindings as volcast uses them (OpenCL 1.2 API, exceptions on). Only
// engine/src/opencl/ includes this: no cl:: type leaves the engine.
#pragma once

#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_ENABLE_EXCEPTIONS
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wignored-attributes"
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#endif
#include <CL/opencl.hpp>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <string>

namespace volcast::ocl {

// "CL_OUT_OF_RESOURCES" for -5, "CL_UNKNOWN_ERROR(-9999)" for codes it does not know.
std::string error_name(cl_int code);

// Throws RuntimeError "OpenCL <call> failed with <CODE> on <device>".
[[noreturn]] void throw_error(const std::string& call, cl_int code, const std::string& device);

// Translates a cl::Error (which carries the call name) into a volcast RuntimeError.
[[noreturn]] void rethrow(const cl::Error& e, const std::string& device);

}  // namespace volcast::ocl
