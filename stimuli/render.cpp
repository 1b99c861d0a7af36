#include "stimuli/render.hpp"

#include <cmath>
#include <cstring>
#include <vector>

#include "core/error.hpp"
#include "stimuli/render_gl.hpp"

namespace natlab {

namespace detail {

GlApi::GlApi(GlProcLoader loader) {
  if (!loader) throw Error("no GL loader given");
#define NATLAB_GL_LOAD(type, name)                                                        \
  name = reinterpret_cast<type>(loader("gl" #name));                                      \
  if (!name) throw Error("OpenGL entry point gl" #name " is missing (need OpenGL 3.3)");
  NATLAB_GL_FUNCTIONS(NATLAB_GL_LOAD)
#undef NATLAB_GL_LOAD
}

void GlApi::check(const std::string& what) const {
  GLenum e = GetError();
  if (e != GL_NO_ERROR) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%04x", e);
    throw Error(what + ": GL error " + buf);
  }
}

}  // namespace detail

Rgb parse_colour(const std::string& hex) {
  auto bad = [&] { return Error("colour '" + hex + "' is not of the form #rrggbb"); };
  if (hex.size() != 7 || hex[0] != '#') throw bad();
  int v[3];
  for (int i = 0; i < 3; ++i) {
    int x = 0;
    for (int k = 0; k < 2; ++k) {
      char c = hex[static_cast<std::size_t>(1 + 2 * i + k)];
      int d = (c >= '0' && c <= '9') ? c - '0' : (c >= 'a' && c <= 'f') ? c - 'a' + 10 : (c >= 'A' && c <= 'F') ? c - 'A' + 10 : -1;
      if (d < 0) throw bad();
      x = x * 16 + d;
    }
    v[i] = x;
  }
  return {v[0] / 255.0f, v[1] / 255.0f, v[2] / 255.0f};
}

void RenderStyle::validate() const {
  if (width < 16 || height < 16 || width > 8192 || height > 8192) throw Error("image size must be 16..8192 pixels");
  if (width % 2 || height % 2) throw Error("image width and height must be even (yuv420p video)");
  if (samples < 0 || samples > 16) throw Error("samples must be 0..16");
  if (!(bone_width_px > 0 && bone_width_px < 200)) throw Error("bone width must be in (0, 200) pixels");
  if (!(head_diameter_px >= 0 && head_diameter_px < 400)) throw Error("head diameter must be in [0, 400) pixels");
  if (!(floor_width_px > 0 && floor_width_px < 200)) throw Error("floor width must be in (0, 200) pixels");
}

namespace {

using Mat4 = std::array<double, 16>;  // column-major

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[static_cast<std::size_t>(k * 4 + row)] * b[static_cast<std::size_t>(c * 4 + k)];
      r[static_cast<std::size_t>(c * 4 + row)] = s;
    }
  return r;
}

Vec3 normalised(const Vec3& v) {
  double n = v.norm();
  return n > 0 ? v * (1.0 / n) : v;
}

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
  Vec3 f = normalised(target - eye);
  Vec3 s = normalised(f.cross(up));
  Vec3 u = s.cross(f);
  return {s.x, u.x, -f.x, 0, s.y, u.y, -f.y, 0, s.z, u.z, -f.z, 0, -s.dot(eye), -u.dot(eye), f.dot(eye), 1};
}

Mat4 perspective(double fov_deg, double aspect, double near, double far) {
  double t = 1.0 / std::tan(fov_deg * M_PI / 360.0);
  return {t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, 2 * far * near / (near - far), 0};
}

Mat4 orthographic(double height, double aspect, double near, double far) {
  double h = height / 2, w = h * aspect;
  return {1 / w, 0, 0, 0, 0, 1 / h, 0, 0, 0, 0, -2 / (far - near), 0, 0, 0, -(far + near) / (far - near), 1};
}

}  // namespace

