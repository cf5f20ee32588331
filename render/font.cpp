#include "render/font.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <tuple>

namespace tv::render {

namespace {

// ---- the bitmap fallback: each glyph 7 rows of 5 columns, '#' = ink ----
const std::map<char, const char*>& glyphs() {
  static const std::map<char, const char*> g = {
      {'0', ".###.#...##..###.#.###..##...#.###."}, {'1', "..#...##....#....#....#....#...###."},
      {'2', ".###.#...#....#...#...#...#...#####"}, {'3', "#####...#...#.....#.....##...#.###."},
      {'4', "...#...##..#.#.#..#.#####...#....#."}, {'5', "######....####.....#....##...#.###."},
      {'6', "..##..#...#....####.#...##...#.###."}, {'7', "#####....#...#...#...#....#....#..."},
      {'8', ".###.#...##...#.###.#...##...#.###."}, {'9', ".###.#...##...#.####....#...#..##.."},
      {'A', ".###.#...##...#######...##...##...#"}, {'B', "####.#...##...#####.#...##...#####."},
      {'C', ".###.#...##....#....#....#...#.###."}, {'D', "###..#..#.#...##...##...##..#.###.."},
      {'E', "######....#....####.#....#....#####"}, {'F', "######....#....####.#....#....#...."},
      {'G', ".###.#...##....#.####...##...#.####"}, {'H', "#...##...##...#######...##...##...#"},
      {'I', ".###...#....#....#....#....#...###."}, {'J', "..###...#....#....#....##..#..##..."},
      {'K', "#...##..#.#.#..##...#.#..#..#.#...#"}, {'L', "#....#....#....#....#....#....#####"},
      {'M', "#...###.###.#.##.#.##...##...##...#"}, {'N', "#...##...###..##.#.##..###...##...#"},
      {'O', ".###.#...##...##...##...##...#.###."}, {'P', "####.#...##...#####.#....#....#...."},
      {'Q', ".###.#...##...##...##.#.##..#..##.#"}, {'R', "####.#...##...#####.#.#..#..#.#...#"},
      {'S', ".####.....#.....###.....#....#####."}, {'T', "#####..#....#....#....#....#....#.."},
      {'U', "#...##...##...##...##...##...#.###."}, {'V', "#...##...##...##...##...#.#.#...#.."},
      {'W', "#...##...##...##.#.##.#.##.#.#.#.#."}, {'X', "#...##...#.#.#...#...#.#.#...##...#"},
      {'Y', "#...##...##...#.#.#...#....#....#.."}, {'Z', "#####....#...#...#...#...#....#####"},
      {'.', "..............................##..."}, {',', ".....................##....#...#..."},
      {'-', "...............#####..............."}, {'+', ".......#....#..#####..#....#......."},
      {'=', "..........#####.....#####.........."}, {':', ".......##...##.........##...##....."},
      {'(', "...#...#...#....#....#.....#.....#."}, {')', ".#.....#.....#....#....#...#...#..."},
      {'/', ".........#...#...#...#...#........."}, {'_', "..............................#####"},
      {'%', "##...##..#...#...#...#...#..##...##"}, {'|', "..#....#....#....#....#....#....#.."},
      {'<', "...#...#...#...#.....#.....#.....#."}, {'>', ".#.....#.....#.....#...#...#...#..."},
      {'*', ".......#..#.#.#.###.#.#.#..#......."}, {'#', ".#.#..#.#.#####.#.#.#####.#.#..#.#."},
  };
  return g;
}

constexpr int kGlyphW = 5, kGlyphH = 7, kGlyphAdvance = 6;
int bitmap_scale(int px) { return std::max(1, static_cast<int>(std::lround(px * 0.72 / kGlyphH))); }

// ---- markup: runs of code points with a style ----
struct Run {
  std::u32string text;
  bool italic = false;
  int level = 0;  // -1 subscript, 0 normal, +1 superscript
};

// One UTF-8 code point from s at i (advances i); malformed bytes give U+FFFD.
char32_t next_utf8(const std::string& s, std::size_t& i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
  if (n == 0 || n < 0 || i + n >= s.size()) {  // ASCII, a stray byte, or a truncated sequence
    ++i;
    return n == 0 ? c : U'\uFFFD';
  }
  char32_t cp = c & (0x3F >> n);
  for (int k = 1; k <= n; ++k) {
    if ((b(i + k) & 0xC0) != 0x80) {
      i += k;
      return U'\uFFFD';
    }
    cp = (cp << 6) | (b(i + k) & 0x3F);
  }
  i += n + 1;
  return cp;
}

std::vector<Run> parse_markup(const std::string& s) {
  std::vector<Run> runs(1);
  bool italic = false;
  auto push = [&](char32_t cp, int level) {
    if (runs.back().italic != italic || runs.back().level != level) {
      if (!runs.back().text.empty()) runs.emplace_back();
      runs.back().italic = italic, runs.back().level = level;
    }
    runs.back().text += cp;
  };
  std::size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\\' && i + 1 < s.size() && std::string("_^$\\").find(s[i + 1]) != std::string::npos) {
      push(static_cast<unsigned char>(s[i + 1]), 0);
      i += 2;
    } else if (c == '$') {
      italic = !italic;
      ++i;
    } else if ((c == '_' || c == '^') && i + 1 < s.size()) {
      const int level = c == '_' ? -1 : 1;
      ++i;
      if (s[i] == '{') {
        const std::size_t close = s.find('}', i);
        const std::size_t stop = close == std::string::npos ? s.size() : close;
        ++i;
        while (i < stop) push(next_utf8(s, i), level);
        i = std::min(s.size(), stop + 1);
      } else {
        push(next_utf8(s, i), level);
      }
    } else {
      push(next_utf8(s, i), 0);
    }
  }
  return runs;
}

