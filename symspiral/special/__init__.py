"""Special functions with stable numeric forms, one record per function (sympy-free at import).

Each file declares its functions as :class:`~symspiral.special.record.SpecialFunction` records (the
sympy definition, the value at the removable singularity, derivatives, the series switch, and the
numpy, mpmath, C, symengine, mpmath-interval and Arb forms); :mod:`symspiral.special.registry` collects
them, and every consumer reads it.
"""
