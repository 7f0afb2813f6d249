// OSMesa offscreen context. Asks for a core 3.3 context first (llvmpipe gives
// 4.5), then core 3.1, then whatever the default is, so older or softpipe
// Mesa on a board still works; the renderer needs 3.1.

// gl_context.h first: it asks GL/gl.h for the prototypes the loader types need.
#include "render/gl_context.h"

#include <GL/osmesa.h>

#include <cstdint>
#include <vector>

namespace mien::render {

namespace {

class OsMesaContext final : public GlContext {
 public:
  OsMesaContext(OSMesaContext ctx, int w, int h)
      : ctx_(ctx), w_(w), h_(h), buffer_(std::size_t(w) * std::size_t(h) * 4) {}
  ~OsMesaContext() override { OSMesaDestroyContext(ctx_); }

  bool bind() { return OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, w_, h_); }
  int width() const override { return w_; }
  int height() const override { return h_; }
  // OSMesaMakeCurrent re-validates the framebuffer each call: only when
  // another context (or none) is current.
  void makeCurrent() override {
    if (OSMesaGetCurrentContext() != ctx_) bind();
  }
  GlProc getProcAddress(const char* name) override {
    return reinterpret_cast<GlProc>(OSMesaGetProcAddress(name));
  }
  void present() override {}
  bool closeRequested() override { return false; }
  std::string describe() const override {
    return "OSMesa offscreen " + std::to_string(w_) + "x" + std::to_string(h_);
  }

 private:
  OSMesaContext ctx_;
  int w_, h_;
  std::vector<uint8_t> buffer_;
};

}  // namespace

std::unique_ptr<GlContext> createOffscreenContext(int width, int height, std::string& error) {
  if (width < 1 || height < 1 || width > 8192 || height > 8192) {
    error = "offscreen size " + std::to_string(width) + "x" + std::to_string(height) +
            " is out of range (1..8192)";
    return nullptr;
  }
  const int versions[][3] = {{OSMESA_CORE_PROFILE, 3, 3}, {OSMESA_CORE_PROFILE, 3, 1}, {0, 0, 0}};
  OSMesaContext ctx = nullptr;
  for (const auto& v : versions) {
    if (v[0]) {
      const int attribs[] = {OSMESA_FORMAT,
                             OSMESA_RGBA,
                             OSMESA_DEPTH_BITS,
                             24,
                             OSMESA_PROFILE,
                             v[0],
                             OSMESA_CONTEXT_MAJOR_VERSION,
                             v[1],
                             OSMESA_CONTEXT_MINOR_VERSION,
                             v[2],
                             0};
      ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    } else {
      ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    }
    if (ctx) break;
  }
  if (!ctx) {
    error = "OSMesa could not create an OpenGL context";
    return nullptr;
  }
  auto c = std::make_unique<OsMesaContext>(ctx, width, height);
  if (!c->bind()) {
    error = "OSMesa could not bind a " + std::to_string(width) + "x" + std::to_string(height) +
            " buffer";
    return nullptr;
  }
  return c;
}

}  // namespace mien::render
