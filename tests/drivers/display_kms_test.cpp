// The KMS display where no KMS device can be driven (CI, a desktop): every way of not
// finding a card fails with a message that names what was looked for. The real path
// runs on the box: hil/display/kms_check.sh. And what a build without a backend says.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "arkiosk/display/display.hpp"

namespace arkiosk::display {
namespace {

bool built_with_kms() {
  const auto b = backends_built();
  return std::find(b.begin(), b.end(), "kms") != b.end();
}

std::string open_error(const KmsOptions& options) {
  auto display = open_kms(options);
  EXPECT_FALSE(display) << "a KMS display opened: " << (*display)->describe();
  return display ? std::string() : display.error().message;
}

TEST(DisplayKms, AMissingDeviceIsNamed) {
  if (!built_with_kms()) GTEST_SKIP() << "built without KMS";
  KmsOptions options;
  options.device = "/dev/dri/card-arkiosk-missing";
  EXPECT_EQ(open_error(options),
            "cannot open DRM device /dev/dri/card-arkiosk-missing: No such file or directory");
  EXPECT_EQ(open_kms(options).error().code, Errc::not_found);
}

TEST(DisplayKms, AFileThatIsNoDrmDeviceIsNamed) {
  if (!built_with_kms()) GTEST_SKIP() << "built without KMS";
  EXPECT_EQ(open_error({"/dev/null", "auto", "auto", 1000}), "/dev/null is not a DRM device");
}

TEST(DisplayKms, WithoutDevDriTheErrorSaysSo) {
  if (!built_with_kms()) GTEST_SKIP() << "built without KMS";
  if (std::filesystem::exists("/dev/dri")) GTEST_SKIP() << "this machine has /dev/dri";
  EXPECT_EQ(open_error({}), "no DRM device: /dev/dri does not exist (no KMS driver is loaded; use the "
                            "window or headless display on this machine)");
}

TEST(DisplayKms, ABadModeIsRefusedBeforeAnyDeviceIsOpened) {
  if (!built_with_kms()) GTEST_SKIP() << "built without KMS";
  const std::string e = open_error({"/dev/dri/card-arkiosk-missing", "auto", "1280x720@fast", 1000});
  EXPECT_NE(e.find("mode '1280x720@fast'"), std::string::npos) << e;
}

TEST(DisplayKms, ABuildWithoutKmsSaysHowToGetIt) {
  if (built_with_kms()) GTEST_SKIP() << "built with KMS";
  EXPECT_NE(open_error({}).find("built without KMS support"), std::string::npos);
}

TEST(DisplayBackends, AreListedAndAMissingOneSaysSo) {
  const auto built = backends_built();
  ASSERT_FALSE(built.empty());
  EXPECT_EQ(built.front(), "headless");
  if (std::find(built.begin(), built.end(), "window") == built.end()) {
    auto window = open_window({});
    ASSERT_FALSE(window);
    EXPECT_NE(window.error().message.find("built without GLFW support"), std::string::npos);
  }
}

}  // namespace
}  // namespace arkiosk::display
