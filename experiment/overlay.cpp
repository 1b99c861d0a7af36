#include "experiment/overlay.hpp"

#include <SDL_ttf.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "stimuli/render_gl.hpp"

namespace natlab::experiment {
namespace {

// The GL entry points, loaded from the context owner's loader (the same table the renderer uses).
using Gl = natlab::detail::GlApi;

const char* kVertex = R"(
layout(location = 0) in vec2 corner;   // 0..1
uniform vec2 origin, size, screen;     // pixels
out vec2 uv;
void main() {
  vec2 p = origin + corner * size;
  gl_Position = vec4(p.x / screen.x * 2.0 - 1.0, 1.0 - p.y / screen.y * 2.0, 0.0, 1.0);
  uv = corner;
})";

const char* kFragment = R"(
in vec2 uv;
uniform vec4 colour;
uniform int textured;
uniform sampler2D glyphs;
out vec4 out_colour;
void main() {
  if (textured == 2) {  // an image: its own colours
    out_colour = vec4(texture(glyphs, uv).rgb, 1.0);
    return;
  }
  float a = textured == 1 ? texture(glyphs, uv).a : 1.0;
  out_colour = vec4(colour.rgb, colour.a * a);
})";

struct Texture {
  GLuint id = 0;
  int width = 0, height = 0;
};

}  // namespace

std::string default_font_path() {
  for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"})
    if (std::filesystem::exists(p)) return p;
  throw Error("no DejaVu Sans font found (apt-get install fonts-dejavu-core)");
}

struct Overlay::Impl {
  Gl gl;
  std::string font_path;
  std::map<int, TTF_Font*> fonts;
  std::map<std::pair<int, std::string>, Texture> cache;
  GLuint program = 0, vao = 0, vbo = 0, frame_texture = 0;
  GLint u_origin = -1, u_size = -1, u_screen = -1, u_colour = -1, u_textured = -1, u_glyphs = -1;
  int width = 0, height = 0;

  Impl(GlProcLoader loader, std::string font) : gl(loader), font_path(std::move(font)) {
    if (TTF_WasInit() == 0 && TTF_Init() != 0) throw Error(std::string("cannot start SDL_ttf: ") + TTF_GetError());
    program = gl.link_program(kVertex, kFragment, "overlay");
    u_origin = gl.GetUniformLocation(program, "origin");
    u_size = gl.GetUniformLocation(program, "size");
    u_screen = gl.GetUniformLocation(program, "screen");
    u_colour = gl.GetUniformLocation(program, "colour");
    u_textured = gl.GetUniformLocation(program, "textured");
    u_glyphs = gl.GetUniformLocation(program, "glyphs");
    const float corners[] = {0, 0, 1, 0, 0, 1, 1, 1};
    gl.GenVertexArrays(1, &vao);
    gl.BindVertexArray(vao);
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
    gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    gl.EnableVertexAttribArray(0);
    gl.BindVertexArray(0);
  }

  ~Impl() {
    for (auto& [key, t] : cache) gl.DeleteTextures(1, &t.id);
    if (frame_texture) gl.DeleteTextures(1, &frame_texture);
    for (auto& [size, f] : fonts) TTF_CloseFont(f);
    gl.DeleteBuffers(1, &vbo);
    gl.DeleteVertexArrays(1, &vao);
    gl.DeleteProgram(program);
  }

  TTF_Font* font(int size) {
    auto it = fonts.find(size);
    if (it != fonts.end()) return it->second;
    TTF_Font* f = TTF_OpenFont(font_path.c_str(), size);
    if (!f) throw Error("cannot open font " + font_path + ": " + TTF_GetError());
    return fonts[size] = f;
  }

