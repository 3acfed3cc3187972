// Loading, checking, printing and documenting a configuration declared with Keys<S>.
//
// A configuration is built in layers: the struct starts at a preset, then a file of
// `key = value` lines (`#` starts a comment), then command-line values; a later layer
// overrides an earlier one. Every value carries its origin so that an error reads
// "run.conf:12: learner.batch_size: not an integer: 'x'" or
// "--learner.batch_size: must be in [1, 65536], got 0".
//
// Contract: ReadConfigFile() only reads the named regular file; Apply() and Validate()
// only touch the struct. Every failure throws ConfigError with a message that names the
// key (an unknown key is named with the nearest key that exists). Nothing here prints,
// exits or writes files: callers print the message and exit 2 before doing anything else.
#ifndef SOFTARM_LIBS_CONFIG_LOADER_H_
#define SOFTARM_LIBS_CONFIG_LOADER_H_

#include <algorithm>
#include <cstddef>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "libs/config/keys.h"

namespace softarm::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One `key = value` with where it came from: "FILE:LINE" or "--key".
struct Assignment {
  std::string key;
  std::string value;
  std::string origin;
};

// The assignments of a config file, in order. Throws ConfigError when the path is not a
// readable regular file (a directory is an error, not an empty file), a line has no
// '=', a key is empty or given twice in the file.
// Refuses files over kMaxConfigFileBytes.
std::vector<Assignment> ReadConfigFile(const std::string& path);
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;
// The same for text already read; `path` names it in messages.
std::vector<Assignment> ParseConfigText(std::string_view text, const std::string& path);

// The name in `names` closest to `name` (edit distance), or empty when none is close.
std::string NearestName(std::string_view name, const std::vector<std::string>& names);

// "ORIGIN: " or "" for command-line values (whose message already starts with the key).
std::string OriginPrefix(const Assignment& a);

template <typename S>
std::vector<std::string> KeyNames(const Keys<S>& keys) {
  std::vector<std::string> names;
  for (const Key<S>& k : keys.keys()) names.push_back(k.name);
  return names;
}

template <typename S>
[[noreturn]] void ThrowUnknownKey(const Keys<S>& keys, const Assignment& a) {
  std::string message = OriginPrefix(a) + "unknown config key '" + a.key + "'";
  const std::string nearest = NearestName(a.key, KeyNames(keys));
  if (!nearest.empty()) message += " (did you mean '" + nearest + "'?)";
  throw ConfigError(message + "; `softarm config` lists every key");
}

// Applies the assignments in order. Throws ConfigError naming the key.
template <typename S>
void Apply(const Keys<S>& keys, const std::vector<Assignment>& values, S& s) {
  for (const Assignment& a : values) {
    const Key<S>* key = keys.Find(a.key);
    if (key == nullptr) ThrowUnknownKey(keys, a);
    try {
      key->set(s, a.value);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(OriginPrefix(a) + a.key + ": " + e.what());
    } catch (const std::out_of_range& e) {
      throw ConfigError(OriginPrefix(a) + a.key + ": " + e.what());
    }
  }
}

// The first problem of `s`: every key's check in declaration order ("<prefix><key>:
// <problem>"), then the cross-field checks (whose messages name their keys in full);
// nullopt when none. `prefix` is where the struct is mounted ("env."), so that a struct's
// own Validate() can run the rules its keys declare and name the keys users type.
template <typename S>
std::optional<std::string> FirstProblem(const Keys<S>& keys, const S& s,
                                        std::string_view prefix = "") {
  for (const Key<S>& k : keys.keys()) {
    if (!k.check) continue;
    if (auto problem = k.check(s)) return std::string(prefix) + k.name + ": " + *problem;
  }
  for (const auto& check : keys.checks()) {
    if (auto problem = check(s)) return problem;
  }
  return std::nullopt;
}

// FirstProblem() as a ConfigError.
template <typename S>
void Validate(const Keys<S>& keys, const S& s) {
  if (auto problem = FirstProblem(keys, s)) throw ConfigError(*problem);
}

// Every key as `key = value`, in declaration order; loadable again.
template <typename S>
std::string Dump(const Keys<S>& keys, const S& s) {
  std::string out;
  for (const Key<S>& k : keys.keys()) out += k.name + " = " + k.get(s) + "\n";
  return out;
}

// A named starting point whose values --help shows as defaults.
template <typename S>
struct NamedDefaults {
  std::string name;
  S settings;
};

// " [default: V; paper: W]": the key's value in each preset, the first always, the
// others only where they differ; "" without presets.
template <typename S>
std::string PresetValues(const Key<S>& key, const std::vector<NamedDefaults<S>>& presets) {
  if (presets.empty()) return "";
  auto shown = [](const std::string& v) { return v.empty() ? std::string("\"\"") : v; };
  const std::string first = key.get(presets.front().settings);
  std::string text = " [" + presets.front().name + ": " + shown(first);
  for (size_t i = 1; i < presets.size(); ++i) {
    const std::string v = key.get(presets[i].settings);
    if (v != first) text += "; " + presets[i].name + ": " + shown(v);
  }
  return text + "]";
}

// Help text: every key with its type, help and PresetValues().
template <typename S>
std::string Help(const Keys<S>& keys, const std::vector<NamedDefaults<S>>& presets) {
  std::ostringstream out;
  for (const Key<S>& k : keys.keys()) {
    std::string left = "  --" + k.name + " " + k.type;
    left += std::string(left.size() < 40 ? 40 - left.size() : 1, ' ');
    out << left << k.help << PresetValues(k, presets) << "\n";
  }
  return out.str();
}

}  // namespace softarm::config

#endif  // SOFTARM_LIBS_CONFIG_LOADER_H_
