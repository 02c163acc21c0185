#pragma once
// A small 2-D overlay for whatever the renderer drew: filled rectangles (panels, bars)
// and text in a TrueType font, alpha-blended into a framebuffer of the size it was made
// for (after Compositor::render, its framebuffer()). It knows nothing of what it draws:
// the menu's layout is host/app's (menu_drawing.hpp). Only GLES 3.0 calls.
//
// Pixels as the image frame has them: x right, y down, (0, 0) the top-left corner of the
// top-left pixel. Text is UTF-8; the glyphs baked are Latin-1 (U+0020..U+007E,
// U+00A0..U+00FF) and a few typographic marks (dashes, quotes, the ellipsis, arrows),
// those the font has. Any other character, or one the font lacks, is drawn as '?'.
// Fonts are trusted files (stb_truetype does not defend against a malicious one).
//
// Use: fill() and text() queue shapes in order (later ones over earlier ones); draw()
// sends the queue to the GPU in one upload, blended over what the framebuffer holds, and
// empties it. Needs a current GLES 3 context for its whole life.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::render {

// The fonts this build found at configure time: DejaVu Sans and DejaVu Sans Bold, from
// Debian's fonts-dejavu-core (CMake's ARKIOSK_FONT and ARKIOSK_BOLD_FONT).
std::filesystem::path default_font();
std::filesystem::path default_bold_font();

struct FontOptions {
  std::filesystem::path file = default_font();
  // The size, as the height of a capital H in pixels, from 4 to 256. Legibility rules
  // measure capitals, and fonts differ in cap height per em by 15 % or more, so asking
  // for it keeps text the size asked when the font changes.
  double cap_height_px = 24;
};

// In pixels, at the size baked.
struct FontMetrics {
  double cap_height = 0;   // a capital H
  double ascent = 0;       // the font's ascent above the baseline
  double descent = 0;      // its descent below the baseline, positive
  double line_height = 0;  // baseline to baseline: ascent + descent + the font's line gap
};

// Straight (not premultiplied) alpha; components 0..1 as stored in the framebuffer.
struct Colour {
  float r = 1, g = 1, b = 1, a = 1;
};

struct PixelRect {
  double x = 0, y = 0, width = 0, height = 0;  // the top-left corner, and the size
};

class TextOverlay {
 public:
  // Draws into framebuffers of `target`'s size.
  static Result<std::unique_ptr<TextOverlay>> create(ImageSize target);
  ~TextOverlay();
  TextOverlay(const TextOverlay&) = delete;
  TextOverlay& operator=(const TextOverlay&) = delete;

  // Loads a font and bakes its glyphs at the size asked; the index names it below.
  // Fails naming the file (missing, unreadable, not a TrueType font, without a capital H
  // to size by) or the size (out of range, too big to bake).
  Result<std::size_t> add_font(const FontOptions& options);
  const FontMetrics& metrics(std::size_t font) const;

  // The advance width of a run of text in pixels, kerning included.
  double advance(std::size_t font, std::string_view utf8) const;
  // Lines no wider than `width` (pixels): broken at spaces, a word wider than the width
  // broken between characters, "\n" a forced break. Spaces at a break are dropped.
  std::vector<std::string> wrap(std::size_t font, std::string_view utf8, double width) const;

  void fill(const PixelRect& rect, const Colour& colour);
  // A run of text whose left end is at x and whose baseline is at row y. Glyphs sit on
  // whole pixels, where the baked coverage is drawn as it is.
  void text(std::size_t font, double x, double baseline_y, std::string_view utf8, const Colour& colour);

  // Draws the queue into `framebuffer` (a GL framebuffer name of the target's size, such
  // as Compositor::framebuffer(); 0 is the window's own) and empties it. Leaves that
  // framebuffer bound and blending off. Fails on a GL error.
  Status draw(unsigned framebuffer);

  ImageSize target() const { return target_; }

  struct Gl;    // the GL objects, in the source file
  struct Font;  // a baked font, in the source file

 private:
  TextOverlay() = default;
  struct Batch {
    bool text = false;
    std::size_t font = 0;
    std::size_t first = 0, count = 0;  // vertices
  };
  void quad(bool text, std::size_t font, float x0, float y0, float x1, float y1, float s0, float t0, float s1,
            float t1, const Colour& colour);

  ImageSize target_;
  std::unique_ptr<Gl> gl_;
  std::vector<std::unique_ptr<Font>> fonts_;
  std::vector<float> vertices_;  // x, y, s, t, premultiplied r, g, b, a
  std::vector<Batch> batches_;
};

}  // namespace arkiosk::render
