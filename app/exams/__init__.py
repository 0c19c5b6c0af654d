"""Exams as content: a folder per exam (exam.toml, statements, robot), read, checked and solved by the engine."""
