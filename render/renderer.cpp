#include "render/renderer.h"

#include <GL/osmesa.h>
#include <GL/glcorearb.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "geometry/types.h"
#include "render/camera.h"

namespace tv::render {

namespace {

// GL 1.1 entry points whose pointer types glcorearb.h leaves out once gl.h (via osmesa.h) is in.
using PFN_PolygonOffset = void(APIENTRYP)(GLfloat factor, GLfloat units);
using PFN_DrawArrays = void(APIENTRYP)(GLenum mode, GLint first, GLsizei count);

// The GL entry points we use, fetched with OSMesaGetProcAddress (no loader library).
#define TV_GL_FUNCS(X)                                                                         \
  X(PFNGLGETSTRINGPROC, GetString) X(PFNGLGETINTEGERVPROC, GetIntegerv)                        \
  X(PFNGLGETERRORPROC, GetError) X(PFNGLVIEWPORTPROC, Viewport)                                \
  X(PFNGLCLEARCOLORPROC, ClearColor) X(PFNGLCLEARPROC, Clear) X(PFNGLENABLEPROC, Enable)       \
  X(PFNGLDISABLEPROC, Disable) X(PFNGLDEPTHFUNCPROC, DepthFunc) X(PFNGLSCISSORPROC, Scissor)    \
  X(PFN_PolygonOffset, PolygonOffset) X(PFNGLLINEWIDTHPROC, LineWidth)                    \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers) X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)    \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                                           \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers) X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer) \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)                                         \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample)                   \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)                                 \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                                   \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer) X(PFNGLREADPIXELSPROC, ReadPixels)              \
  X(PFNGLPIXELSTOREIPROC, PixelStorei) X(PFNGLREADBUFFERPROC, ReadBuffer)                      \
  X(PFNGLFINISHPROC, Finish) X(PFNGLCREATESHADERPROC, CreateShader)                            \
  X(PFNGLSHADERSOURCEPROC, ShaderSource) X(PFNGLCOMPILESHADERPROC, CompileShader)              \
  X(PFNGLGETSHADERIVPROC, GetShaderiv) X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)          \
  X(PFNGLDELETESHADERPROC, DeleteShader) X(PFNGLCREATEPROGRAMPROC, CreateProgram)              \
  X(PFNGLATTACHSHADERPROC, AttachShader) X(PFNGLLINKPROGRAMPROC, LinkProgram)                  \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv) X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)      \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram) X(PFNGLUSEPROGRAMPROC, UseProgram)                  \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                                           \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv) X(PFNGLUNIFORM3FPROC, Uniform3f)              \
  X(PFNGLUNIFORM1FPROC, Uniform1f) X(PFNGLUNIFORM1IPROC, Uniform1i)                            \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays) X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)    \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays) X(PFNGLGENBUFFERSPROC, GenBuffers)        \
  X(PFNGLBINDBUFFERPROC, BindBuffer) X(PFNGLBUFFERDATAPROC, BufferData)                        \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                                     \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                                         \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) X(PFN_DrawArrays, DrawArrays)

struct GL {
#define TV_GL_MEMBER(type, name) type name = nullptr;
  TV_GL_FUNCS(TV_GL_MEMBER)
#undef TV_GL_MEMBER
  void load() {
#define TV_GL_LOAD(type, name)                                                   \
  name = reinterpret_cast<type>(OSMesaGetProcAddress("gl" #name));               \
  if (!name) throw std::runtime_error("render: OpenGL function gl" #name " is not available from OSMesa");
    TV_GL_FUNCS(TV_GL_LOAD)
#undef TV_GL_LOAD
  }
};

const char* kFaceVS = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_view;
uniform mat4 u_proj;
out vec3 v_cam;
flat out vec3 v_normal;
flat out vec3 v_colour;
void main() {
  vec4 c = u_view * vec4(a_pos, 1.0);
  v_cam = c.xyz;
  v_normal = mat3(u_view) * a_normal;
  v_colour = a_colour;
  gl_Position = u_proj * c;
}
)";

const char* kFaceFS = R"(#version 330 core
in vec3 v_cam;
flat in vec3 v_normal;
flat in vec3 v_colour;
uniform vec3 u_light;
uniform float u_ambient;
uniform float u_diffuse;
uniform int u_ortho;
out vec4 o_colour;
void main() {
  vec3 n = normalize(v_normal);
  vec3 to_eye = u_ortho == 1 ? vec3(0.0, 0.0, 1.0) : normalize(-v_cam);
  if (dot(n, to_eye) < 0.0) n = -n;  // two-sided: cut faces are seen from either side
  float k = u_ambient + u_diffuse * max(dot(n, u_light), 0.0);
  o_colour = vec4(v_colour * k, 1.0);
}
)";

const char* kLineVS = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_view;
uniform mat4 u_proj;
void main() { gl_Position = u_proj * (u_view * vec4(a_pos, 1.0)); }
)";

