#include "arkiosk/app/test_emulation.hpp"

#include "arkiosk/core/test_hooks.hpp"

namespace arkiosk::app {

void add_test_emulation_options(CLI::App& command, TestEmulation& emulation) {
  if constexpr (!kTestHooks) return;  // the box build: no test-only options at all
  auto* buttons = command.add_option("--test-emulate-buttons", emulation.buttons_script,
                  "TEST ONLY: load the emulated GPIO chip into this process and play this button script "
                  "(needs umockdev-wrapper; docs/menu.md)");
  buttons->group("Test only");
  command
      .add_option("--test-emulate-tracker", emulation.tracker_trajectory,
                  "TEST ONLY: with --test-emulate-buttons, an emulated tracker in this process playing this "
                  "trajectory")
      ->group("Test only")
      ->needs(buttons);
}

Result<std::shared_ptr<void>> start_test_emulation_if_asked(const TestEmulation& emulation) {
  if (emulation.buttons_script.empty()) return std::shared_ptr<void>();  // the tracker needs() the buttons
  return start_test_emulation(emulation);
}

}  // namespace arkiosk::app
