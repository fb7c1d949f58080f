#include "core/config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace millsim {

Range positive() {
  return {0.0, 1e300, false, true};
}
Range non_negative() {
  return {0.0, 1e300, true, true};
}
Range between(double lo, double hi, bool lo_inclusive, bool hi_inclusive) {
  return {lo, hi, lo_inclusive, hi_inclusive};
}

namespace {

std::string format_number(double v) {
  std::ostringstream os;
  os << std::setprecision(12) << v;
  return os.str();
}

KeySpec make_spec(const std::string& path, KeyType type, const std::string& unit,
                  const std::string& meaning, Range range) {
  KeySpec k;  // Schema::push marks the members of an array of tables
  k.path = path;
  k.type = type;
  k.unit = unit;
  k.meaning = meaning;
  k.min = range.min;
  k.max = range.max;
  k.min_inclusive = range.min_inclusive;
  k.max_inclusive = range.max_inclusive;
  return k;
}

std::string type_name(KeyType t) {
  switch (t) {
    case KeyType::Integer:
      return "integer";
    case KeyType::Real:
      return "number";
    case KeyType::String:
      return "string";
    case KeyType::Boolean:
      return "boolean";
    case KeyType::Vector3:
      return "array of 3 numbers";
    case KeyType::TableArray:
      return "array of tables";
  }
  return "?";
}

// "a number > 0 (m)", "an integer in [1, 100]", "one of \"dem\", \"vof\"".
std::string expectation(const KeySpec& k) {
  std::ostringstream os;
  if (k.type == KeyType::String) {
    if (k.choices.empty()) return "a string";
    os << "one of";
    for (size_t i = 0; i < k.choices.size(); ++i)
      os << (i ? ", " : " ") << '"' << k.choices[i] << '"';
    return os.str();
  }
  if (k.type == KeyType::Boolean) return "true or false";
  if (k.type == KeyType::TableArray) return "tables [[" + k.path + "]] (an array of tables)";
  if (k.type == KeyType::Vector3)
    return "an array of 3 finite numbers [x, y, z]" + (k.unit.empty() ? "" : " (" + k.unit + ")");
  os << (k.type == KeyType::Integer ? "an integer" : "a number");
  const bool has_min = k.min > -1e299, has_max = k.max < 1e299;
  if (has_min && has_max) {
    os << " in " << (k.min_inclusive ? '[' : '(') << format_number(k.min) << ", "
       << format_number(k.max) << (k.max_inclusive ? ']' : ')');
  } else if (has_min) {
    os << (k.min_inclusive ? " >= " : " > ") << format_number(k.min);
  } else if (has_max) {
    os << (k.max_inclusive ? " <= " : " < ") << format_number(k.max);
  }
  if (!k.unit.empty()) os << " (" << k.unit << ")";
  return os.str();
}

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) {
    os << '"' << s->get() << '"';
  } else if (auto f = n.as_floating_point()) {
    os << format_number(f->get());
  } else {
    n.visit([&](auto&& v) { os << v; });
  }
  return os.str();
}

void collect_leaves(const toml::table& t, const std::string& prefix,
                    std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (auto&& [key, value] : t) {
    const std::string path =
        prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (auto sub = value.as_table()) {
      collect_leaves(*sub, path, out);
    } else if (auto array = value.as_array();
               array && !array->empty() && array->is_array_of_tables()) {
      for (std::size_t i = 0; i < array->size(); ++i)
        collect_leaves(*array->get(i)->as_table(), path + "[" + std::to_string(i) + "]", out);
    } else {
      out.emplace_back(path, &value);
    }
  }
}

// "mill.liner[2].file" -> "mill.liner.file".
std::string without_indices(const std::string& path) {
  std::string out;
  bool in_index = false;
  for (char ch : path) {
    if (ch == '[') in_index = true;
    if (!in_index) out += ch;
    if (ch == ']') in_index = false;
  }
  return out;
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  std::string item;
  while (std::getline(ss, item, '.')) parts.push_back(item);
  return parts;
}

}  // namespace

void Schema::push(KeySpec k) {
  for (const auto& other : keys_)
    if (other.type == KeyType::TableArray && k.path.rfind(other.path + ".", 0) == 0)
      k.table_array = other.path;
  keys_.push_back(std::move(k));
}

