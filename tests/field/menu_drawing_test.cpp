// The field menu drawn over the video (issue 8): a real Menu is driven by button events
// and flow events through every screen, and each view is drawn at 1920x1080 over the
// table scene's composite (its real world as the camera sees it, the virtual chairs and
// the objects to drop). Each screenshot is written as a PNG to the artifacts folder and
// then judged from the file alone, with truth independent of the layout:
//   - tesseract (OCR) must read the title and every item and body line;
//   - in the words tesseract found, the ink of the first capital must be >= 32 px high
//     (docs/menu.md: 20 arcmin at 2 m on a 32-inch 1080p panel is 31.5 px), and the
//     luminance contrast between ink and the background around the word, by the WCAG
//     formula, at least 7:1.
// Then 720p against 1080p, and the text overlay's own behaviour: fonts that do not load,
// sizes, missing glyphs, wrapping.
#include "arkiosk/field/field.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/render/text_overlay.hpp"
#include "arkiosk/render/world_view.hpp"

namespace arkiosk::field {
namespace {

namespace fs = std::filesystem;
using gpio::Action;
using gpio::Button;

constexpr TimeNs kMs = 1'000'000;
constexpr TimeNs kS = 1000 * kMs;
constexpr ImageSize k1080p{1920, 1080};

fs::path artifacts_dir() {
  const char* env = std::getenv("ARKIOSK_ARTIFACTS");
  return env && *env ? fs::path(env) : fs::path(ARKIOSK_MENU_ARTIFACTS);
}

// ---------------------------------------------------------------------------------
// The background: the table scene at 1080p, composited as the box would show it.

// One GL context for the whole process, current on the test's thread.
void ensure_context() {
  static std::unique_ptr<render::HeadlessGl> gl = [] {
    auto g = render::HeadlessGl::create();
    if (!g) {
      ADD_FAILURE() << g.error().message;
      return std::unique_ptr<render::HeadlessGl>();
    }
    return std::move(*g);
  }();
}

struct Stage {
  render::Scene scene;
  render::RgbImage video;
  std::unique_ptr<render::Compositor> compositor;
  render::Frame frame;
  std::unique_ptr<MenuDrawing> drawing;
};

// The scene's camera scaled to `size` (its pixel centres stay on the same rays).
render::Scene scaled(render::Scene scene, ImageSize size) {
  const double s = static_cast<double>(size.height) / scene.size.height;
  Intrinsics& k = scene.intrinsics;
  k.fx *= s;
  k.fy *= s;
  k.cx = (k.cx + 0.5) * s - 0.5;
  k.cy = (k.cy + 0.5) * s - 0.5;
  scene.size = size;
  return scene;
}

Stage& stage() {
  ensure_context();
  static const std::unique_ptr<Stage> s = [] {
    auto st = std::make_unique<Stage>();
    auto scene = render::load_named_scene("table", ARKIOSK_SCENES_DIR);
    if (!scene) ADD_FAILURE() << scene.error().message;
    st->scene = scaled(*scene, k1080p);
    {
      // The "camera frame": the scene's real world rendered from its camera, as the
      // emulated camera delivers it.
      auto world = render::WorldRenderer::create(st->scene);
      if (!world) ADD_FAILURE() << world.error().message;
      auto view = (*world)->render(st->scene.T_world_camera);
      if (!view) ADD_FAILURE() << view.error().message;
      st->video = std::move(view->colour);
    }
    auto c = render::Compositor::create(st->scene.intrinsics, st->scene.size, st->scene.clip);
    if (!c) ADD_FAILURE() << c.error().message;
    st->compositor = std::move(*c);
    const Transform T_camera_world = st->scene.T_world_camera.inverse();
    for (const auto& o : st->scene.real)
      st->frame.real.push_back({st->compositor->add_mesh(o.mesh), T_camera_world * o.T_world_object, o.colour});
    for (const auto& o : st->scene.virtual_objects) {
      st->frame.virtual_objects.push_back(
          {st->compositor->add_mesh(o.mesh), T_camera_world * o.T_world_object, o.colour, false, o.material});
    }
    st->frame.occlusion = render::Occlusion::model;
    st->frame.video = render::view_of(st->video);
    auto d = MenuDrawing::create(k1080p);
    if (!d) ADD_FAILURE() << d.error().message;
    st->drawing = std::move(*d);
    return st;
  }();
  return *s;
}

// Draws `view` over the composite and writes it as a PNG.
fs::path screenshot(const MenuView& view, const std::string& name) {
  Stage& s = stage();
  // The registration's verdict shows the registered wireframe, which the app draws
  // through the compositor; the menu adds only its panel.
  s.frame.wireframe_real = view.overlay == Overlay::wireframe;
  EXPECT_TRUE(s.compositor->render(s.frame));
  const auto drawn = s.drawing->draw(view, s.compositor->framebuffer());
  EXPECT_TRUE(drawn) << (drawn ? "" : drawn.error().message);
  std::vector<std::uint8_t> rgba = s.compositor->read_rgba();
  cv::Mat image(k1080p.height, k1080p.width, CV_8UC4, rgba.data()), bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGBA2BGR);
  fs::create_directories(artifacts_dir());
  const fs::path path = artifacts_dir() / (name + ".png");
  EXPECT_TRUE(cv::imwrite(path.string(), bgr)) << path;
  return path;
}

// ---------------------------------------------------------------------------------
// OCR: tesseract's words with their boxes (TSV output).

struct Word {
  std::string text;
  int left = 0, top = 0, width = 0, height = 0;
};

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// tesseract's words in the grey image `grey` (a PNG), in page segmentation mode `psm`.
// Fails the test (never skips) when tesseract is missing: it is in the setup list.
std::vector<Word> ocr(const fs::path& grey, int psm) {
  const fs::path log = fs::path(grey).replace_extension(".log");
  const std::string command = "OMP_THREAD_LIMIT=1 tesseract " + quoted(grey.string()) + " stdout -l eng --psm " +
                              std::to_string(psm) + " tsv 2>" + quoted(log.string());
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string out;
  if (pipe) {
    std::array<char, 4096> buffer{};
    std::size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), n);
  }
  const int status = pipe ? ::pclose(pipe) : -1;
  if (status != 0) {
    std::ifstream err(log);
    std::stringstream why;
    why << err.rdbuf();
    ADD_FAILURE() << "tesseract failed (exit status " << status << ") on " << grey << ": " << why.str()
                  << "\nIt must be on PATH with English data: install the Debian packages 'tesseract-ocr' "
                     "and 'tesseract-ocr-eng' (scripts/setup installs them).";
    return {};
  }
  std::vector<Word> words;
  std::istringstream lines(out);
  std::string line;
  std::getline(lines, line);  // the header
  while (std::getline(lines, line)) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, '\t');) f.push_back(x);
    if (f.size() < 12 || f[0] != "5") continue;  // level 5: a word
    if (f[11].find_first_not_of(' ') == std::string::npos) continue;
    words.push_back({f[11], std::stoi(f[6]), std::stoi(f[7]), std::stoi(f[8]), std::stoi(f[9])});
  }
  return words;
}

