// What both C++ tests of the C ABI share: a check that counts and reports instead of aborting
// (so one run lists every failure), and reading a file whole (the URDF, the parameters).
#pragma once

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace checks {
inline int g_checks = 0;
inline int g_failures = 0;

// Counts a check; prints `what` on stderr when it failed.
inline void check(bool ok, const std::string &what) {
  ++g_checks;
  if (!ok) {
    ++g_failures;
    std::fprintf(stderr, "FAILED: %s\n", what.c_str());
  }
}

// The file's contents ("" when it cannot be read: the caller's checks then fail on it).
inline std::string read_file(const char *path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace checks
