// Colour maps for figures: the paper's white->red for activator, a diverging blue-white-red
// centred on zero for curvature, a categorical palette for ids.
#pragma once
#include <array>
#include <cstdint>
#include <limits>

namespace tv::render {

using RGB = std::array<float, 3>;  // components in [0, 1]

// t in [0,1] (clamped): white (1,1,1) at 0, pure red (1,0,0) at 1, linear in between.
RGB white_red(double t);
// t in [-1,1] (clamped): blue (0.23,0.30,0.75) at -1, white at 0, red (0.70,0.02,0.15) at +1.
RGB diverging(double t);
// A stable colour for an integer id (golden-ratio hue walk).
RGB categorical(std::int64_t id);

// Colour of a value with no data (NaN): a neutral grey.
inline constexpr RGB kNoDataColour{0.62f, 0.62f, 0.62f};

enum class ColorMapKind { WhiteRed, Diverging, Categorical };

// A colour map with its value range. lo/hi NaN = take the range from the data (resolve()).
struct ColorScale {
  ColorMapKind kind = ColorMapKind::WhiteRed;
  double lo = std::numeric_limits<double>::quiet_NaN();
  double hi = std::numeric_limits<double>::quiet_NaN();

  bool has_range() const { return lo == lo && hi == hi; }
  // Fills an unset range from the finite values in [first, last): min..max for WhiteRed,
  // -m..m with m = max |v| for Diverging (so zero stays white). A flat range is widened.
  void resolve(const double* first, const double* last);
  // The colour of v: WhiteRed maps lo->white, hi->red; Diverging maps the symmetric range
  // -max(|lo|,|hi|)..+max(|lo|,|hi|) so that 0 is always white; Categorical colours round(v).
  RGB map(double v) const;
  // The range the bar shows (the symmetric one for Diverging).
  double bar_lo() const;
  double bar_hi() const;
};

}  // namespace tv::render
