// Every mode's table (core/enum_names.hpp) names each of its enumerators once: a name
// and a label, read back to the same value, no name twice; a missing enumerator would be
// written as "?" into the preferences and `config show`. The aliases the appliance's old
// preferences hold read as the values they meant.
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "arkiosk/field/field.hpp"
#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/control/control.hpp"

namespace arkiosk::runtime {
namespace {

// `count`: the enumerators the enum declares, from 0.
template <NamedEnum E>
void expect_complete(int count) {
  std::set<std::string_view> names;
  for (const auto& n : enum_table<E>()) EXPECT_TRUE(names.insert(n.name).second) << "'" << n.name << "' twice";
  EXPECT_EQ(enum_values<E>().size(), static_cast<std::size_t>(count)) << "one offered name per enumerator";
  for (int i = 0; i < count; ++i) {
    const E value = static_cast<E>(i);
    EXPECT_NE(name_of(value), "?") << "enumerator " << i << " has no name";
    EXPECT_NE(label_of(value), "?") << "enumerator " << i << " has no label";
    EXPECT_EQ(enum_named<E>(name_of(value)), value) << name_of(value);
    EXPECT_EQ(place_of(value) >= 0, true);
  }
}

TEST(Modes, EveryTableNamesEachOfItsValues) {
  expect_complete<render::Occlusion>(3);
  expect_complete<render::OcclusionEdge>(2);
  expect_complete<render::OutputMode>(4);
  expect_complete<physics::PointSet::Kind>(3);
  expect_complete<physics::OutOfView>(2);
  expect_complete<physics::GravityFrame>(2);
  expect_complete<camera::CaptureFormat>(5);
  expect_complete<CameraSource>(4);
  expect_complete<CameraBuffers>(2);
  expect_complete<DisplayBackend>(3);
  expect_complete<control::DropWorld>(2);
  expect_complete<field::TopItem>(9);
}

TEST(Modes, OldPreferenceNamesReadAsWhatTheyMeant) {
  EXPECT_EQ(enum_named<render::Occlusion>("off"), render::Occlusion::none);
  EXPECT_EQ(enum_named<render::OutputMode>("luma_key"), render::OutputMode::luma_key);
  EXPECT_EQ(enum_named<render::OutputMode>("alpha_key"), render::OutputMode::alpha_key);
  EXPECT_EQ(enum_named<camera::CaptureFormat>("I420"), camera::CaptureFormat::yuv420);
  EXPECT_EQ(enum_named<render::OutputMode>("depth_view"), std::nullopt) << "never a name anywhere";
}

TEST(Modes, TheConfigurationOffersTheTablesNamesInTheirOrder) {
  Settings s;
  ConfigSchema schema;
  bind_settings(schema, s);
  const std::string shown = schema.describe();
  EXPECT_NE(shown.find("(one of \"composite\", \"luma\", \"alpha\", \"depth\")\noutput = \"composite\""), std::string::npos)
      << shown;
  EXPECT_NE(shown.find("(one of \"libcamera\", \"file\", \"shm\", \"emulated\")\nsource = \"libcamera\""), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::runtime
