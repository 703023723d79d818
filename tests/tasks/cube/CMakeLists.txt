# Cube task tests (added with the task).
