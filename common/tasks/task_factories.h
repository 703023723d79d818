// Constructors each task folder provides; the registry (registry.cc) is the only caller.
#pragma once

#include <memory>

#include "common/tasks/expert.h"
#include "common/tasks/task.h"

namespace prism {

StatusOr<std::unique_ptr<Task>> NewPushTTask(const nlohmann::json& options);
std::unique_ptr<Expert> NewPushTExpert(const ExpertOptions& options);

StatusOr<std::unique_ptr<Task>> NewCubeTask(const nlohmann::json& options);
std::unique_ptr<Expert> NewCubeExpert(const ExpertOptions& options);

}  // namespace prism
