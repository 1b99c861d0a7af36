#include "stimuli/gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <cairo.h>

#include <cstring>
#include <string>

#include "core/error.hpp"
#include "stimuli/gl_api.hpp"

namespace natlab {

namespace {

std::string egl_error(const std::string& what) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04x", eglGetError());
  return what + " (EGL error " + buf + ")";
}

void* egl_loader(const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); }

// The process's EGL surfaceless display, initialised once and shared by every context.
// It is never terminated: eglTerminate would pull the display from under contexts that other
// threads still use (an EGL display handle is per platform, not per caller).
EGLDisplay shared_display() {
  static const EGLDisplay dpy = [] {
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) throw Error("EGL has no eglGetPlatformDisplayEXT (need Mesa's EGL)");
    EGLDisplay d =
        get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d == EGL_NO_DISPLAY) throw Error(egl_error("cannot open the EGL surfaceless display"));
    EGLint major = 0, minor = 0;
    if (!eglInitialize(d, &major, &minor)) throw Error(egl_error("cannot initialise EGL"));
    return d;
  }();
  return dpy;
}

// Owns an EGL context and makes it current for its lifetime.
struct EglContext {
  EGLDisplay dpy;
  EGLContext ctx = EGL_NO_CONTEXT;
  explicit EglContext(EGLDisplay d) : dpy(d) {
    if (!eglBindAPI(EGL_OPENGL_API)) throw Error(egl_error("EGL cannot bind the OpenGL API"));
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                     EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (!eglChooseConfig(dpy, config_attribs, &config, 1, &n) || n < 1) {
      const EGLint any[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      if (!eglChooseConfig(dpy, any, &config, 1, &n) || n < 1)
        throw Error(egl_error("no EGL config for OpenGL"));
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      3,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, context_attribs);
    if (ctx == EGL_NO_CONTEXT) throw Error(egl_error("cannot create an OpenGL 3.3 core context"));
    make_current();
  }
  void make_current() {
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx))
      throw Error(egl_error("cannot make the EGL context current"));
  }
  ~EglContext() {
    if (ctx != EGL_NO_CONTEXT) {
      eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(dpy, ctx);
    }
  }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
};

// Owns a framebuffer with one colour renderbuffer (multisampled when samples > 0).
struct Framebuffer {
  const detail::GlApi& gl;
  GLuint fbo = 0, colour = 0;
  Framebuffer(const detail::GlApi& api, int w, int h, int samples) : gl(api) {
    gl.GenFramebuffers(1, &fbo);
    gl.GenRenderbuffers(1, &colour);
    gl.BindRenderbuffer(GL_RENDERBUFFER, colour);
    if (samples > 0)
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    else
      gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
    GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      release();
      throw Error("offscreen framebuffer " + std::to_string(w) + "x" + std::to_string(h) +
                  " with " + std::to_string(samples) + " samples is incomplete");
    }
  }
  void release() noexcept {
    if (colour) gl.DeleteRenderbuffers(1, &colour);
    if (fbo) gl.DeleteFramebuffers(1, &fbo);
    colour = fbo = 0;
  }
  ~Framebuffer() { release(); }
  Framebuffer(const Framebuffer&) = delete;
  Framebuffer& operator=(const Framebuffer&) = delete;
};

}  // namespace

struct HeadlessGlContext::Impl {
  int width, height, samples;
  EglContext context{shared_display()};
  detail::GlApi gl{egl_loader};
  std::unique_ptr<Framebuffer> draw_fb, resolve_fb;
  std::vector<std::uint8_t> bottom_up;

  Impl(int w, int h, int s) : width(w), height(h), samples(s) {
    if (w <= 0 || h <= 0) throw Error("offscreen size must be positive");
    GLint max_samples = 0;
    gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
    if (samples > max_samples) samples = max_samples;
    draw_fb = std::make_unique<Framebuffer>(gl, w, h, samples);
    if (samples > 0) resolve_fb = std::make_unique<Framebuffer>(gl, w, h, 0);
    gl.check("creating the offscreen framebuffer");
  }
  ~Impl() {
    // GL objects go before the context.
    resolve_fb.reset();
    draw_fb.reset();
  }
};

HeadlessGlContext::HeadlessGlContext(int width, int height, int samples)
    : impl_(std::make_unique<Impl>(width, height, samples)) {}
HeadlessGlContext::~HeadlessGlContext() = default;
int HeadlessGlContext::width() const { return impl_->width; }
int HeadlessGlContext::height() const { return impl_->height; }
int HeadlessGlContext::samples() const { return impl_->samples; }
GlProcLoader HeadlessGlContext::loader() { return egl_loader; }

