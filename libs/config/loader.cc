#include "libs/config/loader.h"

#include <filesystem>
#include <fstream>
#include <set>

namespace softarm::config {
namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::vector<Assignment> ReadConfigFile(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw ConfigError("--config: no such file '" + path + "'");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw ConfigError("--config: '" + path + "' is not a regular file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxConfigFileBytes) {
    throw ConfigError("--config: '" + path + "' is larger than " +
                      std::to_string(kMaxConfigFileBytes) + " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("--config: cannot open '" + path + "'");
  std::string text(kMaxConfigFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw ConfigError("--config: read error in '" + path + "'");
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxConfigFileBytes) {
    throw ConfigError("--config: '" + path + "' grew past " + std::to_string(kMaxConfigFileBytes) +
                      " bytes");
  }
  return ParseConfigText(text, path);
}

std::vector<Assignment> ParseConfigText(std::string_view text, const std::string& path) {
  std::istringstream in{std::string(text)};
  std::vector<Assignment> out;
  std::set<std::string> seen;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    line = Trim(line);
    if (line.empty()) continue;
    const std::string origin = path + ":" + std::to_string(number);
    const size_t eq = line.find('=');
    if (eq == std::string::npos) throw ConfigError(origin + ": expected 'key = value'");
    Assignment a{Trim(line.substr(0, eq)), Trim(line.substr(eq + 1)), origin};
    if (a.key.empty()) throw ConfigError(origin + ": empty key");
    if (!seen.insert(a.key).second) {
      throw ConfigError(origin + ": " + a.key + ": given twice in this file");
    }
    out.push_back(std::move(a));
  }
  return out;
}

std::string NearestName(std::string_view name, const std::vector<std::string>& names) {
  std::string best;
  size_t best_distance = std::max<size_t>(3, name.size() / 3) + 1;
  for (const std::string& candidate : names) {
    // A key typed without its prefix ("batch_size") still finds "learner.batch_size".
    const size_t dot = candidate.rfind('.');
    const std::string_view tail = dot == std::string::npos
                                      ? std::string_view(candidate)
                                      : std::string_view(candidate).substr(dot + 1);
    const size_t d = std::min(EditDistance(name, candidate), EditDistance(name, tail) + 1);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  return best;
}

std::string OriginPrefix(const Assignment& a) {
  if (a.origin.empty() || a.origin.starts_with("--")) return "";
  return a.origin + ": ";
}

}  // namespace softarm::config
