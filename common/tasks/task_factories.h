// Constructors each task folder provides; the registry (registry.cc) is the only caller.
#pragma once

#include <memory>

#include "common/tasks/expert.h"
#include "common/tasks/task.h"

namespace prism {

StatusOr<std::unique_ptr<Task>> NewPushTTask();
std::unique_ptr<Expert> NewPushTExpert(const ExpertOptions& options);

StatusOr<std::unique_ptr<Task>> NewCubeTask();
std::unique_ptr<Expert> NewCubeExpert(const ExpertOptions& options);

}  // namespace prism
