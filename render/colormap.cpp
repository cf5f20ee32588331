#include "render/colormap.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/types.h"

namespace tv::render {

RGB white_red(double t) {
  const float u = static_cast<float>(std::clamp(t, 0.0, 1.0));
  return {1.0f, 1.0f - u, 1.0f - u};
}

RGB diverging(double t) {
  const double u = std::clamp(t, -1.0, 1.0);
  const RGB lo{0.23f, 0.30f, 0.75f}, hi{0.70f, 0.02f, 0.15f};
  const RGB& e = u < 0 ? lo : hi;
  const float a = static_cast<float>(std::abs(u));
  return {(1.0f - a) + a * e[0], (1.0f - a) + a * e[1], (1.0f - a) + a * e[2]};  // exact ends
}

namespace {
#include "render/colormap_tables.inc"

RGB from_table(const float (&tab)[256][3], double t) {
  const double u = std::clamp(t, 0.0, 1.0) * 255.0;
  const int i = std::min(static_cast<int>(u), 254);
  const float f = static_cast<float>(u - i);
  return {tab[i][0] + f * (tab[i + 1][0] - tab[i][0]), tab[i][1] + f * (tab[i + 1][1] - tab[i][1]),
          tab[i][2] + f * (tab[i + 1][2] - tab[i][2])};
}
}  // namespace

RGB viridis(double t) { return from_table(kViridis, t); }
RGB cividis(double t) { return from_table(kCividis, t); }
RGB magma(double t) { return from_table(kMagma, t); }

ColorMapKind parse_colormap(const std::string& name, const std::string& what) {
  if (name == "white-red" || name == "whitered") return ColorMapKind::WhiteRed;
  if (name == "viridis") return ColorMapKind::Viridis;
  if (name == "cividis") return ColorMapKind::Cividis;
  if (name == "magma") return ColorMapKind::Magma;
  if (name == "diverging") return ColorMapKind::Diverging;
  if (name == "categorical") return ColorMapKind::Categorical;
  throw InvalidInput(what + ": '" + name + "' is not a colour map (known: " + kColorMapNames + ")");
}

const char* colormap_name(ColorMapKind k) {
  switch (k) {
    case ColorMapKind::WhiteRed: return "white-red";
    case ColorMapKind::Viridis: return "viridis";
    case ColorMapKind::Cividis: return "cividis";
    case ColorMapKind::Magma: return "magma";
    case ColorMapKind::Diverging: return "diverging";
    case ColorMapKind::Categorical: return "categorical";
  }
  return "?";
}

RGB categorical(std::int64_t id) {
  // |id| without negating INT64_MIN (signed overflow)
  const std::uint64_t a = id < 0 ? 0 - static_cast<std::uint64_t>(id) : static_cast<std::uint64_t>(id);
  const double h = std::fmod(0.618033988749895 * static_cast<double>(a), 1.0) * 6.0;
  const double s = 0.55, v = 0.9;
  const int i = static_cast<int>(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), r = v * (1 - s * (1 - f));
  double c[3];
  switch (i % 6) {
    case 0: c[0] = v; c[1] = r; c[2] = p; break;
    case 1: c[0] = q; c[1] = v; c[2] = p; break;
    case 2: c[0] = p; c[1] = v; c[2] = r; break;
    case 3: c[0] = p; c[1] = q; c[2] = v; break;
    case 4: c[0] = r; c[1] = p; c[2] = v; break;
    default: c[0] = v; c[1] = p; c[2] = q; break;
  }
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
}

void ColorScale::resolve(const double* first, const double* last) {
  if (has_range()) return;
  double mn = std::numeric_limits<double>::infinity(), mx = -mn;
  for (const double* p = first; p != last; ++p)
    if (std::isfinite(*p)) {
      mn = std::min(mn, *p);
      mx = std::max(mx, *p);
    }
  if (!(mn <= mx)) mn = 0.0, mx = 1.0;  // no finite data: any range draws grey
  if (kind == ColorMapKind::Diverging) {
    const double m = std::max(std::abs(mn), std::abs(mx));
    lo = -m, hi = m;
  } else {
    lo = mn, hi = mx;
  }
  if (!(hi > lo)) {  // flat data: a narrow range above it (a sequential map puts it at its low end)
    const double w = std::max(1.0, std::abs(lo)) * 1e-6;
    if (is_sequential(kind)) hi = lo + w;
    else lo -= w, hi += w;
  }
}

double ColorScale::bar_lo() const {
  return kind == ColorMapKind::Diverging ? -std::max(std::abs(lo), std::abs(hi)) : lo;
}
double ColorScale::bar_hi() const {
  return kind == ColorMapKind::Diverging ? std::max(std::abs(lo), std::abs(hi)) : hi;
}

RGB ColorScale::map(double v) const {
  if (!std::isfinite(v)) return kNoDataColour;
  switch (kind) {
    case ColorMapKind::WhiteRed: return white_red(hi > lo ? (v - lo) / (hi - lo) : 0.0);
    case ColorMapKind::Viridis: return viridis(hi > lo ? (v - lo) / (hi - lo) : 0.0);
    case ColorMapKind::Cividis: return cividis(hi > lo ? (v - lo) / (hi - lo) : 0.0);
    case ColorMapKind::Magma: return magma(hi > lo ? (v - lo) / (hi - lo) : 0.0);
    case ColorMapKind::Diverging: {
      const double m = std::max(std::abs(lo), std::abs(hi));
      return diverging(m > 0 ? v / m : 0.0);
    }
    case ColorMapKind::Categorical:  // llround of |v| >= 2^63 is undefined: such an id has no colour
      return std::abs(v) < 9.2e18 ? categorical(static_cast<std::int64_t>(std::llround(v))) : kNoDataColour;
  }
  return kNoDataColour;
}

}  // namespace tv::render
