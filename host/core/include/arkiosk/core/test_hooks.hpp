#pragma once
// Whether this build carries the test-only hooks: the `--test-*` options, the emulated
// camera source, the `demo` verb (it drives the emulators) and the environment variables
// that steer tests (ARKIOSK_SCENES, ARKIOSK_EMULATED_CAMERA, ARKIOSK_EMULATE). The box
// build (preset `box`, and the Yocto recipe) has none of them: CMake's option
// ARKIOSK_TEST_HOOKS defines ARKIOSK_TEST_HOOKS for every target.
namespace arkiosk {

#if defined(ARKIOSK_TEST_HOOKS) && ARKIOSK_TEST_HOOKS
inline constexpr bool kTestHooks = true;
#else
inline constexpr bool kTestHooks = false;
#endif

}  // namespace arkiosk
