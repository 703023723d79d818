// CubeRenderer: MuJoCo's own renderer (mjv_updateScene + mjr_render + mjr_readPixels)
// into its offscreen framebuffer, on a headless GL context (offscreen_gl.h).
//
// It draws from a private mjData that receives only qpos, so rendering never touches
// the simulation's data: the same state gives the same bytes, and rendering or not
// leaves trajectories unchanged. Shadows, reflections and the skybox are off; the
// picture is the scene's fixed camera "front". One renderer per task instance: its GL
// context is made current for each Render() and released after, so the instance may
// be used from any thread (one at a time).
//
// GL contexts are recycled: a destroyed renderer hands its GL context, with MuJoCo's render context for
// its model, to a process-wide pool (at most 16), and the next renderer for the same model takes it
// instead of making a new one (only contexts that passed Create's checks are pooled). That skips context creation and, above all, llvmpipe's shader
// compilation on a new context's first frame (120-300 ms here), which a worker used to pay once per
// job. A context draws the same bytes whoever used it before (every frame sets the state it needs).
// Pooled contexts live until the process exits.
#pragma once

#include <memory>
#include <vector>

#include <mujoco/mujoco.h>

#include "common/tasks/cube/cube_model.h"
#include "common/tasks/cube/offscreen_gl.h"
#include "common/util/image.h"
#include "common/util/status.h"

namespace prism {

class CubeRenderer {
 public:
  // A GL context and MuJoCo render context for the model. Unavailable when no GL
  // context can be made (the message says what failed), Internal if MuJoCo rejects it.
  static StatusOr<std::unique_ptr<CubeRenderer>> Create(std::shared_ptr<const CubeModel> model);
  ~CubeRenderer();
  CubeRenderer(const CubeRenderer&) = delete;
  CubeRenderer& operator=(const CubeRenderer&) = delete;

  // Renders the configuration `qpos` (model->nq values) as size x size RGB, row 0 at
  // the top. InvalidArgument unless 1 <= size <= CubeModel::kMaxRenderSize.
  Status Render(const double* qpos, int size, Image* out);

 private:
  explicit CubeRenderer(std::shared_ptr<const CubeModel> model);

  std::shared_ptr<const CubeModel> cm_;
  std::unique_ptr<OffscreenGl> gl_;
  mjData* data_ = nullptr;
  mjvScene scene_;
  mjvOption option_;
  mjvCamera camera_;
  mjrContext context_;
  bool context_made_ = false;
  bool poolable_ = false;  // made (or recycled) and checked: may go back to the pool
  std::vector<unsigned char> bottom_up_;  // mjr_readPixels' row order
};

}  // namespace prism
