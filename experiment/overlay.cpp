#include "experiment/overlay.hpp"

#include <SDL_ttf.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <tuple>
#include <vector>

#include "core/error.hpp"
#include "stimuli/gl_api.hpp"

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
uniform sampler2D plane_u, plane_v;     // textured == 3: a video frame, glyphs holding Y'
uniform int chroma, full_range, bt709;  // chroma 0: neutral (grey)
out vec4 out_colour;
void main() {
  if (textured == 2) {  // an image: its own colours
    out_colour = vec4(texture(glyphs, uv).rgb, 1.0);
    return;
  }
  if (textured == 3) {  // Y'CbCr 4:2:0 → RGB, as FFmpeg converts
    float y = texture(glyphs, uv).r;
    vec2 c = chroma == 1 ? vec2(texture(plane_u, uv).r, texture(plane_v, uv).r) - 128.0 / 255.0 : vec2(0.0);
    if (full_range == 0) {
      y = (y - 16.0 / 255.0) * (255.0 / 219.0);
      c *= 255.0 / 224.0;
    }
    float kr = bt709 == 1 ? 0.2126 : 0.299, kb = bt709 == 1 ? 0.0722 : 0.114;
    float r = y + 2.0 * (1.0 - kr) * c.y, b = y + 2.0 * (1.0 - kb) * c.x;
    float g = (y - kr * r - kb * b) / (1.0 - kr - kb);
    out_colour = vec4(clamp(vec3(r, g, b), 0.0, 1.0), 1.0);
    return;
  }
  float a = textured == 1 ? texture(glyphs, uv).a : 1.0;
  out_colour = vec4(colour.rgb, colour.a * a);
})";

struct Texture {
  GLuint id = 0;
  int width = 0, height = 0;
};

// ---- text layout (SDL_ttf metrics only; no GL) --------------------------------------------

int text_width(TTF_Font* font, const std::string& s) {
  int w = 0, h = 0;
  if (s.empty() || TTF_SizeUTF8(font, s.c_str(), &w, &h) != 0) return 0;
  return w;
}

// Byte length of the UTF-8 sequence starting with `c`.
std::size_t utf8_length(unsigned char c) {
  return c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
}

// `utf8` as lines no wider than `max_width`: split at '\n', wrapped at spaces; a word wider than
// a line is broken between characters.
std::vector<std::string> wrap_lines(TTF_Font* font, const std::string& utf8, float max_width) {
  std::vector<std::string> out;
  std::istringstream paragraphs(utf8);
  for (std::string paragraph; std::getline(paragraphs, paragraph);) {
    std::string line;
    std::istringstream words(paragraph);
    for (std::string word; words >> word;) {
      std::string candidate = line.empty() ? word : line + " " + word;
      if (text_width(font, candidate) <= max_width) {
        line = std::move(candidate);
        continue;
      }
      if (!line.empty()) out.push_back(std::move(line));
      line.clear();
      // The word alone, broken between characters where it is wider than a line.
      while (text_width(font, word) > max_width) {
        std::size_t cut =
            std::min(word.size(),
                     utf8_length(static_cast<unsigned char>(word[0])));  // one character at least
        while (cut < word.size()) {
          std::size_t next =
              std::min(word.size(), cut + utf8_length(static_cast<unsigned char>(word[cut])));
          if (text_width(font, word.substr(0, next)) > max_width) break;
          cut = next;
        }
        out.push_back(word.substr(0, cut));
        word.erase(0, cut);
      }
      line = word;
    }
    out.push_back(line);  // an empty paragraph is an empty line
  }
  return out;
}

template <class FontOf>
Overlay::Fit fit_with(FontOf&& font_of, const std::string& utf8, int preferred_px, int min_px,
                      float max_width, float max_height) {
  Overlay::Fit f;
  min_px = std::max(1, std::min(min_px, preferred_px));
  for (int px = std::max(1, preferred_px); px >= min_px; --px) {
    TTF_Font* font = font_of(px);
    f.pixel_size = px;
    f.height = static_cast<float>(wrap_lines(font, utf8, max_width).size()) *
               static_cast<float>(TTF_FontLineSkip(font));
    if (f.height <= max_height) {
      f.fits = true;
      break;
    }
  }
  return f;
}

void start_ttf() {
  if (TTF_WasInit() == 0 && TTF_Init() != 0)
    throw Error(std::string("cannot start SDL_ttf: ") + TTF_GetError());
}

}  // namespace

