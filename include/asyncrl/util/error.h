// Errors and checks, in three tiers:
//   user input   -> throw InputError (main turns it into exit code 2)
//   invariants   -> ASYNCRL_CHECK / ASYNCRL_CHECK_EQ (always on, file:line and operands)
//   hot loops    -> ASYNCRL_DCHECK (compiled out of Release)
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace asyncrl {

// Bad input from a person: a config key, an argument, a file, a checkpoint.
// The message names the key, value or file and what was expected.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// A failed read or write of a file the run owns, after the run started (ENOSPC, EFBIG,
// EIO, EACCES ...): not the user's input, so main turns it into exit code 1. what() is the
// one line to print: "cannot write 'PATH': No space left on device".
class IoError : public std::runtime_error {
 public:
  IoError(const std::string& what, std::string path, int error_number)
      : std::runtime_error(what), path_(std::move(path)), errno_(error_number) {}
  const std::string& path() const { return path_; }
  int error_number() const { return errno_; }

 private:
  std::string path_;
  int errno_;
};

// A broken internal invariant: a bug in asyncrl, not in the input.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& what) : std::logic_error(what) {}
};

namespace detail {
[[noreturn]] void FailCheck(const char* file, int line, const std::string& message);

template <typename A, typename B>
[[noreturn]] void FailCheckOp(const char* file, int line, const char* expr, const A& a, const B& b) {
  std::ostringstream os;
  os << "check failed: " << expr << " (" << a << " vs " << b << ")";
  FailCheck(file, line, os.str());
}
}  // namespace detail

// Builds a message from stream pieces: Format("bad value ", v, " for ", key).
template <typename... Args>
std::string Format(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

}  // namespace asyncrl

#define ASYNCRL_CHECK(cond, ...)                                                     \
  do {                                                                               \
    if (!(cond)) [[unlikely]]                                                        \
      ::asyncrl::detail::FailCheck(__FILE__, __LINE__,                               \
                                   ::asyncrl::Format("check failed: " #cond " " __VA_OPT__(, ) __VA_ARGS__)); \
  } while (0)

#define ASYNCRL_CHECK_OP(a, op, b)                                                          \
  do {                                                                                      \
    const auto& asyncrl_a_ = (a);                                                           \
    const auto& asyncrl_b_ = (b);                                                           \
    if (!(asyncrl_a_ op asyncrl_b_)) [[unlikely]]                                           \
      ::asyncrl::detail::FailCheckOp(__FILE__, __LINE__, #a " " #op " " #b, asyncrl_a_, asyncrl_b_); \
  } while (0)

#define ASYNCRL_CHECK_EQ(a, b) ASYNCRL_CHECK_OP(a, ==, b)
#define ASYNCRL_CHECK_LT(a, b) ASYNCRL_CHECK_OP(a, <, b)
#define ASYNCRL_CHECK_LE(a, b) ASYNCRL_CHECK_OP(a, <=, b)

#ifdef NDEBUG
#define ASYNCRL_DCHECK(cond) \
  do {                       \
  } while (0)
#else
#define ASYNCRL_DCHECK(cond) ASYNCRL_CHECK(cond)
#endif