void Schema::add_real(const std::string& path, const std::string& unit, const std::string& meaning,
                      std::optional<double> default_value, Range range) {
  KeySpec k = make_spec(path, KeyType::Real, unit, meaning, range);
  if (default_value) k.default_text = format_number(*default_value);
  push(k);
}

void Schema::add_integer(const std::string& path, const std::string& meaning,
                         std::optional<long long> default_value, Range range) {
  KeySpec k = make_spec(path, KeyType::Integer, "", meaning, range);
  if (default_value) k.default_text = std::to_string(*default_value);
  push(k);
}

void Schema::add_string(const std::string& path, const std::string& meaning,
                        std::optional<std::string> default_value,
                        std::vector<std::string> choices) {
  KeySpec k = make_spec(path, KeyType::String, "", meaning, {});
  if (default_value) k.default_text = '"' + *default_value + '"';
  k.choices = std::move(choices);
  push(k);
}

void Schema::add_boolean(const std::string& path, const std::string& meaning,
                         std::optional<bool> default_value) {
  KeySpec k = make_spec(path, KeyType::Boolean, "", meaning, {});
  if (default_value) k.default_text = *default_value ? "true" : "false";
  push(k);
}

void Schema::add_vector(const std::string& path, const std::string& unit,
                        const std::string& meaning,
                        std::optional<std::array<double, 3>> default_value) {
  KeySpec k = make_spec(path, KeyType::Vector3, unit, meaning, {});
  if (default_value)
    k.default_text = "[" + format_number((*default_value)[0]) + ", " +
                     format_number((*default_value)[1]) + ", " +
                     format_number((*default_value)[2]) + "]";
  push(k);
}

void Schema::add_file(const std::string& path, const std::string& meaning) {
  KeySpec k = make_spec(path, KeyType::String, "", meaning, {});
  k.file_path = true;
  push(k);
}

void Schema::add_table_array(const std::string& path, const std::string& meaning) {
  push(make_spec(path, KeyType::TableArray, "", meaning, {}));
}

const KeySpec* Schema::find(const std::string& path) const {
  const std::string key = without_indices(path);
  for (const auto& k : keys_)
    if (k.path == key) return &k;
  return nullptr;
}

std::string Schema::describe() const {
  std::ostringstream os;
  for (const auto& k : keys_) {
    os << k.path << "  (" << type_name(k.type) << (k.unit.empty() ? "" : ", " + k.unit)
       << (k.table_array.empty() ? "" : ", in each [[" + k.table_array + "]] table") << ")\n"
       << "    " << k.meaning << "\n"
       << "    expected: " << expectation(k) << "; default: "
       << (k.type == KeyType::TableArray ? "none (optional: no tables)"
           : k.default_text.empty()      ? "none (required, or derived as the meaning says)"
                                         : k.default_text)
       << "\n";
  }
  return os.str();
}

CaseFile CaseFile::load(const Schema& schema, const std::string& path,
                        const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the case file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(schema, ss.str(), path, overrides);
}

CaseFile CaseFile::parse(const Schema& schema, const std::string& text, const std::string& source,
                         const std::vector<std::string>& overrides) {
  CaseFile c;
  c.schema_ = &schema;
  c.source_ = source;
  try {
    c.table_ = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ": invalid TOML: " << e.description();
    throw ConfigError(os.str());
  }
  std::vector<std::pair<std::string, const toml::node*>> leaves;
  collect_leaves(c.table_, "", leaves);
  for (const auto& [path, node] : leaves) c.origins_[path] = source;

  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError("--set " + o + ": expected key.path=value");
    const std::string path = o.substr(0, eq), value = o.substr(eq + 1);
    const std::string origin = "--set " + o;
    const KeySpec* key = schema.find(path);
    if (!key) throw ConfigError(origin + ": unknown key " + path + " (see `millsim describe`)");
    if (key->type == KeyType::TableArray || !key->table_array.empty()) {
      const std::string table = key->type == KeyType::TableArray ? key->path : key->table_array;
      throw ConfigError(origin + ": the [[" + table +
                        "]] tables cannot be changed with --set: edit the case file");
    }
    toml::table parsed;
    bool is_value = true;
    try {
      parsed = toml::parse("v = " + value);
    } catch (const toml::parse_error&) {
      is_value = false;  // a bare word: take it as a string
    }
    const auto parts = split_path(path);
    toml::table* t = &c.table_;
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      auto* sub = t->get(parts[i]);
      if (!sub) {
        t->insert_or_assign(parts[i], toml::table{});
        sub = t->get(parts[i]);
      }
      if (!sub->is_table()) throw ConfigError(origin + ": " + parts[i] + " is not a table");
      t = sub->as_table();
    }
    if (is_value) {
      t->insert_or_assign(parts.back(), *parsed.get("v"));
    } else {
      t->insert_or_assign(parts.back(), value);
    }
    c.origins_[path] = origin;
  }
  c.validate();
  return c;
}

