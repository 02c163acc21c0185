// A mode's one table of names: each value has one name to write and show, aliases are
// read but never offered, an unknown name fails listing every choice, and the
// configuration schema's add_enum reads, refuses and describes from the same table.
#include "arkiosk/core/enum_names.hpp"

#include <gtest/gtest.h>

#include "arkiosk/core/config.hpp"

namespace arkiosk {
namespace test_modes {
enum class Output { composite, luma, depth };
inline constexpr EnumName<Output> kOutputNames[] = {
    {Output::composite, "composite", "Composite"},
    {Output::luma, "luma", "Luma key"},
    {Output::luma, "luma_key", "Luma key", true},
    {Output::depth, "depth"},
};
constexpr std::span<const EnumName<Output>> enum_names(Output) { return kOutputNames; }
}  // namespace test_modes

namespace {
using test_modes::Output;

TEST(EnumNames, EachValueHasOneNameAndOneLabel) {
  EXPECT_EQ(name_of(Output::luma), "luma");
  EXPECT_EQ(label_of(Output::luma), "Luma key");
  EXPECT_EQ(label_of(Output::depth), "depth") << "no label: the name";
  EXPECT_EQ(name_of(static_cast<Output>(7)), "?");
}

TEST(EnumNames, AliasesAreReadButNeverOffered) {
  EXPECT_EQ(enum_named<Output>("luma_key"), Output::luma);
  EXPECT_EQ(enum_named<Output>("luma"), Output::luma);
  EXPECT_EQ(enum_named<Output>("Luma"), std::nullopt) << "exact spelling";
  EXPECT_EQ(enum_choices<Output>(), (std::vector<std::string>{"composite", "luma", "depth"}));
  EXPECT_EQ(enum_values<Output>(), (std::vector<Output>{Output::composite, Output::luma, Output::depth}));
}

TEST(EnumNames, AnUnknownNameFailsNamingWhereAndEveryChoice) {
  auto r = parse_enum<Output>("dpeth", "--output");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "--output: 'dpeth' is not one of composite, luma or depth");
  EXPECT_EQ(parse_enum<Output>("depth", "--output").value(), Output::depth);
}

TEST(EnumNames, TheSchemaReadsRefusesAndDescribesFromTheTable) {
  Output out = Output::composite;
  ConfigSchema schema;
  schema.add_enum("render.output", &out, "output mode");
  ASSERT_TRUE(schema.load_string("render.output = \"depth\"\n", "a.toml"));
  EXPECT_EQ(out, Output::depth);
  ASSERT_TRUE(schema.load_string("render.output = \"luma_key\"\n", "a.toml")) << "an alias is read";
  EXPECT_EQ(out, Output::luma);
  auto bad = schema.load_string("render.output = \"key\"\n", "b.toml");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message,
            "b.toml:1:17: key 'render.output' = \"key\" is not allowed; allowed: one of \"composite\", \"luma\", \"depth\"");
  EXPECT_EQ(out, Output::luma) << "nothing applied";
  auto wrong_type = schema.load_string("render.output = 3\n", "c.toml");
  ASSERT_FALSE(wrong_type);
  EXPECT_NE(wrong_type.error().message.find("is an integer"), std::string::npos) << wrong_type.error().message;
  EXPECT_EQ(schema.describe(), "[render]\n# output mode (one of \"composite\", \"luma\", \"depth\")\noutput = \"luma\"\n")
      << "the current value is the default written, by its name";
}

}  // namespace
}  // namespace arkiosk
