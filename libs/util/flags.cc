#include "libs/util/flags.h"

#include <charconv>
#include <cmath>
#include <sstream>

namespace softarm::util {

Flags& Flags::Add(std::string name, std::string value_name, std::string help,
                  std::string default_text) {
  specs_.push_back(
      {std::move(name), std::move(value_name), std::move(help), std::move(default_text)});
  return *this;
}

Flags& Flags::AddBool(std::string name, std::string help) {
  specs_.push_back({std::move(name), "", std::move(help), ""});
  return *this;
}

const FlagSpec* Flags::Find(std::string_view name) const {
  for (const FlagSpec& spec : specs_) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

void Flags::Parse(std::span<const std::string> args) {
  bool flags_done = false;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    // A lone "-" or a negative number is a positional, not a flag.
    const bool looks_like_flag = arg.size() > 2 && arg.starts_with("--");
    if (flags_done || !looks_like_flag) {
      if (!flags_done && arg == "--") {
        flags_done = true;
        continue;
      }
      positionals_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> value;
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.resize(eq);
    }
    const FlagSpec* spec = Find(name);
    if (spec == nullptr) throw FlagError("unknown flag --" + name);
    if (spec->value_name.empty()) {
      if (value) throw FlagError("flag --" + name + " takes no value");
      value = "true";
    } else if (!value) {
      if (i + 1 >= args.size()) throw FlagError("flag --" + name + " needs a value");
      value = args[++i];
    }
    values_[name] = *value;
    given_.emplace_back(name, *value);
  }
}

bool Flags::Has(std::string_view name) const { return values_.find(name) != values_.end(); }

std::optional<std::string> Flags::Get(std::string_view name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Flags::GetOr(std::string_view name, std::string fallback) const {
  auto v = Get(name);
  return v ? *v : std::move(fallback);
}

double Flags::GetDouble(std::string_view name, double fallback) const {
  auto v = Get(name);
  if (!v) return fallback;
  auto d = ParseDouble(*v);
  if (!d) throw FlagError("flag --" + std::string(name) + ": not a number: '" + *v + "'");
  return *d;
}

long long Flags::GetInt(std::string_view name, long long fallback) const {
  auto v = Get(name);
  if (!v) return fallback;
  auto n = ParseInt(*v);
  if (!n) throw FlagError("flag --" + std::string(name) + ": not an integer: '" + *v + "'");
  return *n;
}

std::string Flags::Help() const {
  std::ostringstream out;
  for (const FlagSpec& spec : specs_) {
    std::string left = "  --" + spec.name;
    if (!spec.value_name.empty()) left += " " + spec.value_name;
    out << left;
    out << std::string(left.size() < 28 ? 28 - left.size() : 1, ' ') << spec.help;
    if (!spec.default_text.empty()) out << " (default " << spec.default_text << ")";
    out << "\n";
  }
  return out.str();
}

std::optional<double> ParseDouble(std::string_view text) {
  double value = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || text.empty() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<long long> ParseInt(std::string_view text) {
  long long value = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || text.empty()) return std::nullopt;
  return value;
}

}  // namespace softarm::util