const char* kLineFS = R"(#version 330 core
uniform vec3 u_colour;
out vec4 o_colour;
void main() { o_colour = vec4(u_colour, 1.0); }
)";

void to_float_matrix(const Eigen::Matrix4d& m, float out[16]) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out[4 * c + r] = static_cast<float>(m(r, c));  // column-major
}

}  // namespace

struct OffscreenRenderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> dummy = std::vector<unsigned char>(4 * 4 * 4);
  GL gl;
  GLuint face_prog = 0, line_prog = 0;
  int max_size = 0, max_samples = 1;
  // Framebuffers and vertex buffers are kept between frames of the same size: allocating a
  // multisampled 1600x1200 target costs more than drawing a 50k-triangle frame on llvmpipe.
  GLuint fbo[2] = {0, 0}, rbo[3] = {0, 0, 0};
  int fb_w = 0, fb_h = 0, fb_samples = 0;
  GLuint vao[2] = {0, 0}, vbo[2] = {0, 0};
  std::vector<float> verts;
  std::vector<std::uint8_t> rgba;

  void release_framebuffers() {
    if (fb_w == 0) return;
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl.DeleteFramebuffers(2, fbo);
    gl.DeleteRenderbuffers(3, rbo);
    fb_w = fb_h = fb_samples = 0;
  }
  // Makes (or reuses) the multisampled colour+depth target and its single-sample resolve target.
  void ensure_framebuffers(int W, int H, int samples) {
    if (W == fb_w && H == fb_h && samples == fb_samples) return;
    release_framebuffers();
    while (gl.GetError() != GL_NO_ERROR) {
    }
    gl.GenFramebuffers(2, fbo);
    gl.GenRenderbuffers(3, rbo);
    fb_w = W, fb_h = H, fb_samples = samples;
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo[0]);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rbo[0]);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, W, H);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rbo[0]);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rbo[1]);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, W, H);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rbo[1]);
    const bool ok0 = gl.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo[1]);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rbo[2]);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, W, H);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rbo[2]);
    const bool ok1 = gl.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
    if (!ok0 || !ok1 || gl.GetError() != GL_NO_ERROR) {
      release_framebuffers();
      throw InvalidInput("render: could not allocate a " + std::to_string(W) + "x" + std::to_string(H) +
                         " framebuffer (too large for this machine's memory?)");
    }
  }
  void ensure_vertex_arrays() {
    if (vao[0]) return;
    gl.GenVertexArrays(2, vao);
    gl.GenBuffers(2, vbo);
    gl.BindVertexArray(vao[0]);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    for (int a = 0; a < 3; ++a) {
      gl.VertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float), reinterpret_cast<void*>(3 * a * sizeof(float)));
      gl.EnableVertexAttribArray(a);
    }
    gl.BindVertexArray(vao[1]);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo[1]);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(0);
    gl.BindVertexArray(0);
  }
  float line_width_max = 1;
  std::string description;

  void make_current() {
    if (OSMesaGetCurrentContext() != ctx && !OSMesaMakeCurrent(ctx, dummy.data(), GL_UNSIGNED_BYTE, 4, 4))
      throw std::runtime_error("render: OSMesaMakeCurrent failed");
  }

  GLuint compile(GLenum type, const char* src) {
    GLuint s = gl.CreateShader(type);
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[2048];
      gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
      throw std::runtime_error(std::string("render: shader compile failed: ") + log);
    }
    return s;
  }
  GLuint link(const char* vs, const char* fs) {
    GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
    GLuint p = gl.CreateProgram();
    gl.AttachShader(p, v);
    gl.AttachShader(p, f);
    gl.LinkProgram(p);
    gl.DeleteShader(v);
    gl.DeleteShader(f);
    GLint ok = 0;
    gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[2048];
      gl.GetProgramInfoLog(p, sizeof log, nullptr, log);
      throw std::runtime_error(std::string("render: shader link failed: ") + log);
    }
    return p;
  }
  // The steps of render(): upload the mesh (colours from `scale`), draw faces and outlines into
  // the multisampled target, read the resolved image back (W x H RGBA, GL rows bottom-up).
  void upload(const RenderMesh& mesh, const ColorScale& scale);
  void draw(const RenderMesh& mesh, const FrameOptions& opt, const CameraMatrices& M, int W, int H, int SW);
  void read_back(int W, int H);
};

