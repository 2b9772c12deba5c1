#pragma once
// The one error type for bad configuration and input files: its message is a single line
// that names the file, the key (or line) and what is wrong, ready to print to a user.

#include <stdexcept>
#include <string>

namespace mfvins {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& key, const std::string& what);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  std::string key_;
};

// Levenshtein distance, for "did you mean" hints on mistyped keys.
int EditDistance(const std::string& a, const std::string& b);

}  // namespace mfvins
