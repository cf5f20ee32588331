// Text on figures, drawn on the read-back image: FreeType with DejaVu Sans (Debian
// fonts-dejavu-core; DejaVuSans-Oblique for italics), antialiased and alpha-blended, UTF-8 so a
// label can read "ρ_A". When the font file is missing, a warning goes to stderr once and a small
// built-in 5x7 bitmap font (ASCII only, capitals) is used instead.
//
// Label markup (TeX-like, kept small): `_x` or `_{...}` subscript, `^x` or `^{...}` superscript,
// `$...$` italic; `\_`, `\^`, `\$`, `\\` are the characters themselves. "ρ_A" is ρ with a
// subscript A; "$c$ (mM)" an italic c.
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

// Vertical metrics of a line of text at nominal size `px` (the em, in pixels): the line box is
// [top, top + ascent + descent); the baseline is at top + ascent; capitals and digits reach `cap`
// above the baseline.
struct TextMetrics {
  int ascent = 0, descent = 0, cap = 0;
  int height() const { return ascent + descent; }
};
TextMetrics text_metrics(int px);
// Advance width in pixels of the (marked-up, UTF-8) string at size px.
int text_width(const std::string& s, int px);
// Draws s with the top-left corner of its line box at (x, y); clipped to the image.
void draw_text(Image& img, int x, int y, const std::string& s, int px, const RGB& colour);
void fill_rect(Image& img, int x0, int y0, int x1, int y1, const RGB& colour);  // [x0,x1) x [y0,y1)

// True when text is drawn by FreeType; false when the font was missing (bitmap fallback).
bool freetype_text();
// Where DejaVuSans.ttf (and DejaVuSans-Oblique.ttf) are looked for: `dir`, or when empty
// $TV_FONT_DIR, else /usr/share/fonts/truetype/dejavu. Resets this thread's loaded fonts.
void set_font_directory(const std::string& dir);

// "%.4g"-style number for labels, without a trailing "e+00" clutter.
std::string format_number(double v);

}  // namespace tv::render
