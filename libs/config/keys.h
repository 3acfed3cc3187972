// Configuration keys declared next to the settings they set.
//
// Every settings struct that users may configure has a function returning its
// Keys<Settings>: one Key per knob with its name (relative to where the struct is
// mounted), a one-line help text, how its text parses and prints, and an optional check.
// A parent mounts a child's keys under a prefix with Include(), so the root
// (services/common/run_config.cc) is a list of mounts, not a table of 80 hand-written
// setters, and a key means the same field in every process and command.
//
// Contract: values parse strictly (whole text, finite numbers, integers within the
// field's type); a parse failure throws std::invalid_argument whose message says what
// was expected (the caller adds the key name). Checks return a problem text or nullopt
// and run after all values are applied (so a check may look at the whole struct).
// Nothing here does I/O; see libs/config/loader.h for files and command lines.
#ifndef SOFTARM_LIBS_CONFIG_KEYS_H_
#define SOFTARM_LIBS_CONFIG_KEYS_H_

#include <concepts>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace softarm::config {

// Parses and prints one value type. Specialised for the field types settings use.
template <typename T>
struct ValueCodec;

// Whole-text parsers; std::invalid_argument names what was expected.
long long ParseInteger(std::string_view text, long long min, long long max);
unsigned long long ParseUnsigned(std::string_view text, unsigned long long max);
double ParseFinite(std::string_view text, double max_magnitude);
bool ParseBool(std::string_view text);
std::vector<std::string> SplitList(std::string_view text);
// Shortest text that parses back to the same value.
std::string FormatDouble(double value);
std::string FormatFloat(float value);