OffscreenRenderer::OffscreenRenderer() : impl_(std::make_unique<Impl>()) {
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!impl_->ctx)
    throw std::runtime_error("render: OSMesa could not create an OpenGL 3.3 core-profile context "
                             "(is libosmesa6 with llvmpipe installed?)");
  impl_->make_current();
  GL& gl = impl_->gl;
  gl.load();
  impl_->face_prog = impl_->link(kFaceVS, kFaceFS);
  impl_->line_prog = impl_->link(kLineVS, kLineFS);
  GLint rb = 0, vp[2] = {0, 0}, samples = 1;
  gl.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &rb);
  gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, vp);
  gl.GetIntegerv(GL_MAX_SAMPLES, &samples);
  int osmesa_max = 0;
  OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &osmesa_max);
  impl_->max_size = std::min({rb, vp[0], vp[1]});
  impl_->max_samples = std::max(1, samples);
  float lw[2] = {1, 1};
  reinterpret_cast<PFNGLGETFLOATVPROC>(OSMesaGetProcAddress("glGetFloatv"))(GL_ALIASED_LINE_WIDTH_RANGE, lw);
  impl_->line_width_max = lw[1];
  impl_->description = std::string(reinterpret_cast<const char*>(gl.GetString(GL_VERSION))) + " / " +
                       reinterpret_cast<const char*>(gl.GetString(GL_RENDERER));
}

OffscreenRenderer::~OffscreenRenderer() {
  if (!impl_ || !impl_->ctx) return;
  try {
    impl_->make_current();
    impl_->release_framebuffers();
    if (impl_->vao[0]) {
      impl_->gl.DeleteBuffers(2, impl_->vbo);
      impl_->gl.DeleteVertexArrays(2, impl_->vao);
    }
    impl_->gl.DeleteProgram(impl_->face_prog);
    impl_->gl.DeleteProgram(impl_->line_prog);
  } catch (...) {
  }
  OSMesaDestroyContext(impl_->ctx);
}

int OffscreenRenderer::max_size() const { return impl_->max_size; }
int OffscreenRenderer::max_samples() const { return impl_->max_samples; }
std::string OffscreenRenderer::gl_description() const { return impl_->description; }

namespace {

void check_render_input(const RenderMesh& mesh, const FrameOptions& opt_in, int max_size) {
  if (mesh.empty()) throw InvalidInput("render: nothing to draw (the view contains no faces)");
  if (mesh.tri_xyz.size() != 9 * mesh.num_triangles() || mesh.tri_normal.size() != 3 * mesh.num_triangles() ||
      mesh.edge_xyz.size() % 6 != 0)
    throw InvalidInput("render: inconsistent render mesh arrays");
  if (opt_in.width <= 0 || opt_in.height <= 0)
    throw InvalidInput("render: image size " + std::to_string(opt_in.width) + "x" + std::to_string(opt_in.height) +
                       " must be at least 1x1");
  if (opt_in.width > max_size || opt_in.height > max_size)
    throw InvalidInput("render: image size " + std::to_string(opt_in.width) + "x" +
                       std::to_string(opt_in.height) + " exceeds this OpenGL context's maximum of " +
                       std::to_string(max_size) + " per side");
}

// The supersampling factor: as asked, but within the context limits and ~40M samples per colour
// plane (clamped first so that width * ss cannot overflow an int, and the loop stays short).
int supersample_factor(const FrameOptions& opt, int max_size) {
  int ss = std::clamp(opt.supersample, 1, std::max(1, max_size / std::max(opt.width, opt.height)));
  while (ss > 1 && (opt.width * ss > max_size || opt.height * ss > max_size ||
                    double(opt.width) * opt.height * ss * ss > 40e6))
    --ss;
  return ss;
}

// The image from the read-back samples: rows flipped (GL is y up), the supersampling box-filtered away.
Image downsample(const std::vector<std::uint8_t>& rgba, int W, int H, int ss, const FrameOptions& opt) {
  Image img;
  img.width = opt.width;
  img.height = opt.height;
  img.rgb.resize(3 * static_cast<std::size_t>(opt.width) * opt.height);
  const int n = ss * ss;
  if (ss == 1) {
    for (int y = 0; y < opt.height; ++y) {
      const std::uint8_t* src = &rgba[4 * static_cast<std::size_t>(H - 1 - y) * W];
      std::uint8_t* dst = img.at(0, y);
      for (int x = 0; x < opt.width; ++x)
        dst[3 * x] = src[4 * x], dst[3 * x + 1] = src[4 * x + 1], dst[3 * x + 2] = src[4 * x + 2];
    }
  } else
    for (int y = 0; y < opt.height; ++y)
      for (int x = 0; x < opt.width; ++x) {
        int sum[3] = {0, 0, 0};
        for (int sy = 0; sy < ss; ++sy) {
          const std::size_t row = static_cast<std::size_t>(H - 1 - (y * ss + sy)) * W;
          for (int sx = 0; sx < ss; ++sx) {
            const std::uint8_t* p = &rgba[4 * (row + x * ss + sx)];
            sum[0] += p[0], sum[1] += p[1], sum[2] += p[2];
          }
        }
        std::uint8_t* q = img.at(x, y);
        for (int d = 0; d < 3; ++d) q[d] = static_cast<std::uint8_t>((sum[d] + n / 2) / n);
      }
  return img;
}

}  // namespace

