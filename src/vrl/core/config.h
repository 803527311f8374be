#pragma once
// Reading and writing plain config structs from TOML, with every key named once.
//
// A config struct lists its fields in one visit function:
//   template <class V> void visit(V& v, MyConfig& c) { v("group.key", c.key, "unit/help"); }
// TomlReader fills a struct from a TOML table and rejects missing types, wrong types and
// unknown keys; TomlWriter turns a struct back into TOML. Range checks live beside the struct.
//
// A setting with a fixed set of values is an enum class E whose namespace declares
//   std::string_view to_string(E value);
//   void from_string(std::string_view text, E& out);  // throws InputError naming key and values
// It is written as its name and parsed once, when the config is read; code compares enums.

#include <array>
#include <concepts>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>

#include <toml++/toml.h>

#include "vrl/core/check.h"

namespace vrl::core {

/// An enum setting as described above.
template <class E>
concept Choice = std::is_enum_v<E> && requires(E e, std::string_view s) {
  { to_string(e) } -> std::convertible_to<std::string_view>;
  from_string(s, e);
};

/// The value whose name is `text`, where names[i] names the enum value i; nothing otherwise.
template <class E, std::size_t N>
std::optional<E> find_choice(std::string_view text, const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == text) return static_cast<E>(i);
  }
  return std::nullopt;
}

/// The names as a message lists them: "a" or "b"; "a", "b" or "c".
template <std::size_t N>
std::string choice_list(const std::array<std::string_view, N>& names) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    out += i == 0 ? "" : (i + 1 == N ? " or " : ", ");
    // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "\"" + std::string(...)
    out += '"';
    out += names[i];
    out += '"';
  }
  return out;
}

/// Sets `out` to the value named `text`, or throws InputError
/// "config: KEY must be "a" or "b" (got "TEXT")": the body of every enum setting's from_string.
template <class E, std::size_t N>
void parse_choice(std::string_view key, std::string_view text,
                  const std::array<std::string_view, N>& names, E& out) {
  const auto e = find_choice<E>(text, names);
  if (!e) {
    throw InputError("config: " + std::string(key) + " must be " + choice_list(names) + " (got \"" +
                     std::string(text) + "\")");
  }
  out = *e;
}

/// Fills config fields from a TOML table. Keys absent from the table keep their defaults.
class TomlReader {
 public:
  TomlReader(const toml::table& root, std::string source);

  void operator()(std::string_view path, double& value, std::string_view doc = {});
  void operator()(std::string_view path, int& value, std::string_view doc = {});
  void operator()(std::string_view path, std::int64_t& value, std::string_view doc = {});
  void operator()(std::string_view path, bool& value, std::string_view doc = {});
  void operator()(std::string_view path, std::string& value, std::string_view doc = {});
  /// Reads the name and parses it here, once (from_string throws for an unknown name).
  template <Choice E>
  void operator()(std::string_view path, E& value, std::string_view doc = {}) {
    std::string text(to_string(value));
    (*this)(path, text, doc);
    from_string(text, value);
  }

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
  /// Writes the name, exactly as a string setting would be written.
  template <Choice E>
  void operator()(std::string_view path, const E& value, std::string_view doc = {}) {
    (*this)(path, std::string(to_string(value)), doc);
  }

  const toml::table& table() const { return root_; }

  /// The table as TOML text. Floats are written in their shortest form that reads back to the
  /// same double (0.3, not 0.29999999999999999 as toml++ writes them).
  std::string text() const;

 private:
  template <class T>
  void put(std::string_view path, T value);
  toml::table root_;
};

/// Parses a TOML file, a `what` in messages, read whole (core::read_input_file: a FIFO, device or
/// folder is refused); throws InputError with the file name, line and column on a syntax error.
toml::table parse_toml_file(const std::string& path, const std::string& what = "config file");
/// The same for TOML text; `source` names it in messages.
toml::table parse_toml_text(std::string_view text, const std::string& source);

/// Applies one `key=value` override (value in TOML syntax; a bare word is taken as a string).
/// Throws InputError when the text has no '=' or the value cannot be parsed.
void apply_override(toml::table& root, std::string_view assignment);

/// Throws InputError "<name> must be <what> (got <value>)" unless `ok`.
void require(bool ok, std::string_view name, std::string_view what, double value);

}  // namespace vrl::core
