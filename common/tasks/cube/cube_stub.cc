// Placeholder: the Cube task is not implemented yet.
#include "common/tasks/task_factories.h"

namespace prism {
StatusOr<std::unique_ptr<Task>> NewCubeTask() { return FailedPrecondition("task 'cube' is not implemented yet"); }
std::unique_ptr<Expert> NewCubeExpert(const ExpertOptions&) { return nullptr; }
}  // namespace prism