void OffscreenRenderer::Impl::upload(const RenderMesh& mesh, const ColorScale& scale) {
  // Vertex data: position, normal, colour per corner (flat per triangle).
  const std::size_t T = mesh.num_triangles();
  verts.resize(T * 27);
  for (std::size_t t = 0; t < T; ++t) {
    const RGB c = scale.map(mesh.tri_value[t]);
    for (int k = 0; k < 3; ++k) {
      float* v = &verts[27 * t + 9 * k];
      for (int d = 0; d < 3; ++d) {
        v[d] = mesh.tri_xyz[9 * t + 3 * k + d];
        v[3 + d] = mesh.tri_normal[3 * t + d];
        v[6 + d] = c[d];
      }
    }
  }
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo[0]);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(float)), verts.data(), GL_STREAM_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo[1]);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.edge_xyz.size() * sizeof(float)),
                mesh.edge_xyz.empty() ? nullptr : mesh.edge_xyz.data(), GL_STREAM_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, 0);
}

void OffscreenRenderer::Impl::draw(const RenderMesh& mesh, const FrameOptions& opt, const CameraMatrices& M,
                                   int W, int H, int SW) {
  const std::size_t T = mesh.num_triangles();
  float view[16], proj[16];
  to_float_matrix(M.view, view);
  to_float_matrix(M.proj, proj);

  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo[0]);
  gl.Viewport(0, 0, W, H);
  gl.ClearColor(opt.background[0], opt.background[1], opt.background[2], 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl.Viewport(0, 0, SW, H);
  // The scene stays in its viewport: wide outlines may reach past the viewport's edge (GL clips
  // a wide line by its centre line), and the colour bar's side is drawn on the CPU afterwards.
  gl.Scissor(0, 0, SW, H);
  gl.Enable(GL_SCISSOR_TEST);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LEQUAL);
  gl.Enable(GL_MULTISAMPLE);

  // Faces, pushed slightly back so that outlines on them win the depth test.
  gl.UseProgram(face_prog);
  gl.UniformMatrix4fv(gl.GetUniformLocation(face_prog, "u_view"), 1, GL_FALSE, view);
  gl.UniformMatrix4fv(gl.GetUniformLocation(face_prog, "u_proj"), 1, GL_FALSE, proj);
  const Eigen::Vector3d L = Lighting::light_dir();
  gl.Uniform3f(gl.GetUniformLocation(face_prog, "u_light"), float(L.x()), float(L.y()), float(L.z()));
  gl.Uniform1f(gl.GetUniformLocation(face_prog, "u_ambient"), float(Lighting::ambient));
  gl.Uniform1f(gl.GetUniformLocation(face_prog, "u_diffuse"), float(Lighting::diffuse));
  gl.Uniform1i(gl.GetUniformLocation(face_prog, "u_ortho"), M.orthographic ? 1 : 0);
  // The drawn faces always bound closed, outward-oriented surfaces (the tissue's, or the kept
  // cells' in a cut-away), so back faces are hidden by front ones: culling them halves the work.
  if (opt.cull_back_faces) gl.Enable(GL_CULL_FACE);
  else gl.Disable(GL_CULL_FACE);
  gl.Enable(GL_POLYGON_OFFSET_FILL);
  gl.PolygonOffset(2.0f, 8.0f);
  gl.BindVertexArray(vao[0]);
  gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(3 * T));
  gl.Disable(GL_POLYGON_OFFSET_FILL);
  gl.Disable(GL_CULL_FACE);

  if (opt.edges && mesh.num_edges() > 0) {
    gl.UseProgram(line_prog);
    gl.UniformMatrix4fv(gl.GetUniformLocation(line_prog, "u_view"), 1, GL_FALSE, view);
    gl.UniformMatrix4fv(gl.GetUniformLocation(line_prog, "u_proj"), 1, GL_FALSE, proj);
    gl.Uniform3f(gl.GetUniformLocation(line_prog, "u_colour"), opt.edge_colour[0], opt.edge_colour[1],
                 opt.edge_colour[2]);
    const double w = std::clamp(opt.edge_width * H / 1200.0, 1.0, double(line_width_max));
    gl.LineWidth(static_cast<float>(w));
    gl.BindVertexArray(vao[1]);
    gl.DrawArrays(GL_LINES, 0, static_cast<GLsizei>(2 * mesh.num_edges()));
  }
  gl.BindVertexArray(0);
  gl.Disable(GL_SCISSOR_TEST);  // the blit below is scissored too
}