template <typename T>
requires(std::integral<T> && !std::same_as<T, bool>) struct ValueCodec<T> {
  static constexpr std::string_view kType = std::is_signed_v<T> ? "INT" : "UINT";
  static T Parse(std::string_view text) {
    if constexpr (std::is_signed_v<T>) {
      return static_cast<T>(
          ParseInteger(text, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
    } else {
      return static_cast<T>(ParseUnsigned(text, std::numeric_limits<T>::max()));
    }
  }
  static std::string Format(T value) { return std::to_string(value); }
};
template <>
struct ValueCodec<bool> {
  static constexpr std::string_view kType = "BOOL";
  static bool Parse(std::string_view text) { return ParseBool(text); }
  static std::string Format(bool value) { return value ? "true" : "false"; }
};
template <>
struct ValueCodec<double> {
  static constexpr std::string_view kType = "NUM";
  static double Parse(std::string_view text) {
    return ParseFinite(text, std::numeric_limits<double>::max());
  }
  static std::string Format(double value) { return FormatDouble(value); }
};
template <>
struct ValueCodec<float> {
  static constexpr std::string_view kType = "NUM";
  // A value that overflows float (1e300) is refused, not stored as inf.
  static float Parse(std::string_view text) {
    return static_cast<float>(ParseFinite(text, std::numeric_limits<float>::max()));
  }
  static std::string Format(float value) { return FormatFloat(value); }
};
template <>
struct ValueCodec<std::string> {
  static constexpr std::string_view kType = "TEXT";
  static std::string Parse(std::string_view text) { return std::string(text); }
  static std::string Format(const std::string& value) { return value; }
};
template <>
struct ValueCodec<std::vector<std::string>> {
  static constexpr std::string_view kType = "LIST";
  static std::vector<std::string> Parse(std::string_view text) { return SplitList(text); }
  static std::string Format(const std::vector<std::string>& value);
};
template <>
struct ValueCodec<std::vector<int>> {
  static constexpr std::string_view kType = "N,N,..";
  static std::vector<int> Parse(std::string_view text);
  static std::string Format(const std::vector<int>& value);
};

// A check on a field's value: nullopt when fine, else what is wrong ("must be >= 1").
template <typename T>
using Check = std::function<std::optional<std::string>(const T&)>;

// value in [lo, hi]
template <typename T>
Check<T> InRange(T lo, T hi) {
  return [lo, hi](const T& v) -> std::optional<std::string> {
    if (v >= lo && v <= hi) return std::nullopt;
    return "must be in [" + ValueCodec<T>::Format(lo) + ", " + ValueCodec<T>::Format(hi) +
           "], got " + ValueCodec<T>::Format(v);
  };
}
// AtLeast and Positive also refuse inf (v - v is NaN), which only settings built in code
// can hold: the parsers refuse it.
template <typename T>
Check<T> AtLeast(T lo) {
  return [lo](const T& v) -> std::optional<std::string> {
    if (v >= lo && v - v == T{0}) return std::nullopt;
    return "must be >= " + ValueCodec<T>::Format(lo) + ", got " + ValueCodec<T>::Format(v);
  };
}
template <typename T>
Check<T> Positive() {
  return [](const T& v) -> std::optional<std::string> {
    if (v > T{0} && v - v == T{0}) return std::nullopt;
    return "must be > 0, got " + ValueCodec<T>::Format(v);
  };
}
// A finite value (settings built in code may hold NaN or inf; parsed values cannot).
template <typename T>
Check<T> Finite() {
  return [](const T& v) -> std::optional<std::string> {
    if (v - v == T{0}) return std::nullopt;  // false for NaN and +-inf
    return "must be finite, got " + ValueCodec<T>::Format(v);
  };
}
// Every width in [lo, hi] and at least one.
Check<std::vector<int>> Widths(int lo, int hi);
// A text of lo..hi characters.
Check<std::string> Length(std::size_t lo, std::size_t hi);
// Letters, digits and '_' only, 1..max_length characters (ids used in names and paths).
Check<std::string> Identifier(std::size_t max_length);

// One key of a settings struct S.
template <typename S>
struct Key {
  std::string name;
  std::string help;
  std::string type;  // shown in --help, e.g. "INT"
  // Parses `text` into the field; throws std::invalid_argument.
  std::function<void(S&, std::string_view)> set;
  std::function<std::string(const S&)> get;
  // Runs after every value is applied; nullopt when fine.
  std::function<std::optional<std::string>(const S&)> check;
};

template <typename S>
class Keys {
 public:
  // A key bound to a field: `field` is a data-member pointer (&S::x) or a callable
  // returning a reference into S ([](S& s) -> float& { return s.opt.lr; }).
  template <typename Field, typename T = std::remove_cvref_t<std::invoke_result_t<Field, S&>>>
  Keys& Add(std::string name, Field field, std::string help,
            std::type_identity_t<Check<T>> check = {}) {
    Key<S> key;
    key.name = std::move(name);
    key.help = std::move(help);
    key.type = std::string(ValueCodec<T>::kType);
    key.set = [field](S& s, std::string_view text) {
      std::invoke(field, s) = ValueCodec<T>::Parse(text);
    };
    key.get = [field](const S& s) {
      // The accessor takes S&; reading through it does not modify s.
      return ValueCodec<T>::Format(std::invoke(field, const_cast<S&>(s)));
    };
    if (check) {
      key.check = [field, check](const S& s) {
        return check(std::invoke(field, const_cast<S&>(s)));
      };
    }
    keys_.push_back(std::move(key));
    return *this;
  }

  // A key whose text does not map 1:1 onto one field (an inverted flag, an enum).
  Keys& AddCustom(std::string name, std::string help, std::string type,
                  std::function<void(S&, std::string_view)> set,
                  std::function<std::string(const S&)> get,
                  std::function<std::optional<std::string>(const S&)> check = {}) {
    keys_.push_back({std::move(name), std::move(help), std::move(type), std::move(set),
                     std::move(get), std::move(check)});
    return *this;
  }

  // A check over the whole struct (cross-field); its message must name the key(s)
  // with their full names as mounted in a run ("env.task.min_length_mm"), which
  // tests/config/check_messages_test.cc checks against the registry. One per struct:
  // a range of one field belongs on its key, and a struct's Validate() runs these same
  // rules (config::FirstProblem) rather than stating them again.
  Keys& AddCheck(std::function<std::optional<std::string>(const S&)> check) {
    checks_.push_back(std::move(check));
    return *this;
  }

  // Mounts `sub`'s keys (and checks) under `prefix`; `member` reaches the sub-struct
  // (a data-member pointer or a callable returning a reference).
  template <typename Member, typename Sub = std::remove_cvref_t<std::invoke_result_t<Member, S&>>>
  Keys& Include(std::string_view prefix, Member member, const Keys<Sub>& sub) {
    for (const Key<Sub>& k : sub.keys()) {
      Key<S> key;
      key.name = std::string(prefix) + k.name;
      key.help = k.help;
      key.type = k.type;
      key.set = [member, set = k.set](S& s, std::string_view text) {
        set(std::invoke(member, s), text);
      };
      key.get = [member, get = k.get](const S& s) {
        return get(std::invoke(member, const_cast<S&>(s)));
      };
      if (k.check) {
        key.check = [member, check = k.check](const S& s) {
          return check(std::invoke(member, const_cast<S&>(s)));
        };
      }
      keys_.push_back(std::move(key));
    }
    for (const auto& check : sub.checks()) {
      checks_.push_back(
          [member, check](const S& s) { return check(std::invoke(member, const_cast<S&>(s))); });
    }
    return *this;
  }

  const std::vector<Key<S>>& keys() const { return keys_; }
  const std::vector<std::function<std::optional<std::string>(const S&)>>& checks() const {
    return checks_;
  }
  const Key<S>* Find(std::string_view name) const {
    for (const Key<S>& k : keys_) {
      if (k.name == name) return &k;
    }
    return nullptr;
  }

 private:
  std::vector<Key<S>> keys_;
  std::vector<std::function<std::optional<std::string>(const S&)>> checks_;
};

}  // namespace softarm::config

#endif  // SOFTARM_LIBS_CONFIG_KEYS_H_
