// Placeholder: the PushT task is not implemented yet.
#include "common/tasks/task_factories.h"

namespace prism {
StatusOr<std::unique_ptr<Task>> NewPushTTask() { return FailedPrecondition("task 'pusht' is not implemented yet"); }
std::unique_ptr<Expert> NewPushTExpert(const ExpertOptions&) { return nullptr; }
}  // namespace prism
