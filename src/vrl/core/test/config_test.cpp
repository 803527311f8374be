#include "vrl/core/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "vrl/core/check.h"

namespace vrl::core {
namespace {

using ::testing::HasSubstr;

struct Demo {
  double gain = 1.5;
  int count = 3;
  bool on = false;
  std::string mode = "a";
};

template <class V, class C>
void visit(V& v, C& c) {
  v("group.gain", c.gain);
  v("group.count", c.count);
  v("on", c.on);
  v("mode", c.mode);
}

std::string error_of(const std::string& text) {
  try {
    const auto table = toml::parse(text);
    Demo d;
    TomlReader r(table, "demo.toml");
    visit(r, d);
    r.reject_unknown_keys();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsAndKeepsDefaults) {
  const auto table = toml::parse("on = true\n[group]\ngain = 2\n");
  Demo d;
  TomlReader r(table, "demo.toml");
  visit(r, d);
  r.reject_unknown_keys();
  EXPECT_EQ(d.gain, 2.0);
  EXPECT_EQ(d.count, 3);
  EXPECT_TRUE(d.on);
}

TEST(Config, RoundTripsThroughWriter) {
  Demo d{0.1, 9, true, "b"};
  TomlWriter w;
  visit(w, d);
  Demo e;
  TomlReader r(w.table(), "written");
  visit(r, e);
  r.reject_unknown_keys();
  EXPECT_EQ(e.gain, 0.1);
  EXPECT_EQ(e.count, 9);
  EXPECT_EQ(e.mode, "b");
}

TEST(Config, ErrorsNameTheProblem) {
  EXPECT_THAT(error_of("[group]\ngain = \"x\"\n"),
              HasSubstr("key 'group.gain' must be a number, got a string"));
  EXPECT_THAT(error_of("[group]\ncount = 1.5\n"), HasSubstr("'group.count' must be an integer"));
  EXPECT_THAT(error_of("[group]\ngian = 1.0\n"), HasSubstr("unknown key(s): group.gian"));
  EXPECT_THAT(error_of("on = 1\n"), HasSubstr("'on' must be a boolean"));
}

// a setting with a fixed set of values: written as its name, parsed once when read
enum class Shade { kLight, kDark };
constexpr std::array<std::string_view, 2> kShadeNames = {"light", "dark"};
std::string_view to_string(Shade s) { return kShadeNames[static_cast<std::size_t>(s)]; }
void from_string(std::string_view text, Shade& out) {
  parse_choice("shade", text, kShadeNames, out);
}
struct Painted {
  Shade shade = Shade::kLight;
};
template <class V, class C>
void visit_paint(V& v, C& c) {
  v("paint.shade", c.shade);
}

TEST(Config, ReadsAndWritesAChoiceByName) {
  TomlWriter w;
  const Painted dark{Shade::kDark};
  visit_paint(w, dark);
  EXPECT_EQ(w.text(), "[paint]\nshade = 'dark'\n");  // as a string setting is written
  Painted p;
  TomlReader r(w.table(), "written");
  visit_paint(r, p);
  EXPECT_EQ(p.shade, Shade::kDark);
  const auto bad = toml::parse("[paint]\nshade = \"grey\"\n");
  TomlReader rb(bad, "bad");
  EXPECT_THAT([&] { visit_paint(rb, p); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("shade must be \"light\" or \"dark\" (got \"grey\")")));
  EXPECT_EQ(choice_list(std::array<std::string_view, 3>{"a", "b", "c"}), "\"a\", \"b\" or \"c\"");
}

TEST(Config, OverridesParseTomlOrBareWords) {
  toml::table t;
  apply_override(t, "group.gain=0.25");
  apply_override(t, "mode=previous");
  Demo d;
  TomlReader r(t, "--set");
  visit(r, d);
  EXPECT_EQ(d.gain, 0.25);
  EXPECT_EQ(d.mode, "previous");
  try {
    apply_override(t, "novalue");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("expected key=value"));
  }
}

TEST(Config, MalformedFileNamesLine) {
  try {
    parse_toml_file(VRL_SOURCE_DIR "/src/vrl/core/test/data/malformed.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("malformed.toml:2:"));
  }
}

// a key or table given twice is named as the file writes it (toml++ garbles quoted keys in its
// own text: '"lelearner".gamma'; issue 22 item 18)
TEST(Config, AKeyGivenTwiceIsNamedAsWritten) {
  const auto error = [](const char* text) {
    try {
      parse_toml_text(text, "d.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("\"learner\".gamma = 0.9\n\"learner\".gamma = 0.8\n"),
            "d.toml:2:19: malformed TOML: the key \"learner\".gamma is defined twice");
  EXPECT_EQ(error("[learner]\ngamma = 0.9\n  gamma\t= 0.8\n"),
            "d.toml:3:11: malformed TOML: the key gamma is defined twice");
  EXPECT_EQ(error("[run]\nseed = 1\n[run]\n"), "d.toml:3:1: malformed TOML: the table [run] is defined twice");
  // other errors keep toml++'s own words
  EXPECT_THAT(error("a = = 1\n"), HasSubstr("d.toml:1:"));
  EXPECT_THAT(error("a = = 1\n"), testing::Not(HasSubstr("defined twice")));
}

// a config.toml says 0.3, not 0.29999999999999999, and still reads back bit for bit
TEST(Config, WriterUsesTheShortestRoundTripFloats) {
  TomlWriter w;
  const double values[] = {0.3, 0.1 + 0.2, 1.0, 1e-4, 6.02214076e23, -2.5e-300, 0.98, 1.0 / 3.0};
  const char* keys[] = {"g.a", "g.b", "g.c", "g.d", "g.e", "g.f", "g.h", "g.i"};
  for (int i = 0; i < 8; ++i) w(keys[i], values[i]);
  w("g.n", 7);
  w("g.s", std::string("it's"));
  w("top.flag", true);
  const std::string text = w.text();
  EXPECT_THAT(text, HasSubstr("a = 0.3\n"));
  EXPECT_THAT(text, HasSubstr("b = 0.30000000000000004\n"));
  EXPECT_THAT(text, HasSubstr("c = 1.0\n"));  // a float stays a float
  EXPECT_THAT(text, HasSubstr("d = 0.0001\n"));
  EXPECT_THAT(text, HasSubstr("h = 0.98\n"));
  EXPECT_THAT(text, HasSubstr("n = 7\n"));
  EXPECT_THAT(text, HasSubstr("[top]\nflag = true\n"));
  const auto back = toml::parse(text);
  for (int i = 0; i < 8; ++i) {
    const auto* f = back.at_path(keys[i]).as_floating_point();
    ASSERT_NE(f, nullptr) << keys[i];
    EXPECT_EQ(f->get(), values[i]) << keys[i];
  }
  EXPECT_EQ(back.at_path("g.n").value<std::int64_t>(), 7);
  EXPECT_EQ(back.at_path("g.s").value<std::string>(), "it's");
}

}  // namespace
}  // namespace vrl::core