std::array<double, 2> CameraFrame::to_pixel(const Vec3& p, int width, int height) const {
  const auto& m = view_proj;
  double x = m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12];
  double y = m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13];
  double w = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
  return {(x / w * 0.5 + 0.5) * width, (0.5 - y / w * 0.5) * height};
}

CameraFrame camera_frame(const CameraOptions& camera, const Motion& motion, int frame, double aspect) {
  CameraFrame out;
  Vec3 target{0, camera.target_height, 0};
  if (motion.frames > 0 && motion.joints > 0) {
    if (camera.follow == CameraFollow::root) {
      Vec3 r = motion.position(std::min(std::max(frame, 0), motion.frames - 1), 0);
      target.x = r.x, target.z = r.z;
    } else {
      double sx = 0, sz = 0;
      for (int f = 0; f < motion.frames; ++f) {
        Vec3 r = motion.position(f, 0);
        sx += r.x, sz += r.z;
      }
      target.x = sx / motion.frames, target.z = sz / motion.frames;
    }
  }
  double az = camera.azimuth_deg * M_PI / 180, el = camera.elevation_deg * M_PI / 180;
  Vec3 dir{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  double dist = camera.projection == Projection::perspective ? camera.distance : 20.0;
  Vec3 eye = target + dir * dist;
  Vec3 up = std::abs(std::sin(el)) > 0.999 ? Vec3{0, 0, -1} : Vec3{0, 1, 0};
  Mat4 proj = camera.projection == Projection::perspective ? perspective(camera.fov_deg, aspect, 0.05, 200.0)
                                                           : orthographic(camera.ortho_height, aspect, 0.05, 200.0);
  Mat4 vp = multiply(proj, look_at(eye, target, up));
  for (std::size_t i = 0; i < 16; ++i) out.view_proj[i] = static_cast<float>(vp[i]);
  out.eye = eye, out.target = target;
  return out;
}

// ---- the renderer -------------------------------------------------------------------------

namespace {

// One instance = one capsule: segment a–b in world space, radius in pixels, colour.
// A zero-length segment is a disc. Bones, joints, head, floor and shadow are all capsules.
struct Capsule {
  float a[3], b[3];
  float colour[4];
  float radius;
};

constexpr int kCapTriangles = 16;
constexpr int kVerticesPerCapsule = 6 + 2 * kCapTriangles * 3;

const char* kVertexShader = R"(
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 b_pos;
layout(location = 2) in vec4 colour;
layout(location = 3) in float radius;
uniform mat4 u_view_proj;
uniform vec2 u_half_viewport;
out vec4 v_colour;
const int CAP = 16;
const float PI = 3.14159265358979;
void main() {
  vec4 ca = u_view_proj * vec4(a_pos, 1.0);
  vec4 cb = u_view_proj * vec4(b_pos, 1.0);
  vec2 sa = ca.xy / ca.w * u_half_viewport;
  vec2 sb = cb.xy / cb.w * u_half_viewport;
  vec2 d = sb - sa;
  float len = length(d);
  vec2 dir = len > 1e-4 ? d / len : vec2(1.0, 0.0);
  vec2 nrm = vec2(-dir.y, dir.x);
  int id = gl_VertexID;
  vec2 p;
  float z;
  if (id < 6) {
    int q = id == 0 ? 0 : id == 1 ? 1 : id == 2 ? 2 : id == 3 ? 2 : id == 4 ? 1 : 3;
    bool at_b = (q == 1 || q == 3);
    float side = q < 2 ? -1.0 : 1.0;
    p = (at_b ? sb : sa) + nrm * side * radius;
    z = at_b ? cb.z / cb.w : ca.z / ca.w;
  } else {
    int k = id - 6;
    int cap = k / (CAP * 3);
    int tri = (k - cap * CAP * 3) / 3;
    int v = k - cap * CAP * 3 - tri * 3;
    vec2 c = cap == 0 ? sa : sb;
    z = cap == 0 ? ca.z / ca.w : cb.z / cb.w;
    if (v == 0) {
      p = c;
    } else {
      float base = cap == 0 ? 0.5 * PI : -0.5 * PI;
      float ang = base + float(tri + v - 1) * PI / float(CAP);
      p = c + radius * (cos(ang) * dir + sin(ang) * nrm);
    }
  }
  gl_Position = vec4(p / u_half_viewport, clamp(z, -1.0, 1.0), 1.0);
  v_colour = colour;
}
)";

const char* kFragmentShader = R"(
in vec4 v_colour;
out vec4 frag_colour;
void main() { frag_colour = v_colour; }
)";

}  // namespace

