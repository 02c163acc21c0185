#pragma once
// The text files the calibration verbs read, parsed strictly: every malformed line is an
// error that names the file, the line and what was expected. '#' starts a comment; blank
// lines are skipped; numbers are separated by spaces, tabs or commas.
//
//   points with pixels  x y z row col        (the paper's picked grid points)
//   points              x y z
//   pixels              row col
//   poses               x y z qx qy qz qw    (T_tracker_receiver; scalar last)
//   intrinsics          JSON: {"fx","fy","cx","cy","width","height", optional
//                       "distortion": [k1,k2,p1,p2,k3]}, bare or inside "intrinsics",
//                       as `arkiosk calibrate camera --json` and the state store write it
#include <filesystem>
#include <string_view>
#include <vector>

#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::calib {

// `source` names the input in messages; `metres_per_unit` scales positions (1e-3 for mm).
Result<std::vector<PointPixel>> parse_point_pixels(std::string_view text, std::string_view source,
                                                   double metres_per_unit = 1.0);
Result<std::vector<Vec3>> parse_points(std::string_view text, std::string_view source,
                                       double metres_per_unit = 1.0);
Result<std::vector<Vec2>> parse_pixels(std::string_view text, std::string_view source);
Result<std::vector<Transform>> parse_poses(std::string_view text, std::string_view source,
                                           double metres_per_unit = 1.0);

struct CameraIntrinsics {
  Intrinsics intrinsics;
  ImageSize size;
};
Result<CameraIntrinsics> parse_intrinsics(std::string_view text, std::string_view source);

// "mm" -> 1e-3, "m" -> 1; anything else fails.
Result<double> metres_per_unit(std::string_view units);

// read_file() then the parser, the path naming the source.
Result<std::vector<PointPixel>> load_point_pixels(const std::filesystem::path& path, double metres_per_unit = 1.0);
Result<std::vector<Vec3>> load_points(const std::filesystem::path& path, double metres_per_unit = 1.0);
Result<std::vector<Vec2>> load_pixels(const std::filesystem::path& path);
Result<std::vector<Transform>> load_poses(const std::filesystem::path& path, double metres_per_unit = 1.0);
Result<CameraIntrinsics> load_intrinsics(const std::filesystem::path& path);

}  // namespace arkiosk::calib
