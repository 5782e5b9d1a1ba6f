// Invariants the code relies on, checked where breaking one would give a wrong image
// silently: VOLCAST_CHECK(cond), VOLCAST_CHECK_EQ(a, b) (which prints both values) and
// VOLCAST_UNREACHABLE(what) after switches that cover every enumerator. A failure is a
// bug in volcast, never bad input: it throws RuntimeError ("internal error: file:line: ...,
// please report it"), which the CLI turns into exit 2.
#pragma once

#include <sstream>
#include <string>

#include "volcast/error.h"

namespace volcast::detail {

[[noreturn]] inline void invariant_failed(const std::string& what, const char* file, int line) {
  throw RuntimeError(std::string("internal error: ") + file + ":" + std::to_string(line) + ": " + what +
                     "; this is a bug in volcast, please report it with the scene");
}

template <class A, class B>
void check_eq(const A& a, const B& b, const char* a_text, const char* b_text, const char* file, int line) {
  if (a == b) return;
  std::ostringstream o;
  o << a_text << " == " << b_text << " failed (" << a << " vs " << b << ")";
  invariant_failed(o.str(), file, line);
}

}  // namespace volcast::detail

#define VOLCAST_CHECK(cond) \
  ((cond) ? void(0) : ::volcast::detail::invariant_failed("VOLCAST_CHECK(" #cond ") failed", __FILE__, __LINE__))
#define VOLCAST_CHECK_EQ(a, b) ::volcast::detail::check_eq((a), (b), #a, #b, __FILE__, __LINE__)
#define VOLCAST_UNREACHABLE(what) \
  ::volcast::detail::invariant_failed(std::string("unreachable: ") + (what), __FILE__, __LINE__)
