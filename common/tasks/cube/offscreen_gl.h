// OffscreenGl: a headless OpenGL context for MuJoCo's renderer, no window or display.
//
// The backend is chosen at build time (CMake option PRISM_GL):
//   EGL    (default) Mesa's EGL on the surfaceless platform (EGL_MESA_platform_surfaceless),
//          a configless / surfaceless context: MuJoCo draws into its own framebuffer
//          object, so no EGL surface is needed. Needs libegl1 + libegl-mesa0 +
//          libgl1-mesa-dri (swrast / llvmpipe).
//   OSMESA Mesa's off-screen library (libOSMesa, llvmpipe built in) with a tiny
//          client-memory colour buffer that is never drawn to.
// Both give Mesa's software rasteriser on machines without a GPU, and the same bytes.
//
// A context is current on at most one thread at a time. Owners call MakeCurrent()
// before GL work and Release() after, so an object (and the task that holds it) may
// move between threads between calls. Not thread-safe itself.
#pragma once

#include <memory>
#include <string>

#include "common/util/status.h"

namespace prism {

class OffscreenGl {
 public:
  // A fresh context. Unavailable (with what failed and which packages provide it) when
  // no context can be made: no display, no driver, or too old a GL.
  static StatusOr<std::unique_ptr<OffscreenGl>> Create();
  ~OffscreenGl();
  OffscreenGl(const OffscreenGl&) = delete;
  OffscreenGl& operator=(const OffscreenGl&) = delete;

  // Makes the context current on the calling thread.
  Status MakeCurrent();
  // Detaches the context from the calling thread (no-op if it is not current).
  void Release();

  // "EGL" or "OSMesa", and the GL_RENDERER string (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
  static const char* BackendName();
  const std::string& renderer() const { return renderer_; }

 private:
  struct Impl;
  explicit OffscreenGl(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::string renderer_;
};

}  // namespace prism
