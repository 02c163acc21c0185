#pragma once
// The compositor's modes and their names (core/enum_names.hpp): what the configuration's
// [render] keys, the command line and the field menu choose between. Apart from
// compositor.hpp, so that the menu takes the names without the renderer.
#include <span>

#include "arkiosk/core/enum_names.hpp"

namespace arkiosk::render {

enum class Occlusion { none, model, depth };
// Hard: the paper's per-pixel depth test. Soft: a blend over a depth ramp, averaged over
// the pixel and four taps around it (field-references.md), against jagged, flickering edges.
enum class OcclusionEdge { hard, soft };
enum class OutputMode {
  composite,   // video with the virtual objects over it
  luma_key,    // virtual objects on exact black, for an external keyer (the paper's setup)
  alpha_key,   // virtual objects, premultiplied RGBA, alpha 0 elsewhere
  depth_view,  // debug: the frame's depth buffer as grey, near bright, black without data
};

// Their names (core/enum_names.hpp), in the order the menu offers them. "off" and the
// "_key" spellings are what the appliance's preferences held before the names were one.
inline constexpr EnumName<Occlusion> kOcclusionNames[] = {
    {Occlusion::model, "model", "Model"},
    {Occlusion::depth, "depth", "Depth"},
    {Occlusion::none, "none", "Off"},
    {Occlusion::none, "off", "Off", true},
};
constexpr std::span<const EnumName<Occlusion>> enum_names(Occlusion) { return kOcclusionNames; }
inline constexpr EnumName<OcclusionEdge> kOcclusionEdgeNames[] = {
    {OcclusionEdge::hard, "hard", "Hard"},
    {OcclusionEdge::soft, "soft", "Soft"},
};
constexpr std::span<const EnumName<OcclusionEdge>> enum_names(OcclusionEdge) { return kOcclusionEdgeNames; }
inline constexpr EnumName<OutputMode> kOutputModeNames[] = {
    {OutputMode::composite, "composite", "Composite"},
    {OutputMode::luma_key, "luma", "Luma key"},
    {OutputMode::alpha_key, "alpha", "Alpha key"},
    {OutputMode::depth_view, "depth", "Depth view"},
    {OutputMode::luma_key, "luma_key", "Luma key", true},
    {OutputMode::alpha_key, "alpha_key", "Alpha key", true},
};
constexpr std::span<const EnumName<OutputMode>> enum_names(OutputMode) { return kOutputModeNames; }

}  // namespace arkiosk::render
