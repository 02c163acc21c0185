#include "arkiosk/render/text_overlay.hpp"

#include <GLES3/gl3.h>
#include <stb_truetype.h>  // the implementation: Debian's libstb, or stb_truetype_implementation.cpp

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "arkiosk/core/file.hpp"
#include "arkiosk_render_shaders.hpp"
#include "gl_program.hpp"
#include "gl_util.hpp"

namespace arkiosk::render {

std::filesystem::path default_font() { return ARKIOSK_FONT; }
std::filesystem::path default_bold_font() { return ARKIOSK_BOLD_FONT; }

namespace {

constexpr double kMinCapHeight = 4, kMaxCapHeight = 256;
constexpr int kMaxAtlas = 4096;
constexpr char32_t kReplacement = 0xFFFD;

// What is baked: Latin-1's printable characters and the typographic marks a message may
// carry (dashes, quotes, bullet, ellipsis, arrows).
std::vector<int> wanted_codepoints() {
  std::vector<int> c;
  for (int i = 0x20; i <= 0x7E; ++i) c.push_back(i);
  for (int i = 0xA0; i <= 0xFF; ++i) c.push_back(i);
  for (int i = 0x2010; i <= 0x2026; ++i) c.push_back(i);
  for (int i = 0x2190; i <= 0x2193; ++i) c.push_back(i);
  return c;
}

std::u32string decode_utf8(std::string_view s) {
  std::u32string out;
  out.reserve(s.size());
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    // The lead byte gives the continuation bytes to come and the value's top bits.
    const int extra = b < 0x80 ? 0 : (b & 0xE0) == 0xC0 ? 1 : (b & 0xF0) == 0xE0 ? 2 : (b & 0xF8) == 0xF0 ? 3 : -1;
    if (extra < 0) {
      out.push_back(kReplacement);  // a stray continuation byte or 0xF8..0xFF
      ++i;
      continue;
    }
    static constexpr unsigned kLeadBits[] = {0x7F, 0x1F, 0x0F, 0x07};
    char32_t c = b & kLeadBits[extra];
    bool ok = i + static_cast<std::size_t>(extra) < s.size();
    for (int k = 1; ok && k <= extra; ++k) {
      const auto cont = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      if ((cont & 0xC0) != 0x80) ok = false;
      else c = (c << 6) | (cont & 0x3Fu);
    }
    // Overlong forms, surrogates and values past U+10FFFF are not characters.
    static constexpr char32_t kSmallest[] = {0, 0x80, 0x800, 0x10000};
    if (ok && (c < kSmallest[extra] || (c >= 0xD800 && c <= 0xDFFF) || c > 0x10FFFF)) ok = false;
    if (!ok) {
      out.push_back(kReplacement);
      ++i;
      continue;
    }
    out.push_back(c);
    i += static_cast<std::size_t>(extra) + 1;
  }
  return out;
}

// The byte length of the UTF-8 character starting at s[i] (1 for a bad byte).
std::size_t char_length(std::string_view s, std::size_t i) {
  std::size_t n = 1;
  while (i + n < s.size() && (static_cast<unsigned char>(s[i + n]) & 0xC0) == 0x80 && n < 4) ++n;
  return n;
}

}  // namespace

struct TextOverlay::Gl {
  GLuint fill = 0, text = 0;
  GLuint vao = 0, vbo = 0;
};

struct TextOverlay::Font {
  struct Glyph {
    int packed = 0;  // into `packed`
    int index = 0;   // the font's glyph index, for kerning
  };
  std::string bytes;  // the file: `info` points into it
  stbtt_fontinfo info{};
  float scale = 0;    // pixels per font unit
  FontMetrics metrics;
  GLuint atlas = 0;
  ImageSize atlas_size;
  std::vector<stbtt_packedchar> packed;
  std::unordered_map<char32_t, Glyph> glyphs;

  ~Font() { glDeleteTextures(1, &atlas); }

  // The glyph drawn for `c`: its own, or '?' when the atlas lacks it; null when even
  // '?' is missing (then nothing is drawn).
  const Glyph* find(char32_t c) const {
    auto it = glyphs.find(c);
    if (it == glyphs.end()) it = glyphs.find(U'?');
    return it == glyphs.end() ? nullptr : &it->second;
  }
};

