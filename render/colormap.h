// Colour maps for figures: the paper's white->red for activator, the perceptually uniform
// viridis, cividis (colour-vision-deficiency friendly) and magma, a diverging blue-white-red
// centred on zero for curvature, a categorical palette for ids.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <string>

namespace tv::render {

using RGB = std::array<float, 3>;  // components in [0, 1]

// t in [0,1] (clamped): white (1,1,1) at 0, pure red (1,0,0) at 1, linear in between.
RGB white_red(double t);
// t in [-1,1] (clamped): blue (0.23,0.30,0.75) at -1, white at 0, red (0.70,0.02,0.15) at +1.
RGB diverging(double t);
// t in [0,1] (clamped): matplotlib's 256-entry tables (render/colormap_tables.inc, origin cited
// there), linearly interpolated between entries: t = 0 is entry 0, t = 1 entry 255.
RGB viridis(double t);
RGB cividis(double t);
RGB magma(double t);
// A stable colour for an integer id (golden-ratio hue walk).
RGB categorical(std::int64_t id);

// Colour of a value with no data (NaN): a neutral grey.
inline constexpr RGB kNoDataColour{0.62f, 0.62f, 0.62f};

enum class ColorMapKind { WhiteRed, Diverging, Categorical, Viridis, Cividis, Magma };

// "white-red", "diverging", "categorical", "viridis", "cividis", "magma" <-> kind. Parsing throws
// InvalidInput naming `what` (e.g. "--cmap") and the known names.
ColorMapKind parse_colormap(const std::string& name, const std::string& what);
const char* colormap_name(ColorMapKind k);
inline constexpr const char* kColorMapNames = "white-red, viridis, cividis, magma, diverging, categorical";
// Sequential maps: low..high from one end to the other (all but diverging and categorical).
inline bool is_sequential(ColorMapKind k) { return k != ColorMapKind::Diverging && k != ColorMapKind::Categorical; }

// A colour map with its value range. lo/hi NaN = take the range from the data (resolve()).
struct ColorScale {
  ColorMapKind kind = ColorMapKind::WhiteRed;
  double lo = std::numeric_limits<double>::quiet_NaN();
  double hi = std::numeric_limits<double>::quiet_NaN();

  bool has_range() const { return lo == lo && hi == hi; }
  // Fills an unset range from the finite values in [first, last): min..max for sequential maps,
  // -m..m with m = max |v| for Diverging (so zero stays white). A flat range is widened.
  void resolve(const double* first, const double* last);
  // The colour of v: a sequential map takes lo to its low end (white for WhiteRed), hi to its high end; Diverging maps the symmetric range
  // -max(|lo|,|hi|)..+max(|lo|,|hi|) so that 0 is always white; Categorical colours round(v).
  RGB map(double v) const;
  // The range the bar shows (the symmetric one for Diverging).
  double bar_lo() const;
  double bar_hi() const;
};

}  // namespace tv::render