void HeadlessGlContext::bind() {
  impl_->context.make_current();
  impl_->gl.BindFramebuffer(GL_FRAMEBUFFER, impl_->draw_fb->fbo);
  impl_->gl.Viewport(0, 0, impl_->width, impl_->height);
}

void HeadlessGlContext::read(Image& out) {
  auto& gl = impl_->gl;
  int w = impl_->width, h = impl_->height;
  GLuint src = impl_->draw_fb->fbo;
  if (impl_->resolve_fb) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, impl_->draw_fb->fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, impl_->resolve_fb->fbo);
    gl.BlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    src = impl_->resolve_fb->fbo;
  }
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, src);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  std::size_t row = static_cast<std::size_t>(w) * 4;
  impl_->bottom_up.resize(row * static_cast<std::size_t>(h));
  gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, impl_->bottom_up.data());
  gl.BindFramebuffer(GL_FRAMEBUFFER, impl_->draw_fb->fbo);
  gl.check("reading the offscreen framebuffer");
  out.width = w, out.height = h;
  out.rgba.resize(row * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    std::memcpy(&out.rgba[row * static_cast<std::size_t>(y)],
                &impl_->bottom_up[row * static_cast<std::size_t>(h - 1 - y)], row);
}

Image render_frame(const Motion& motion, int frame, const CameraOptions& camera,
                   const RenderStyle& style) {
  style.validate();
  camera.validate();
  HeadlessGlContext ctx(style.width, style.height, style.samples);
  StickFigureRenderer renderer(HeadlessGlContext::loader());
  ctx.bind();
  renderer.draw(motion, frame, camera, style, style.width, style.height);
  Image img;
  ctx.read(img);
  return img;
}

namespace {
struct CairoSurface {
  cairo_surface_t* s;
  explicit CairoSurface(cairo_surface_t* surface) : s(surface) {}
  ~CairoSurface() { cairo_surface_destroy(s); }
  CairoSurface(const CairoSurface&) = delete;
  CairoSurface& operator=(const CairoSurface&) = delete;
};
}  // namespace

void write_png(const std::string& path, const Image& image) {
  CairoSurface surf(cairo_image_surface_create(CAIRO_FORMAT_RGB24, image.width, image.height));
  if (cairo_surface_status(surf.s) != CAIRO_STATUS_SUCCESS)
    throw Error("cannot create a " + std::to_string(image.width) + "x" +
                std::to_string(image.height) + " image");
  cairo_surface_flush(surf.s);
  unsigned char* data = cairo_image_surface_get_data(surf.s);
  int stride = cairo_image_surface_get_stride(surf.s);
  for (int y = 0; y < image.height; ++y) {
    auto* dst = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride);
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.pixel(x, y);
      dst[x] = (0xFFu << 24) | (std::uint32_t(p[0]) << 16) | (std::uint32_t(p[1]) << 8) | p[2];
    }
  }
  cairo_surface_mark_dirty(surf.s);
  cairo_status_t st = cairo_surface_write_to_png(surf.s, path.c_str());
  if (st != CAIRO_STATUS_SUCCESS)
    throw Error("cannot write " + path + ": " + cairo_status_to_string(st));
}

Image read_png(const std::string& path) {
  CairoSurface surf(cairo_image_surface_create_from_png(path.c_str()));
  if (cairo_surface_status(surf.s) != CAIRO_STATUS_SUCCESS)
    throw Error("cannot read " + path + ": " +
                cairo_status_to_string(cairo_surface_status(surf.s)));
  cairo_format_t fmt = cairo_image_surface_get_format(surf.s);
  if (fmt != CAIRO_FORMAT_RGB24 && fmt != CAIRO_FORMAT_ARGB32)
    throw Error(path + ": unsupported PNG pixel format");
  Image img;
  img.width = cairo_image_surface_get_width(surf.s);
  img.height = cairo_image_surface_get_height(surf.s);
  img.rgba.resize(static_cast<std::size_t>(img.width) * img.height * 4);
  const unsigned char* data = cairo_image_surface_get_data(surf.s);
  int stride = cairo_image_surface_get_stride(surf.s);
  for (int y = 0; y < img.height; ++y) {
    const auto* src =
        reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride);
    for (int x = 0; x < img.width; ++x) {
      std::uint32_t v = src[x];
      std::uint8_t* d = &img.rgba[(static_cast<std::size_t>(y) * img.width + x) * 4];
      d[0] = (v >> 16) & 0xFF, d[1] = (v >> 8) & 0xFF, d[2] = v & 0xFF;
      d[3] = fmt == CAIRO_FORMAT_ARGB32 ? (v >> 24) & 0xFF : 0xFF;
    }
  }
  return img;
}

}  // namespace natlab