// Lower case, runs of whitespace as one space, trimmed.
std::string normalised(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

// The fewest edits (insertions, deletions, substitutions) that turn `pattern` into some
// substring of `text` starting at `from` or later (Sellers' approximate matching), and
// where the first such substring ends (one past it).
struct Match {
  std::size_t errors = 0, end = 0;
};
Match find_approx(const std::string& pattern, const std::string& text, std::size_t from = 0) {
  std::vector<std::size_t> column(pattern.size() + 1);
  for (std::size_t i = 0; i <= pattern.size(); ++i) column[i] = i;
  Match best{column.back(), from};
  for (std::size_t j = from; j < text.size(); ++j) {
    std::size_t diagonal = column[0];  // a match may start anywhere: row 0 stays 0
    for (std::size_t i = 1; i <= pattern.size(); ++i) {
      const std::size_t up = column[i];
      column[i] = std::min({column[i] + 1, column[i - 1] + 1, diagonal + (pattern[i - 1] == text[j] ? 0 : 1)});
      diagonal = up;
    }
    if (column.back() < best.errors) best = {column.back(), j + 1};
  }
  return best;
}

// One error allowed per 10 characters (none in lines under 10): tesseract may misread
// a glyph, as a person might, but not a word.
std::size_t allowed_errors(const std::string& s) { return s.size() / 10; }

// ---------------------------------------------------------------------------------
// Measured from the pixels: luminance, ink, cap height, contrast.

double linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
// WCAG 2's relative luminance of an sRGB pixel (OpenCV's BGR order).
double luminance(const cv::Vec3b& bgr) {
  return 0.2126 * linear(bgr[2] / 255.0) + 0.7152 * linear(bgr[1] / 255.0) + 0.0722 * linear(bgr[0] / 255.0);
}
double contrast_ratio(double a, double b) { return (std::max(a, b) + 0.05) / (std::min(a, b) + 0.05); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::round(p * static_cast<double>(v.size() - 1)))];
}

