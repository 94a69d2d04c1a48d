// An options struct's config keys as plain data: per key its name, its kind
// and range, where its value lives in the struct, a valid non-default example
// and a one-line doc. The module that owns an options struct declares its
// table beside it; train reads and writes the tables as TOML (a config's
// tables, the run's config.toml), lists them in the docs and knows from them
// which keys a resume may change, so no module below train knows the file
// format. A table holds no defaults: a key's default is the value of a
// default-constructed options struct, declared once in its header.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace sarad {

// A key's value on its way in or out of an options struct; std::monostate:
// unset (an unset optional, which a config file leaves out).
using KeyValue = std::variant<std::monostate, double, int64_t, bool, std::string, std::vector<int>>;

// kPositive: finite and > 0; kNonNegative: finite and >= 0; kUnit: in [0, 1]
enum class Range { kAny, kPositive, kNonNegative, kUnit };

// Upper bounds of counts: of most integer keys, and of env steps.
constexpr int64_t kKeyMaxInt = 1 << 30;
constexpr int64_t kKeyMaxSteps = int64_t{1} << 40;

// What a key's value is, and the values it may take.
struct RealKind {
  Range range = Range::kAny;
  std::string word;      // also accepted instead of a number ("": none), e.g. threshold = "validated"
  std::string word_doc;  // what the word means, for errors
};
struct WholeKind {
  int64_t lo = 0, hi = 0;  // inclusive
};
struct FlagKind {};
struct TextKind {
  std::vector<std::string> allowed;  // empty: any string
};
struct WidthsKind {};  // a non-empty list of layer widths
struct TableKind {};   // a table of free-form fields, held as the text of a JSON object
using KeyKind = std::variant<RealKind, WholeKind, FlagKind, TextKind, WidthsKind, TableKind>;

template <typename Options>
struct Key {
  std::string name;
  KeyKind kind;
  std::function<KeyValue(const Options&)> get;
  std::function<void(Options&, const KeyValue&)> set;  // REQUIRES: a value of the key's kind, within its range
  std::string example;  // a valid value other than the default, in TOML syntax ("" for a flag: the default flipped)
  std::string doc;      // one line
  bool resume_may_change = false;  // how long a run runs or what it writes, never what it learns from
};

template <typename Options>
using KeyTable = std::vector<Key<Options>>;

// The helpers below take `at`, a generic accessor of the member, e.g.
// [](auto& o) -> auto& { return o.gamma; }, which serves reads and writes.

// A double, or a std::optional<double> (unset: left out).
template <typename Options, typename At>
Key<Options> real_key(std::string name, At at, Range range, std::string example, std::string doc) {
  using Field = std::remove_cvref_t<decltype(at(std::declval<Options&>()))>;
  return {std::move(name), RealKind{range, "", ""},
          [at](const Options& o) -> KeyValue {
            const Field& f = at(o);
            if constexpr (std::is_same_v<Field, std::optional<double>>) {
              if (!f) return std::monostate{};
              return *f;
            } else {
              return f;
            }
          },
          [at](Options& o, const KeyValue& v) { at(o) = std::get<double>(v); }, std::move(example), std::move(doc)};
}

// An integer member (int, int64_t, uint64_t, or std::optional<int64_t>:
// unset is left out) within [lo, hi].
template <typename Options, typename At>
Key<Options> whole_key(std::string name, At at, int64_t lo, int64_t hi, std::string example, std::string doc) {
  using Field = std::remove_cvref_t<decltype(at(std::declval<Options&>()))>;
  return {std::move(name), WholeKind{lo, hi},
          [at](const Options& o) -> KeyValue {
            const Field& f = at(o);
            if constexpr (std::is_same_v<Field, std::optional<int64_t>>) {
              if (!f) return std::monostate{};
              return *f;
            } else {
              return static_cast<int64_t>(f);
            }
          },
          [at](Options& o, const KeyValue& v) {
            if constexpr (std::is_same_v<Field, std::optional<int64_t>>) {
              at(o) = std::get<int64_t>(v);
            } else {
              at(o) = static_cast<Field>(std::get<int64_t>(v));
            }
          },
          std::move(example), std::move(doc)};
}

