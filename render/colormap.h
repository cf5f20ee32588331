// Colour maps for figures: the paper's white->red for activator, a diverging blue-white-red
// centred on zero for curvature, a categorical palette for ids.
#pragma once
#include <array>
#include <cstdint>

namespace tv::render {

using RGB = std::array<float, 3>;  // components in [0, 1]

// t in [0,1] (clamped): white (1,1,1) at 0, pure red (1,0,0) at 1, linear in between.
RGB white_red(double t);
// t in [-1,1] (clamped): blue (0.23,0.30,0.75) at -1, white at 0, red (0.70,0.02,0.15) at +1.
RGB diverging(double t);
// A stable colour for an integer id (golden-ratio hue walk).
RGB categorical(std::int64_t id);

}  // namespace tv::render