struct Measure {
  double cap_px = 0;    // ink rows of the word's first capital
  double contrast = 0;  // ink against the background around the word
};

// In the box tesseract gave (grown by 2 px, as its boxes are tight): the background is
// the median of a ring 4 to 8 px outside; ink is every pixel past half way from it to
// the most distant 5 % (light text on dark or dark on light, whichever the word is).
Measure measure_word(const cv::Mat& image, const Word& w) {
  const cv::Rect frame(0, 0, image.cols, image.rows);
  const cv::Rect box = cv::Rect(w.left - 2, w.top - 2, w.width + 4, w.height + 4) & frame;
  const cv::Rect outer = cv::Rect(w.left - 8, w.top - 8, w.width + 16, w.height + 16) & frame;
  const cv::Rect inner_ring = cv::Rect(w.left - 4, w.top - 4, w.width + 8, w.height + 8) & frame;
  std::vector<double> ring, inside;
  for (int y = outer.y; y < outer.y + outer.height; ++y)
    for (int x = outer.x; x < outer.x + outer.width; ++x) {
      const double l = luminance(image.at<cv::Vec3b>(y, x));
      if (box.contains({x, y})) inside.push_back(l);
      else if (!inner_ring.contains({x, y})) ring.push_back(l);
    }
  const double background = percentile(ring, 0.5);
  const double bright = percentile(inside, 0.95), dark = percentile(inside, 0.05);
  const bool light_text = bright - background > background - dark;
  const double far = light_text ? bright : dark;
  const double threshold = (background + far) / 2;
  const auto ink = [&](int x, int y) {
    const double l = luminance(image.at<cv::Vec3b>(y, x));
    return light_text ? l > threshold : l < threshold;
  };
  std::vector<double> ink_values;
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x)
      if (ink(x, y)) ink_values.push_back(luminance(image.at<cv::Vec3b>(y, x)));
  const double text = percentile(ink_values, light_text ? 0.75 : 0.25);
  // The first glyph: from the first column with ink to the next column without.
  int first = -1, last = -1;
  for (int x = box.x; x < box.x + box.width; ++x) {
    bool any = false;
    for (int y = box.y; y < box.y + box.height && !any; ++y) any = ink(x, y);
    if (any && first < 0) first = x;
    if (!any && first >= 0) break;
    if (any) last = x;
  }
  int top = -1, bottom = -1;
  for (int y = box.y; first >= 0 && y < box.y + box.height; ++y)
    for (int x = first; x <= last; ++x)
      if (ink(x, y)) {
        if (top < 0) top = y;
        bottom = y;
        break;
      }
  return {top < 0 ? 0.0 : bottom - top + 1.0, contrast_ratio(text, background)};
}

