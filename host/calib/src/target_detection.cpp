// Calibration targets in images: OpenCV finds them, with sub-pixel corners.
#include <map>

#include <fmt/format.h>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "arkiosk/calib/camera_calibration.hpp"

namespace arkiosk::calib {
namespace {

Result<cv::Ptr<cv::aruco::Dictionary>> dictionary_named(const std::string& name) {
  static const std::map<std::string, cv::aruco::PREDEFINED_DICTIONARY_NAME> known = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},     {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},   {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},     {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},   {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},     {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},   {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};
  const auto it = known.find(name);
  if (it == known.end()) {
    return fail(Errc::invalid_argument,
                fmt::format("unknown ArUco dictionary '{}'; use one of OpenCV's predefined names, "
                            "like DICT_4X4_50 or DICT_6X6_250",
                            name));
  }
  return cv::aruco::getPredefinedDictionary(it->second);
}

Status check_spec(const TargetSpec& spec) {
  if (spec.columns < 2 || spec.rows < 2 || spec.columns > 200 || spec.rows > 200) {
    return fail(Errc::invalid_argument,
                fmt::format("board size {}x{} must be between 2 and 200 each way", spec.columns, spec.rows));
  }
  if (!(spec.square_m > 0) || !std::isfinite(spec.square_m)) {
    return fail(Errc::invalid_argument, "the square size must be a positive length in metres");
  }
  if (spec.kind == TargetSpec::Kind::charuco &&
      (!(spec.marker_m > 0) || !(spec.marker_m < spec.square_m))) {
    return fail(Errc::invalid_argument,
                "a ChArUco marker must be a positive length smaller than the square");
  }
  return {};
}

// live: a camera frame, where most frames may hold no board; OpenCV's fast check then
// gives up in milliseconds instead of searching for hundreds.
void find_chessboard(const cv::Mat& gray, const TargetSpec& spec, bool live, Detection& d) {
  const cv::Size pattern(spec.columns, spec.rows);
  std::vector<cv::Point2f> corners;
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | (live ? cv::CALIB_CB_FAST_CHECK : 0);
  if (!cv::findChessboardCorners(gray, pattern, corners, flags)) {
    return;
  }
  cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
  for (int r = 0; r < spec.rows; ++r)
    for (int c = 0; c < spec.columns; ++c) {
      const cv::Point2f& px = corners[static_cast<std::size_t>(r * spec.columns + c)];
      d.view.points.push_back({Vec3(c * spec.square_m, r * spec.square_m, 0.0), Vec2(px.x, px.y)});
    }
  d.found = true;
}

void find_charuco(const cv::Mat& gray, const TargetSpec& spec,
                  const cv::Ptr<cv::aruco::Dictionary>& dictionary, Detection& d) {
  const auto board = cv::aruco::CharucoBoard::create(
      spec.columns, spec.rows, static_cast<float>(spec.square_m), static_cast<float>(spec.marker_m),
      dictionary);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) return;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, board, corners, ids);
  if (ids.size() < 6) return;  // too few for a pose, let alone a calibration
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const cv::Point3f& p = board->chessboardCorners[static_cast<std::size_t>(ids[i])];
    d.view.points.push_back({Vec3(p.x, p.y, p.z), Vec2(corners[i].x, corners[i].y)});
  }
  d.found = true;
}

Result<Detection> detect_in(const cv::Mat& gray, const TargetSpec& spec, std::string name, bool live) {
  if (auto ok = check_spec(spec); !ok) return tl::unexpected(ok.error());
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  if (spec.kind == TargetSpec::Kind::charuco) {
    auto found = dictionary_named(spec.dictionary);
    if (!found) return tl::unexpected(found.error());
    dictionary = *found;
  }
  Detection d;
  d.size = {gray.cols, gray.rows};
  try {
    if (spec.kind == TargetSpec::Kind::chessboard) {
      find_chessboard(gray, spec, live, d);
    } else {
      find_charuco(gray, spec, dictionary, d);
    }
  } catch (const cv::Exception& e) {
    return fail(Errc::invalid_argument, name + ": target detection failed: " + e.what());
  }
  d.view.name = std::move(name);
  return d;
}

}  // namespace

Result<Detection> detect_target(const std::filesystem::path& image, const TargetSpec& spec) {
  if (auto ok = check_spec(spec); !ok) return tl::unexpected(ok.error());
  std::error_code ec;
  if (!std::filesystem::exists(image, ec)) {
    return fail(Errc::not_found, image.string() + ": no such image");
  }
  const cv::Mat gray = cv::imread(image.string(), cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    return fail(Errc::io, image.string() + ": cannot read it as an image (PNG, JPEG, ...)");
  }
  auto d = detect_in(gray, spec, image.string(), false);
  if (d) d->view.name = image.filename().string();
  return d;
}

Result<Detection> detect_target(const VideoFrame& frame, const TargetSpec& spec, std::string name) {
  if (frame.planes[0].data == nullptr) {  // a dmabuf frame that is not also mapped
    return fail(Errc::invalid_argument, name + ": target detection needs the frame in memory, not only a dmabuf");
  }
  if (auto ok = check_video_frame(frame); !ok) {
    return fail(Errc::invalid_argument, name + ": " + ok.error().message);
  }
  // Views, not copies: OpenCV only reads them (const_cast for cv::Mat's constructor).
  auto* first = const_cast<std::uint8_t*>(frame.planes[0].data);
  const auto stride = static_cast<std::size_t>(frame.planes[0].stride);
  if (frame.format == PixelFormat::rgb24) {
    cv::Mat gray;
    cv::cvtColor(cv::Mat(frame.size.height, frame.size.width, CV_8UC3, first, stride), gray, cv::COLOR_RGB2GRAY);
    return detect_in(gray, spec, std::move(name), true);
  }
  if (frame.format == PixelFormat::yuyv) {  // the luma is every other byte
    cv::Mat gray;
    cv::extractChannel(cv::Mat(frame.size.height, frame.size.width, CV_8UC2, first, stride), gray, 0);
    return detect_in(gray, spec, std::move(name), true);
  }
  return detect_in(cv::Mat(frame.size.height, frame.size.width, CV_8UC1, first, stride), spec, std::move(name), true);
}

}  // namespace arkiosk::calib
