#include "train/key_toml.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "base/error.h"

namespace sarad::train {

using nlohmann::json;

void TableReader::fail(const std::string& key, const std::string& what) const {
  throw InputError(source_ + ": [" + table_ + "] " + key + ": " + what);
}

double TableReader::number(const std::string& key, const toml::node& n) const {
  if (const auto* v = n.as_floating_point()) return v->get();
  if (const auto* v = n.as_integer()) return static_cast<double>(v->get());
  fail(key, "expected a number");
}

double TableReader::positive(const std::string& key, const toml::node& n) const {
  const double x = number(key, n);
  if (!(x > 0) || !std::isfinite(x)) fail(key, "must be > 0, got " + std::to_string(x));
  return x;
}

double TableReader::non_negative(const std::string& key, const toml::node& n) const {
  const double x = number(key, n);
  if (!(x >= 0) || !std::isfinite(x)) fail(key, "must be >= 0, got " + std::to_string(x));
  return x;
}

double TableReader::unit(const std::string& key, const toml::node& n) const {
  const double x = number(key, n);
  if (!(x >= 0 && x <= 1)) fail(key, "must be in [0, 1], got " + std::to_string(x));
  return x;
}

int64_t TableReader::integer(const std::string& key, const toml::node& n, int64_t lo, int64_t hi) const {
  const auto* v = n.as_integer();
  if (v == nullptr) fail(key, "expected an integer");
  if (v->get() < lo || v->get() > hi)
    fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v->get()));
  return v->get();
}

bool TableReader::boolean(const std::string& key, const toml::node& n) const {
  const auto* v = n.as_boolean();
  if (v == nullptr) fail(key, "expected true or false");
  return v->get();
}

namespace {

std::string quoted(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += std::string(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + "\"" + names[i] + "\"";
  return out;
}

const char* range_text(Range range) {
  switch (range) {
    case Range::kUnit: return "a number in [0, 1]";
    case Range::kPositive: return "a number > 0";
    case Range::kNonNegative: return "a number >= 0";
    case Range::kAny: break;
  }
  return "a number";
}

toml::array to_toml_array(const json& value) {
  toml::array out;
  for (const auto& e : value) {
    if (e.is_number_integer()) out.push_back(e.get<int64_t>());
    else if (e.is_number()) out.push_back(e.get<double>());
    else if (e.is_boolean()) out.push_back(e.get<bool>());
    else out.push_back(e.get<std::string>());
  }
  return out;
}

}  // namespace

std::string TableReader::choice(const std::string& key, const toml::node& n, const std::vector<std::string>& allowed) const {
  const auto* v = n.as_string();
  if (v == nullptr) fail(key, allowed.empty() ? "expected a string" : "expected " + quoted(allowed));
  if (allowed.empty() || std::find(allowed.begin(), allowed.end(), v->get()) != allowed.end()) return v->get();
  fail(key, "expected " + quoted(allowed) + ", got \"" + v->get() + "\"");
}

KeyValue read_value(const std::string& name, const KeyKind& kind, const std::string& example, const toml::node& n,
                    const TableReader& r) {
  if (const auto* real = std::get_if<RealKind>(&kind)) {
    if (const auto* word = n.as_string(); word != nullptr && !real->word.empty()) {
      if (word->get() != real->word)
        r.fail(name, "expected " + std::string(range_text(real->range)) + " or \"" + real->word + "\" (" + real->word_doc + ")");
      return word->get();
    }
    switch (real->range) {
      case Range::kUnit: return r.unit(name, n);
      case Range::kPositive: return r.positive(name, n);
      case Range::kNonNegative: return r.non_negative(name, n);
      case Range::kAny: break;
    }
    return r.number(name, n);
  }
  if (const auto* whole = std::get_if<WholeKind>(&kind)) return r.integer(name, n, whole->lo, whole->hi);
  if (std::holds_alternative<FlagKind>(kind)) return r.boolean(name, n);
  if (const auto* text = std::get_if<TextKind>(&kind)) return r.choice(name, n, text->allowed);
  if (std::holds_alternative<WidthsKind>(kind)) {
    const auto* arr = n.as_array();
    if (arr == nullptr || arr->empty()) r.fail(name, "expected a list of layer widths, e.g. [256, 256]");
    std::vector<int> widths;
    for (const auto& e : *arr) widths.push_back(static_cast<int>(r.integer(name, e, 1, 1 << 16)));
    return widths;
  }
  if (!n.is_table()) r.fail(name, "expected a table, e.g. " + name + " = " + example);  // TableKind
  return to_json(n).dump();
}

void write_value(const std::string& name, const KeyKind& kind, const KeyValue& value, toml::table* t) {
  if (std::holds_alternative<TableKind>(kind)) {
    toml::table fields;
    const json body = json::parse(std::get<std::string>(value));  // outlives the loop over its items
    for (const auto& [k, v] : body.items()) insert_json(&fields, k, v);
    t->insert(name, std::move(fields));
    return;
  }
  if (const auto* x = std::get_if<double>(&value)) t->insert(name, *x);
  if (const auto* x = std::get_if<int64_t>(&value)) t->insert(name, *x);
  if (const auto* x = std::get_if<bool>(&value)) t->insert(name, *x);
  if (const auto* x = std::get_if<std::string>(&value)) t->insert(name, *x);
  if (const auto* x = std::get_if<std::vector<int>>(&value)) {
    toml::array widths;
    for (int w : *x) widths.push_back(w);
    t->insert(name, widths);
  }
}

std::string toml_text(const toml::node& n) {
  toml::table holder{{"v", n}};
  if (toml::table* t = holder["v"].as_table()) t->is_inline(true);
  std::ostringstream out;
  out << toml::toml_formatter(holder, toml::toml_formatter::default_flags | toml::format_flags::relaxed_float_precision);
  const std::string line = out.str();
  return line.substr(line.find(" = ") + 3);
}

json to_json(const toml::node& node) {
  if (const auto* t = node.as_table()) {
    json out = json::object();
    for (const auto& [key, value] : *t) out[std::string(key.str())] = to_json(value);
    return out;
  }
  if (const auto* a = node.as_array()) {
    json out = json::array();
    for (const auto& value : *a) out.push_back(to_json(value));
    return out;
  }
  if (const auto* v = node.as_integer()) return v->get();
  if (const auto* v = node.as_floating_point()) return v->get();
  if (const auto* v = node.as_boolean()) return v->get();
  if (const auto* v = node.as_string()) return v->get();
  throw InputError("unsupported TOML value (dates are not config values)");
}

void insert_json(toml::table* table, const std::string& key, const json& value) {
  if (value.is_object()) {
    toml::table sub;
    for (const auto& [k, v] : value.items()) insert_json(&sub, k, v);
    table->insert_or_assign(key, std::move(sub));
  } else if (value.is_array()) {
    table->insert_or_assign(key, to_toml_array(value));
  } else if (value.is_number_integer()) {
    table->insert_or_assign(key, value.get<int64_t>());
  } else if (value.is_number()) {
    table->insert_or_assign(key, value.get<double>());
  } else if (value.is_boolean()) {
    table->insert_or_assign(key, value.get<bool>());
  } else if (value.is_string()) {
    table->insert_or_assign(key, value.get<std::string>());
  }
}

}  // namespace sarad::train