// What tesseract read: its words, and their text as one normalised string, which starts
// and ends with a space so that a line matched as " line " matches whole words ("No"
// is not found in "cannot").
struct Reading {
  std::vector<Word> words;
  std::string text = " ";
  std::vector<std::size_t> word_start;  // where each word starts in `text`
};

std::string as_words(const std::string& line) { return " " + normalised(line) + " "; }

// A screenshot read twice, from its luminance (BT.601 grey: the contrast a reader sees,
// which spares tesseract its own colour conversion; that lost dark text on an amber bar
// in an earlier design). Two page segmentation modes, because neither reads every
// screen alone: 3 (automatic)
// finds the band's two columns and keeps a wrapped line together; 11 (sparse text)
// reads short words on a bar ("No") that 3 takes for a picture. A line counts as read
// when either reading has it.
std::vector<Reading> read_screenshot(const cv::Mat& image, const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("arkiosk-menu-ocr-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path grey = dir / (name + ".png");
  cv::Mat luma;
  cv::cvtColor(image, luma, cv::COLOR_BGR2GRAY);
  EXPECT_TRUE(cv::imwrite(grey.string(), luma)) << grey;
  std::vector<Reading> readings;
  for (int psm : {3, 11}) {
    Reading r;
    r.words = ocr(grey, psm);
    for (const Word& w : r.words) {
      r.word_start.push_back(r.text.size());
      r.text += normalised(w.text) + " ";
    }
    readings.push_back(std::move(r));
  }
  fs::remove_all(dir);
  return readings;
}

// The fewest errors with which a reading has `line`.
std::size_t errors_reading(const std::vector<Reading>& readings, const std::string& line) {
  std::size_t best = line.size() + 2;
  for (const Reading& r : readings) best = std::min(best, find_approx(as_words(line), r.text).errors);
  return best;
}

// The words a reading has as `line`, and of those the first that starts with a capital
// whose height is the cap height (not J or Q, which reach below the baseline); null if
// no reading has one.
const Word* capital_word_of(const std::vector<Reading>& readings, const std::string& line) {
  const std::string n = as_words(line);
  for (const Reading& r : readings) {
    const Match m = find_approx(n, r.text);
    if (m.errors > allowed_errors(normalised(line))) continue;
    const std::size_t start = m.end >= n.size() + m.errors ? m.end - n.size() - m.errors : 0;
    for (std::size_t i = 0; i < r.words.size(); ++i) {
      if (r.word_start[i] < start || r.word_start[i] >= m.end) continue;
      const char c = r.words[i].text[0];
      if (std::isupper(static_cast<unsigned char>(c)) && c != 'J' && c != 'Q') return &r.words[i];
    }
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------
// The menu, driven like the box.

struct Kiosk {
  Kiosk() : menu(*Menu::create({})) {}
  void press(Button b) {
    t += 400 * kMs;
    menu.on_button({b, Action::press, t});
    t += 80 * kMs;
    menu.on_button({b, Action::release, t});
    menu.take_commands();
  }
  void choose(TopItem top_item) {  // from the top menu, by its place in the menu model
    const int item = place_of(top_item);
    for (int i = 0; i < 20 && menu.view().selected != item; ++i) press(Button::down);
    press(Button::ok);
  }
  void wait(TimeNs dt) {
    t += dt;
    menu.on_tick(t);
  }
  Menu menu;
  TimeNs t = 5000 * kS;
};

struct Shot {
  std::string name;
  MenuView view;
};

// Every screen but `closed`, through the flows as a technician goes through them.
std::vector<Shot> walk() {
  std::vector<Shot> shots;
  Kiosk k;
  const auto shoot = [&](const std::string& name) { shots.push_back({name, k.menu.view()}); };
  k.press(Button::ok);
  shoot("top");
  // Camera: three views, then the solve and a good verdict, accepted.
  k.choose(TopItem::camera);
  k.menu.on_target_seen(true, "Tilt the board left");
  for (int i = 1; i <= 3; ++i) {
    k.press(Button::ok);
    k.menu.on_view_captured(i);
  }
  shoot("camera_capture");
  k.press(Button::down);
  k.press(Button::ok);
  shoot("camera_solving");
  k.menu.on_camera_solved(0.41, Verdict::good);
  k.wait(500 * kMs);
  shoot("verdict_camera_good");
  k.press(Button::ok);
  // Pointer: the countdown, the collection, the solve and a poor verdict, rejected.
  k.choose(TopItem::pointer);
  k.wait(1 * kS);
  shoot("pointer_countdown");
  k.wait(2 * kS);
  k.menu.on_pointer_sample(18, 40);
  shoot("pointer_collecting");
  k.menu.on_pointer_sample(40, 40);
  shoot("pointer_solving");
  k.menu.on_pointer_solved(0.0031, Verdict::poor, "The tip moved: keep it in the divot");
  k.wait(500 * kMs);
  shoot("verdict_pointer_poor");
  k.press(Button::back);
  // Registration: the table top's four corners, then a good verdict over the wireframe.
  k.choose(TopItem::registration);
  shoot("registration_loading");
  k.menu.on_registration_started({"table top, front left corner", "table top, front right corner",
                                  "table top, back right corner", "table top, back left corner"});
  k.press(Button::ok);
  k.menu.on_landmark_touched(0);
  shoot("registration_touch");
  for (int i = 1; i < 4; ++i) {
    k.press(Button::ok);
    k.menu.on_landmark_touched(i);
  }
  shoot("registration_solving");
  k.menu.on_registration_solved(0.0012, Verdict::good);
  k.wait(500 * kMs);
  shoot("verdict_registration_good");
  k.press(Button::ok);
  // A flow the app could not go on with.
  k.choose(TopItem::camera);
  k.menu.on_flow_failed(Flow::camera, "No camera frames for 2 s: check the camera cable");
  shoot("flow_error");
  k.press(Button::ok);
  // The settings and the status.
  k.choose(TopItem::occlusion);
  shoot("occlusion");
  k.press(Button::back);
  k.choose(TopItem::output);
  shoot("output");
  k.press(Button::back);
  MenuStatus status;
  status.tracker_hz = 1000;
  status.tracker_drops = 3;
  status.camera_fps = 30;
  status.render_fps = 59.9;
  status.loop_jitter_p99_us = 42;
  status.loop_jitter_max_us = 180;
  status.camera_age_s = 3600 * 5;
  status.pointer_age_s = 600;
  k.menu.on_status(status);
  k.choose(TopItem::status);
  shoot("status");
  k.press(Button::back);
  k.choose(TopItem::data);
  shoot("calibration_data");
  k.press(Button::down);
  k.press(Button::down);
  k.press(Button::ok);
  shoot("confirm_reset");
  return shots;
}

TEST(MenuDrawing, WalkReachesEveryScreenButClosed) {
  std::set<Screen> seen;
  for (const Shot& s : walk()) seen.insert(s.view.screen);
  for (int i = 0; i <= static_cast<int>(Screen::confirm_reset); ++i) {
    const auto screen = static_cast<Screen>(i);
    if (screen == Screen::closed) continue;
    EXPECT_TRUE(seen.count(screen)) << to_string(screen) << " is not reached";
  }
}

TEST(MenuDrawing, EveryScreenIsLegibleOverTheVideo) {
  const std::vector<Shot> shots = walk();
  std::cout << "menu screenshots: " << artifacts_dir().string() << "\n";
  std::ofstream table(artifacts_dir().string() + "/legibility.tsv");
  table << "screen\tline\tcap_px\tcontrast\n";
  ASSERT_EQ(shots.size(), 18u);
  for (const Shot& shot : shots) {
    SCOPED_TRACE(shot.name);
    const fs::path png = screenshot(shot.view, shot.name);
    std::cout << "  " << png.string() << "\n";
    const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);  // judged from the file alone
    ASSERT_FALSE(image.empty()) << png;
    ASSERT_EQ(image.cols, 1920);
    ASSERT_EQ(image.rows, 1080);
    const std::vector<Reading> readings = read_screenshot(image, shot.name);
    ASSERT_FALSE(readings[0].words.empty() && readings[1].words.empty()) << "tesseract read no words in " << png;

    // (a) OCR: the title and every item and body line.
    std::vector<std::string> wanted{shot.view.title};
    wanted.insert(wanted.end(), shot.view.items.begin(), shot.view.items.end());
    wanted.insert(wanted.end(), shot.view.body.begin(), shot.view.body.end());
    for (const std::string& line : wanted) {
      const std::size_t errors = errors_reading(readings, line);
      EXPECT_LE(errors, allowed_errors(normalised(line)))
          << "'" << line << "' is not in what tesseract read:\n  psm 3: " << readings[0].text
          << "\n  psm 11: " << readings[1].text;
      std::cout << "    ocr " << (errors == 0 ? "exact" : std::to_string(errors) + " error(s)") << ": " << line << "\n";
    }

    // (b) Cap height and contrast of the title, the first item or body line, and the
    // selected item, measured in the words OCR found.
    // The first item is on the selection bar when it is the one selected.
    struct Probe {
      std::string what, line;
    };
    std::vector<Probe> probes{{"title", shot.view.title}};
    if (shot.view.items.empty()) probes.push_back({"body", shot.view.body.at(0)});
    else probes.push_back({shot.view.selected == 0 ? "selected item" : "item", shot.view.items.at(0)});
    if (shot.view.selected > 0) probes.push_back({"selected item", shot.view.items.at(shot.view.selected)});
    for (const Probe& p : probes) {
      const Word* word = capital_word_of(readings, p.line);
      ASSERT_NE(word, nullptr) << "no word of '" << p.line << "' found by OCR to measure";
      const Measure m = measure_word(image, *word);
      std::cout << "    " << p.what << " '" << word->text << "': cap " << m.cap_px
                << " px, contrast " << std::round(m.contrast * 10) / 10 << ":1\n";
      table << shot.name << "\t" << p.what << ": " << p.line << "\t" << m.cap_px << "\t" << m.contrast << "\n";
      EXPECT_GE(m.cap_px, 32) << p.what << " '" << p.line << "'";
      EXPECT_GE(m.contrast, 7.0) << p.what << " '" << p.line << "'";
    }
  }
}

// 720p looks like 1080p, two thirds the size: the panel drawn over black, measured.
TEST(MenuDrawing, ScalesWithTheFrameHeight) {
  ensure_context();
  Kiosk k;
  k.press(Button::ok);
  const MenuView view = k.menu.view();
  std::vector<cv::Rect> panels;
  for (ImageSize size : {ImageSize{1920, 1080}, ImageSize{1280, 720}}) {
    Intrinsics intrinsics;
    intrinsics.fx = intrinsics.fy = size.height;
    intrinsics.cx = size.width / 2.0;
    intrinsics.cy = size.height / 2.0;
    auto c = render::Compositor::create(intrinsics, size, {0.1, 10});
    ASSERT_TRUE(c);
    auto d = MenuDrawing::create(size);
    ASSERT_TRUE(d) << d.error().message;
    ASSERT_TRUE((*c)->render({}));  // black
    ASSERT_TRUE((*d)->draw(view, (*c)->framebuffer()));
    std::vector<std::uint8_t> rgba = (*c)->read_rgba();
    cv::Mat image(size.height, size.width, CV_8UC4, rgba.data()), grey, lit;
    cv::cvtColor(image, grey, cv::COLOR_RGBA2GRAY);
    cv::findNonZero(grey, lit);
    panels.push_back(cv::boundingRect(lit));
  }
  const cv::Rect big = panels[0], small = panels[1];
  EXPECT_NEAR(small.x * 1.5, big.x, 2);
  EXPECT_NEAR(small.y * 1.5, big.y, 2);
  EXPECT_NEAR(small.width * 1.5, big.width, 0.02 * big.width) << big << " " << small;
  EXPECT_NEAR(small.height * 1.5, big.height, 0.02 * big.height) << big << " " << small;
  EXPECT_GT(big.height, 500);  // the top menu's nine items
}

TEST(MenuDrawing, ABandWithTooMuchTextStaysBelowTheCentre) {
  // A landmark screen (a band along the bottom) with far more body and hint than fit:
  // the band must still leave the upper half of the picture, where the objects are.
  ensure_context();
  const ImageSize size{1280, 720};
  Intrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = size.height;
  intrinsics.cx = size.width / 2.0;
  intrinsics.cy = size.height / 2.0;
  auto c = render::Compositor::create(intrinsics, size, {0.1, 10});
  ASSERT_TRUE(c);
  auto d = MenuDrawing::create(size);
  ASSERT_TRUE(d) << d.error().message;
  MenuView view;
  view.screen = Screen::registration_touch;
  view.title = "Register object";
  view.overlay = Overlay::landmark;
  for (int i = 0; i < 20; ++i) view.body.push_back("Touch the café's table corner, then hold it still " + std::to_string(i));
  for (int i = 0; i < 40; ++i) view.hint += "a long notice from the app, é ";
  view.legend = "OK: record  Back: cancel";
  ASSERT_TRUE((*c)->render({}));  // black
  ASSERT_TRUE((*d)->draw(view, (*c)->framebuffer()));
  std::vector<std::uint8_t> rgba = (*c)->read_rgba();
  cv::Mat image(size.height, size.width, CV_8UC4, rgba.data()), grey, lit;
  cv::cvtColor(image, grey, cv::COLOR_RGBA2GRAY);
  cv::findNonZero(grey, lit);
  const cv::Rect band = cv::boundingRect(lit);
  EXPECT_GE(band.y, size.height / 2) << "the band reaches above the centre: " << band;
  EXPECT_GT(band.height, 100) << "and it is there";
}

// ---------------------------------------------------------------------------------
// The text overlay itself.

struct OverlayFixture {
  OverlayFixture() {
    ensure_context();
    auto o = render::TextOverlay::create({640, 160});
    EXPECT_TRUE(o);
    overlay = std::move(*o);
  }
  std::unique_ptr<render::TextOverlay> overlay;
};

TEST(TextOverlay, FontsThatDoNotLoadAreNamed) {
  OverlayFixture o;
  const fs::path dir = fs::path(testing::TempDir()) / ("arkiosk-text-overlay-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path missing = dir / "no-such-font.ttf";
  auto a = o.overlay->add_font({missing, 24});
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, Errc::not_found);
  EXPECT_NE(a.error().message.find(missing.string()), std::string::npos) << a.error().message;

  const fs::path text = dir / "not-a-font.ttf";
  std::ofstream(text) << "This is a text file, not a TrueType font.\n";
  auto b = o.overlay->add_font({text, 24});
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().code, Errc::parse);
  EXPECT_NE(b.error().message.find(text.string()), std::string::npos) << b.error().message;

  const fs::path tiny = dir / "tiny.ttf";
  std::ofstream(tiny) << "true";  // a TrueType tag and nothing after it
  auto c = o.overlay->add_font({tiny, 24});
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find(tiny.string()), std::string::npos) << c.error().message;

  auto d = o.overlay->add_font({dir, 24});
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find(dir.string()), std::string::npos) << d.error().message;

  for (double bad : {0.0, 3.0, 300.0, std::nan("")}) {
    auto e = o.overlay->add_font({render::default_font(), bad});
    ASSERT_FALSE(e) << bad;
    EXPECT_EQ(e.error().code, Errc::invalid_argument);
    EXPECT_NE(e.error().message.find("cap_height_px"), std::string::npos) << e.error().message;
  }
  EXPECT_TRUE(o.overlay->add_font({render::default_font(), 24}));
  fs::remove_all(dir);
}

