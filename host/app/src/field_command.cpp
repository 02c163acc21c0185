#include "arkiosk/app/field_command.hpp"

#include <memory>

#include "arkiosk/app/render_commands.hpp"  // add_display_options
#include "arkiosk/app/run_command.hpp"
#include "arkiosk/app/test_emulation.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/runtime/runtime.hpp"

namespace arkiosk::app {
namespace {

struct FieldOptions {
  runtime::ApplianceRequest request;
  std::string scene = "table";  // where the registration's landmarks come from
  std::string object;           // the real object to register (default: the scene's first)
  std::string board = "9x6";
  double square_m = 0.025;
  TestEmulation emulation;      // test only
};

// The appliance's loop for the field menu alone, its scene, object and board as asked.
int field_calibration(FieldOptions options, Settings s) {
  options.request.purpose = runtime::Purpose::field_calibration;
  s.world_scene = options.scene;
  s.world_object = options.object;
  s.field_board = options.board;
  s.field_square_m = options.square_m;
  return run_appliance_emulated(std::move(options.request), options.emulation, s, "field");
}

}  // namespace

void add_field_command(CLI::App& calibrate, const std::function<void(CLI::App*, Action)>& set_action) {
  auto o = std::make_shared<FieldOptions>();
  auto* f = calibrate.add_subcommand("field", "the field-calibration menu on the GPIO buttons, over the live video");
  f->add_option("--camera", o->request.camera, "the camera source: libcamera[:ID], file:PATH, shm:NAME or emulated "
                                               "(default: camera.source)");
  f->add_option("--scene", o->scene, "the scene whose landmarks the registration touches (file or name)")
      ->capture_default_str();
  f->add_option("--object", o->object, "the real object to register (default: the scene's first)");
  f->add_option("--board", o->board, "the chessboard's inner corners, COLUMNSxROWS")->capture_default_str();
  f->add_option("--square", o->square_m, "the chessboard's square, metres")
      ->check(CLI::Range(0.001, 1.0))->capture_default_str();
  f->add_option("--max-s", o->request.max_s, "stop after this many seconds (0: when the menu is closed)")
      ->check(CLI::Range(0.0, 1e6));
  add_display_options(*f, o->request.display);
  add_test_emulation_options(*f, o->emulation);
  set_action(f, [o](const Settings& s) { return field_calibration(*o, s); });
}

}  // namespace arkiosk::app
