"""Special functions with stable numeric forms, one record per function (sympy-free at import)."""
