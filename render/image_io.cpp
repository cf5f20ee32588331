// Image files by extension: PNG (renderer.cpp, libpng) and JPEG (libjpeg-turbo).
#include <csetjmp>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
// (after <cstdio> and <cstddef>: jpeglib.h uses FILE and size_t without including them)
#include <jpeglib.h>

#include "geometry/types.h"
#include "render/renderer.h"

namespace tv::render {

namespace {

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// libjpeg reports errors through error_exit, which must not return: jump back to the caller.
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {0};
};
void jpeg_error_exit(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}

}  // namespace

namespace detail {
void close_and_rename(std::FILE* f, const std::string& tmp, const std::string& path) {
  if (std::fclose(f) != 0) {
    std::remove(tmp.c_str());
    throw WriteError("cannot write '" + path + "' (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw WriteError("cannot write '" + path + "': " + ec.message());
  }
}
}  // namespace detail

ImageFormat image_format_for(const std::string& path) {
  const std::string e = lower_extension(path);
  if (e == ".png") return ImageFormat::Png;
  if (e == ".jpg" || e == ".jpeg") return ImageFormat::Jpeg;
  std::string why = e.empty() ? "has no extension" : "asks for '" + e + "'";
  if (e == ".pdf" || e == ".svg" || e == ".eps" || e == ".ps")
    why +=
        ", a vector format, which is not written (the scene is rasterised by OpenGL; write a PNG at the size "
        "the journal asks for, --size, and convert it, e.g. img2pdf)";
  throw InvalidInput("cannot write '" + path + "': the name " + why +
                     "; supported extensions: .png, .jpg, .jpeg");
}

void write_jpeg(const std::string& path, const Image& img, int quality) {
  if (img.width <= 0 || img.height <= 0 || img.rgb.size() != 3 * std::size_t(img.width) * img.height)
    throw std::runtime_error("write_jpeg: bad image for " + path);
  if (img.width > 65500 || img.height > 65500)
    throw InvalidInput("cannot write '" + path + "': JPEG images are at most 65500 pixels per side");
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw WriteError("cannot write '" + path + "' (cannot open '" + tmp + "')");
  jpeg_compress_struct cinfo{};
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_error_exit;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&cinfo);
    std::fclose(f);
    std::remove(tmp.c_str());
    throw WriteError("cannot write JPEG '" + path + "': " + err.message);
  }
  jpeg_create_compress(&cinfo);
  jpeg_stdio_dest(&cinfo, f);
  cinfo.image_width = static_cast<JDIMENSION>(img.width);
  cinfo.image_height = static_cast<JDIMENSION>(img.height);
  cinfo.input_components = 3;
  cinfo.in_color_space = JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  // 4:4:4 (no chroma subsampling): thin coloured outlines and text stay sharp.
  for (int c = 0; c < cinfo.num_components; ++c)
    cinfo.comp_info[c].h_samp_factor = cinfo.comp_info[c].v_samp_factor = 1;
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(img.at(0, static_cast<int>(cinfo.next_scanline)));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  detail::close_and_rename(f, tmp, path);
}

Image read_jpeg(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ReadError("cannot open JPEG '" + path + "'");
  jpeg_decompress_struct cinfo{};
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_error_exit;
  Image img;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    std::fclose(f);
    throw ReadError("'" + path + "' is not a readable JPEG: " + err.message);
  }
  jpeg_create_decompress(&cinfo);
  jpeg_stdio_src(&cinfo, f);
  jpeg_read_header(&cinfo, TRUE);
  cinfo.out_color_space = JCS_RGB;
  jpeg_start_decompress(&cinfo);
  img.width = static_cast<int>(cinfo.output_width);
  img.height = static_cast<int>(cinfo.output_height);
  img.rgb.resize(3 * static_cast<std::size_t>(img.width) * img.height);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = img.at(0, static_cast<int>(cinfo.output_scanline));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  std::fclose(f);
  return img;
}

void write_image(const std::string& path, const Image& img) {
  switch (image_format_for(path)) {
    case ImageFormat::Png:
      write_png(path, img);
      return;
    case ImageFormat::Jpeg:
      write_jpeg(path, img);
      return;
  }
}

}  // namespace tv::render