std::string default_font_path() {
  for (const char* p :
       {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"})
    if (std::filesystem::exists(p)) return p;
  throw Error("no DejaVu Sans font found (apt-get install fonts-dejavu-core)");
}

struct Overlay::Impl {
  Gl gl;
  std::string font_path;
  std::map<int, TTF_Font*> fonts;
  std::map<std::pair<int, std::string>, Texture> cache;
  std::map<std::tuple<int, int, std::string>, std::vector<std::string>>
      wrapped;  // (size, width, text) → lines
  GLuint program = 0, vao = 0, vbo = 0, frame_texture = 0;
  GLuint planes[3] = {0, 0, 0};  // a video frame's Y', Cb, Cr
  int plane_width[3] = {0, 0, 0}, plane_height[3] = {0, 0, 0};
  PFNGLTEXSUBIMAGE2DPROC tex_sub_image = nullptr;
  GLint u_origin = -1, u_size = -1, u_screen = -1, u_colour = -1, u_textured = -1, u_glyphs = -1;
  GLint u_plane_u = -1, u_plane_v = -1, u_chroma = -1, u_full_range = -1, u_bt709 = -1;
  int width = 0, height = 0;

  Impl(GlProcLoader loader, std::string font) : gl(loader), font_path(std::move(font)) {
    start_ttf();
    tex_sub_image = reinterpret_cast<PFNGLTEXSUBIMAGE2DPROC>(loader("glTexSubImage2D"));
    if (!tex_sub_image) throw Error("OpenGL entry point glTexSubImage2D is missing");
    program = gl.link_program(kVertex, kFragment, "overlay");
    u_plane_u = gl.GetUniformLocation(program, "plane_u");
    u_plane_v = gl.GetUniformLocation(program, "plane_v");
    u_chroma = gl.GetUniformLocation(program, "chroma");
    u_full_range = gl.GetUniformLocation(program, "full_range");
    u_bt709 = gl.GetUniformLocation(program, "bt709");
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
    for (GLuint& t : planes)
      if (t) gl.DeleteTextures(1, &t);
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

  const std::vector<std::string>& lines(const std::string& text, int size, float max_width) {
    auto key = std::make_tuple(size, static_cast<int>(max_width), text);
    auto it = wrapped.find(key);
    if (it != wrapped.end()) return it->second;
    if (wrapped.size() > 256) wrapped.clear();
    return wrapped[key] = wrap_lines(font(size), text, std::floor(max_width));
  }

  const Texture& glyphs(const std::string& line, int size) {
    auto key = std::make_pair(size, line);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    SDL_Surface* rendered =
        TTF_RenderUTF8_Blended(font(size), line.c_str(), SDL_Color{255, 255, 255, 255});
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
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, t.width, t.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                  rgba->pixels);
    gl.PixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    SDL_FreeSurface(rgba);
    return cache[key] = t;
  }

  void quad(float x, float y, float w, float h, const Rgba& c, bool textured,
            bool full_colour = false, int mode = -1) {
    gl.UseProgram(program);
    gl.Uniform2f(u_origin, x, y);
    gl.Uniform2f(u_size, w, h);
    gl.Uniform2f(u_screen, static_cast<float>(width), static_cast<float>(height));
    gl.Uniform4f(u_colour, c.r, c.g, c.b, c.a);
    gl.Uniform1i(u_textured, mode >= 0 ? mode : full_colour ? 2 : textured ? 1 : 0);
    gl.Uniform1i(u_glyphs, 0);
    gl.BindVertexArray(vao);
    gl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    gl.BindVertexArray(0);
  }
};

Overlay::Overlay(GlProcLoader loader, const std::string& font_path)
    : impl_(std::make_unique<Impl>(loader, font_path)) {}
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

void Overlay::rect(float x, float y, float w, float h, const Rgba& colour) {
  impl_->quad(x, y, w, h, colour, false);
}

void Overlay::outline(float x, float y, float w, float h, float t, const Rgba& c) {
  rect(x, y, w, t, c);
  rect(x, y + h - t, w, t, c);
  rect(x, y, t, h, c);
  rect(x + w - t, y, t, h, c);
}

float text_margin(int width) {
  return std::max(2.0f, std::ceil(0.03f * static_cast<float>(width)));
}

Overlay::Fit fit_text(const std::string& font_path, const std::string& utf8, int preferred_px,
                      int min_px, float max_width, float max_height) {
  start_ttf();
  std::map<int, TTF_Font*> fonts;
  auto font_of = [&](int px) {
    TTF_Font*& f = fonts[px];
    if (!f && !(f = TTF_OpenFont(font_path.c_str(), px)))
      throw Error("cannot open font " + font_path + ": " + TTF_GetError());
    return f;
  };
  try {
    Overlay::Fit f = fit_with(font_of, utf8, preferred_px, min_px, max_width, max_height);
    for (auto& [px, font] : fonts) TTF_CloseFont(font);
    return f;
  } catch (...) {
    for (auto& [px, font] : fonts)
      if (font) TTF_CloseFont(font);
    throw;
  }
}

Overlay::Fit Overlay::fit(const std::string& utf8, int preferred_px, int min_px, float max_width,
                          float max_height) {
  return fit_with([this](int px) { return impl_->font(px); }, utf8, preferred_px, min_px, max_width,
                  max_height);
}

float Overlay::text(const std::string& utf8, float x, float y, int size, const Rgba& colour,
                    float max_width) {
  size = std::max(1, size);
  const float screen = static_cast<float>(impl_->width);
  const float room = 2 * (std::min(x, screen - x) - text_margin(impl_->width));
  max_width = std::max(1.0f, max_width > 0 ? std::min(max_width, room) : room);
  float top = y;
  float line_height = static_cast<float>(TTF_FontLineSkip(impl_->font(size)));
  for (const std::string& line : impl_->lines(utf8, size, max_width)) {
    if (!line.empty()) {
      const Texture& t = impl_->glyphs(line, size);
      float left = x - static_cast<float>(t.width) / 2.0f;
      impl_->gl.BindTexture(GL_TEXTURE_2D, t.id);
      impl_->quad(std::round(left), std::round(top), static_cast<float>(t.width),
                  static_cast<float>(t.height), colour, true);
    }
    top += line_height;
  }
  return top - y;
}

void Overlay::image(const std::uint8_t* rgba, int width, int height, float x, float y, float w,
                    float h) {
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

void Overlay::video_frame(const DecodedVideo& video, std::size_t index, float x, float y, float w,
                          float h) {
  auto& gl = impl_->gl;
  const DecodedVideo::Frame& f = video.frames.at(index);
  const bool chroma = !f.u.empty();
  const std::uint8_t* data[3] = {f.y.data(), chroma ? f.u.data() : nullptr,
                                 chroma ? f.v.data() : nullptr};
  const int pw[3] = {video.width, video.chroma_width, video.chroma_width};
  const int ph[3] = {video.height, video.chroma_height, video.chroma_height};
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int p = 0; p < 3; ++p) {
    gl.ActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(p));
    if (!impl_->planes[p]) {
      gl.GenTextures(1, &impl_->planes[p]);
      gl.BindTexture(GL_TEXTURE_2D, impl_->planes[p]);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    gl.BindTexture(GL_TEXTURE_2D, impl_->planes[p]);
    if (!data[p]) continue;  // neutral chroma: the shader does not read it
    if (impl_->plane_width[p] != pw[p] || impl_->plane_height[p] != ph[p]) {
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, pw[p], ph[p], 0, GL_RED, GL_UNSIGNED_BYTE, data[p]);
      impl_->plane_width[p] = pw[p];
      impl_->plane_height[p] = ph[p];
    } else {
      impl_->tex_sub_image(GL_TEXTURE_2D, 0, 0, 0, pw[p], ph[p], GL_RED, GL_UNSIGNED_BYTE, data[p]);
    }
  }
  gl.ActiveTexture(GL_TEXTURE0);
  gl.UseProgram(impl_->program);
  gl.Uniform1i(impl_->u_plane_u, 1);
  gl.Uniform1i(impl_->u_plane_v, 2);
  gl.Uniform1i(impl_->u_chroma, chroma ? 1 : 0);
  gl.Uniform1i(impl_->u_full_range, video.full_range ? 1 : 0);
  gl.Uniform1i(impl_->u_bt709, video.bt709 ? 1 : 0);
  impl_->quad(x, y, w, h, {1, 1, 1, 1}, false, false, 3);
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
    std::copy_n(&flipped[static_cast<std::size_t>(height - 1 - y) * row], row,
                &img.rgba[static_cast<std::size_t>(y) * row]);
  return img;
}

}  // namespace natlab::experiment
