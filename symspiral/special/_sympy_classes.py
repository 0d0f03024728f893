"""The sympy classes of the special-function records (imports sympy; loaded only when a record's sympy side is
asked for, through :func:`symspiral.special._forms.sympy_function` or :mod:`symspiral.symbolic.functions`, which
names them).

A record's class is made from the record (:func:`function_of`): its value at the removable singularity, its
derivatives (other records' classes, found by name in the registry) and its defining formula as
``rewrite(sp.log)``.  The clothoid moments ``clothoid_<cos|sin><n>`` of any order n are one family of classes
(:func:`clothoid_moment`); orders 0 to 2 have records (:mod:`symspiral.special.fresnel`).
"""

from __future__ import annotations

import sympy as sp

from . import registry

__all__ = ["RecordFunction", "ClothoidMoment", "function_of", "function_named", "special_functions",
           "clothoid_moment", "prec_to_dps", "MOMENT_CLASSES"]


class RecordFunction(sp.Function):
    """A sympy function whose rules come from a :class:`~symspiral.special.record.SpecialFunction`."""

    _record = None

    @classmethod
    def eval(cls, *args):
        rec = cls._record
        if rec.limit is not None:
            v = rec.limit(*args)
            if v is not None:
                return sp.sympify(v)
        if rec.evaluate is not None:
            v = rec.evaluate(*args)
            if v is not None:
                return v
        if all(a.is_Number for a in args):
            return rec.definition(*args)
        return None

    def fdiff(self, argindex=1):
        d = self._record.derivatives
        if not d:
            return super().fdiff(argindex)
        if argindex > len(d) or d[argindex - 1] is None:
            raise sp.ArgumentIndexError(self, argindex)
        return d[argindex - 1](*self.args)

    def _eval_rewrite_as_log(self, *args, **kwargs):
        return self._record.definition(*args)

    def _eval_nseries(self, x, n, logx, cdir=0):
        return self.rewrite(sp.log)._eval_nseries(x, n, logx, cdir)

    def _eval_evalf(self, prec):
        import mpmath as mp

        if not all(a.is_number for a in self.args):
            return None
        dps = prec_to_dps(prec)
        with mp.workprec(prec + 20):
            vals = [mp.mpf(a.evalf(dps + 10)) for a in self.args]
            v = self._record.mpmath(*vals)
        return sp.Float(v, dps)

    def _eval_is_real(self):
        if not self._record.real:
            return None
        return True if all(a.is_real for a in self.args) else None


CLASSES: dict = {}


def function_of(record):
    """The sympy class of ``record`` (made once per record; its name is the record's)."""
    hit = CLASSES.get(id(record))
    if hit is not None and hit[0] is record:
        return hit[1]
    if record.sympy_class is not None:
        cls = record.sympy_class()
    else:
        cls = type(record.name, (RecordFunction,), {"_record": record, "nargs": record.nargs,
                                                     "__doc__": record.doc or record.name,
                                                     "__module__": __name__})
    CLASSES[id(record)] = (record, cls)
    return cls


def function_named(name: str):
    """The sympy class of the registered function ``name``."""
    return function_of(registry.get(name))


def special_functions() -> tuple:
    """The sympy classes of every registered special function (built-in and registered at run time)."""
    return tuple(function_of(r) for r in registry.records())


class ClothoidMoment(sp.Function):
    r"""One real part of the clothoid moment M_n(b, c) = ∫_0^1 t^n e^{i(bt + ct²/2)} dt.

    ``clothoid_cos<n>(b, c)`` = ∫ t^n cos φ dt, ``clothoid_sin<n>(b, c)`` = ∫ t^n sin φ dt.  The canonical
    chord of a clothoid span is L (cos0, sin0)(κ_a L, (κ_b − κ_a) L); the derivatives follow from
    ∂φ/∂b = t, ∂φ/∂c = t²/2 (numeric forms: :mod:`symspiral.special.fresnel`, n ≤ 2).
    """

    nargs = 2
    _n = 0
    _part = "cos"

    @classmethod
    def eval(cls, b, c):
        if b.is_zero and c.is_zero:  # the straight line
            return sp.Rational(1, cls._n + 1) if cls._part == "cos" else sp.Integer(0)
        nb, nc = sp.expand(b), sp.expand(c)  # one canonical form of the arguments, so that equal
        if nb != b or nc != c:  # calls are recognised (and evaluated once) by the kernels
            return cls(nb, nc)
        return None

    def fdiff(self, argindex=1):
        b, c = self.args
        if argindex not in (1, 2):
            raise sp.ArgumentIndexError(self, argindex)
        k = self._n + argindex  # d/db brings t, d/dc brings t²/2
        scale = 1 if argindex == 1 else sp.Rational(1, 2)
        if self._part == "cos":
            return -scale * clothoid_moment(k, "sin")(b, c)
        return scale * clothoid_moment(k, "cos")(b, c)

    def _eval_rewrite_as_log(self, b, c, **kwargs):  # plain(): the defining integral
        t = sp.Dummy("t")
        f = sp.cos if self._part == "cos" else sp.sin
        return sp.Integral(t**self._n * f(b * t + c * t**2 / 2), (t, 0, 1))

    def _eval_evalf(self, prec):
        import mpmath as mp

        if self._n > 2:
            return self._eval_rewrite_as_log(*self.args).evalf(prec_to_dps(prec))
        twin = registry.get(f"clothoid_{self._part}{self._n}").mpmath  # special/fresnel.py's erf reduction
        with mp.workprec(prec):
            v = twin(*(mp.mpf(a.evalf(prec_to_dps(prec) + 5)) for a in self.args))
            return sp.Float(v, prec_to_dps(prec))

    def _eval_is_real(self):
        return self.args[0].is_real and self.args[1].is_real


def prec_to_dps(prec: int) -> int:
    return max(1, int(round(int(prec) / 3.3219280948873626) - 1))


MOMENT_CLASSES: dict = {}


def clothoid_moment(n: int, part: str):
    """The sympy function ``clothoid_<part><n>`` (part "cos" or "sin"), created once."""
    key = (int(n), part)
    if key not in MOMENT_CLASSES:
        MOMENT_CLASSES[key] = type(f"clothoid_{part}{int(n)}", (ClothoidMoment,), {"_n": int(n), "_part": part})
    return MOMENT_CLASSES[key]
