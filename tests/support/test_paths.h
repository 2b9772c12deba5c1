#pragma once
// Where tests find repository files and the shared real-data excerpts. Both are fixed at
// configure time and can be overridden with MFVINS_SOURCE_DIR / MFVINS_SHARED_DIR.

#include <cstdlib>
#include <string>

namespace mfvins::test {

inline std::string SourceDir() {
  const char* env = std::getenv("MFVINS_SOURCE_DIR");
  return env ? env : MFVINS_TEST_SOURCE_DIR;
}

inline std::string SharedDataDir() {
  const char* env = std::getenv("MFVINS_SHARED_DIR");
  return std::string(env ? env : MFVINS_TEST_SHARED_DIR) + "/data";
}

}  // namespace mfvins::test
