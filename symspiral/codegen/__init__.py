"""Code generation: derived sympy expressions -> kernel bundles."""