template <typename Options, typename At>
Key<Options> flag_key(std::string name, At at, std::string doc) {
  return {std::move(name), FlagKind{}, [at](const Options& o) -> KeyValue { return static_cast<bool>(at(o)); },
          [at](Options& o, const KeyValue& v) { at(o) = std::get<bool>(v); }, "", std::move(doc)};
}

// A string among `allowed` (any string when empty).
template <typename Options, typename At>
Key<Options> text_key(std::string name, At at, std::vector<std::string> allowed, std::string example, std::string doc) {
  return {std::move(name), TextKind{std::move(allowed)}, [at](const Options& o) -> KeyValue { return std::string(at(o)); },
          [at](Options& o, const KeyValue& v) { at(o) = std::get<std::string>(v); }, std::move(example), std::move(doc)};
}

// One value's spelling in a config, e.g. {"all", ShieldMode::kAll}.
template <typename Value>
using Names = std::vector<std::pair<std::string, Value>>;

// The spelling of `value` among `names` ("?" when it has none).
template <typename Value>
const char* name_of(const Names<Value>& names, Value value) {
  for (const auto& [text, v] : names) {
    if (v == value) return text.c_str();
  }
  return "?";
}

// The value spelled `text` among `names`; nullopt when none is.
template <typename Value>
std::optional<Value> value_of(const Names<Value>& names, const std::string& text) {
  for (const auto& [spelling, v] : names) {
    if (spelling == text) return v;
  }
  return std::nullopt;
}

// A mode: one of `names`, each a value's spelling (an enum's, or a bool's).
template <typename Options, typename At, typename Value>
Key<Options> named_key(std::string name, At at, Names<Value> names, std::string example, std::string doc) {
  std::vector<std::string> allowed;
  for (const auto& entry : names) allowed.push_back(entry.first);
  return {std::move(name), TextKind{std::move(allowed)},
          [at, names](const Options& o) -> KeyValue {
            for (const auto& [text, value] : names) {
              if (value == at(o)) return text;
            }
            return std::monostate{};
          },
          [at, names](Options& o, const KeyValue& v) {
            for (const auto& [text, value] : names) {
              if (text == std::get<std::string>(v)) at(o) = value;
            }
          },
          std::move(example), std::move(doc)};
}

template <typename Options, typename At>
Key<Options> widths_key(std::string name, At at, std::string example, std::string doc) {
  return {std::move(name), WidthsKind{}, [at](const Options& o) -> KeyValue { return at(o); },
          [at](Options& o, const KeyValue& v) { at(o) = std::get<std::vector<int>>(v); }, std::move(example),
          std::move(doc)};
}

// The same key with resume_may_change set.
template <typename Options>
Key<Options> resumable(Key<Options> key) {
  key.resume_may_change = true;
  return key;
}

// `inner`'s keys as keys of Outer, whose member `at` (a generic accessor) is
// the Inner they describe.
template <typename Outer, typename Inner, typename At>
KeyTable<Outer> nested_keys(const KeyTable<Inner>& inner, At at) {
  KeyTable<Outer> out;
  for (const Key<Inner>& k : inner) {
    out.push_back({k.name, k.kind, [at, get = k.get](const Outer& o) { return get(at(o)); },
                   [at, set = k.set](Outer& o, const KeyValue& v) { set(at(o), v); }, k.example, k.doc,
                   k.resume_may_change});
  }
  return out;
}

// The tables one after the other.
template <typename Options>
KeyTable<Options> joined_keys(std::vector<KeyTable<Options>> parts) {
  KeyTable<Options> out;
  for (KeyTable<Options>& part : parts) {
    for (Key<Options>& k : part) out.push_back(std::move(k));
  }
  return out;
}

}  // namespace sarad