void CaseFile::validate() {
  std::vector<std::pair<std::string, const toml::node*>> leaves;
  collect_leaves(table_, "", leaves);
  for (const auto& [path, n] : leaves) {
    const KeySpec* k = schema_->find(path);
    if (!k)
      throw ConfigError(origin(path) + ": " + path + " = " + node_text(*n) +
                        ": unknown key (see `millsim describe` for the keys)");
    if (!k->table_array.empty() && path.find('[') == std::string::npos)
      throw ConfigError(origin(path) + ": " + path + " = " + node_text(*n) + ": expected " +
                        k->path.substr(k->table_array.size() + 1) + " inside [[" + k->table_array +
                        "]] tables (an array of tables)");
    bool type_ok = false;
    switch (k->type) {
      case KeyType::Integer:
        type_ok = n->is_integer();
        break;
      case KeyType::Real:
        type_ok = n->is_integer() || n->is_floating_point();
        break;
      case KeyType::String:
        type_ok = n->is_string();
        break;
      case KeyType::Boolean:
        type_ok = n->is_boolean();
        break;
      case KeyType::TableArray:  // a non-empty array of tables was collected table by table
        type_ok = n->is_array() && n->as_array()->empty();
        break;
      case KeyType::Vector3: {
        const toml::array* a = n->as_array();
        type_ok = a && a->size() == 3;
        for (std::size_t i = 0; type_ok && i < 3; ++i)
          type_ok = a->get(i)->is_number() && std::isfinite(a->get(i)->value<double>().value());
        break;
      }
    }
    if (!type_ok) fail(path, expectation(*k));
    if (k->type == KeyType::Integer || k->type == KeyType::Real) {
      const double v = n->value<double>().value();
      const bool below = k->min_inclusive ? v < k->min : v <= k->min;
      const bool above = k->max_inclusive ? v > k->max : v >= k->max;
      if (!std::isfinite(v) || below || above) fail(path, expectation(*k));
    }
    if (k->type == KeyType::String && !k->choices.empty()) {
      const std::string v = n->value<std::string>().value();
      bool found = false;
      for (const auto& ch : k->choices) found = found || ch == v;
      if (!found) fail(path, expectation(*k));
    }
  }
}

const KeySpec& CaseFile::spec(const std::string& path) const {
  const KeySpec* k = schema_->find(path);
  if (!k) throw std::logic_error("millsim: internal error: key not in schema: " + path);
  return *k;
}

const toml::node* CaseFile::node(const std::string& path) const {
  return table_.at_path(path).node();
}

bool CaseFile::has(const std::string& path) const {
  return node(path) != nullptr;
}

std::string CaseFile::origin(const std::string& path) const {
  auto it = origins_.find(path);
  return it == origins_.end() ? source_ : it->second;
}

std::string CaseFile::value_text(const std::string& path) const {
  const toml::node* n = node(path);
  if (n) return node_text(*n);
  const KeySpec& k = spec(path);
  return k.default_text.empty() ? "(missing)" : k.default_text + " (default)";
}

void CaseFile::fail(const std::string& path, const std::string& expected) const {
  if (!has(path) && spec(path).default_text.empty())
    throw ConfigError(origin(path) + ": " + path + " is missing: expected " + expected);
  throw ConfigError(origin(path) + ": " + path + " = " + value_text(path) + ": expected " +
                    expected);
}