struct StickFigureRenderer::Impl {
  detail::GlApi gl;
  Skeleton skeleton;
  GLuint program = 0, vao = 0, vbo = 0;
  GLint u_view_proj = -1, u_half_viewport = -1;
  std::vector<Capsule> capsules;
  std::size_t vbo_capacity = 0;

  Impl(GlProcLoader loader, const Skeleton& s) : gl(loader), skeleton(s) {
    try {
      build_program();
      gl.GenVertexArrays(1, &vao);
      gl.GenBuffers(1, &vbo);
      gl.BindVertexArray(vao);
      gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
      auto attrib = [&](GLuint loc, GLint n, std::size_t offset) {
        gl.VertexAttribPointer(loc, n, GL_FLOAT, GL_FALSE, sizeof(Capsule), reinterpret_cast<const void*>(offset));
        gl.EnableVertexAttribArray(loc);
        gl.VertexAttribDivisor(loc, 1);
      };
      attrib(0, 3, offsetof(Capsule, a));
      attrib(1, 3, offsetof(Capsule, b));
      attrib(2, 4, offsetof(Capsule, colour));
      attrib(3, 1, offsetof(Capsule, radius));
      gl.BindVertexArray(0);
      gl.BindBuffer(GL_ARRAY_BUFFER, 0);
      gl.check("creating the stick-figure renderer");
    } catch (...) {
      release();
      throw;
    }
  }
  ~Impl() { release(); }

  void release() noexcept {
    if (vbo) gl.DeleteBuffers(1, &vbo);
    if (vao) gl.DeleteVertexArrays(1, &vao);
    if (program) gl.DeleteProgram(program);
    vbo = vao = program = 0;
  }

