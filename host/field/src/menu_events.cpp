#include "arkiosk/field/field.hpp"

#include "arkiosk/core/event_log.hpp"

namespace arkiosk::field {
namespace {

bool same_text(const MenuView& a, const MenuView& b) {
  return a.screen == b.screen && a.title == b.title && a.items == b.items && a.selected == b.selected &&
         a.body == b.body && a.hint == b.hint && a.legend == b.legend;
}

}  // namespace

void MenuScreenEvents::on_view(const MenuView& view, std::uint64_t frame) {
  if (last_ && same_text(*last_, view)) return;
  last_ = view;
  if (!events_open()) return;
  emit_event("menu_screen", {{"screen", to_string(view.screen)},
                             {"title", view.title},
                             {"items", view.items},
                             {"selected", view.selected},
                             {"body", view.body},
                             {"hint", view.hint},
                             {"legend", view.legend},
                             {"frame", frame}});
}

}  // namespace arkiosk::field
