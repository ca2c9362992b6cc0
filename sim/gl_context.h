#pragma once
/// A headless OpenGL context for offscreen rendering, chosen at run time.
///
/// EGL first: a GPU device when the machine has one (NVIDIA or Mesa hardware drivers through
/// EGL_EXT_platform_device), else Mesa's surfaceless platform (llvmpipe on the CPU). OSMesa
/// when no EGL works. `TRAYTWIN_GL=egl|osmesa` forces one. The libraries are opened with
/// dlopen, not linked: MuJoCo finds its GL functions through whichever of eglGetProcAddress or
/// OSMesaGetProcAddress is loaded, and having both loaded breaks OSMesa. For the same reason a
/// process uses one backend for its whole life: asking for the other later is an error.

#include <memory>
#include <string>

namespace traytwin::sim {

enum class GlBackend { kAuto, kEgl, kOsmesa };

const char* GlBackendName(GlBackend backend);

/// Parses "auto", "egl" or "osmesa"; throws InputError otherwise.
GlBackend ParseGlBackend(const std::string& name);

class GlContext {
 public:
  /// Makes a context current on the calling thread. `kAuto` honours TRAYTWIN_GL, then tries
  /// EGL and OSMesa in turn. Throws std::runtime_error naming every attempt that failed.
  static std::unique_ptr<GlContext> Create(GlBackend backend = GlBackend::kAuto);

  virtual ~GlContext() = default;
  GlBackend backend() const { return backend_; }
  /// What drives it: "EGL device (NVIDIA ...)", "EGL surfaceless (llvmpipe ...)", "OSMesa".
  const std::string& description() const { return description_; }
  /// GL_RENDERER of the context.
  std::string Renderer() const;
  /// Makes the context current on the calling thread again.
  virtual void MakeCurrent() = 0;

 protected:
  GlContext(GlBackend backend, std::string description)
      : backend_(backend), description_(std::move(description)) {}
  /// glGetString, looked up through the backend.
  virtual void* GetProc(const char* name) const = 0;

 private:
  GlBackend backend_;
  std::string description_;
};

}  // namespace traytwin::sim