Result<std::unique_ptr<TextOverlay>> TextOverlay::create(ImageSize target) {
  if (target.width <= 0 || target.height <= 0) {
    return fail(Errc::invalid_argument, "text overlay: the target size " + std::to_string(target.width) + "x" +
                                            std::to_string(target.height) + " must be positive");
  }
  std::unique_ptr<TextOverlay> o(new TextOverlay);
  o->target_ = target;
  o->gl_ = std::make_unique<Gl>();
  Gl& gl = *o->gl_;
  auto fill = detail::link_program("overlay fill", shaders::overlay_vert, shaders::overlay_fill_frag);
  if (!fill) return tl::unexpected(fill.error());
  gl.fill = *fill;
  auto text = detail::link_program("overlay text", shaders::overlay_vert, shaders::overlay_text_frag);
  if (!text) return tl::unexpected(text.error());
  gl.text = *text;
  glUseProgram(gl.text);
  glUniform1i(glGetUniformLocation(gl.text, "u_atlas"), 0);
  glGenVertexArrays(1, &gl.vao);
  glGenBuffers(1, &gl.vbo);
  glBindVertexArray(gl.vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl.vbo);
  constexpr GLsizei stride = 8 * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(2 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(4 * sizeof(float)));
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  if (glGetError() != GL_NO_ERROR) return fail(Errc::device, "GL error while creating the text overlay");
  return o;
}

TextOverlay::~TextOverlay() {
  fonts_.clear();
  if (!gl_) return;
  glDeleteProgram(gl_->fill);
  glDeleteProgram(gl_->text);
  glDeleteVertexArrays(1, &gl_->vao);
  glDeleteBuffers(1, &gl_->vbo);
}

Result<std::size_t> TextOverlay::add_font(const FontOptions& options) {
  const std::string name = options.file.string();
  if (!(options.cap_height_px >= kMinCapHeight && options.cap_height_px <= kMaxCapHeight)) {
    char value[32];
    std::snprintf(value, sizeof value, "%g", options.cap_height_px);
    return fail(Errc::invalid_argument, std::string("font ") + name + ": cap_height_px " + value +
                                            " is out of range; it must be from 4 to 256 pixels");
  }
  auto font = std::make_unique<Font>();
  auto bytes = read_file(options.file);
  if (!bytes) return tl::unexpected(Error{bytes.error().code, "font file " + bytes.error().message});
  font->bytes = std::move(*bytes);
  const auto* data = reinterpret_cast<const unsigned char*>(font->bytes.data());
  // stb_truetype reads the table directory without bounds checks: a file shorter than
  // a header is refused first.
  const int offset = font->bytes.size() < 12 ? -1 : stbtt_GetFontOffsetForIndex(data, 0);
  if (offset < 0 || !stbtt_InitFont(&font->info, data, offset)) {
    return fail(Errc::parse, "font file " + name + ": is not a TrueType or OpenType font");
  }
  const int h = stbtt_FindGlyphIndex(&font->info, 'H');
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  if (h == 0 || !stbtt_GetGlyphBox(&font->info, h, &x0, &y0, &x1, &y1) || y1 <= 0) {
    return fail(Errc::parse, "font file " + name + ": has no capital H to size the text by");
  }
  font->scale = static_cast<float>(options.cap_height_px / y1);
  int ascent = 0, descent = 0, gap = 0;
  stbtt_GetFontVMetrics(&font->info, &ascent, &descent, &gap);
  const double s = font->scale;
  font->metrics = {options.cap_height_px, ascent * s, -descent * s, (ascent - descent + gap) * s};
  const float em_px = font->scale / stbtt_ScaleForMappingEmToPixels(&font->info, 1.0f);

  std::vector<int> codepoints;
  for (int c : wanted_codepoints())
    if (stbtt_FindGlyphIndex(&font->info, c) != 0) codepoints.push_back(c);
  font->packed.resize(codepoints.size());
  // The pack API rather than BakeFontBitmap: it takes a list of codepoints (Latin-1 has a
  // hole at U+007F..U+009F, and only the glyphs the font has are wanted) and pads each
  // glyph so none bleeds into its neighbour. No oversampling: the text is drawn on whole
  // pixels at exactly the size baked, where 1x coverage is the sharpest; oversampling
  // pays off for sub-pixel positions or scaled text, which this overlay does not draw.
  stbtt_pack_range range{};
  range.font_size = STBTT_POINT_SIZE(em_px);
  range.array_of_unicode_codepoints = codepoints.data();
  range.num_chars = static_cast<int>(codepoints.size());
  range.chardata_for_range = font->packed.data();
  std::vector<unsigned char> pixels;
  ImageSize size{256, 256};
  for (;;) {
    pixels.assign(static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height), 0);
    stbtt_pack_context pack;
    if (!stbtt_PackBegin(&pack, pixels.data(), size.width, size.height, 0, 1, nullptr)) {
      return fail(Errc::io, "font " + name + ": out of memory for the glyph atlas");
    }
    stbtt_PackSetOversampling(&pack, 1, 1);
    const int ok = stbtt_PackFontRanges(&pack, data, 0, &range, 1);
    stbtt_PackEnd(&pack);
    if (ok) break;
    if (size.width == kMaxAtlas && size.height == kMaxAtlas) {
      char value[32];
      std::snprintf(value, sizeof value, "%g", options.cap_height_px);
      return fail(Errc::invalid_argument, std::string("font ") + name + ": its glyphs at cap_height_px " + value +
                                              " do not fit a 4096x4096 atlas; ask for a smaller size");
    }
    (size.width <= size.height ? size.width : size.height) *= 2;
  }
  for (std::size_t i = 0; i < codepoints.size(); ++i) {
    font->glyphs[static_cast<char32_t>(codepoints[i])] = {static_cast<int>(i),
                                                          stbtt_FindGlyphIndex(&font->info, codepoints[i])};
  }

  while (glGetError() != GL_NO_ERROR) {
  }
  font->atlas_size = size;
  font->atlas = detail::make_texture(GL_R8, size, GL_RED, GL_UNSIGNED_BYTE);
  GLint alignment = 4;
  glGetIntegerv(GL_UNPACK_ALIGNMENT, &alignment);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, size.width, size.height, GL_RED, GL_UNSIGNED_BYTE, pixels.data());
  glPixelStorei(GL_UNPACK_ALIGNMENT, alignment);
  if (glGetError() != GL_NO_ERROR) return fail(Errc::device, "font " + name + ": GL error uploading its atlas");
  fonts_.push_back(std::move(font));
  return fonts_.size() - 1;
}

