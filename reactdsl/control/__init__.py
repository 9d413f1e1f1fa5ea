"""Low-level controllers: the acceleration-resolved QPs of DESIGN §3 and their solvers."""
