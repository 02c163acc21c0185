#pragma once
// The menu's screen in the event stream (docs/events.md, menu_screen): the words the menu
// draws, sent whole each time they change, so that a test reads what the screen says
// from the events (tesseract on a snapshot only samples that the frame is legible).
// `run` and `calibrate field` both draw the menu; each keeps one of these.
#include <cstdint>
#include <optional>

#include "arkiosk/app/menu.hpp"

namespace arkiosk::app {

class MenuScreenEvents {
 public:
  // Emits menu_screen (screen, title, items, selected, body, hint, legend, frame) when
  // any of its text differs from the last one sent; the progress bar alone does not count.
  void on_view(const MenuView& view, std::uint64_t frame);

 private:
  std::optional<MenuView> last_;
};

}  // namespace arkiosk::app
