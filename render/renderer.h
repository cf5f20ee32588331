// Off-screen OpenGL through OSMesa (no display, no X, no EGL): a core-profile context on
// llvmpipe, a small shader pipeline with depth test, 4x MSAA resolved by a framebuffer blit,
// optional supersampling, overlays (colour bar, labels) on the read-back image, PNG via libpng,
// JPEG via libjpeg.
#pragma once
#include <cstdio>
#include <memory>
#include <string>

#include "render/font.h"
#include "render/frame.h"
#include "render/render_mesh.h"

namespace tv::render {

class OffscreenRenderer {
 public:
  // Creates the context. Throws std::runtime_error when OSMesa cannot give a 3.3+ core context.
  OffscreenRenderer();
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // Largest width or height this context can draw (GL_MAX_RENDERBUFFER_SIZE, viewport limits).
  int max_size() const;
  int max_samples() const;
  std::string gl_description() const;  // "4.5 (Core Profile) Mesa ... / llvmpipe ..."

  // Draws the mesh. Throws InvalidInput for an empty mesh, a size of 0 or beyond max_size(),
  // or a bad camera. The colour scale's range, when unset, comes from the mesh's values.
  Image render(const RenderMesh& mesh, const FrameOptions& opt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One renderer per thread, created on first use (OSMesa contexts are bound per thread).
OffscreenRenderer& thread_renderer();

// Writes an 8-bit RGB PNG (no timestamp chunks, so the same image gives the same bytes), to a
// temporary name first, then renamed. Throws std::runtime_error naming the path on failure.
void write_png(const std::string& path, const Image& img);
// Reads an 8-bit RGB or RGBA PNG (alpha dropped). Throws ReadError naming the path.
Image read_png(const std::string& path);

// Output files by the name's extension (case-insensitive): .png (lossless, the default for
// figures and frames) or .jpg/.jpeg (quality 95, no chroma subsampling). Any other name (.pdf,
// .svg, .tif, none) throws InvalidInput naming the path and the supported extensions.
enum class ImageFormat { Png, Jpeg };
ImageFormat image_format_for(const std::string& path);
void write_jpeg(const std::string& path, const Image& img, int quality = 95);
Image read_jpeg(const std::string& path);  // 8-bit RGB; throws ReadError naming the path
void write_image(const std::string& path, const Image& img);  // by image_format_for(path)
namespace detail {
// Closes f, an image written to `tmp`, and renames it to `path`; removes tmp and throws
// std::runtime_error naming path on failure (full disk, rename).
void close_and_rename(std::FILE* f, const std::string& tmp, const std::string& path);
}  // namespace detail

// Convenience: thread_renderer().render(mesh, opt) then write_png.
void render_png(const RenderMesh& mesh, const FrameOptions& opt, const std::string& path);

// Draws the colour bar, its labels and the time/title text onto an image whose scene part
// has been drawn already (done by render(); exposed for tests of the layout).
void draw_overlays(Image& img, const FrameOptions& opt);

}  // namespace tv::render
