#include "common/tasks/cube/cube_model.h"

#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "common/tasks/cube/ik.h"

namespace prism {
namespace {

// MuJoCo's default error handler prints and exits the process. A throwing one lets the
// few call sites that can fail for environmental reasons (GL context creation) turn
// the error into a Status; elsewhere it still ends the program, as before.
void ThrowingMujocoError(const char* message) { throw std::runtime_error(std::string("MuJoCo: ") + message); }

StatusOr<int> Id(const mjModel* m, mjtObj type, const char* name, const char* kind) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) return Internal(std::string("cube scene: no ") + kind + " named '" + name + "'");
  return id;
}

StatusOr<std::shared_ptr<const CubeModel>> Load() {
  // mj_loadXML reads files by name; serve the embedded text through a virtual file
  // system so the binary needs nothing on disk. mjVFS is large (~2 MB): heap it.
  constexpr const char* kFile = "prism_cube_scene.xml";
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(std::strlen(kCubeSceneXml));
  if (mj_makeEmptyFileVFS(vfs.get(), kFile, size) != 0) return Internal("cube scene: cannot create VFS file");
  const int index = mj_findFileVFS(vfs.get(), kFile);
  std::memcpy(vfs->filedata[index], kCubeSceneXml, static_cast<size_t>(size));
  char error[1024] = "";
  mjModel* raw = mj_loadXML(kFile, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (raw == nullptr) return InvalidArgument(std::string("cube scene does not compile: ") + error);

  auto cm = std::make_shared<CubeModel>();
  cm->model = std::shared_ptr<const mjModel>(raw, [](const mjModel* m) { mj_deleteModel(const_cast<mjModel*>(m)); });
  const mjModel* m = raw;
  if (m->nv > 32) return Internal("cube scene: more degrees of freedom than the IK buffers hold");

  const char* arm[CubeModel::kArmJoints] = {"base_yaw", "shoulder", "elbow", "wrist_pitch", "tool_roll"};
  for (int i = 0; i < CubeModel::kArmJoints; ++i) {
    PRISM_ASSIGN_OR_RETURN(const int j, Id(m, mjOBJ_JOINT, arm[i], "joint"));
    PRISM_ASSIGN_OR_RETURN(const int a, Id(m, mjOBJ_ACTUATOR, arm[i], "actuator"));
    cm->arm_qpos[i] = m->jnt_qposadr[j];
    cm->arm_dof[i] = m->jnt_dofadr[j];
    cm->arm_actuator[i] = a;
    cm->arm_low[i] = m->jnt_range[2 * j];
    cm->arm_high[i] = m->jnt_range[2 * j + 1];
  }
  const char* fingers[2] = {"finger_left", "finger_right"};
  for (int i = 0; i < 2; ++i) {
    PRISM_ASSIGN_OR_RETURN(const int j, Id(m, mjOBJ_JOINT, fingers[i], "joint"));
    PRISM_ASSIGN_OR_RETURN(const int a, Id(m, mjOBJ_ACTUATOR, fingers[i], "actuator"));
    cm->finger_qpos[i] = m->jnt_qposadr[j];
    cm->finger_dof[i] = m->jnt_dofadr[j];
    cm->finger_actuator[i] = a;
  }
  PRISM_ASSIGN_OR_RETURN(const int cube_joint, Id(m, mjOBJ_JOINT, "cube", "joint"));
  cm->cube_qpos = m->jnt_qposadr[cube_joint];
  cm->cube_dof = m->jnt_dofadr[cube_joint];
  PRISM_ASSIGN_OR_RETURN(cm->ee_site, Id(m, mjOBJ_SITE, "ee", "site"));
  PRISM_ASSIGN_OR_RETURN(cm->camera, Id(m, mjOBJ_CAMERA, "front", "camera"));

  // The down orientation: base yaw and tool roll at 0, pitches summing to pi (any split).
  std::unique_ptr<mjData, void (*)(mjData*)> scratch(mj_makeData(m), mj_deleteData);
  const ArmJoints down = {0.0, 0.5, 1.6, std::numbers::pi - 2.1, 0.0};
  for (int i = 0; i < CubeModel::kArmJoints; ++i) scratch->qpos[cm->arm_qpos[i]] = down[i];
  mj_kinematics(m, scratch.get());
  mju_mat2Quat(cm->down_quat.data(), scratch->site_xmat + 9 * cm->ee_site);

  ArmJoints home = down;
  const IkResult ik = SolveArmIk(*cm, scratch.get(), CubeModel::kHomePosition, 0.0, &home, 200);
  if (!ik.converged) return Internal("cube scene: IK does not reach the home pose");
  cm->home_qpos = home;
  return std::shared_ptr<const CubeModel>(std::move(cm));
}

}  // namespace

StatusOr<std::shared_ptr<const CubeModel>> LoadCubeModel() {
  static std::once_flag once;
  static std::optional<StatusOr<std::shared_ptr<const CubeModel>>> loaded;
  std::call_once(once, [] {
    if (mju_user_error == nullptr) mju_user_error = ThrowingMujocoError;
    loaded.emplace(Load());
  });
  return *loaded;
}

}  // namespace prism
