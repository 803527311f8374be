#include "vrl/core/config.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/files.h"

namespace vrl::core {
namespace {

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    parts.emplace_back(path.substr(start, dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

void collect_leaves(const toml::table& table, const std::string& prefix,
                    std::vector<std::string>& out) {
  for (const auto& [key, node] : table) {
    const std::string path = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (const auto* sub = node.as_table()) {
      collect_leaves(*sub, path, out);
    } else {
      out.push_back(path);
    }
  }
}

}  // namespace

TomlReader::TomlReader(const toml::table& root, std::string source)
    : root_(root), source_(std::move(source)) {}

const toml::node* TomlReader::find(std::string_view path) {
  used_.emplace(path);
  const toml::node* node = &root_;
  for (const auto& part : split_path(path)) {
    const auto* table = node->as_table();
    if (table == nullptr) return nullptr;
    node = table->get(part);
    if (node == nullptr) return nullptr;
  }
  return node;
}

void TomlReader::type_error(std::string_view path, std::string_view expected,
                            const toml::node& node) const {
  throw InputError(fmt::format("{}: key '{}' must be {}, got {}", source_, path, expected,
                               type_name(node)));
}

void TomlReader::operator()(std::string_view path, double& value, std::string_view) {
  const auto* node = find(path);
  if (node == nullptr) return;
  if (const auto* f = node->as_floating_point()) {
    value = f->get();
  } else if (const auto* i = node->as_integer()) {
    value = static_cast<double>(i->get());
  } else {
    type_error(path, "a number", *node);
  }
  if (!std::isfinite(value)) {
    throw InputError(fmt::format("{}: key '{}' must be finite, got {}", source_, path, value));
  }
}

void TomlReader::operator()(std::string_view path, std::int64_t& value, std::string_view) {
  const auto* node = find(path);
  if (node == nullptr) return;
  const auto* i = node->as_integer();
  if (i == nullptr) type_error(path, "an integer", *node);
  value = i->get();
}

void TomlReader::operator()(std::string_view path, int& value, std::string_view doc) {
  std::int64_t wide = value;
  (*this)(path, wide, doc);
  if (wide < INT32_MIN || wide > INT32_MAX) {
    throw InputError(fmt::format("{}: key '{}' is out of range for an integer ({})", source_,
                                 path, wide));
  }
  value = static_cast<int>(wide);
}

void TomlReader::operator()(std::string_view path, bool& value, std::string_view) {
  const auto* node = find(path);
  if (node == nullptr) return;
  const auto* b = node->as_boolean();
  if (b == nullptr) type_error(path, "a boolean", *node);
  value = b->get();
}

void TomlReader::operator()(std::string_view path, std::string& value, std::string_view) {
  const auto* node = find(path);
  if (node == nullptr) return;
  const auto* s = node->as_string();
  if (s == nullptr) type_error(path, "a string", *node);
  value = s->get();
}

void TomlReader::reject_unknown_keys() const {
  std::vector<std::string> leaves;
  collect_leaves(root_, "", leaves);
  std::string unknown;
  for (const auto& leaf : leaves) {
    if (used_.find(leaf) == used_.end()) unknown += (unknown.empty() ? "" : ", ") + leaf;
  }
  if (!unknown.empty()) throw InputError(fmt::format("{}: unknown key(s): {}", source_, unknown));
}

template <class T>
void TomlWriter::put(std::string_view path, T value) {
  const auto parts = split_path(path);
  toml::table* table = &root_;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    auto* next = table->get_as<toml::table>(parts[i]);
    if (next == nullptr) {
      table->insert_or_assign(parts[i], toml::table{});
      next = table->get_as<toml::table>(parts[i]);
    }
    table = next;
  }
  table->insert_or_assign(parts.back(), std::move(value));
}

void TomlWriter::operator()(std::string_view path, const double& value, std::string_view) {
  put(path, value);
}
void TomlWriter::operator()(std::string_view path, const int& value, std::string_view) {
  put(path, static_cast<std::int64_t>(value));
}
void TomlWriter::operator()(std::string_view path, const std::int64_t& value, std::string_view) {
  put(path, value);
}
void TomlWriter::operator()(std::string_view path, const bool& value, std::string_view) {
  put(path, value);
}
void TomlWriter::operator()(std::string_view path, const std::string& value, std::string_view) {
  put(path, value);
}

namespace {

std::string float_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", v);  // shortest round trip
  // TOML reads "1" as an integer: keep a float a float
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string key_text(std::string_view k) {
  const bool bare = !k.empty() && k.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") ==
                                      std::string_view::npos;
  if (bare) return std::string(k);
  std::ostringstream os;
  os << toml::value<std::string>(std::string(k));
  return os.str();
}

void emit(const toml::table& t, const std::string& path, std::string& out) {
  // the table's own values first, then its sub-tables, as toml++ lays them out
  for (const auto& [key, node] : t) {
    if (node.is_table()) continue;
    out += key_text(key.str()) + " = ";
    if (const auto* f = node.as_floating_point()) {
      out += float_text(f->get());
    } else {
      std::ostringstream os;
      node.visit([&](const auto& n) { os << n; });
      out += os.str();
    }
    out += "\n";
  }
  for (const auto& [key, node] : t) {
    const auto* sub = node.as_table();
    if (sub == nullptr) continue;
    const std::string p = path.empty() ? key_text(key.str()) : path + "." + key_text(key.str());
    if (!out.empty()) out += "\n";
    out += "[" + p + "]\n";
    emit(*sub, p, out);
  }
}

}  // namespace

std::string TomlWriter::text() const {
  std::string out;
  emit(root_, "", out);
  return out;
}

toml::table parse_toml_file(const std::string& path, const std::string& what) {
  // read whole first: a FIFO, a device or a folder is refused, never read as an empty table
  return parse_toml_text(read_input_file(path, what, 16u << 20), path);
}

namespace {

// toml++ garbles a quoted key when it reports a redefinition ('"lelearner".gamma' for
// "learner".gamma): the key is named as the file writes it, from the line itself
std::string redefinition(std::string_view text, std::size_t line_no, std::string_view description) {
  if (description.find("cannot redefine existing") == std::string_view::npos) return {};
  std::size_t begin = 0;
  for (std::size_t n = 1; n < line_no && begin != std::string_view::npos; ++n) {
    begin = text.find('\n', begin);
    if (begin != std::string_view::npos) ++begin;
  }
  if (begin == std::string_view::npos) return {};
  std::string_view line = text.substr(begin, text.find('\n', begin) - begin);
  const auto first = line.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  line.remove_prefix(first);
  if (line.front() == '[') {
    const auto close = line.find(']');
    if (close == std::string_view::npos) return {};
    return fmt::format("the table {} is defined twice", line.substr(0, close + 1 + (line.substr(0, 2) == "[[" ? 1 : 0)));
  }
  const auto eq = line.find('=');
  if (eq == std::string_view::npos) return {};
  line = line.substr(0, eq);
  line.remove_suffix(line.size() - line.find_last_not_of(" \t") - 1);
  return fmt::format("the key {} is defined twice", line);
}

}  // namespace

toml::table parse_toml_text(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    const auto twice = redefinition(text, where.line, e.description());
    throw InputError(fmt::format("{}:{}:{}: malformed TOML: {}", source, where.line, where.column,
                                 twice.empty() ? std::string(e.description()) : twice));
  }
}

void apply_override(toml::table& root, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw InputError(fmt::format("--set '{}': expected key=value", assignment));
  }
  const std::string key(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    // a bare word such as `previous` is a string
    parsed = toml::table{};
    parsed.insert("v", text);
  }
  const auto parts = split_path(key);
  toml::table* table = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    auto* next = table->get_as<toml::table>(parts[i]);
    if (next == nullptr) {
      table->insert_or_assign(parts[i], toml::table{});
      next = table->get_as<toml::table>(parts[i]);
    }
    table = next;
  }
  table->insert_or_assign(parts.back(), *parsed.get("v"));
}

void require(bool ok, std::string_view name, std::string_view what, double value) {
  if (!ok) throw InputError(fmt::format("config: {} must be {} (got {})", name, what, value));
}

}  // namespace vrl::core