// ---- FreeType ----
struct Glyph {
  int w = 0, h = 0, left = 0, top = 0, advance = 0;
  std::vector<std::uint8_t> alpha;  // w * h coverage
};

struct Fonts {
  FT_Library lib = nullptr;
  FT_Face face[2] = {nullptr, nullptr};  // regular, oblique
  bool synthetic_oblique = false;        // no oblique file: the regular face sheared
  bool ok = false;
  std::map<std::tuple<int, int, char32_t>, Glyph> cache;  // (italic, px, code point)

  explicit Fonts(const std::string& dir_in) {
    std::string dir = dir_in;
    if (dir.empty())
      if (const char* e = std::getenv("TV_FONT_DIR")) dir = e;
    if (dir.empty()) dir = "/usr/share/fonts/truetype/dejavu";
    const std::string regular = dir + "/DejaVuSans.ttf", oblique = dir + "/DejaVuSans-Oblique.ttf";
    if (FT_Init_FreeType(&lib) != 0) {
      lib = nullptr;
      std::fprintf(stderr,
                   "warning: FreeType could not start; labels use the built-in bitmap font (ASCII only)\n");
      return;
    }
    if (FT_New_Face(lib, regular.c_str(), 0, &face[0]) != 0) {
      face[0] = nullptr;
      std::fprintf(
          stderr,
          "warning: font '%s' not found (install fonts-dejavu-core, or set TV_FONT_DIR); labels use the "
          "built-in bitmap font (ASCII capitals only, no Greek or italics)\n",
          regular.c_str());
      return;
    }
    if (FT_New_Face(lib, oblique.c_str(), 0, &face[1]) != 0) {
      face[1] = nullptr;
      synthetic_oblique = true;
    }
    ok = true;
  }
  ~Fonts() {
    for (FT_Face f : face)
      if (f) FT_Done_Face(f);
    if (lib) FT_Done_FreeType(lib);
  }
  Fonts(const Fonts&) = delete;
  Fonts& operator=(const Fonts&) = delete;

  FT_Face sized(bool italic, int px) {
    FT_Face f = italic && face[1] ? face[1] : face[0];
    FT_Set_Pixel_Sizes(f, 0, static_cast<FT_UInt>(std::max(1, px)));
    if (f == face[0]) {
      FT_Matrix shear{0x10000, italic && synthetic_oblique ? 0x3800 : 0, 0, 0x10000};  // ~12 degrees
      FT_Set_Transform(f, &shear, nullptr);
    }
    return f;
  }
  const Glyph& glyph(bool italic, int px, char32_t cp) {
    const auto key = std::make_tuple(int(italic), px, cp);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    Glyph g;
    FT_Face f = sized(italic, px);
    if (FT_Load_Char(f, cp, FT_LOAD_RENDER) == 0) {
      const FT_GlyphSlot s = f->glyph;
      g.w = static_cast<int>(s->bitmap.width);
      g.h = static_cast<int>(s->bitmap.rows);
      g.left = s->bitmap_left;
      g.top = s->bitmap_top;
      g.advance = static_cast<int>((s->advance.x + 32) >> 6);
      g.alpha.resize(static_cast<std::size_t>(g.w) * g.h);
      for (int r = 0; r < g.h; ++r)
        for (int c = 0; c < g.w; ++c) g.alpha[r * g.w + c] = s->bitmap.buffer[r * s->bitmap.pitch + c];
    }
    return cache.emplace(key, std::move(g)).first->second;
  }
  TextMetrics metrics(int px) {
    FT_Face f = sized(false, px);
    TextMetrics m;
    m.ascent = static_cast<int>((f->size->metrics.ascender + 63) >> 6);
    m.descent = static_cast<int>((-f->size->metrics.descender + 63) >> 6);
    const Glyph& H = glyph(false, px, U'H');
    m.cap = H.top > 0 ? H.top : static_cast<int>(std::lround(0.73 * px));
    return m;
  }
};

