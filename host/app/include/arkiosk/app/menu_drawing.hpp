#pragma once
// Draws the field menu's view (menu.hpp's MenuView) over the composite frame, with the
// renderer's text overlay: after Compositor::render, into its framebuffer(). It draws
// the text panel only; the view's Overlay (the target, the landmark, the wireframe) is
// the app's to draw through the compositor.
//
// Layout, for a 1080p screen read from 2 m (docs/menu.md, "Drawing"): every size scales
// with the frame's height, so 720p looks the same, only smaller. At 1080p capitals are
// 34 px high in the body and 46 px in the title, white on a dark panel about 85 %
// opaque; the selected item on a blue bar; then the body, the progress bar, the hint in
// amber and the button legend in grey. A menu is a panel in the frame's left column
// (never past 45 % of its width). A screen with an overlay (the target, the landmark,
// the wireframe) is a band along the bottom in two columns, never above the centre, so
// the objects being calibrated stay in view. Lines wider than their column wrap; a view
// too tall loses its last body lines, the last one kept ending in an ellipsis.
#include <cstddef>
#include <filesystem>
#include <memory>

#include "arkiosk/app/menu.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/render/text_overlay.hpp"

namespace arkiosk::app {

struct MenuDrawingOptions {
  std::filesystem::path font = render::default_font();            // the body, items, hint and legend
  std::filesystem::path title_font = render::default_bold_font();
};

class MenuDrawing {
 public:
  // Needs a current GLES 3 context; draws into frames of `size` (the compositor's).
  // Fails naming a font that does not load, or a frame too small to draw in.
  static Result<std::unique_ptr<MenuDrawing>> create(ImageSize size, const MenuDrawingOptions& options = {});

  // Draws `view` over what `framebuffer` holds (Compositor::framebuffer()). A closed
  // menu draws nothing.
  Status draw(const MenuView& view, unsigned framebuffer);

 private:
  MenuDrawing() = default;
  std::unique_ptr<render::TextOverlay> overlay_;
  std::size_t title_font_ = 0, body_font_ = 0;
  double unit_ = 1;  // pixels per pixel of a 1080p frame
};

}  // namespace arkiosk::app
