#include "arkiosk/field/field.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace arkiosk::field {
namespace {

using render::Colour;
using render::PixelRect;

// Sizes in pixels of a 1080p frame; a frame of another height scales them all.
//
// Why 34 px capitals: text to be read should subtend about 20 arcmin at the eye (ANSI/
// HFES 100 prefers 20 to 22 for character height). At 2 m that is 2000 mm * tan(20') =
// 11.6 mm. A 32-inch 16:9 panel is 708 mm wide, so a 1080p pixel is 0.37 mm and 11.6 mm
// is 31.5 px: at least 32 px, and 34 px leaves a margin for a larger panel further
// away. The title is larger, 46 px.
constexpr double kBodyCap = 34, kTitleCap = 46;
constexpr double kMargin = 40;   // from the frame's edges to the panel
constexpr double kPadding = 28;  // inside the panel, and between the band's columns
constexpr double kRow = 62;      // one body-size line: the cap and room for descenders
constexpr double kTitleRow = 78;
constexpr double kRuleRow = 18, kRuleThickness = 3;
constexpr double kProgressRow = 50, kProgressHeight = 24;
constexpr double kItemsGap = 20;  // between the items and the body lines
constexpr double kMinPanelWidth = 600, kMaxPanelWidth = 820;
constexpr double kMaxPanelFraction = 0.45;  // of the frame's width: the panel stays left of the centre
constexpr int kMinSize = 240;

// White on a dark panel ~85 % opaque: over a white video the panel is still at most
// 15 % of it (sRGB 38), so white text keeps a contrast ratio over 9:1. The selected item
// stays white, on a blue bar (8.9:1): one polarity for all the text, and a bar seen
// across a room.
constexpr Colour kPanel{0.03f, 0.04f, 0.06f, 0.85f};
constexpr Colour kText{1, 1, 1, 1};
constexpr Colour kBar{0.04f, 0.27f, 0.62f, 1};
constexpr Colour kAmber{1.0f, 0.76f, 0.03f, 1};
constexpr Colour kHint{1.0f, 0.84f, 0.40f, 1};
constexpr Colour kLegend{0.80f, 0.80f, 0.80f, 1};
constexpr Colour kRule{0.45f, 0.45f, 0.45f, 1};
constexpr Colour kTrack{0.28f, 0.28f, 0.28f, 1};

enum class Style { title, item, selected, body, hint, legend };

// One piece of a column, top to bottom.
struct Block {
  enum class Kind { text, rule, progress, gap } kind = Kind::text;
  Style style = Style::body;
  std::vector<std::string> lines;  // Kind::text, already wrapped
  double progress = 0;             // Kind::progress, 0..1
};
using Column = std::vector<Block>;

// The legend's entries ("OK: select"), which it separates by two spaces.
std::vector<std::string> legend_entries(const std::string& legend) {
  std::vector<std::string> entries;
  for (std::size_t i = 0; i < legend.size();) {
    const std::size_t start = legend.find_first_not_of(' ', i);
    if (start == std::string::npos) break;
    const std::size_t end = std::min(legend.find("  ", start), legend.size());
    entries.push_back(legend.substr(start, end - start));
    i = end;
  }
  return entries;
}

// Lays out and paints columns with the overlay's two fonts, at the frame's scale.
struct Painter {
  render::TextOverlay& o;
  std::size_t title_font, body_font;
  double u;  // pixels per pixel of a 1080p frame

  std::size_t font(Style s) const { return s == Style::title ? title_font : body_font; }
  double row(Style s) const { return (s == Style::title ? kTitleRow : kRow) * u; }

  double height(const Block& b) const {
    switch (b.kind) {
      case Block::Kind::rule: return kRuleRow * u;
      case Block::Kind::progress: return kProgressRow * u;
      case Block::Kind::gap: return kItemsGap * u;
      case Block::Kind::text: break;
    }
    return static_cast<double>(b.lines.size()) * row(b.style);
  }
  double height(const Column& c) const {
    double h = 0;
    for (const Block& b : c) h += height(b);
    return h;
  }

