#include "stimuli/gl_api.hpp"

#include <cstring>
#include <vector>

#include "core/error.hpp"

namespace natlab {

namespace detail {

GlApi::GlApi(GlProcLoader loader) {
  if (!loader) throw Error("no GL loader given");
#define NATLAB_GL_LOAD(type, name)                   \
  name = reinterpret_cast<type>(loader("gl" #name)); \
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

namespace {
GLuint compile_shader(const GlApi& gl, GLenum type, const char* body, const std::string& what) {
  const char* version = reinterpret_cast<const char*>(gl.GetString(GL_VERSION));
  bool es = version && std::strstr(version, "OpenGL ES");
  const char* header = es ? "#version 300 es\nprecision highp float;\nprecision highp int;\n"
                          : "#version 330 core\n";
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
    throw Error("cannot compile the " + what + " shader: " + log);
  }
  return sh;
}
}  // namespace

GLuint GlApi::link_program(const char* vertex_body, const char* fragment_body,
                           const std::string& what) const {
  GLuint vs = compile_shader(*this, GL_VERTEX_SHADER, vertex_body, what);
  GLuint fs = 0;
  try {
    fs = compile_shader(*this, GL_FRAGMENT_SHADER, fragment_body, what);
  } catch (...) {
    DeleteShader(vs);
    throw;
  }
  GLuint program = CreateProgram();
  AttachShader(program, vs);
  AttachShader(program, fs);
  LinkProgram(program);
  DeleteShader(vs);
  DeleteShader(fs);
  GLint ok = 0;
  GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    GetProgramInfoLog(program, sizeof log, nullptr, log);
    DeleteProgram(program);
    throw Error("cannot link the " + what + " shader: " + log);
  }
  return program;
}

}  // namespace detail

}  // namespace natlab
