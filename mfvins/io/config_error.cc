#include "mfvins/io/config_error.h"

#include <algorithm>
#include <vector>

namespace mfvins {
namespace {
std::string Compose(const std::string& file, const std::string& key, const std::string& what) {
  std::string msg = file;
  if (!key.empty()) msg += ": key '" + key + "'";
  msg += ": " + what;
  std::replace(msg.begin(), msg.end(), '\n', ' ');
  return msg;
}
}  // namespace

ConfigError::ConfigError(const std::string& file, const std::string& key, const std::string& what)
    : std::runtime_error(Compose(file, key, what)), file_(file), key_(key) {}

int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace mfvins