  void add_text(Column& c, Style style, const std::string& text, double width) const {
    c.push_back({Block::Kind::text, style, o.wrap(font(style), text, width), 0});
  }
  // The legend's entries on as few lines as fit, never broken inside unless one alone
  // is wider than the line; after a rule when something is above it.
  void add_legend(Column& c, const std::string& legend, double width) const {
    std::vector<std::string> lines;
    for (const std::string& e : legend_entries(legend)) {
      if (!lines.empty() && o.advance(body_font, lines.back() + "  " + e) <= width) {
        lines.back() += "  " + e;
      } else {
        for (std::string& piece : o.wrap(body_font, e, width)) lines.push_back(std::move(piece));
      }
    }
    if (!c.empty()) c.push_back({Block::Kind::rule, Style::body, {}, 0});
    c.push_back({Block::Kind::text, Style::legend, std::move(lines), 0});
  }

  // A column taller than `room` (a long message from the app) loses its last lines of
  // the style given (the body; the band's side column: the hint); the last one kept ends
  // in an ellipsis.
  void fit(Column& c, double room, double width, Style cut_style) const {
    const auto last_body = [&] {
      return std::find_if(c.rbegin(), c.rend(),
                          [&](const Block& b) { return b.kind == Block::Kind::text && b.style == cut_style; });
    };
    bool cut = false;
    for (auto last = last_body(); height(c) > room && last != c.rend(); last = last_body()) {
      last->lines.pop_back();
      if (last->lines.empty()) c.erase(std::next(last).base());
      cut = true;
    }
    const auto last = last_body();
    if (!cut || last == c.rend()) return;
    std::string& line = last->lines.back();
    while (!line.empty() && o.advance(body_font, line + "\u2026") > width) {
      // One whole UTF-8 character off the end: its continuation bytes, then its lead byte.
      while (!line.empty() && (static_cast<unsigned char>(line.back()) & 0xC0) == 0x80) line.pop_back();
      if (!line.empty()) line.pop_back();
    }
    line += "\u2026";
  }

  // Paints a column whose text starts at (x, y) and is `width` wide.
  void paint(const Column& c, double x, double y, double width) const {
    for (const Block& b : c) {
      const double h = height(b);
      switch (b.kind) {
        case Block::Kind::gap: break;
        case Block::Kind::rule:
          o.fill({x, std::round(y + (h - kRuleThickness * u) / 2), width, std::round(kRuleThickness * u)}, kRule);
          break;
        case Block::Kind::progress: {
          const double bar = std::round(kProgressHeight * u), bar_y = std::round(y + (h - bar) / 2);
          o.fill({x, bar_y, width, bar}, kTrack);
          o.fill({x, bar_y, std::round(width * b.progress), bar}, kAmber);
          break;
        }
        case Block::Kind::text: {
          if (b.style == Style::selected) {
            const double reach = std::round(kPadding * u / 2);  // past the text on either side
            o.fill({x - reach, std::round(y), width + 2 * reach, std::round(h)}, kBar);
          }
          const Colour colour = b.style == Style::hint ? kHint : b.style == Style::legend ? kLegend : kText;
          const std::size_t f = font(b.style);
          for (std::size_t i = 0; i < b.lines.size(); ++i) {
            // The capitals centred in their row.
            const double top = y + static_cast<double>(i) * row(b.style);
            o.text(f, x, std::round(top + (row(b.style) + o.metrics(f).cap_height) / 2), b.lines[i], colour);
          }
          break;
        }
      }
      y += h;
    }
  }
};

}  // namespace