  const Texture& glyphs(const std::string& line, int size) {
    auto key = std::make_pair(size, line);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    SDL_Surface* rendered = TTF_RenderUTF8_Blended(font(size), line.c_str(), SDL_Color{255, 255, 255, 255});
    if (!rendered) throw Error(std::string("cannot render text: ") + TTF_GetError());
    SDL_Surface* rgba = SDL_ConvertSurfaceFormat(rendered, SDL_PIXELFORMAT_ABGR8888, 0);
    SDL_FreeSurface(rendered);
    if (!rgba) throw Error(std::string("cannot convert text surface: ") + SDL_GetError());
    Texture t;
    t.width = rgba->w;
    t.height = rgba->h;
    gl.GenTextures(1, &t.id);
    gl.BindTexture(GL_TEXTURE_2D, t.id);
    gl.PixelStorei(GL_UNPACK_ROW_LENGTH, rgba->pitch / 4);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, t.width, t.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba->pixels);
    gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    SDL_FreeSurface(rgba);
    return cache[key] = t;
  }

  void quad(float x, float y, float w, float h, const Rgba& c, bool textured, bool full_colour = false) {
    gl.UseProgram(program);
    gl.Uniform2f(u_origin, x, y);
    gl.Uniform2f(u_size, w, h);
    gl.Uniform2f(u_screen, static_cast<float>(width), static_cast<float>(height));
    gl.Uniform4f(u_colour, c.r, c.g, c.b, c.a);
    gl.Uniform1i(u_textured, full_colour ? 2 : textured ? 1 : 0);
    gl.Uniform1i(u_glyphs, 0);
    gl.BindVertexArray(vao);
    gl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    gl.BindVertexArray(0);
  }
};

Overlay::Overlay(GlProcLoader loader, const std::string& font_path) : impl_(std::make_unique<Impl>(loader, font_path)) {}
Overlay::~Overlay() = default;

void Overlay::begin(int width, int height) {
  impl_->width = width;
  impl_->height = height;
  impl_->gl.Viewport(0, 0, width, height);
  impl_->gl.Enable(GL_BLEND);
  impl_->gl.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  impl_->gl.ActiveTexture(GL_TEXTURE0);
}

void Overlay::clear(const Rgb& c) {
  impl_->gl.ClearColor(c.r, c.g, c.b, 1.0f);
  impl_->gl.Clear(GL_COLOR_BUFFER_BIT);
}

void Overlay::rect(float x, float y, float w, float h, const Rgba& colour) { impl_->quad(x, y, w, h, colour, false); }

void Overlay::outline(float x, float y, float w, float h, float t, const Rgba& c) {
  rect(x, y, w, t, c);
  rect(x, y + h - t, w, t, c);
  rect(x, y, t, h, c);
  rect(x + w - t, y, t, h, c);
}

float Overlay::text(const std::string& utf8, float x, float y, int size, const Rgba& colour) {
  std::istringstream lines(utf8);
  std::string line;
  float top = y;
  float line_height = static_cast<float>(TTF_FontLineSkip(impl_->font(size)));
  while (std::getline(lines, line)) {
    if (!line.empty()) {
      const Texture& t = impl_->glyphs(line, size);
      float left = x - static_cast<float>(t.width) / 2.0f;
      impl_->gl.BindTexture(GL_TEXTURE_2D, t.id);
      impl_->quad(std::round(left), std::round(top), static_cast<float>(t.width), static_cast<float>(t.height), colour, true);
    }
    top += line_height;
  }
  return top - y;
}

void Overlay::image(const std::uint8_t* rgba, int width, int height, float x, float y, float w, float h) {
  auto& gl = impl_->gl;
  if (!impl_->frame_texture) {
    gl.GenTextures(1, &impl_->frame_texture);
    gl.BindTexture(GL_TEXTURE_2D, impl_->frame_texture);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  gl.BindTexture(GL_TEXTURE_2D, impl_->frame_texture);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
  impl_->quad(x, y, w, h, {1, 1, 1, 1}, true, true);
}

Image Overlay::read_screen(int width, int height) {
  Image img;
  img.width = width;
  img.height = height;
  img.rgba.resize(static_cast<std::size_t>(width) * height * 4);
  std::vector<std::uint8_t> flipped(img.rgba.size());
  impl_->gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  impl_->gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, flipped.data());
  std::size_t row = static_cast<std::size_t>(width) * 4;
  for (int y = 0; y < height; ++y)
    std::copy_n(&flipped[static_cast<std::size_t>(height - 1 - y) * row], row, &img.rgba[static_cast<std::size_t>(y) * row]);
  return img;
}

}  // namespace natlab::experiment
