"""The state the core advances: materials, the solid's configuration and state, the rigid
body, the target lattice (uniform and graded), the particle from a case, the one
chunked driver loop, and the verification runner's frames."""