std::string& font_dir() {
  thread_local std::string d;
  return d;
}
std::unique_ptr<Fonts>& fonts_slot() {
  thread_local std::unique_ptr<Fonts> f;
  return f;
}
Fonts& fonts() {
  auto& f = fonts_slot();
  if (!f) f = std::make_unique<Fonts>(font_dir());
  return *f;
}

int run_px(int px, int level) {
  return level == 0 ? px : std::max(1, static_cast<int>(std::lround(0.7 * px)));
}
// Baseline shift (pixels, + is down) of a sub/superscript run.
int run_shift(int px, int level) {
  return level < 0   ? static_cast<int>(std::lround(0.22 * px))
         : level > 0 ? -static_cast<int>(std::lround(0.38 * px))
                     : 0;
}

void blend(Image& img, int x, int y, const RGB& colour, std::uint8_t a) {
  if (a == 0 || x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  std::uint8_t* p = img.at(x, y);
  const float k = a / 255.0f;
  for (int d = 0; d < 3; ++d) p[d] = to_byte((p[d] / 255.0f) * (1.0f - k) + colour[d] * k);
}

}  // namespace

std::uint8_t to_byte(float c) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f));
}

void set_font_directory(const std::string& dir) {
  font_dir() = dir;
  fonts_slot().reset();
}

bool freetype_text() { return fonts().ok; }

TextMetrics text_metrics(int px) {
  Fonts& F = fonts();
  if (F.ok) return F.metrics(px);
  const int s = bitmap_scale(px);
  return {kGlyphH * s, s, kGlyphH * s};
}

int text_width(const std::string& str, int px) {
  Fonts& F = fonts();
  int w = 0;
  for (const Run& r : parse_markup(str)) {
    if (F.ok) {
      for (char32_t cp : r.text) w += F.glyph(r.italic, run_px(px, r.level), cp).advance;
    } else {
      w += static_cast<int>(r.text.size()) * kGlyphAdvance * bitmap_scale(px);
    }
  }
  if (!F.ok && w > 0) w -= bitmap_scale(px);  // no spacing column after the last glyph
  return w;
}

void fill_rect(Image& img, int x0, int y0, int x1, int y1, const RGB& colour) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, img.width), y1 = std::min(y1, img.height);
  const std::uint8_t r = to_byte(colour[0]), g = to_byte(colour[1]), b = to_byte(colour[2]);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      std::uint8_t* p = img.at(x, y);
      p[0] = r, p[1] = g, p[2] = b;
    }
}

void draw_text(Image& img, int x, int y, const std::string& str, int px, const RGB& colour) {
  Fonts& F = fonts();
  const std::vector<Run> runs = parse_markup(str);
  if (!F.ok) {
    const auto& g = glyphs();
    const int scale = bitmap_scale(px);
    int gx = x;
    for (const Run& r : runs)
      for (char32_t cp : r.text) {
        const char ch = cp < 128 ? static_cast<char>(std::toupper(static_cast<int>(cp))) : '?';
        const auto it = g.find(ch);
        if (it != g.end())  // space and unknown characters leave a gap
          for (int row = 0; row < kGlyphH; ++row)
            for (int c = 0; c < kGlyphW; ++c)
              if (it->second[row * kGlyphW + c] == '#')
                fill_rect(img, gx + c * scale, y + row * scale, gx + (c + 1) * scale, y + (row + 1) * scale,
                          colour);
        gx += kGlyphAdvance * scale;
      }
    return;
  }
  const int baseline = y + F.metrics(px).ascent;
  int pen = x;
  for (const Run& r : runs) {
    const int rpx = run_px(px, r.level), by = baseline + run_shift(px, r.level);
    for (char32_t cp : r.text) {
      const Glyph& g = F.glyph(r.italic, rpx, cp);
      for (int row = 0; row < g.h; ++row)
        for (int c = 0; c < g.w; ++c)
          blend(img, pen + g.left + c, by - g.top + row, colour, g.alpha[row * g.w + c]);
      pen += g.advance;
    }
  }
}

std::string format_number(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[32];
  if (v != 0 && (std::abs(v) < 1e-3 || std::abs(v) >= 1e5))
    std::snprintf(buf, sizeof buf, "%.2e", v);
  else
    std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace tv::render