void OffscreenRenderer::Impl::read_back(int W, int H) {
  // Resolve the samples, read back, box-filter the supersampling away (rows flipped: GL is y up).
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo[0]);
  gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo[1]);
  gl.BlitFramebuffer(0, 0, W, H, 0, 0, W, H, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo[1]);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  rgba.resize(static_cast<std::size_t>(W) * H * 4);
  gl.ReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  const GLenum err = gl.GetError();
  gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
  if (err != GL_NO_ERROR) throw std::runtime_error("render: OpenGL error " + std::to_string(err) + " while drawing");
}

Image OffscreenRenderer::render(const RenderMesh& mesh, const FrameOptions& opt_in) {
  check_render_input(mesh, opt_in, impl_->max_size);
  FrameOptions opt = opt_in;
  opt.scale.resolve(mesh.tri_value.data(), mesh.tri_value.data() + mesh.tri_value.size());
  const int ss = supersample_factor(opt, impl_->max_size);
  const FrameLayout layout = frame_layout(opt);
  const int W = opt.width * ss, H = opt.height * ss, SW = layout.scene_width * ss;
  const int samples = std::clamp(opt.msaa_samples, 1, impl_->max_samples);

  const CameraMatrices M = frame_camera(opt, mesh);

  impl_->make_current();
  GL& gl = impl_->gl;
  while (gl.GetError() != GL_NO_ERROR) {
  }

  impl_->ensure_framebuffers(W, H, samples);
  impl_->ensure_vertex_arrays();
  impl_->upload(mesh, opt.scale);
  impl_->draw(mesh, opt, M, W, H, SW);
  impl_->read_back(W, H);
  Image img = downsample(impl_->rgba, W, H, ss, opt);
  draw_overlays(img, opt);
  return img;
}

