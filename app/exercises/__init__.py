"""Pure solvers of the exam's five exercises: no web, no Viser, one function per quantity."""