namespace {
template <typename T>
T default_or_fail(const CaseFile& c, const KeySpec& k, const std::string& path) {
  if (k.default_text.empty()) c.fail(path, expectation(k));
  toml::table t = toml::parse("v = " + k.default_text);
  return t.get("v")->value<T>().value();
}
}  // namespace

double CaseFile::real(const std::string& path) const {
  const KeySpec& k = spec(path);
  if (const toml::node* n = node(path)) return n->value<double>().value();
  return default_or_fail<double>(*this, k, path);
}

long long CaseFile::integer(const std::string& path) const {
  const KeySpec& k = spec(path);
  if (const toml::node* n = node(path)) return n->value<long long>().value();
  return default_or_fail<long long>(*this, k, path);
}

std::string CaseFile::string(const std::string& path) const {
  const KeySpec& k = spec(path);
  if (const toml::node* n = node(path)) return n->value<std::string>().value();
  return default_or_fail<std::string>(*this, k, path);
}

bool CaseFile::boolean(const std::string& path) const {
  const KeySpec& k = spec(path);
  if (const toml::node* n = node(path)) return n->value<bool>().value();
  return default_or_fail<bool>(*this, k, path);
}

std::array<double, 3> CaseFile::vector3(const std::string& path) const {
  const KeySpec& k = spec(path);
  const toml::node* n = node(path);
  toml::table parsed;
  if (!n) {
    if (k.default_text.empty()) fail(path, expectation(k));
    parsed = toml::parse("v = " + k.default_text);
    n = parsed.get("v");
  }
  const toml::array& a = *n->as_array();
  return {a.get(0)->value<double>().value(), a.get(1)->value<double>().value(),
          a.get(2)->value<double>().value()};
}

namespace {
std::string resolve_file(const std::string& source, const std::string& name) {
  const std::filesystem::path file(name);
  if (file.is_absolute()) return file.lexically_normal().string();
  return std::filesystem::absolute(std::filesystem::path(source).parent_path() / file)
      .lexically_normal()
      .string();
}
}  // namespace

std::string CaseFile::file_path(const std::string& path) const {
  return resolve_file(source_, string(path));
}

int CaseFile::table_count(const std::string& path) const {
  const toml::node* n = node(path);
  const toml::array* a = n ? n->as_array() : nullptr;
  return a ? static_cast<int>(a->size()) : 0;
}

std::string CaseFile::resolved_toml() const {
  toml::table out = table_;
  // Each table of an array of tables gets its members' defaults, and its files absolute.
  for (const auto& array_key : schema_->keys()) {
    if (array_key.type != KeyType::TableArray) continue;
    toml::node* n = out.at_path(array_key.path).node();
    toml::array* tables = n ? n->as_array() : nullptr;
    if (!tables) continue;
    for (std::size_t i = 0; i < tables->size(); ++i) {
      toml::table* t = tables->get(i)->as_table();
      const std::string prefix = array_key.path + "[" + std::to_string(i) + "]";
      for (const auto& k : schema_->keys()) {
        if (k.table_array != array_key.path) continue;
        const std::string name = k.path.substr(array_key.path.size() + 1);
        if (k.file_path && t->get(name)) {
          t->insert_or_assign(name, file_path(prefix + "." + name));
        } else if (!t->get(name) && !k.default_text.empty()) {
          toml::table parsed = toml::parse("v = " + k.default_text);
          t->insert_or_assign(name, *parsed.get("v"));
        }
      }
    }
  }
  for (const auto& k : schema_->keys()) {
    if (!k.table_array.empty() || k.type == KeyType::TableArray) continue;
    if (has(k.path) || k.default_text.empty()) continue;
    toml::table parsed = toml::parse("v = " + k.default_text);
    const auto parts = split_path(k.path);
    toml::table* t = &out;
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      if (!t->get(parts[i])) t->insert_or_assign(parts[i], toml::table{});
      t = t->get(parts[i])->as_table();
    }
    t->insert_or_assign(parts.back(), *parsed.get("v"));
  }
  std::ostringstream os;
  os << "# The complete case as run by millsim, defaults filled in.\n" << out << "\n";
  return os.str();
}

}  // namespace millsim
