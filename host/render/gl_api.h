#pragma once
// The OpenGL functions the renderer uses, loaded at run time through the
// context's getProcAddress. Nothing links a GL library's symbols directly:
// OSMesa and the window system's libGL both export gl* entry points, and a
// process that has both must call the one belonging to the current context.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>

namespace mien::render {

using GlProc = void (*)();

// X(name): every function, core since GL 3.1 at the latest.
#define MIEN_GL_FUNCTIONS(X)                                                                       \
  X(glGetString)                                                                                   \
  X(glGetIntegerv)                                                                                 \
  X(glGetError) X(glViewport) X(glClearColor) X(glClear) X(glEnable) X(glDisable) X(glDepthFunc)   \
      X(glReadPixels) X(glPixelStorei) X(glFinish) X(glGenTextures) X(glBindTexture)               \
          X(glTexImage2D) X(glTexParameteri) X(glGenerateMipmap) X(glActiveTexture)                \
              X(glDeleteTextures) X(glCreateShader) X(glShaderSource) X(glCompileShader)           \
                  X(glGetShaderiv) X(glGetShaderInfoLog) X(glCreateProgram) X(glAttachShader)      \
                      X(glBindAttribLocation) X(glBindFragDataLocation) X(glLinkProgram) X(        \
                          glGetProgramiv) X(glGetProgramInfoLog) X(glUseProgram) X(glDeleteShader) \
                          X(glDeleteProgram) X(glGetUniformLocation) X(glUniformMatrix4fv)         \
                              X(glUniformMatrix3fv) X(glUniform1i) X(glUniform1f) X(glUniform3fv)  \
                                  X(glUniform4fv) X(glGenVertexArrays) X(glBindVertexArray)        \
                                      X(glDeleteVertexArrays) X(glGenBuffers) X(glBindBuffer)      \
                                          X(glBufferData) X(glBufferSubData) X(glDeleteBuffers)    \
                                              X(glVertexAttribPointer)                             \
                                                  X(glEnableVertexAttribArray) X(glDrawElements)

struct GlApi {
#define MIEN_GL_MEMBER(name) decltype(&::name) name = nullptr;
  MIEN_GL_FUNCTIONS(MIEN_GL_MEMBER)
#undef MIEN_GL_MEMBER

  // Fills every pointer; false and the first missing name in `missing`.
  template <typename GetProc>
  bool load(GetProc getProc, std::string& missing) {
#define MIEN_GL_LOAD(name)                                    \
  name = reinterpret_cast<decltype(&::name)>(getProc(#name)); \
  if (!name) {                                                \
    missing = #name;                                          \
    return false;                                             \
  }
    MIEN_GL_FUNCTIONS(MIEN_GL_LOAD)
#undef MIEN_GL_LOAD
    return true;
  }
};

}  // namespace mien::render
