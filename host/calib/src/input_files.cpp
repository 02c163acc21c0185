#include "arkiosk/calib/input_files.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arkiosk/core/file.hpp"

namespace arkiosk::calib {
namespace {

struct Row {
  std::size_t line = 0;  // in the file, for messages
  std::vector<double> values;
  double operator[](std::size_t i) const { return values[i]; }
};

// Each data line must hold exactly `columns` finite numbers laid out as `layout`.
Result<std::vector<Row>> parse_table(std::string_view text, std::string_view source,
                                     std::size_t columns, std::string_view layout) {
  std::vector<Row> rows;
  std::size_t line_no = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    Row row{line_no, {}};
    std::size_t pos = 0;
    const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == ','; };
    while (pos < line.size()) {
      while (pos < line.size() && is_space(line[pos])) ++pos;
      if (pos == line.size()) break;
      std::size_t stop = pos;
      while (stop < line.size() && !is_space(line[stop])) ++stop;
      const std::string_view token = line.substr(pos, stop - pos);
      double value = 0;
      const char* first = token.data();
      if (token.size() > 1 && token[0] == '+' && token[1] != '-') ++first;  // from_chars takes no '+'
      const auto [ptr, ec] = std::from_chars(first, token.data() + token.size(), value);
      if (ec != std::errc() || ptr != token.data() + token.size()) {
        return fail(Errc::parse, fmt::format("{}:{}: '{}' is not a number (expected {})", source,
                                             line_no, token, layout));
      }
      if (!std::isfinite(value)) {
        return fail(Errc::parse, fmt::format("{}:{}: '{}' is not a finite number", source, line_no, token));
      }
      row.values.push_back(value);
      pos = stop;
    }
    if (row.values.empty()) continue;
    if (row.values.size() != columns) {
      return fail(Errc::parse, fmt::format("{}:{}: expected {} numbers ({}), found {}", source,
                                           line_no, columns, layout, row.values.size()));
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) {
    return fail(Errc::parse, fmt::format("{}: holds no data lines (expected lines of {})", source, layout));
  }
  return rows;
}

Status check_scale(double metres_per_unit) {
  if (!(metres_per_unit > 0) || !std::isfinite(metres_per_unit)) {
    return fail(Errc::invalid_argument, "the unit scale must be positive");
  }
  return {};
}

template <class T, class Parse>
Result<T> load(const std::filesystem::path& path, Parse parse) {
  auto text = read_file(path);
  if (!text) return tl::unexpected(text.error());
  return parse(*text, path.string());
}

}  // namespace

Result<double> metres_per_unit(std::string_view units) {
  if (units == "m") return 1.0;
  if (units == "mm") return 1e-3;
  return fail(Errc::invalid_argument, fmt::format("units '{}' must be mm or m", units));
}

Result<std::vector<PointPixel>> parse_point_pixels(std::string_view text, std::string_view source,
                                                   double scale) {
  if (auto ok = check_scale(scale); !ok) return tl::unexpected(ok.error());
  auto rows = parse_table(text, source, 5, "x y z row col");
  if (!rows) return tl::unexpected(rows.error());
  std::vector<PointPixel> out;
  for (const Row& r : *rows) out.push_back({Vec3(r[0], r[1], r[2]) * scale, Vec2(r[4], r[3])});
  return out;
}

Result<std::vector<Vec3>> parse_points(std::string_view text, std::string_view source, double scale) {
  if (auto ok = check_scale(scale); !ok) return tl::unexpected(ok.error());
  auto rows = parse_table(text, source, 3, "x y z");
  if (!rows) return tl::unexpected(rows.error());
  std::vector<Vec3> out;
  for (const Row& r : *rows) out.emplace_back(Vec3(r[0], r[1], r[2]) * scale);
  return out;
}

Result<std::vector<Vec2>> parse_pixels(std::string_view text, std::string_view source) {
  auto rows = parse_table(text, source, 2, "row col");
  if (!rows) return tl::unexpected(rows.error());
  std::vector<Vec2> out;
  for (const Row& r : *rows) out.emplace_back(r[1], r[0]);
  return out;
}

