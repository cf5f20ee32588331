// A tiny built-in 5x7 bitmap font (digits, capital letters, a few symbols; small letters are
// drawn as capitals) and the CPU overlays drawn on the read-back image: colour bar and labels.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "render/colormap.h"

namespace tv::render {

// An 8-bit RGB image, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 3 * width * height
  std::uint8_t* at(int x, int y) { return &rgb[3 * (static_cast<std::size_t>(y) * width + x)]; }
  const std::uint8_t* at(int x, int y) const { return &rgb[3 * (static_cast<std::size_t>(y) * width + x)]; }
};

std::uint8_t to_byte(float c);  // [0,1] -> 0..255, rounded

// Glyph cell: 5x7 pixels plus one column of spacing, scaled by `scale`.
constexpr int kGlyphW = 5, kGlyphH = 7, kGlyphAdvance = 6;
int text_width(const std::string& s, int scale);
// Draws s with its top-left corner at (x, y); clipped to the image.
void draw_text(Image& img, int x, int y, const std::string& s, int scale, const RGB& colour);
void fill_rect(Image& img, int x0, int y0, int x1, int y1, const RGB& colour);  // [x0,x1) x [y0,y1)

// "%.3g"-style number for labels, without a trailing "e+00" clutter.
std::string format_number(double v);

}  // namespace tv::render
