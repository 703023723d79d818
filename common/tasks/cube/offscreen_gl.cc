#include "common/tasks/cube/offscreen_gl.h"

#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>

#if defined(PRISM_GL_EGL)
#include <EGL/egl.h>
#include <EGL/eglext.h>
#elif defined(PRISM_GL_OSMESA)
#include <GL/osmesa.h>
#else
#error "define PRISM_GL_EGL or PRISM_GL_OSMESA (CMake option PRISM_GL)"
#endif
#include <GL/gl.h>  // constants and types only; GL entry points are fetched at run time

namespace prism {
namespace {

Status Unavailable(const std::string& message) { return Status(StatusCode::kUnavailable, message); }

using GetStringFn = const GLubyte* (*)(GLenum);

// Checks what MuJoCo's renderer needs (GL >= 1.5 with framebuffer objects) on the current
// context, so that a missing feature is a Status here rather than mju_error (which exits).
StatusOr<std::string> CheckCurrentContext(GetStringFn get_string) {
  if (get_string == nullptr) return Unavailable("cannot resolve glGetString");
  const char* version = reinterpret_cast<const char*>(get_string(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(get_string(GL_RENDERER));
  if (version == nullptr) return Unavailable("glGetString(GL_VERSION) failed on the new context");
  int major = 0, minor = 0;
  if (std::sscanf(version, "%d.%d", &major, &minor) != 2)
    return Unavailable(std::string("unparseable GL_VERSION '") + version + "'");
  if (major < 1 || (major == 1 && minor < 5))
    return Unavailable(std::string("MuJoCo needs OpenGL >= 1.5, the context has ") + version);
  if (major < 3) {
    const char* ext = reinterpret_cast<const char*>(get_string(GL_EXTENSIONS));
    if (ext == nullptr || std::strstr(ext, "GL_ARB_framebuffer_object") == nullptr)
      return Unavailable(std::string("MuJoCo needs GL_ARB_framebuffer_object, missing from ") + version);
  }
  return std::string(renderer ? renderer : "unknown");
}

}  // namespace

#if defined(PRISM_GL_EGL)

namespace {

const char* EglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    default: return "EGL error";
  }
}

std::string EglFailure(const std::string& what) {
  const EGLint error = eglGetError();  // reading it clears it: read once
  char code[16];
  std::snprintf(code, sizeof code, "0x%04X", static_cast<unsigned>(error));
  return "EGL: " + what + " (" + EglErrorName(error) + " " + code + ")";
}

// The process-wide display: initialised once, never terminated (eglTerminate would pull
// it from under every other instance's context).
struct EglDisplay {
  EGLDisplay display = EGL_NO_DISPLAY;
  bool surfaceless = false;  // EGL_KHR_surfaceless_context
  Status status;
};

const EglDisplay& SharedDisplay() {
  static EglDisplay d;
  static std::once_flag once;
  std::call_once(once, [] {
    const char* hint = "; install libegl1, libegl-mesa0 and libgl1-mesa-dri (scripts/install-deps)";
    const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (client_ext == nullptr || std::strstr(client_ext, "EGL_MESA_platform_surfaceless") == nullptr) {
      d.status = Unavailable(std::string("EGL: the Mesa surfaceless platform is not available") + hint);
      return;
    }
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_platform_display == nullptr) {
      d.status = Unavailable(std::string("EGL: eglGetPlatformDisplayEXT is missing") + hint);
      return;
    }
    d.display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d.display == EGL_NO_DISPLAY) {
      d.status = Unavailable(EglFailure("no surfaceless display") + hint);
      return;
    }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(d.display, &major, &minor)) {
      d.status = Unavailable(EglFailure("eglInitialize failed on the surfaceless display") + hint);
      d.display = EGL_NO_DISPLAY;
      return;
    }
    const char* ext = eglQueryString(d.display, EGL_EXTENSIONS);
    d.surfaceless = ext != nullptr && std::strstr(ext, "EGL_KHR_surfaceless_context") != nullptr;
  });
  return d;
}

}  // namespace