TEST(TextOverlay, SizesByCapHeightAndDrawsMissingGlyphsAsQuestionMarks) {
  OverlayFixture o;
  auto font = o.overlay->add_font({render::default_font(), 40});
  ASSERT_TRUE(font);
  EXPECT_DOUBLE_EQ(o.overlay->metrics(*font).cap_height, 40);
  EXPECT_GT(o.overlay->metrics(*font).line_height, 40);
  // A CJK character (not baked), a bad UTF-8 byte: each one '?' wide.
  const double q = o.overlay->advance(*font, "?");
  EXPECT_GT(q, 0);
  EXPECT_DOUBLE_EQ(o.overlay->advance(*font, "\xe4\xb8\xad"), q);
  EXPECT_DOUBLE_EQ(o.overlay->advance(*font, "\xff"), q);
  // Latin-1 is baked: an e-acute is its own width, not '?'s.
  EXPECT_NE(o.overlay->advance(*font, "\xc3\xa9"), q);

  // Drawn: the CJK character's pixels equal a '?' drawn at the same place.
  Intrinsics k;
  k.fx = k.fy = 500;
  k.cx = 320;
  k.cy = 80;
  auto gl_frame = render::Compositor::create(k, {640, 160}, {0.1, 10});
  ASSERT_TRUE(gl_frame);
  render::Compositor& c = **gl_frame;
  const auto draw = [&](const char* text) {
    EXPECT_TRUE(c.render({}));  // black
    o.overlay->text(*font, 20, 100, text, {1, 1, 1, 1});
    EXPECT_TRUE(o.overlay->draw(c.framebuffer()));
    return c.read_rgba();
  };
  const auto cjk = draw("A\xe4\xb8\xad"), question = draw("A?"), other = draw("AB");
  EXPECT_EQ(cjk, question);
  EXPECT_NE(question, other);
  // The ink of an H is the cap height asked, and its rows are white at full coverage.
  const auto h = draw("H");
  int top = 160, bottom = -1;
  for (int y = 0; y < 160; ++y)
    for (int x = 0; x < 640; ++x) {
      if (h[(static_cast<std::size_t>(y) * 640 + x) * 4] <= 127) continue;
      top = std::min(top, y);
      bottom = std::max(bottom, y);
    }
  EXPECT_EQ(bottom, 99);  // the row above the baseline
  EXPECT_EQ(bottom - top + 1, 40);
}

TEST(TextOverlay, WrapsToTheWidth) {
  OverlayFixture o;
  auto font = o.overlay->add_font({render::default_font(), 24});
  ASSERT_TRUE(font);
  const std::string text = "Hold the tip on the landmark, then press OK; a word like "
                           "Supercalifragilisticexpialidocious is broken\nhere.";
  for (double width : {120.0, 300.0, 600.0}) {
    const auto lines = o.overlay->wrap(*font, text, width);
    std::string joined;
    for (const auto& line : lines) {
      EXPECT_LE(o.overlay->advance(*font, line), width) << "'" << line << "' at " << width;
      EXPECT_FALSE(line.empty());
      joined += line;
    }
    std::string letters;  // nothing lost but the spaces at breaks and the forced break
    for (char ch : text)
      if (ch != ' ' && ch != '\n') letters += ch;
    joined.erase(std::remove(joined.begin(), joined.end(), ' '), joined.end());
    EXPECT_EQ(joined, letters);
    EXPECT_EQ(lines.back(), "here.");
  }
  EXPECT_EQ(o.overlay->wrap(*font, "", 100), std::vector<std::string>{""});
}

}  // namespace
}  // namespace arkiosk::field