Result<std::unique_ptr<MenuDrawing>> MenuDrawing::create(ImageSize size, const MenuDrawingOptions& options) {
  if (size.height < kMinSize || size.width < kMinSize) {
    return fail(Errc::invalid_argument, "menu drawing: a frame of " + std::to_string(size.width) + "x" +
                                            std::to_string(size.height) + " is too small; it needs at least " +
                                            std::to_string(kMinSize) + "x" + std::to_string(kMinSize));
  }
  std::unique_ptr<MenuDrawing> d(new MenuDrawing);
  d->unit_ = size.height / 1080.0;
  auto overlay = render::TextOverlay::create(size);
  if (!overlay) return tl::unexpected(overlay.error());
  d->overlay_ = std::move(*overlay);
  auto title = d->overlay_->add_font({options.title_font, kTitleCap * d->unit_});
  if (!title) return tl::unexpected(title.error());
  auto body = d->overlay_->add_font({options.font, kBodyCap * d->unit_});
  if (!body) return tl::unexpected(body.error());
  d->title_font_ = *title;
  d->body_font_ = *body;
  return d;
}

Status MenuDrawing::draw(const MenuView& view, unsigned framebuffer) {
  render::TextOverlay& o = *overlay_;
  if (view.screen == Screen::closed) return o.draw(framebuffer);
  const Painter p{o, title_font_, body_font_, unit_};
  const double u = unit_, pad = kPadding * u, margin = std::round(kMargin * u);
  const ImageSize frame = o.target();

  // Where it goes. Menus: a panel in the left column, as wide as its text needs. Screens
  // with an overlay (the target, the landmark to touch, the registered wireframe): a band
  // along the bottom, in two columns, so the middle and the top of the image, where the
  // objects being calibrated stand, stay clear; it never reaches above the centre.
  const bool band = view.overlay != Overlay::none;
  double width = 0, inner = 0;
  if (band) {
    width = frame.width - 2 * margin;
    inner = std::floor((width - 3 * pad) / 2);
  } else {
    double natural = o.advance(title_font_, view.title);
    for (const auto* list : {&view.items, &view.body})
      for (const std::string& line : *list) natural = std::max(natural, o.advance(body_font_, line));
    natural = std::max(natural, o.advance(body_font_, view.hint));
    for (const std::string& e : legend_entries(view.legend)) natural = std::max(natural, o.advance(body_font_, e));
    const double most = std::min(kMaxPanelFraction * frame.width, kMaxPanelWidth * u);
    width = std::ceil(std::clamp(natural + 2 * pad, std::min(kMinPanelWidth * u, most), most));
    inner = width - 2 * pad;
  }

  Column main, side;  // side: the band's right column
  if (!view.title.empty()) {
    p.add_text(main, Style::title, view.title, inner);
    main.push_back({Block::Kind::rule, Style::body, {}, 0});
  }
  for (std::size_t i = 0; i < view.items.size(); ++i)
    p.add_text(main, static_cast<int>(i) == view.selected ? Style::selected : Style::item, view.items[i], inner);
  if (!view.items.empty() && !view.body.empty()) main.push_back({Block::Kind::gap, Style::body, {}, 0});
  for (const std::string& line : view.body) p.add_text(main, Style::body, line, inner);
  if (view.progress) main.push_back({Block::Kind::progress, Style::body, {}, std::clamp(*view.progress, 0.0, 1.0)});
  Column& tail = band ? side : main;
  if (!view.hint.empty()) p.add_text(tail, Style::hint, view.hint, inner);
  if (!view.legend.empty()) p.add_legend(tail, view.legend, inner);

  const double room = (band ? frame.height / 2.0 - margin : frame.height - 2.0 * margin) - 2 * pad;
  p.fit(main, room, inner, Style::body);
  if (band) p.fit(side, room, inner, Style::hint);  // a long notice must not lift the band
  const double height = std::round(std::max(p.height(main), p.height(side)) + 2 * pad);
  const double left = margin, top = band ? frame.height - margin - height : margin;
  o.fill({left, top, width, height}, kPanel);
  const double text_x = left + std::round(pad);
  p.paint(main, text_x, top + std::round(pad), inner);
  p.paint(side, text_x + inner + std::round(pad), top + std::round(pad), inner);
  return o.draw(framebuffer);
}

}  // namespace arkiosk::field
