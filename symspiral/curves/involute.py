"""The involute of a spline, exact (Kuroda et al. 1998, eqs. (15), (17), (18)); see :mod:`.associated`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np

from symspiral.core.spline import Spline
from symspiral.errors import InputError

from .approximation import _Associated
from .pieces import _HALF_PI, _tangent

def eq18_constant(spline: Spline) -> float:
    r"""The involute constant for which the first involute segment is an exact log spiral.

    With ρ = ρ_0 + k s on the first span (k = Δρ_0/Δs_0), eq. (15) gives r_I' = ((c − s)/ρ) N, and
    (c − s)/ρ is constant iff c = −ρ_0/k = −Δs_0 ρ_0/Δρ_0.  Its magnitude is the involute's radius
    at s = 0, ρ*_0 = Δs_0 ρ_0/Δρ_0 of eq. (18).  The paper prints c = +Δs_0 ρ_0/Δρ_0, which
    belongs to the involute written r − (c + s) T (eq. (15) with c → −c; the offsets of eq. (17)
    also read that way); we keep eq. (15) as printed and return the sign that makes the
    segment a spiral.

    Raises
    ------
    InputError
        The first span is a circular arc (Δρ_0 = 0): no involute of it is a log spiral.
    """
    ra, rb = spline.span_radii()
    d = float(rb[0] - ra[0])
    if abs(d) <= 1e-14 * max(abs(float(ra[0])), 1e-300):
        raise InputError("the first span is a circular arc (Δρ_0 = 0): eq. (18) has no finite c")
    return -float(spline.ds[0]) * float(ra[0]) / d

@dataclass(frozen=True, eq=False)
class Involute(_Associated):
    r"""The involute of eq. (15), exact: r_I(s) = r(s) + (c − s) T(s).

    Position, tangent angle θ + sgn((c − s)/ρ) π/2, signed radius sgn(ρ)|c − s| and speed
    |c − s|/|ρ| as functions of the original's arclength s.  Works on any spline (any family);
    ``c="eq18"`` picks :func:`eq18_constant`.

    Attributes
    ----------
    spline : Spline
    c : float
        The constant of eq. (15) (the length of string unwound at s = 0).
    """

    spline: Spline
    c: float
    what = "involute"

    def _terms(self, s):
        s = np.asarray(s, float)
        p, th, rho = self._base(s)
        arm = self.c - s
        g = arm / rho
        pos = p + arm[..., None] * _tangent(th)
        head = th + np.where(g >= 0, _HALF_PI, -_HALF_PI)
        rad = np.sign(rho) * np.abs(arm)
        return pos, head, rad, np.abs(g)

    def _sign_function(self, s):
        _, _, rho = self._base(s)
        return (self.c - np.asarray(s, float)) * np.sign(rho)

    def _cusp_detail(self, s: float) -> str:
        if abs(s - self.c) <= 1e-9 * max(1.0, abs(self.c)):
            return (f"the involute has a cusp at s = {s:.6g} where the unwound string c - s vanishes "
                    f"(c = {self.c:.6g} lies on the curve, 0 <= c <= {self.spline.length:.6g}); choose c "
                    f"outside [0, length]")
        return f"the involute has a cusp at s = {s:.6g} (the curve inflects there)"

def involute(spline: Spline, c: Union[float, str] = "eq18") -> Involute:
    """The exact involute of eq. (15) (``c="eq18"``: :func:`eq18_constant`)."""
    if isinstance(c, str):
        if c != "eq18":
            raise InputError(f"c must be a number or 'eq18', not {c!r}")
        c = eq18_constant(spline)
    c = float(c)
    if not np.isfinite(c):
        raise InputError(f"c must be finite, not {c!r}")
    return Involute(spline, c)
