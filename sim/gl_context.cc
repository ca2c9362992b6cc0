#include "sim/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "common/errors.h"
#include "common/input_checks.h"

namespace traytwin::sim {
namespace {

// The backend this process committed to (kAuto while none).
std::mutex g_mutex;
GlBackend g_process_backend = GlBackend::kAuto;

// Offscreen rendering goes to MuJoCo's own framebuffer; OSMesa still needs a buffer.
constexpr int kOsmesaSize = 64;

template <typename F>
F Sym(void* lib, const char* name) {
  return reinterpret_cast<F>(dlsym(lib, name));
}

struct EglApi {
  void* lib = nullptr;
  PFNEGLGETPROCADDRESSPROC GetProcAddress = nullptr;
  PFNEGLINITIALIZEPROC Initialize = nullptr;
  PFNEGLTERMINATEPROC Terminate = nullptr;
  PFNEGLCHOOSECONFIGPROC ChooseConfig = nullptr;
  PFNEGLBINDAPIPROC BindAPI = nullptr;
  PFNEGLCREATECONTEXTPROC CreateContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC DestroyContext = nullptr;
  PFNEGLMAKECURRENTPROC MakeCurrent = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplay = nullptr;
  PFNEGLQUERYDEVICESEXTPROC QueryDevices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC QueryDeviceString = nullptr;

  bool Load(std::string* why) {
    lib = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      *why = std::string("cannot load libEGL.so.1 (") + dlerror() + ")";
      return false;
    }
    GetProcAddress = Sym<PFNEGLGETPROCADDRESSPROC>(lib, "eglGetProcAddress");
    Initialize = Sym<PFNEGLINITIALIZEPROC>(lib, "eglInitialize");
    Terminate = Sym<PFNEGLTERMINATEPROC>(lib, "eglTerminate");
    ChooseConfig = Sym<PFNEGLCHOOSECONFIGPROC>(lib, "eglChooseConfig");
    BindAPI = Sym<PFNEGLBINDAPIPROC>(lib, "eglBindAPI");
    CreateContext = Sym<PFNEGLCREATECONTEXTPROC>(lib, "eglCreateContext");
    DestroyContext = Sym<PFNEGLDESTROYCONTEXTPROC>(lib, "eglDestroyContext");
    MakeCurrent = Sym<PFNEGLMAKECURRENTPROC>(lib, "eglMakeCurrent");
    if (!GetProcAddress || !Initialize || !ChooseConfig || !BindAPI || !CreateContext ||
        !MakeCurrent) {
      *why = "libEGL.so.1 lacks core EGL functions";
      return false;
    }
    GetPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        GetProcAddress("eglGetPlatformDisplayEXT"));
    QueryDevices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(GetProcAddress("eglQueryDevicesEXT"));
    QueryDeviceString =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(GetProcAddress("eglQueryDeviceStringEXT"));
    if (!GetPlatformDisplay) {
      *why = "EGL has no eglGetPlatformDisplayEXT";
      return false;
    }
    return true;
  }
};

class EglContext : public GlContext {
 public:
  EglContext(EglApi api, EGLDisplay display, EGLContext context, std::string description)
      : GlContext(GlBackend::kEgl, std::move(description)),
        api_(api),
        display_(display),
        context_(context) {}
  ~EglContext() override {
    api_.MakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    api_.DestroyContext(display_, context_);
    // the display stays initialised: EGL displays are shared by the whole process
  }
  void MakeCurrent() override {
    if (!api_.MakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      throw std::runtime_error("eglMakeCurrent failed");
    }
  }

 protected:
  void* GetProc(const char* name) const override {
    return reinterpret_cast<void*>(api_.GetProcAddress(name));
  }

 private:
  EglApi api_;
  EGLDisplay display_;
  EGLContext context_;
};

// A desktop-GL context on `display`, current on this thread; nullptr on failure.
EGLContext MakeEglContext(const EglApi& api, EGLDisplay display) {
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY || !api.Initialize(display, &major, &minor)) return nullptr;
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_ALPHA_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_NONE};
  EGLConfig config;
  EGLint count = 0;
  if (!api.ChooseConfig(display, config_attribs, &config, 1, &count) || count < 1) return nullptr;
  // without this the context is OpenGL ES, which MuJoCo cannot use
  if (!api.BindAPI(EGL_OPENGL_API)) return nullptr;
  EGLContext context = api.CreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) return nullptr;
  if (!api.MakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    api.DestroyContext(display, context);
    return nullptr;
  }
  return context;
}

std::unique_ptr<GlContext> TryEgl(std::string* why) {
  EglApi api;
  if (!api.Load(why)) {
    if (api.lib) dlclose(api.lib);
    return nullptr;
  }
  struct Candidate {
    EGLDisplay display;
    std::string description;
  };
  std::vector<Candidate> hardware, software;
  if (api.QueryDevices) {
    EGLDeviceEXT devices[16];
    EGLint n = 0;
    if (api.QueryDevices(16, devices, &n)) {
      for (int i = 0; i < n; ++i) {
        const char* ext =
            api.QueryDeviceString ? api.QueryDeviceString(devices[i], EGL_EXTENSIONS) : nullptr;
        const bool is_software = ext && std::strstr(ext, "EGL_MESA_device_software");
        EGLDisplay dpy = api.GetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        (is_software ? software : hardware)
            .push_back(
                {dpy, "EGL device " + std::to_string(i) + (is_software ? " (software)" : "")});
      }
    }
  }
  // GPUs first, then Mesa's surfaceless platform, then a software device
  std::vector<Candidate> order = hardware;
  order.push_back({api.GetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA,
                                          reinterpret_cast<void*>(EGL_DEFAULT_DISPLAY), nullptr),
                   "EGL surfaceless"});
  order.insert(order.end(), software.begin(), software.end());
  for (const Candidate& c : order) {
    EGLContext context = MakeEglContext(api, c.display);
    if (!context) continue;
    // MuJoCo looks eglGetProcAddress up among the symbols already loaded
    if (!dlopen("libEGL.so.1", RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL)) {
      *why = "cannot promote libEGL.so.1 to global symbols";
      return nullptr;
    }
    return std::make_unique<EglContext>(api, c.display, context, c.description);
  }
  *why = "EGL found no display that gives a desktop OpenGL context (tried " +
         std::to_string(order.size()) + ")";
  dlclose(api.lib);
  return nullptr;
}

