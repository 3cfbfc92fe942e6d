// IBRAC_CHECK: assertions for programming mistakes, never for bad input (see base/status.h).
// A failed check prints both operands and the place, then aborts. Standard library only.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace ibrac::detail {

[[noreturn]] inline void check_failed(const char* file, int line, const std::string& what) {
  std::fprintf(stderr, "%s:%d: check failed: %s\n", file, line, what.c_str());
  std::abort();
}

template <typename A, typename B>
std::string describe(const char* expr, const A& a, const B& b) {
  std::ostringstream s;
  s << expr << " (" << a << " vs " << b << ")";
  return s.str();
}

}  // namespace ibrac::detail

#define IBRAC_CHECK(cond) \
  ((cond) ? (void)0 : ::ibrac::detail::check_failed(__FILE__, __LINE__, #cond))

#define IBRAC_CHECK_OP(a, op, b)                                                                 \
  do {                                                                                           \
    const auto& ibrac_a_ = (a);                                                                  \
    const auto& ibrac_b_ = (b);                                                                  \
    if (!(ibrac_a_ op ibrac_b_))                                                                 \
      ::ibrac::detail::check_failed(                                                             \
          __FILE__, __LINE__, ::ibrac::detail::describe(#a " " #op " " #b, ibrac_a_, ibrac_b_)); \
  } while (0)
#define IBRAC_CHECK_EQ(a, b) IBRAC_CHECK_OP(a, ==, b)
#define IBRAC_CHECK_LT(a, b) IBRAC_CHECK_OP(a, <, b)
#define IBRAC_CHECK_LE(a, b) IBRAC_CHECK_OP(a, <=, b)