const FontMetrics& TextOverlay::metrics(std::size_t font) const { return fonts_.at(font)->metrics; }

double TextOverlay::advance(std::size_t font, std::string_view utf8) const {
  const Font& f = *fonts_.at(font);
  double x = 0;
  const Font::Glyph* previous = nullptr;
  for (char32_t c : decode_utf8(utf8)) {
    const Font::Glyph* g = f.find(c);
    if (!g) continue;
    if (previous) x += static_cast<double>(f.scale) * stbtt_GetGlyphKernAdvance(&f.info, previous->index, g->index);
    x += f.packed[static_cast<std::size_t>(g->packed)].xadvance;
    previous = g;
  }
  return x;
}

std::vector<std::string> TextOverlay::wrap(std::size_t font, std::string_view utf8, double width) const {
  std::vector<std::string> lines;
  const auto fits = [&](std::string_view s) { return advance(font, s) <= width; };
  std::size_t start = 0;
  for (;;) {  // each paragraph, up to a "\n"
    const std::size_t end = std::min(utf8.find('\n', start), utf8.size());
    const std::string_view paragraph = utf8.substr(start, end - start);
    std::string line;
    std::size_t i = 0;
    while (i < paragraph.size()) {
      const std::size_t word_start = paragraph.find_first_not_of(' ', i);
      if (word_start == std::string_view::npos) break;  // trailing spaces
      const std::size_t word_end = std::min(paragraph.find(' ', word_start), paragraph.size());
      const std::string_view gap = paragraph.substr(i, word_start - i);
      std::string_view word = paragraph.substr(word_start, word_end - word_start);
      i = word_end;
      if (!line.empty()) {
        std::string joined = line;
        joined.append(gap).append(word);
        if (fits(joined)) {
          line = std::move(joined);
          continue;
        }
        lines.push_back(std::move(line));
        line.clear();
      }
      // The word starts a line; one wider than the width is broken between characters
      // (at least one character a line, so a narrow width still makes progress).
      while (!fits(word)) {
        std::size_t cut = char_length(word, 0);
        while (cut < word.size()) {
          const std::size_t next = cut + char_length(word, cut);
          if (!fits(word.substr(0, next))) break;
          cut = next;
        }
        if (cut >= word.size()) break;
        lines.emplace_back(word.substr(0, cut));
        word.remove_prefix(cut);
      }
      line = std::string(word);
    }
    lines.push_back(std::move(line));
    if (end >= utf8.size()) break;
    start = end + 1;
  }
  return lines;
}

