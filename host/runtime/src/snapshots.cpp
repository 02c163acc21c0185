#include "arkiosk/runtime/runtime.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace arkiosk::runtime {
namespace {

Result<double> seconds(std::string_view text, std::string_view spec) {
  const std::string s(text);
  char* end = nullptr;
  const double v = s.empty() ? NAN : std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || v < 0 || v > 86400)
    return fail(Errc::invalid_argument,
                fmt::format("snapshot '{}': '{}' is not a number of seconds from 0 to 86400", spec, text));
  return v;
}

}  // namespace

Result<SnapshotSpec> parse_snapshot(std::string_view spec) {
  const auto bad = [&](const std::string& why) {
    return fail(Errc::invalid_argument,
                fmt::format("snapshot '{}': {} (NAME=SECONDS, NAME=rest[+S], NAME=blocked[+S] or NAME=verdict[+S], then "
                            ",wireframe if wanted)",
                            spec, why));
  };
  const auto eq = spec.find('=');
  if (eq == std::string_view::npos) return bad("no '='");
  SnapshotSpec out;
  out.name = std::string(spec.substr(0, eq));
  if (out.name.empty()) return bad("no name before '='");
  for (char c : out.name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_'))
      return bad(fmt::format("the name may hold letters, digits, '.', '-' and '_', not '{}'", c));
  std::string_view rest = spec.substr(eq + 1);
  if (const auto comma = rest.find(','); comma != std::string_view::npos) {
    if (rest.substr(comma + 1) != "wireframe") return bad(fmt::format("'{}' is not 'wireframe'", rest.substr(comma + 1)));
    out.wireframe = true;
    rest = rest.substr(0, comma);
  }
  std::string_view trigger = rest, delay;
  if (const auto plus = rest.find('+'); plus != std::string_view::npos) {
    trigger = rest.substr(0, plus);
    delay = rest.substr(plus + 1);
  }
  if (trigger == "rest" || trigger == "blocked" || trigger == "verdict") {
    out.trigger = trigger == "rest"      ? SnapshotTrigger::rest
                  : trigger == "blocked" ? SnapshotTrigger::blocked
                                         : SnapshotTrigger::verdict;
    if (!delay.empty() || rest.size() > trigger.size()) {
      auto d = seconds(delay, spec);
      if (!d) return tl::unexpected(d.error());
      out.delay_s = *d;
    }
  } else {
    if (!delay.empty()) return bad("a time takes no '+'");
    auto d = seconds(trigger, spec);
    if (!d) return tl::unexpected(d.error());
    out.delay_s = *d;
  }
  return out;
}

Result<SnapshotSchedule> SnapshotSchedule::create(std::vector<SnapshotSpec> specs) {
  for (std::size_t i = 0; i < specs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (specs[i].name == specs[j].name)
        return fail(Errc::invalid_argument, fmt::format("snapshot '{}' is asked for twice", specs[i].name));
  return SnapshotSchedule(std::move(specs));
}

std::optional<TimeNs> SnapshotSchedule::when(const SnapshotSpec& s) const {
  const std::optional<TimeNs>* base = &first_frame_;
  switch (s.trigger) {
    case SnapshotTrigger::time: break;
    case SnapshotTrigger::rest: base = &rest_; break;
    case SnapshotTrigger::blocked: base = &blocked_; break;
    case SnapshotTrigger::verdict: base = &verdict_; break;
  }
  if (!*base) return std::nullopt;
  return **base + s_to_ns(s.delay_s);
}

std::vector<SnapshotSpec> SnapshotSchedule::due(TimeNs now_ns) {
  std::vector<SnapshotSpec> out;
  for (const SnapshotSpec& s : specs_) {
    if (std::find(taken_.begin(), taken_.end(), s.name) != taken_.end()) continue;
    if (auto t = when(s); t && now_ns >= *t) {
      out.push_back(s);
      taken_.push_back(s.name);
    }
  }
  return out;
}

bool SnapshotSchedule::wireframe_due(TimeNs now_ns) const {
  for (const SnapshotSpec& s : specs_) {
    if (!s.wireframe || std::find(taken_.begin(), taken_.end(), s.name) != taken_.end()) continue;
    if (auto t = when(s); t && now_ns >= *t) return true;
  }
  return false;
}

}  // namespace arkiosk::runtime