void draw_overlays(Image& img, const FrameOptions& opt) {
  const FrameLayout L = frame_layout(opt);
  const int px = L.text_px;
  const TextMetrics tm = text_metrics(px);
  const float lum = 0.299f * opt.background[0] + 0.587f * opt.background[1] + 0.114f * opt.background[2];
  const RGB ink = lum > 0.5f ? RGB{0.1f, 0.1f, 0.1f} : RGB{0.95f, 0.95f, 0.95f};
  const int pad = L.text_pad;
  int y_text = pad;
  if (!opt.title.empty()) {
    draw_text(img, pad, y_text, opt.title, px, ink);
    y_text += tm.height() + px / 5;
  }
  if (opt.time) draw_text(img, pad, y_text, "$t$ = " + format_number(*opt.time), px, ink);

  if (opt.colorbar && opt.scale.kind == ColorMapKind::Categorical && !opt.colorbar_label.empty()) {
    draw_text(img, opt.width - pad - text_width(opt.colorbar_label, px), pad, opt.colorbar_label, px, ink);
    return;
  }
  if (!opt.colorbar || opt.scale.kind == ColorMapKind::Categorical || L.bar_y1 <= L.bar_y0) return;
  const double lo = opt.scale.bar_lo(), hi = opt.scale.bar_hi();
  const int h = L.bar_y1 - L.bar_y0;
  for (int y = L.bar_y0; y < L.bar_y1; ++y) {
    const double t = 1.0 - (y - L.bar_y0 + 0.5) / h;  // top = hi
    fill_rect(img, L.bar_x0, y, L.bar_x1, y + 1, opt.scale.map(lo + t * (hi - lo)));
  }
  const int b = std::max(1, px / 12);  // frame
  fill_rect(img, L.bar_x0 - b, L.bar_y0 - b, L.bar_x1 + b, L.bar_y0, ink);
  fill_rect(img, L.bar_x0 - b, L.bar_y1, L.bar_x1 + b, L.bar_y1 + b, ink);
  fill_rect(img, L.bar_x0 - b, L.bar_y0, L.bar_x0, L.bar_y1, ink);
  fill_rect(img, L.bar_x1, L.bar_y0, L.bar_x1 + b, L.bar_y1, ink);
  // Ticks and labels at top, middle, bottom; a label's digits are centred on its tick.
  const int tick = std::max(2, px / 4);
  const int tx = L.bar_x1 + b + tick + std::max(2, px / 3);
  for (int k = 0; k < 3; ++k) {
    const double v = k == 0 ? hi : k == 1 ? 0.5 * (lo + hi) : lo;
    const int y = k == 0 ? L.bar_y0 : k == 1 ? (L.bar_y0 + L.bar_y1) / 2 : L.bar_y1;
    fill_rect(img, L.bar_x1, y - b / 2, L.bar_x1 + b + tick, y - b / 2 + b, ink);
    draw_text(img, tx, y + tm.cap / 2 - tm.ascent, format_number(v), px, ink);
  }
  if (!opt.colorbar_label.empty()) {
    // Above the bar and its top tick label, right-aligned to the image; shrunk only when it
    // would not fit in the image at all.
    int lpx = px;
    while (lpx > 6 && text_width(opt.colorbar_label, lpx) > opt.width - 2 * pad) --lpx;
    const TextMetrics lm = text_metrics(lpx);
    const int x = std::max(0, std::min(L.bar_x0, opt.width - pad - text_width(opt.colorbar_label, lpx)));
    const int y = L.bar_y0 - tm.cap / 2 - px / 3 - lm.height();
    draw_text(img, x, std::max(0, y), opt.colorbar_label, lpx, ink);
  }
}

OffscreenRenderer& thread_renderer() {
  thread_local OffscreenRenderer r;
  return r;
}

void render_png(const RenderMesh& mesh, const FrameOptions& opt, const std::string& path) {
  write_png(path, thread_renderer().render(mesh, opt));
}

void write_png(const std::string& path, const Image& img) {
  if (img.width <= 0 || img.height <= 0 || img.rgb.size() != 3 * std::size_t(img.width) * img.height)
    throw std::runtime_error("write_png: bad image for " + path);
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw WriteError("cannot write '" + path + "' (cannot open '" + tmp + "')");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    std::remove(tmp.c_str());
    throw WriteError("cannot write PNG '" + path + "'");
  }
  png_init_io(png, f);
  png_set_compression_level(png, 3);  // fast; frames are written often
  png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) png_write_row(png, const_cast<png_bytep>(img.at(0, y)));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  detail::close_and_rename(f, tmp, path);
}

Image read_png(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ReadError("cannot open PNG '" + path + "'");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  Image img;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    throw ReadError("'" + path + "' is not a readable PNG");
  }
  png_init_io(png, f);
  png_read_info(png, info);
  png_set_strip_16(png);
  png_set_palette_to_rgb(png);
  png_set_gray_to_rgb(png);
  png_set_strip_alpha(png);
  png_read_update_info(png, info);
  img.width = static_cast<int>(png_get_image_width(png, info));
  img.height = static_cast<int>(png_get_image_height(png, info));
  if (png_get_rowbytes(png, info) != 3 * static_cast<std::size_t>(img.width)) longjmp(png_jmpbuf(png), 1);
  img.rgb.resize(3 * static_cast<std::size_t>(img.width) * img.height);
  for (int y = 0; y < img.height; ++y) png_read_row(png, img.at(0, y), nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  return img;
}

}  // namespace tv::render