void TextOverlay::quad(bool text, std::size_t font, float x0, float y0, float x1, float y1, float s0, float t0,
                       float s1, float t1, const Colour& colour) {
  if (batches_.empty() || batches_.back().text != text || batches_.back().font != font) {
    batches_.push_back({text, font, vertices_.size() / 8, 0});
  }
  const float a = std::clamp(colour.a, 0.0f, 1.0f);
  const float r = colour.r * a, g = colour.g * a, b = colour.b * a;  // premultiplied
  const float corners[6][4] = {{x0, y0, s0, t0}, {x1, y0, s1, t0}, {x1, y1, s1, t1},
                               {x0, y0, s0, t0}, {x1, y1, s1, t1}, {x0, y1, s0, t1}};
  for (const auto& c : corners) vertices_.insert(vertices_.end(), {c[0], c[1], c[2], c[3], r, g, b, a});
  batches_.back().count += 6;
}

void TextOverlay::fill(const PixelRect& rect, const Colour& colour) {
  if (rect.width <= 0 || rect.height <= 0 || colour.a <= 0) return;
  const auto x0 = static_cast<float>(rect.x), y0 = static_cast<float>(rect.y);
  quad(false, 0, x0, y0, x0 + static_cast<float>(rect.width), y0 + static_cast<float>(rect.height), 0, 0, 0, 0,
       colour);
}

void TextOverlay::text(std::size_t font, double x, double baseline_y, std::string_view utf8, const Colour& colour) {
  const Font& f = *fonts_.at(font);
  auto pen_x = static_cast<float>(x), pen_y = static_cast<float>(std::round(baseline_y));
  const Font::Glyph* previous = nullptr;
  for (char32_t c : decode_utf8(utf8)) {
    const Font::Glyph* g = f.find(c);
    if (!g) continue;
    if (previous) pen_x += f.scale * static_cast<float>(stbtt_GetGlyphKernAdvance(&f.info, previous->index, g->index));
    stbtt_aligned_quad q;
    stbtt_GetPackedQuad(f.packed.data(), f.atlas_size.width, f.atlas_size.height, g->packed, &pen_x, &pen_y, &q, 1);
    if (q.x1 > q.x0 && q.y1 > q.y0) quad(true, font, q.x0, q.y0, q.x1, q.y1, q.s0, q.t0, q.s1, q.t1, colour);
    previous = g;
  }
}

Status TextOverlay::draw(unsigned framebuffer) {
  const Gl& gl = *gl_;
  while (glGetError() != GL_NO_ERROR) {
  }  // what earlier code left is not the overlay's error
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  if (batches_.empty()) return {};
  glViewport(0, 0, target_.width, target_.height);
  for (GLenum off : {GL_DEPTH_TEST, GL_STENCIL_TEST, GL_SCISSOR_TEST, GL_CULL_FACE, GL_RASTERIZER_DISCARD})
    glDisable(off);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // premultiplied: right over a composite and an alpha key
  glBindVertexArray(gl.vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices_.size() * sizeof(float)), vertices_.data(),
               GL_STREAM_DRAW);
  glActiveTexture(GL_TEXTURE0);
  for (const Batch& b : batches_) {
    const GLuint program = b.text ? gl.text : gl.fill;
    glUseProgram(program);
    glUniform2f(glGetUniformLocation(program, "u_target"), static_cast<float>(target_.width),
                static_cast<float>(target_.height));
    if (b.text) glBindTexture(GL_TEXTURE_2D, fonts_[b.font]->atlas);
    glDrawArrays(GL_TRIANGLES, static_cast<GLint>(b.first), static_cast<GLsizei>(b.count));
  }
  glDisable(GL_BLEND);
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  vertices_.clear();
  batches_.clear();
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", e);
    return fail(Errc::device, std::string("GL error ") + code + " while drawing the overlay");
  }
  return {};
}

}  // namespace arkiosk::render
