"""Low-level controllers: the acceleration-resolved QPs (docs/architecture.md) and their solvers."""