struct OffscreenGl::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;  // a 1 x 1 pbuffer only without surfaceless contexts
  ~Impl() {
    if (context != EGL_NO_CONTEXT) {
      if (eglGetCurrentContext() == context) eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(display, context);
    }
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
  }
};

StatusOr<std::unique_ptr<OffscreenGl>> OffscreenGl::Create() {
  const EglDisplay& shared = SharedDisplay();
  if (!shared.status.ok()) return shared.status;
  auto impl = std::make_unique<Impl>();
  impl->display = shared.display;
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                   EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
                                   EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(impl->display, config_attribs, &config, 1, &n) || n < 1)
    return Unavailable(EglFailure("no RGBA8 / depth-24 OpenGL pbuffer config"));
  if (!eglBindAPI(EGL_OPENGL_API)) return Unavailable(EglFailure("desktop OpenGL API not supported"));
  impl->context = eglCreateContext(impl->display, config, EGL_NO_CONTEXT, nullptr);
  if (impl->context == EGL_NO_CONTEXT) return Unavailable(EglFailure("eglCreateContext failed"));
  if (!shared.surfaceless) {
    const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
    impl->surface = eglCreatePbufferSurface(impl->display, config, pbuffer_attribs);
    if (impl->surface == EGL_NO_SURFACE) return Unavailable(EglFailure("eglCreatePbufferSurface failed"));
  }
  std::unique_ptr<OffscreenGl> gl(new OffscreenGl(std::move(impl)));
  PRISM_RETURN_IF_ERROR(gl->MakeCurrent());
  auto renderer = CheckCurrentContext(reinterpret_cast<GetStringFn>(eglGetProcAddress("glGetString")));
  gl->Release();
  if (!renderer.ok()) return renderer.status();
  gl->renderer_ = *renderer;
  return gl;
}

Status OffscreenGl::MakeCurrent() {
  if (eglGetCurrentContext() == impl_->context) return Status::Ok();
  if (!eglMakeCurrent(impl_->display, impl_->surface, impl_->surface, impl_->context))
    return Unavailable(EglFailure("eglMakeCurrent failed"));
  return Status::Ok();
}

void OffscreenGl::Release() {
  if (eglGetCurrentContext() == impl_->context)
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

const char* OffscreenGl::BackendName() { return "EGL"; }

#else  // PRISM_GL_OSMESA

struct OffscreenGl::Impl {
  OSMesaContext context = nullptr;
  // OSMesaMakeCurrent needs a colour buffer; MuJoCo renders into its own framebuffer
  // object, so a few pixels suffice.
  unsigned char buffer[4 * 4 * 4] = {};
  ~Impl() {
    if (context != nullptr) {
      if (OSMesaGetCurrentContext() == context) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
      OSMesaDestroyContext(context);
    }
  }
};

StatusOr<std::unique_ptr<OffscreenGl>> OffscreenGl::Create() {
  auto impl = std::make_unique<Impl>();
  impl->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (impl->context == nullptr)
    return Unavailable("OSMesa: OSMesaCreateContextExt failed (install libosmesa6, scripts/install-deps)");
  std::unique_ptr<OffscreenGl> gl(new OffscreenGl(std::move(impl)));
  PRISM_RETURN_IF_ERROR(gl->MakeCurrent());
  auto renderer = CheckCurrentContext(reinterpret_cast<GetStringFn>(OSMesaGetProcAddress("glGetString")));
  gl->Release();
  if (!renderer.ok()) return renderer.status();
  gl->renderer_ = *renderer;
  return gl;
}

Status OffscreenGl::MakeCurrent() {
  if (OSMesaGetCurrentContext() == impl_->context) return Status::Ok();
  if (!OSMesaMakeCurrent(impl_->context, impl_->buffer, GL_UNSIGNED_BYTE, 4, 4))
    return Unavailable("OSMesa: OSMesaMakeCurrent failed");
  return Status::Ok();
}

void OffscreenGl::Release() {
  if (OSMesaGetCurrentContext() == impl_->context) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
}

const char* OffscreenGl::BackendName() { return "OSMesa"; }

#endif

OffscreenGl::OffscreenGl(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OffscreenGl::~OffscreenGl() = default;

}  // namespace prism
