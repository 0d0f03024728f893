"""The offset of a spline, exact (Kuroda et al. 1998, eq. (16)), and the offset drawn as an involute of
the evolute (Fig. 4); see :mod:`.associated`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symspiral.core.spline import Spline
from symspiral.errors import InputError
from symspiral.numeric.projection import safe_curvature

from .approximation import _Associated
from .evolute import evolute
from .pieces import _normal, _tangent

@dataclass(frozen=True, eq=False)
class Offset(_Associated):
    r"""The offset of eq. (16), exact: r_O(s) = r(s) + w N(s) (w > 0 to the left).

    Tangent angle θ (θ + π where w/ρ > 1), signed radius sgn(ρ)|ρ − w|, speed |1 − w/ρ|.
    Where ρ(s) = w the offset passes the centre of curvature: a cusp, reported in
    :attr:`singularities` with any self-intersections; :meth:`approximate` refuses such offsets.

    Attributes
    ----------
    spline : Spline
    w : float
        Signed distance, positive towards the left normal N (the centre side of a left turn).
    """

    spline: Spline
    w: float
    what = "offset"

    @property
    def closed(self) -> bool:
        """The offset of a closed contour without corners is closed (at a corner it has a gap)."""
        return bool(getattr(self.spline, "closed", False)) and not self.spline.corners

    @property
    def lines(self) -> tuple:
        """The straight spans (the offset of a straight span is a straight segment)."""
        return tuple(getattr(self.spline, "lines", ()))

    def _terms(self, s):
        s = np.asarray(s, float)
        p, th, rho = self._base(s)
        h = 1.0 - self.w * safe_curvature(rho)
        pos = p + self.w * _normal(th)
        head = th + np.where(h >= 0, 0.0, np.pi)
        rad = np.sign(rho) * np.abs(rho - self.w)
        return pos, head, rad, np.abs(h)

    def _sign_function(self, s):
        _, _, rho = self._base(s)
        return 1.0 - self.w * safe_curvature(rho)

    def _rate_breaks(self) -> list:
        # dρ_O/dσ = ρ'/(1 − w/ρ) jumps with ρ' at every knot the original's rate jumps
        sp = self.spline
        if sp.n_spans < 2:
            return []
        ra, rb = sp.span_radii()
        k = (rb - ra) / sp.ds
        jump = np.abs(np.diff(k)) > 1e-10 + 1e-9 * np.maximum(np.abs(k[1:]), np.abs(k[:-1]))
        return [float(x) for x in sp.s[1:-1][jump]]

    def _gaps(self) -> list:
        from .pieces import Singularity

        sp = self.spline
        if self.w == 0 or not sp.corners:
            return []
        out = []
        ta, tb = sp.span_thetas()
        for c in sp.corners:
            before, after = (tb[c - 1] if c > 0 else tb[-1]), ta[c % sp.n_spans]
            p = sp.points[c]
            out.append(Singularity(
                "gap", float(sp.s[c]), tuple(map(float, p)), int(c),
                f"the offset w = {self.w:.6g} has a gap at the corner point {c} ({p[0]:.6g}, {p[1]:.6g}): the "
                f"normals either side differ by {float(after - before):.6g} rad; offset the pieces between "
                f"corners (split the spline there) and join them as the drawing needs"))
        return out

    def _cusp_detail(self, s: float) -> str:
        r = float(self.spline.radius(np.array([s]))[0])
        return (f"the offset w = {self.w:.6g} passes the centre of curvature at s = {s:.6g} (radius "
                f"{r:.6g} there): it has a cusp; use |w| below the smallest radius on that side")




def offset(spline: Spline, w: float) -> Offset:
    """The exact offset of eq. (16) at signed distance ``w`` (positive to the left)."""
    w = float(w)
    if not np.isfinite(w):
        raise InputError(f"w must be finite, not {w!r}")
    return Offset(spline, w)


def offset_via_evolute(spline: Spline, w: float, s) -> np.ndarray:
    r"""The offset at distance ``w`` drawn as an involute of the evolute (the paper's Fig. 4).

    On each G1 branch b of the evolute (between cusps), whose tangent is sgn(k_b) N, eq. (15)
    applied to the evolute spline, r_E(σ) + (c_b − σ) T_E(σ), equals r + ((c_b − σ) sgn(k_b) + ρ) N;
    that is the offset r + w N for c_b = σ + sgn(k_b)(w − ρ), which is constant along the branch
    (dσ = |k| ds, dρ = k ds).  At a cusp the string switches branch (c_b changes), so the drawn
    involute stays the one offset.  Over a circular span the evolute is one point and the string
    pivots about it.

    Parameters
    ----------
    spline : Spline
        Log-spiral spline with a connected evolute.
    w : float
        Offset distance (positive to the left).
    s : array_like
        Original arclengths.

    Returns
    -------
    ndarray, shape s.shape + (2,)
    """
    ev = evolute(spline)
    s = np.asarray(s, float)
    sig = ev.sigma(s)
    th = spline.tangent_angle(s)
    rho = spline.radius(s)
    ra, rb = spline.span_radii()
    i = np.clip(np.searchsorted(spline.s, s, side="right") - 1, 0, spline.n_spans - 1)
    k = (rb - ra)[i] / spline.ds[i]
    flat = np.abs(rb - ra)[i] <= 1e-12 * float(np.max(np.abs(spline.rho)))
    sgn = np.where(k >= 0, 1.0, -1.0)
    c_b = sig + sgn * (w - rho)  # constant along each branch (checked by the tests)
    # evaluate on the evolute spline itself, inside the right span of it
    j = np.clip(np.searchsorted(ev.source_s, s, side="right") - 1, 0, ev.n_spans - 1)
    sig_eval = np.clip(sig, ev.s[j], np.nextafter(ev.s[j + 1], ev.s[j]))
    E = ev.position(sig_eval)
    TE = _tangent(ev.tangent_angle(sig_eval))
    out = E + (c_b - sig)[..., None] * TE
    if np.any(flat):
        out[flat] = E[flat] + (w - rho[flat])[:, None] * _normal(th[flat])
    return out