Result<std::vector<Transform>> parse_poses(std::string_view text, std::string_view source, double scale) {
  if (auto ok = check_scale(scale); !ok) return tl::unexpected(ok.error());
  auto rows = parse_table(text, source, 7, "x y z qx qy qz qw");
  if (!rows) return tl::unexpected(rows.error());
  std::vector<Transform> out;
  for (std::size_t i = 0; i < rows->size(); ++i) {
    const Row& r = (*rows)[i];
    const double norm = std::sqrt(r[3] * r[3] + r[4] * r[4] + r[5] * r[5] + r[6] * r[6]);
    if (std::abs(norm - 1.0) > 0.01) {
      return fail(Errc::parse, fmt::format("{}:{}: the quaternion (qx qy qz qw) has length "
                                           "{:.4g}, not 1; is a column missing or out of order?",
                                           source, r.line, norm));
    }
    const Quat q = Quat(r[6], r[3], r[4], r[5]).normalized();
    out.push_back(make_transform(q, Vec3(r[0], r[1], r[2]) * scale));
  }
  return out;
}

Result<CameraIntrinsics> parse_intrinsics(std::string_view text, std::string_view source) {
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  if (doc.is_discarded()) return fail(Errc::parse, fmt::format("{}: not valid JSON", source));
  const nlohmann::json* k = &doc;
  if (doc.is_object() && doc.contains("data") && doc["data"].is_object()) k = &doc["data"];
  if (k->is_object() && k->contains("intrinsics")) k = &(*k)["intrinsics"];
  if (!k->is_object()) return fail(Errc::parse, fmt::format("{}: expected a JSON object of intrinsics", source));
  const auto number = [&](const char* key) -> Result<double> {
    const auto it = k->find(key);
    if (it == k->end() || !it->is_number()) {
      return fail(Errc::parse, fmt::format("{}: intrinsics need the number '{}'", source, key));
    }
    return it->get<double>();
  };
  CameraIntrinsics out;
  double* fields[] = {&out.intrinsics.fx, &out.intrinsics.fy, &out.intrinsics.cx, &out.intrinsics.cy};
  const char* names[] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    auto v = number(names[i]);
    if (!v) return tl::unexpected(v.error());
    *fields[i] = *v;
  }
  for (auto [key, field] : {std::pair{"width", &out.size.width}, std::pair{"height", &out.size.height}}) {
    const auto it = k->find(key);
    if (it == k->end() || !it->is_number_integer()) {
      return fail(Errc::parse, fmt::format("{}: intrinsics need the image's integer '{}'", source, key));
    }
    const auto v = it->get<std::int64_t>();
    if (v <= 0 || v > 65536) return fail(Errc::parse, fmt::format("{}: '{}' {} is out of range", source, key, v));
    *field = static_cast<int>(v);
  }
  if (const auto it = k->find("distortion"); it != k->end()) {
    if (!it->is_array() || it->size() != 5 ||
        !std::all_of(it->begin(), it->end(), [](const nlohmann::json& v) { return v.is_number(); })) {
      return fail(Errc::parse, fmt::format("{}: 'distortion' must be 5 numbers: k1 k2 p1 p2 k3", source));
    }
    auto& d = out.intrinsics.distortion;
    d = {(*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>(),
         (*it)[3].get<double>(), (*it)[4].get<double>()};
    if (!std::isfinite(d.k1 + d.k2 + d.p1 + d.p2 + d.k3)) {
      return fail(Errc::parse, fmt::format("{}: 'distortion' holds a non-finite value", source));
    }
  }
  if (auto ok = check_intrinsics(out.intrinsics, out.size, source); !ok) return tl::unexpected(ok.error());
  return out;
}

Result<std::vector<PointPixel>> load_point_pixels(const std::filesystem::path& path, double scale) {
  return load<std::vector<PointPixel>>(path, [scale](std::string_view t, const std::string& s) {
    return parse_point_pixels(t, s, scale);
  });
}
Result<std::vector<Vec3>> load_points(const std::filesystem::path& path, double scale) {
  return load<std::vector<Vec3>>(path, [scale](std::string_view t, const std::string& s) {
    return parse_points(t, s, scale);
  });
}
Result<std::vector<Vec2>> load_pixels(const std::filesystem::path& path) {
  return load<std::vector<Vec2>>(path, [](std::string_view t, const std::string& s) { return parse_pixels(t, s); });
}
Result<std::vector<Transform>> load_poses(const std::filesystem::path& path, double scale) {
  return load<std::vector<Transform>>(path, [scale](std::string_view t, const std::string& s) {
    return parse_poses(t, s, scale);
  });
}
Result<CameraIntrinsics> load_intrinsics(const std::filesystem::path& path) {
  return load<CameraIntrinsics>(path, [](std::string_view t, const std::string& s) { return parse_intrinsics(t, s); });
}

}  // namespace arkiosk::calib
