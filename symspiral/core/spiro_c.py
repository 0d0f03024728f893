"""The evaluation of libspiro's equations (:mod:`symspiral.core.spiro_solve`) compiled: residuals and
Jacobian entries of a whole Spiro list in one C call.

The same computation as :func:`symspiral.core.spiro_solve._evaluate_numpy` (the reference path, used
where no C compiler is found; the two agree to rounding, tests/test_spiro_g4.py): per span the unit
chord z = ∫ e^{iθ(u)} du and ∂z/∂k_j = i ∫ u^{j+1}/(j+1)! e^{iθ} du by composite 16-node Gauss–Legendre
(nodes and weights passed in, enough pieces that each turns at most 3 radians), the end quantities
Q[s, end, order] and their gradients dQ, then the rows gathered through the system's index arrays.
The only per-span loop is in C; the library is built once per machine (:mod:`symspiral.numeric.cbuild`).
"""

from __future__ import annotations

import ctypes
import functools

__all__ = ["spiro_eval"]

_SOURCE = r"""
#include <math.h>

/* return 0, or 1 + the first span whose turning bound exceeds max_turn (the iteration diverged) */
int symspiral_spiro_eval(int n, const double *ks, const double *chord, double lref,
                         const double *gx, const double *gw, const double *G, double turn_per_piece,
                         int max_pieces, int r, const long long *ia, const long long *ib, const double *wb,
                         const double *bendrow, const long long *theta, int nnz, const long long *sel,
                         const double *sign, double *f, double *v, double *Q, double *dQ)
{
    const double two_pi = 6.283185307179586476925286766559;
    const double pi = 3.141592653589793238462643383280;
    for (int s = 0; s < n; ++s) {
        const double *k = ks + 4 * s;
        double bound = fabs(k[0]) + 0.5 * fabs(k[1]) + 0.125 * fabs(k[2]) + fabs(k[3]) / 48.0;
        if (!(bound <= turn_per_piece * max_pieces))
            return 1 + s;
        int pieces = (int)ceil(bound / turn_per_piece);
        if (pieces < 1) pieces = 1;
        double h = 1.0 / pieces, zr = 0.0, zi = 0.0, A[4] = {0, 0, 0, 0}, B[4] = {0, 0, 0, 0};
        for (int p = 0; p < pieces; ++p) {
            for (int q = 0; q < 16; ++q) {
                double u = -0.5 + h * (p + 0.5 * (gx[q] + 1.0)), w = 0.5 * h * gw[q];
                double pw[4];
                pw[0] = u;
                pw[1] = u * u / 2.0;
                pw[2] = u * u * u / 6.0;
                pw[3] = u * u * u * u / 24.0;
                double th = k[0] * pw[0] + k[1] * pw[1] + k[2] * pw[2] + k[3] * pw[3];
                double c = cos(th) * w, sn = sin(th) * w;
                zr += c;
                zi += sn;
                for (int j = 0; j < 4; ++j) {
                    A[j] += pw[j] * c;
                    B[j] += pw[j] * sn;
                }
            }
        }
        double cabs = hypot(zr, zi), psi = atan2(zi, zr);
        double rr = cabs * (lref / chord[s]), dr[4], dpsi[4], rp[4], drp[4][4];
        for (int j = 0; j < 4; ++j) {  /* dz_j = -B_j + i A_j; conj(z) dz_j */
            double re = -zr * B[j] + zi * A[j], im = zr * A[j] + zi * B[j];
            dpsi[j] = im / (cabs * cabs);
            dr[j] = re * (lref / (chord[s] * cabs));
        }
        rp[0] = 1.0; rp[1] = rr; rp[2] = rr * rr; rp[3] = rr * rr * rr;
        for (int j = 0; j < 4; ++j) {
            drp[0][j] = 0.0;
            drp[1][j] = dr[j];
            drp[2][j] = 2.0 * rr * dr[j];
            drp[3][j] = 3.0 * rr * rr * dr[j];
        }
        for (int e = 0; e < 2; ++e) {
            for (int m = 0; m < 4; ++m) {
                const double *g = G + (e * 4 + m) * 4;
                double D = g[0] * k[0] + g[1] * k[1] + g[2] * k[2] + g[3] * k[3];
                Q[(s * 2 + e) * 4 + m] = D * rp[m] - (m == 0 ? psi : 0.0);
                double *dq = dQ + ((s * 2 + e) * 4 + m) * 4;
                for (int j = 0; j < 4; ++j)
                    dq[j] = g[j] * rp[m] + D * drp[m][j] - (m == 0 ? dpsi[j] : 0.0);
            }
        }
    }
    for (int i = 0; i < r; ++i) {
        double x = Q[ia[i]] - wb[i] * Q[ib[i]] - bendrow[i];
        if (theta[i]) {
            double y = x + pi;
            x = y - two_pi * floor(y / two_pi) - pi;
        }
        f[i] = x;
    }
    for (int i = 0; i < nnz; ++i)
        v[i] = sign[i] * dQ[sel[i]];
    return 0;
}
"""


@functools.lru_cache(maxsize=1)
def spiro_eval():
    """The compiled evaluator (a ctypes function; arguments as in ``_SOURCE``), or None where no C
    compiler builds it."""
    from ..numeric.cbuild import CompilerNotFound, compile_library

    try:
        path = compile_library(_SOURCE, stem="symspiral_spiro_eval")
        lib = ctypes.CDLL(str(path))
    except (CompilerNotFound, OSError):
        return None
    fn = lib.symspiral_spiro_eval
    P, I, D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    fn.argtypes = [I, P, P, D, P, P, P, D, I, I, P, P, P, P, P, I, P, P, P, P, P, P]
    fn.restype = I
    return fn
