#include "stimuli/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <vector>

#include "core/error.hpp"
#include "stimuli/gl_api.hpp"

namespace natlab {

// ---- the renderer -------------------------------------------------------------------------
//
// Every shape is a capsule: a segment in pixels plus a radius, a disc when the segment has zero
// length. Each capsule is one screen-space quad (two triangles) around its segment, enlarged by
// the radius plus 1 px on every side, and the fragment shader computes how much of each pixel the
// shape covers from the pixel centre's distance to the segment: coverage =
// clamp(radius + 0.5 − distance, 0, 1), a 1 px ramp across the outline. This is analytic
// anti-aliasing: no multisampling is needed (llvmpipe, rendering on the CPU, pays 4× for 4× MSAA).
//
// Capsules come in layers of one colour each, drawn in order: floor line, shadow, figure (bones
// and head marker). Within a layer every pixel is written once, by one capsule, with the coverage
// of the whole layer: the fragment shader evaluates the distance to every capsule of its layer
// (a uniform array; ~21 for the standard skeleton), takes the smallest distance minus radius
// (the union of the capsules) and only the capsule that attains it (the first on ties) writes the
// pixel. Pixels fully inside a capsule skip that search (full coverage is the layer's colour
// whoever writes it), so it runs only in the 1 px band along the outline. So where bones overlap at a joint the outline is exactly that of their union: no seams,
// no brighter or darker rims where the anti-aliasing bands of two bones meet. Layers are blended
// over what is below with premultiplied alpha (GL_ONE, GL_ONE_MINUS_SRC_ALPHA), which keeps the
// framebuffer's alpha at 1.

namespace {

// One instance = one capsule: endpoints a, b in window pixels (origin bottom-left), colour, radius.
struct Capsule {
  float seg[4];  // a.x, a.y, b.x, b.y
  float colour[4];
  float radius;
};

struct Layer {
  std::size_t first, count;
};

// Capsules of one layer that one draw call handles (uniform arrays of the fragment shader:
// 2 × 64 vectors, within GLES 3.0's minimum of 224). A larger layer is drawn in chunks; overlaps
// between chunks are then blended rather than united.
constexpr int kMaxLayer = 64;

const char* kVertexShader = R"(
layout(location = 0) in vec4 seg;
layout(location = 1) in vec4 colour;
layout(location = 2) in float radius;
uniform vec2 u_viewport;
flat out vec4 v_colour;
flat out int v_index;
void main() {
  vec2 a = seg.xy, b = seg.zw;
  vec2 d = b - a;
  float len = length(d);
  vec2 dir = len > 1e-4 ? d / len : vec2(1.0, 0.0);
  vec2 nrm = vec2(-dir.y, dir.x);
  float e = radius + 1.0;
  int id = gl_VertexID;
  int q = id == 0 ? 0 : id == 1 ? 1 : id == 2 ? 2 : id == 3 ? 2 : id == 4 ? 1 : 3;
  bool at_b = (q == 1 || q == 3);
  float side = q < 2 ? -1.0 : 1.0;
  vec2 p = (at_b ? b + dir * e : a - dir * e) + nrm * side * e;
  gl_Position = vec4(p / u_viewport * 2.0 - 1.0, 0.0, 1.0);
  v_colour = colour;
  v_index = gl_InstanceID;
}
)";

const char* kFragmentShader = R"(
const int MAX = 64;
uniform vec4 u_seg[MAX];
uniform float u_rad[MAX];
uniform int u_count;
flat in vec4 v_colour;
flat in int v_index;
out vec4 frag_colour;
// Signed distance from p to capsule j's outline, negative inside.
float capsule_distance(vec2 p, int j) {
  vec2 a = u_seg[j].xy, ba = u_seg[j].zw - a, pa = p - a;
  float l2 = dot(ba, ba);
  float t = l2 > 0.0 ? clamp(dot(pa, ba) / l2, 0.0, 1.0) : 0.0;
  return length(pa - ba * t) - u_rad[j];
}
void main() {
  vec2 p = gl_FragCoord.xy;
  float best = capsule_distance(p, v_index);
  if (best >= 0.5) discard;  // not covered by this capsule
  // Fully covered by this capsule: the layer's colour, whichever capsule owns the pixel. Only in
  // the anti-aliasing band does it matter who writes: the first capsule nearest to the pixel,
  // found by the same loop in every capsule's fragments, so all of them agree.
  if (best > -0.5) {
    best = 1e30;
    int owner = -1;
    for (int j = 0; j < u_count; ++j) {
      float s = capsule_distance(p, j);
      if (s < best) {
        best = s;
        owner = j;
      }
    }
    if (owner != v_index) discard;
  }
  float coverage = clamp(0.5 - best, 0.0, 1.0) * v_colour.a;
  frag_colour = vec4(v_colour.rgb * coverage, coverage);
}
)";

}  // namespace