  GLuint compile(GLenum type, const char* body) {
    const char* version = reinterpret_cast<const char*>(gl.GetString(GL_VERSION));
    bool es = version && std::strstr(version, "OpenGL ES");
    const char* header = es ? "#version 300 es\nprecision highp float;\n" : "#version 330 core\n";
    const char* sources[2] = {header, body};
    GLuint sh = gl.CreateShader(type);
    gl.ShaderSource(sh, 2, sources, nullptr);
    gl.CompileShader(sh);
    GLint ok = 0;
    gl.GetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[2048] = {};
      gl.GetShaderInfoLog(sh, sizeof log, nullptr, log);
      gl.DeleteShader(sh);
      throw Error(std::string("cannot compile the stick-figure shader: ") + log);
    }
    return sh;
  }

  void build_program() {
    GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader);
    GLuint fs = 0;
    try {
      fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
    } catch (...) {
      gl.DeleteShader(vs);
      throw;
    }
    program = gl.CreateProgram();
    gl.AttachShader(program, vs);
    gl.AttachShader(program, fs);
    gl.LinkProgram(program);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = 0;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[2048] = {};
      gl.GetProgramInfoLog(program, sizeof log, nullptr, log);
      throw Error(std::string("cannot link the stick-figure shader: ") + log);
    }
    u_view_proj = gl.GetUniformLocation(program, "u_view_proj");
    u_half_viewport = gl.GetUniformLocation(program, "u_half_viewport");
  }

  static void put(Capsule& c, const Vec3& a, const Vec3& b, const Rgb& col, float alpha, double radius) {
    c.a[0] = static_cast<float>(a.x), c.a[1] = static_cast<float>(a.y), c.a[2] = static_cast<float>(a.z);
    c.b[0] = static_cast<float>(b.x), c.b[1] = static_cast<float>(b.y), c.b[2] = static_cast<float>(b.z);
    c.colour[0] = col.r, c.colour[1] = col.g, c.colour[2] = col.b, c.colour[3] = alpha;
    c.radius = static_cast<float>(radius);
  }

  void add(const Vec3& a, const Vec3& b, const Rgb& col, double radius) {
    capsules.emplace_back();
    put(capsules.back(), a, b, col, 1.0f, radius);
  }

  void draw(const Motion& m, int frame, const CameraOptions& camera, const RenderStyle& style, int vw, int vh) {
    if (m.joints != skeleton.size()) throw Error("motion has " + std::to_string(m.joints) + " joints, the renderer's skeleton " + std::to_string(skeleton.size()));
    if (frame < 0 || frame >= m.frames) throw Error("frame " + std::to_string(frame) + " is outside the motion");
    // Pixel sizes are defined at the style's resolution and scale with the viewport height,
    // so a window of another size shows the same picture as the video.
    double px = static_cast<double>(vh) / style.height;
    CameraFrame cam = camera_frame(camera, m, frame, static_cast<double>(vw) / vh);
    capsules.clear();
    auto bones = skeleton.bones();
    if (style.floor_line) {
      Vec3 fwd = normalised(Vec3{cam.target.x - cam.eye.x, 0, cam.target.z - cam.eye.z});
      Vec3 right{-fwd.z, 0, fwd.x};
      Vec3 c{cam.target.x, 0, cam.target.z};
      add(c - right * 100.0, c + right * 100.0, style.floor_colour, style.floor_width_px * px / 2);
    }
    if (style.shadow) {
      auto flat = [&](int j) {
        Vec3 p = m.position(frame, j);
        return Vec3{p.x, 0.0, p.z};
      };
      for (auto [child, parent] : bones) add(flat(parent), flat(child), style.shadow_colour, style.bone_width_px * px / 2);
    }
    double r = style.bone_width_px * px / 2;
    for (auto [child, parent] : bones) add(m.position(frame, parent), m.position(frame, child), style.figure, r);
    if (style.head_marker && style.head_diameter_px > 0) {
      int head = skeleton.index_of("Head");
      if (head >= 0) {
        Vec3 h = m.position(frame, head);
        add(h, h, style.figure, style.head_diameter_px * px / 2);
      }
    }

    gl.Viewport(0, 0, vw, vh);
    gl.Disable(GL_DEPTH_TEST);
    gl.Disable(GL_CULL_FACE);
    gl.Disable(GL_BLEND);
    gl.ClearColor(style.background.r, style.background.g, style.background.b, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    gl.UseProgram(program);
    gl.UniformMatrix4fv(u_view_proj, 1, GL_FALSE, cam.view_proj.data());
    gl.Uniform2f(u_half_viewport, vw * 0.5f, vh * 0.5f);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    std::size_t bytes = capsules.size() * sizeof(Capsule);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), capsules.data(), GL_STREAM_DRAW);
    gl.BindVertexArray(vao);
    gl.DrawArraysInstanced(GL_TRIANGLES, 0, kVerticesPerCapsule, static_cast<GLsizei>(capsules.size()));
    gl.BindVertexArray(0);
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.UseProgram(0);
    gl.check("drawing the stick figure");
  }
};

StickFigureRenderer::StickFigureRenderer(GlProcLoader loader, const Skeleton& skeleton)
    : impl_(std::make_unique<Impl>(loader, skeleton)) {}
StickFigureRenderer::~StickFigureRenderer() = default;
StickFigureRenderer::StickFigureRenderer(StickFigureRenderer&&) noexcept = default;
StickFigureRenderer& StickFigureRenderer::operator=(StickFigureRenderer&&) noexcept = default;

void StickFigureRenderer::draw(const Motion& motion, int frame, const CameraOptions& camera, const RenderStyle& style,
                               int viewport_width, int viewport_height) {
  impl_->draw(motion, frame, camera, style, viewport_width, viewport_height);
}

}  // namespace natlab