class OsmesaContext : public GlContext {
 public:
  using CreateFn = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
  using MakeCurrentFn = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
  using DestroyFn = void (*)(OSMesaContext);
  using GetProcFn = void* (*)(const char*);

  OsmesaContext(void* lib, OSMesaContext ctx)
      : GlContext(GlBackend::kOsmesa, "OSMesa"),
        make_current_(Sym<MakeCurrentFn>(lib, "OSMesaMakeCurrent")),
        destroy_(Sym<DestroyFn>(lib, "OSMesaDestroyContext")),
        get_proc_(Sym<GetProcFn>(lib, "OSMesaGetProcAddress")),
        context_(ctx),
        buffer_(4 * kOsmesaSize * kOsmesaSize) {}
  ~OsmesaContext() override {
    if (destroy_) destroy_(context_);
  }
  void MakeCurrent() override {
    if (!make_current_(context_, buffer_.data(), GL_UNSIGNED_BYTE, kOsmesaSize, kOsmesaSize)) {
      throw std::runtime_error("OSMesaMakeCurrent failed");
    }
  }

 protected:
  void* GetProc(const char* name) const override { return get_proc_(name); }

 private:
  MakeCurrentFn make_current_;
  DestroyFn destroy_;
  GetProcFn get_proc_;
  OSMesaContext context_;
  std::vector<unsigned char> buffer_;
};

std::unique_ptr<GlContext> TryOsmesa(std::string* why) {
  void* lib = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_GLOBAL);
  if (!lib) lib = dlopen("libOSMesa.so.6", RTLD_NOW | RTLD_GLOBAL);
  if (!lib) {
    *why = std::string("cannot load libOSMesa.so.8 (") + dlerror() + ")";
    return nullptr;
  }
  auto create = Sym<OsmesaContext::CreateFn>(lib, "OSMesaCreateContextExt");
  if (!create || !Sym<void*>(lib, "OSMesaMakeCurrent") ||
      !Sym<void*>(lib, "OSMesaGetProcAddress")) {
    *why = "libOSMesa lacks OSMesaCreateContextExt/MakeCurrent/GetProcAddress";
    return nullptr;
  }
  OSMesaContext ctx = create(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!ctx) {
    *why = "OSMesaCreateContextExt failed";
    return nullptr;
  }
  auto context = std::make_unique<OsmesaContext>(lib, ctx);
  context->MakeCurrent();
  return context;
}

}  // namespace

const char* GlBackendName(GlBackend backend) {
  switch (backend) {
    case GlBackend::kAuto:
      return "auto";
    case GlBackend::kEgl:
      return "egl";
    case GlBackend::kOsmesa:
      return "osmesa";
  }
  return "?";
}

GlBackend ParseGlBackend(const std::string& name) {
  if (name == "auto" || name.empty()) return GlBackend::kAuto;
  if (name == "egl") return GlBackend::kEgl;
  if (name == "osmesa") return GlBackend::kOsmesa;
  throw InputError("", 0, "TRAYTWIN_GL",
                   "'" + Excerpt(name) + "' is not one of: auto, egl, osmesa");
}

std::string GlContext::Renderer() const {
  using GetStringFn = const unsigned char* (*)(unsigned int);
  auto get_string = reinterpret_cast<GetStringFn>(GetProc("glGetString"));
  const unsigned char* s = get_string ? get_string(0x1F01 /* GL_RENDERER */) : nullptr;
  return s ? reinterpret_cast<const char*>(s) : "unknown";
}

std::unique_ptr<GlContext> GlContext::Create(GlBackend backend) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (backend == GlBackend::kAuto) {
    const char* env = std::getenv("TRAYTWIN_GL");
    backend = ParseGlBackend(env ? env : "");
  }
  if (backend == GlBackend::kAuto && g_process_backend != GlBackend::kAuto) {
    backend = g_process_backend;
  }
  if (g_process_backend != GlBackend::kAuto && backend != g_process_backend) {
    throw std::runtime_error(std::string("this process already renders through ") +
                             GlBackendName(g_process_backend) + "; it cannot switch to " +
                             GlBackendName(backend));
  }
  std::string why_egl, why_osmesa;
  std::unique_ptr<GlContext> context;
  if (backend != GlBackend::kOsmesa) context = TryEgl(&why_egl);
  if (!context && backend != GlBackend::kEgl) context = TryOsmesa(&why_osmesa);
  if (!context) {
    std::string message = "no offscreen OpenGL context could be made:";
    if (!why_egl.empty()) message += " EGL: " + why_egl + ";";
    if (!why_osmesa.empty()) message += " OSMesa: " + why_osmesa + ";";
    message += " install libegl1 and libgl1-mesa-dri (EGL) or libosmesa6 (OSMesa)";
    throw std::runtime_error(message);
  }
  g_process_backend = context->backend();
  return context;
}

}  // namespace traytwin::sim
