# PushT task tests (added with the task).