struct StickFigureRenderer::Impl {
  detail::GlApi gl;
  Skeleton skeleton;
  GLuint program = 0, vao = 0, vbo = 0;
  GLint u_viewport = -1, u_seg = -1, u_rad = -1, u_count = -1;
  std::vector<Capsule> capsules;
  std::vector<Layer> layers;
  std::vector<float> seg_uniform, rad_uniform;

  Impl(GlProcLoader loader, const Skeleton& s) : gl(loader), skeleton(s) {
    try {
      build_program();
      gl.GenVertexArrays(1, &vao);
      gl.GenBuffers(1, &vbo);
      gl.BindVertexArray(vao);
      gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
      for (GLuint loc = 0; loc < 3; ++loc) {
        gl.EnableVertexAttribArray(loc);
        gl.VertexAttribDivisor(loc, 1);
      }
      attrib_pointers(0);
      gl.BindVertexArray(0);
      gl.BindBuffer(GL_ARRAY_BUFFER, 0);
      gl.check("creating the stick-figure renderer");
    } catch (...) {
      release();
      throw;
    }
  }
  ~Impl() { release(); }

  // Points the instanced attributes at capsule `first` of the bound buffer (there is no
  // glDrawArraysInstancedBaseInstance in GL 3.3).
  void attrib_pointers(std::size_t first) {
    auto attrib = [&](GLuint loc, GLint n, std::size_t offset) {
      gl.VertexAttribPointer(loc, n, GL_FLOAT, GL_FALSE, sizeof(Capsule),
                             reinterpret_cast<const void*>(first * sizeof(Capsule) + offset));
    };
    attrib(0, 4, offsetof(Capsule, seg));
    attrib(1, 4, offsetof(Capsule, colour));
    attrib(2, 1, offsetof(Capsule, radius));
  }

  void release() noexcept {
    if (vbo) gl.DeleteBuffers(1, &vbo);
    if (vao) gl.DeleteVertexArrays(1, &vao);
    if (program) gl.DeleteProgram(program);
    vbo = vao = program = 0;
  }

  void build_program() {
    program = gl.link_program(kVertexShader, kFragmentShader, "stick-figure");
    u_viewport = gl.GetUniformLocation(program, "u_viewport");
    u_seg = gl.GetUniformLocation(program, "u_seg");
    u_rad = gl.GetUniformLocation(program, "u_rad");
    u_count = gl.GetUniformLocation(program, "u_count");
  }

  void begin_layer() { layers.push_back({capsules.size(), 0}); }

