#pragma once
// Reading and writing plain config structs from TOML, with every key named once.
//
// A config struct lists its fields in one visit function:
//   template <class V> void visit(V& v, MyConfig& c) { v("group.key", c.key, "unit/help"); }
// TomlReader fills a struct from a TOML table and rejects missing types, wrong types and
// unknown keys; TomlWriter turns a struct back into TOML. Range checks live beside the struct.

#include <cstdint>
#include <set>
#include <string>
#include <string_view>

#include <toml++/toml.h>

namespace vrl::core {

/// Fills config fields from a TOML table. Keys absent from the table keep their defaults.
class TomlReader {
 public:
  TomlReader(const toml::table& root, std::string source);

  void operator()(std::string_view path, double& value, std::string_view doc = {});
  void operator()(std::string_view path, int& value, std::string_view doc = {});
  void operator()(std::string_view path, std::int64_t& value, std::string_view doc = {});
  void operator()(std::string_view path, bool& value, std::string_view doc = {});
  void operator()(std::string_view path, std::string& value, std::string_view doc = {});

  /// Throws InputError naming every key in the table that no field consumed.
  void reject_unknown_keys() const;

 private:
  const toml::node* find(std::string_view path);
  [[noreturn]] void type_error(std::string_view path, std::string_view expected,
                               const toml::node& node) const;

  const toml::table& root_;
  std::string source_;
  std::set<std::string, std::less<>> used_;
};

/// Writes config fields into a TOML table, creating nested tables from dotted paths.
class TomlWriter {
 public:
  void operator()(std::string_view path, const double& value, std::string_view doc = {});
  void operator()(std::string_view path, const int& value, std::string_view doc = {});
  void operator()(std::string_view path, const std::int64_t& value, std::string_view doc = {});
  void operator()(std::string_view path, const bool& value, std::string_view doc = {});
  void operator()(std::string_view path, const std::string& value, std::string_view doc = {});

  const toml::table& table() const { return root_; }

  /// The table as TOML text. Floats are written in their shortest form that reads back to the
  /// same double (0.3, not 0.29999999999999999 as toml++ writes them).
  std::string text() const;

 private:
  template <class T>
  void put(std::string_view path, T value);
  toml::table root_;
};

/// Parses a TOML file; throws InputError with the file name, line and column on a syntax error.
toml::table parse_toml_file(const std::string& path);
/// The same for TOML text; `source` names it in messages.
toml::table parse_toml_text(std::string_view text, const std::string& source);

/// Applies one `key=value` override (value in TOML syntax; a bare word is taken as a string).
/// Throws InputError when the text has no '=' or the value cannot be parsed.
void apply_override(toml::table& root, std::string_view assignment);

/// Throws InputError "<name> must be <what> (got <value>)" unless `ok`.
void require(bool ok, std::string_view name, std::string_view what, double value);

}  // namespace vrl::core
