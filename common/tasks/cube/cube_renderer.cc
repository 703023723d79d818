#include "common/tasks/cube/cube_renderer.h"

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace prism {
namespace {

// MuJoCo loads GL entry points into process-wide tables when it makes or frees a
// render context; serialise those calls across threads.
std::mutex& MujocoGlMutex() {
  static auto* mu = new std::mutex();  // never destroyed: a renderer may be destroyed during static destruction
  return *mu;
}

constexpr int kMaxGeoms = 200;  // the scene has ~25

// Recycled GL contexts (see the header): a GL context with MuJoCo's render context for `model`, not current on
// any thread. The pool is never destroyed, so no context is torn down during static destruction.
struct PooledContext {
  std::shared_ptr<const CubeModel> model;  // held, so a pooled context never outlives (or mismatches) its model
  std::unique_ptr<OffscreenGl> gl;
  mjrContext context;
};
constexpr size_t kMaxPooledContexts = 16;  // more episode threads than this make some contexts per job again

std::mutex& PoolMutex() {
  static auto* mu = new std::mutex();  // never destroyed, like the pool
  return *mu;
}

std::vector<std::unique_ptr<PooledContext>>& Pool() {
  static auto* pool = new std::vector<std::unique_ptr<PooledContext>>();
  return *pool;
}

std::unique_ptr<PooledContext> TakePooled(const CubeModel* model) {
  std::lock_guard<std::mutex> lock(PoolMutex());
  auto& pool = Pool();
  for (auto it = pool.begin(); it != pool.end(); ++it)
    if ((*it)->model.get() == model) {
      std::unique_ptr<PooledContext> p = std::move(*it);
      pool.erase(it);
      return p;
    }
  return nullptr;
}

}  // namespace

CubeRenderer::CubeRenderer(std::shared_ptr<const CubeModel> model) : cm_(std::move(model)) {
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  mjr_defaultContext(&context_);
}

CubeRenderer::~CubeRenderer() {
  if (poolable_ && context_made_ && gl_) {
    gl_->Release();
    std::lock_guard<std::mutex> lock(PoolMutex());
    if (Pool().size() < kMaxPooledContexts) {
      auto p = std::make_unique<PooledContext>();
      p->model = cm_;
      p->gl = std::move(gl_);
      p->context = context_;
      Pool().push_back(std::move(p));
      context_made_ = false;
    }
  }
  if (context_made_ && gl_ && gl_->MakeCurrent().ok()) {
    std::lock_guard<std::mutex> lock(MujocoGlMutex());
    mjr_freeContext(&context_);
  }
  if (gl_) gl_->Release();
  mjv_freeScene(&scene_);
  if (data_ != nullptr) mj_deleteData(data_);
}

StatusOr<std::unique_ptr<CubeRenderer>> CubeRenderer::Create(std::shared_ptr<const CubeModel> model) {
  std::unique_ptr<CubeRenderer> r(new CubeRenderer(std::move(model)));
  const mjModel* m = r->cm_->model.get();
  std::unique_ptr<PooledContext> pooled = TakePooled(r->cm_.get());
  if (pooled) {
    r->gl_ = std::move(pooled->gl);
    r->context_ = pooled->context;
    r->context_made_ = true;
    r->poolable_ = true;  // it passed the checks below when it was made
  } else {
    PRISM_ASSIGN_OR_RETURN(r->gl_, OffscreenGl::Create());
  }
  r->data_ = mj_makeData(m);
  mjv_makeScene(m, &r->scene_, kMaxGeoms);
  r->scene_.flags[mjRND_SHADOW] = 0;
  r->scene_.flags[mjRND_REFLECTION] = 0;
  r->scene_.flags[mjRND_SKYBOX] = 0;
  r->camera_.type = mjCAMERA_FIXED;
  r->camera_.fixedcamid = r->cm_->camera;

  if (r->context_made_) return r;  // a recycled context: MuJoCo's render context for this model is in it
  PRISM_RETURN_IF_ERROR(r->gl_->MakeCurrent());
  Status status;
  {
    std::lock_guard<std::mutex> lock(MujocoGlMutex());
    try {
      mjr_makeContext(m, &r->context_, mjFONTSCALE_100);
      r->context_made_ = true;
      mjr_setBuffer(mjFB_OFFSCREEN, &r->context_);
      if (r->context_.currentBuffer != mjFB_OFFSCREEN)
        status = Internal("MuJoCo renderer: the offscreen framebuffer is not available");
    } catch (const std::exception& e) {
      status = Status(StatusCode::kUnavailable, std::string("MuJoCo renderer: ") + e.what());
    }
  }
  r->gl_->Release();
  if (!status.ok()) return status;  // not poolable: the destructor frees it
  r->poolable_ = true;
  return r;
}

Status CubeRenderer::Render(const double* qpos, int size, Image* out) {
  if (size < 1 || size > CubeModel::kMaxRenderSize)
    return InvalidArgument("render size " + std::to_string(size) + " outside [1, " +
                           std::to_string(CubeModel::kMaxRenderSize) + "]");
  const mjModel* m = cm_->model.get();
  std::memcpy(data_->qpos, qpos, sizeof(mjtNum) * m->nq);
  mj_kinematics(m, data_);
  mj_camlight(m, data_);

  const mjrRect viewport = {0, 0, size, size};
  const size_t row = static_cast<size_t>(size) * 3;
  bottom_up_.resize(row * size);
  mjv_updateScene(m, data_, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  {
    // Mesa's software rasteriser (swrast_dri) segfaulted here with two threads rendering
    // into their own contexts at once (seen during a 2-worker collect); GL work is serialised.
    std::lock_guard<std::mutex> lock(MujocoGlMutex());
    PRISM_RETURN_IF_ERROR(gl_->MakeCurrent());
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    mjr_render(viewport, &scene_, &context_);
    mjr_readPixels(bottom_up_.data(), nullptr, viewport, &context_);
    gl_->Release();
  }

  if (out->height != size || out->width != size || out->rgb.size() != row * size) *out = Image(size, size);
  for (int y = 0; y < size; ++y)
    std::memcpy(out->rgb.data() + row * y, bottom_up_.data() + row * (size - 1 - y), row);
  return Status::Ok();
}

}  // namespace prism
