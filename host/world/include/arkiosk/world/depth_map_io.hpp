#pragma once
// Depth maps on disk, two formats (the paper's "artificially generated" depth maps are
// written with these and read back by depth-based occlusion; world::FileDepthSource
// serves one):
//   *.png  16-bit greyscale, millimetres of camera Z, 0 = no data (at most 65.535 m)
//   *.akd  "AKDEPTH" + version byte 1, then width and height as uint32 little-endian,
//          then width*height float32 little-endian metres of camera Z, row 0 at the top;
//          0 or NaN = no data
#include <filesystem>
#include <string_view>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::world {

// The format comes from the extension (.png or .akd). Writing is atomic (a temporary
// file renamed into place), so a power cut leaves the old file or the new one.
Status write_depth_map(const DepthMap& depth, const std::filesystem::path& path);
Result<DepthMap> read_depth_map(const std::filesystem::path& path);
// The parser behind read_depth_map(): `path` names the input and its extension the format.
Result<DepthMap> decode_depth_map(std::string_view bytes, const std::filesystem::path& path);

}  // namespace arkiosk::world
