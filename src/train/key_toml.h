// The TOML form of key tables (base/key_table.h): a config table read into
// an options struct by its table, checked, and written back out. Private to
// train: no module below it knows the file format.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "base/key_table.h"
#include "base/suggest.h"

namespace sarad::train {

// Typed access to one table's values, naming "source: [table] key" in errors.
class TableReader {
 public:
  TableReader(std::string source, std::string table) : source_(std::move(source)), table_(std::move(table)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  double number(const std::string& key, const toml::node& n) const;
  double positive(const std::string& key, const toml::node& n) const;
  double non_negative(const std::string& key, const toml::node& n) const;
  double unit(const std::string& key, const toml::node& n) const;
  int64_t integer(const std::string& key, const toml::node& n, int64_t lo, int64_t hi) const;
  bool boolean(const std::string& key, const toml::node& n) const;
  // A string among `allowed` (any string when empty).
  std::string choice(const std::string& key, const toml::node& n, const std::vector<std::string>& allowed) const;

 private:
  std::string source_, table_;
};

// The value of key `name` (of `kind`, `example` its valid non-default value)
// in `n`; throws InputError naming the key when it is not of its kind or
// out of its range.
KeyValue read_value(const std::string& name, const KeyKind& kind, const std::string& example, const toml::node& n,
                    const TableReader& r);
// Inserts `value` under `name` (nothing when unset).
void write_value(const std::string& name, const KeyKind& kind, const KeyValue& value, toml::table* t);

// Reads `t` into `section` by its key table; an unknown key is named with
// the closest declared one, a key of `refused` with its reason.
template <typename Section>
void read_table(const toml::table& t, const TableReader& r, const KeyTable<Section>& keys, Section* section,
                const std::map<std::string, std::string>& refused = {}) {
  std::vector<std::string> names;
  for (const Key<Section>& k : keys) names.push_back(k.name);
  for (const auto& [key, value] : t) {
    const std::string name(key.str());
    if (refused.count(name)) r.fail(name, refused.at(name));
    const auto it = std::find_if(keys.begin(), keys.end(), [&](const Key<Section>& k) { return k.name == name; });
    if (it == keys.end()) r.fail(name, "unknown key" + did_you_mean(name, names));
    it->set(*section, read_value(it->name, it->kind, it->example, value, r));
  }
}

// Every key of `section` (an unset optional writes nothing).
template <typename Section>
toml::table write_table(const Section& section, const KeyTable<Section>& keys) {
  toml::table t;
  for (const Key<Section>& k : keys) write_value(k.name, k.kind, k.get(section), &t);
  return t;
}

// A TOML value as a config file would spell it after `key = ` (tables inline).
std::string toml_text(const toml::node& n);

// TOML values as JSON and back (highway-env's [env] keys, [llm] extra_body).
nlohmann::json to_json(const toml::node& node);
// null (e.g. initial_lane_id = None) has no TOML form: the key is omitted.
void insert_json(toml::table* table, const std::string& key, const nlohmann::json& value);

}  // namespace sarad::train