  // Projects a–b into window pixels (origin bottom-left, as gl_FragCoord) and appends the capsule
  // to the current layer. A capsule with an end behind a perspective camera is left out.
  void add(const CameraFrame& cam, int vw, int vh, const Vec3& a, const Vec3& b, const Rgb& col,
           double radius) {
    const auto& m = cam.view_proj;
    auto w_of = [&](const Vec3& p) { return m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15]; };
    if (!(w_of(a) > 1e-6) || !(w_of(b) > 1e-6)) return;
    auto pa = cam.to_pixel(a, vw, vh), pb = cam.to_pixel(b, vw, vh);
    Capsule c;
    c.seg[0] = static_cast<float>(pa[0]), c.seg[1] = static_cast<float>(vh - pa[1]);
    c.seg[2] = static_cast<float>(pb[0]), c.seg[3] = static_cast<float>(vh - pb[1]);
    c.colour[0] = col.r, c.colour[1] = col.g, c.colour[2] = col.b, c.colour[3] = 1.0f;
    c.radius = static_cast<float>(radius);
    capsules.push_back(c);
    ++layers.back().count;
  }

  void draw(const Motion& m, int frame, const CameraOptions& camera, const RenderStyle& style,
            int vw, int vh) {
    if (m.joints != skeleton.size())
      throw Error("motion has " + std::to_string(m.joints) + " joints, the renderer's skeleton " +
                  std::to_string(skeleton.size()));
    if (frame < 0 || frame >= m.frames)
      throw Error("frame " + std::to_string(frame) + " is outside the motion");
    // Pixel sizes are defined at the style's resolution and scale with the viewport height,
    // so a window of another size shows the same picture as the video.
    double px = static_cast<double>(vh) / style.height;
    CameraFrame cam = camera_frame(camera, m, frame, static_cast<double>(vw) / vh);
    capsules.clear();
    layers.clear();
    auto bones = skeleton.bones();
    if (style.floor_line) {
      begin_layer();
      Vec3 fwd = Vec3{cam.target.x - cam.eye.x, 0, cam.target.z - cam.eye.z}.normalised();
      Vec3 right{-fwd.z, 0, fwd.x};
      Vec3 c{cam.target.x, 0, cam.target.z};
      add(cam, vw, vh, c - right * 100.0, c + right * 100.0, style.floor_colour,
          style.floor_width_px * px / 2);
    }
    if (style.shadow) {
      begin_layer();
      auto flat = [&](int j) {
        Vec3 p = m.position(frame, j);
        return Vec3{p.x, 0.0, p.z};
      };
      for (auto [child, parent] : bones)
        add(cam, vw, vh, flat(parent), flat(child), style.shadow_colour,
            style.bone_width_px * px / 2);
    }
    begin_layer();
    double r = style.bone_width_px * px / 2;
    for (auto [child, parent] : bones)
      add(cam, vw, vh, m.position(frame, parent), m.position(frame, child), style.figure, r);
    if (style.head_marker && style.head_diameter_px > 0) {
      int head = skeleton.index_of("Head");
      if (head >= 0) {
        Vec3 h = m.position(frame, head);
        add(cam, vw, vh, h, h, style.figure, style.head_diameter_px * px / 2);
      }
    }

    gl.Viewport(0, 0, vw, vh);
    gl.Disable(GL_DEPTH_TEST);
    gl.Disable(GL_CULL_FACE);
    gl.ClearColor(style.background.r, style.background.g, style.background.b, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    gl.Enable(GL_BLEND);
    gl.BlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl.UseProgram(program);
    gl.Uniform2f(u_viewport, static_cast<float>(vw), static_cast<float>(vh));
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    std::size_t bytes = capsules.size() * sizeof(Capsule);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), capsules.data(), GL_STREAM_DRAW);
    gl.BindVertexArray(vao);
    for (const Layer& layer : layers)
      for (std::size_t first = layer.first; first < layer.first + layer.count; first += kMaxLayer) {
        std::size_t n =
            std::min(static_cast<std::size_t>(kMaxLayer), layer.first + layer.count - first);
        seg_uniform.resize(4 * n);
        rad_uniform.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          const Capsule& c = capsules[first + i];
          std::memcpy(&seg_uniform[4 * i], c.seg, sizeof c.seg);
          rad_uniform[i] = c.radius;
        }
        gl.Uniform4fv(u_seg, static_cast<GLsizei>(n), seg_uniform.data());
        gl.Uniform1fv(u_rad, static_cast<GLsizei>(n), rad_uniform.data());
        gl.Uniform1i(u_count, static_cast<GLint>(n));
        attrib_pointers(first);
        gl.DrawArraysInstanced(GL_TRIANGLES, 0, 6, static_cast<GLsizei>(n));
      }
    gl.BindVertexArray(0);
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.UseProgram(0);
    gl.Disable(GL_BLEND);
    gl.check("drawing the stick figure");
  }
};

StickFigureRenderer::StickFigureRenderer(GlProcLoader loader, const Skeleton& skeleton)
    : impl_(std::make_unique<Impl>(loader, skeleton)) {}
StickFigureRenderer::~StickFigureRenderer() = default;
StickFigureRenderer::StickFigureRenderer(StickFigureRenderer&&) noexcept = default;
StickFigureRenderer& StickFigureRenderer::operator=(StickFigureRenderer&&) noexcept = default;

void StickFigureRenderer::draw(const Motion& motion, int frame, const CameraOptions& camera,
                               const RenderStyle& style, int viewport_width, int viewport_height) {
  impl_->draw(motion, frame, camera, style, viewport_width, viewport_height);
}

}  // namespace natlab
