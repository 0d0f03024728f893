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

__all__ = ["spiro_eval", "spiro_dense_step", "spiro_band_step", "spiro_newton"]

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

/* the Newton step of a small list: A (m x m, row-major) = the entries v at their flat places, then
   A step = -f by Gaussian elimination with partial pivoting; return 0, or 1 if A is singular */
int symspiral_spiro_dense_step(int m, int nnz, const long long *flat, const double *v, const double *f,
                               double *A, double *step)
{
    for (int i = 0; i < m * m; ++i) A[i] = 0.0;
    for (int i = 0; i < nnz; ++i) A[flat[i]] += v[i];
    for (int i = 0; i < m; ++i) step[i] = -f[i];
    for (int k = 0; k < m; ++k) {
        int p = k;
        double best = fabs(A[k * m + k]);
        for (int i = k + 1; i < m; ++i) {
            double a = fabs(A[i * m + k]);
            if (a > best) { best = a; p = i; }
        }
        if (!(best > 0.0)) return 1;
        if (p != k) {
            for (int j = k; j < m; ++j) { double t = A[k * m + j]; A[k * m + j] = A[p * m + j]; A[p * m + j] = t; }
            double t = step[k]; step[k] = step[p]; step[p] = t;
        }
        double inv = 1.0 / A[k * m + k];
        for (int i = k + 1; i < m; ++i) {
            double l = A[i * m + k] * inv;
            if (l != 0.0) {
                for (int j = k + 1; j < m; ++j) A[i * m + j] -= l * A[k * m + j];
                step[i] -= l * step[k];
            }
        }
    }
    for (int k = m - 1; k >= 0; --k) {
        double acc = step[k];
        for (int j = k + 1; j < m; ++j) acc -= A[k * m + j] * step[j];
        step[k] = acc / A[k * m + k];
    }
    return 0;
}

/* the Newton step of a long list on its band: rows and columns reordered (row i of the band is equation
   rowof[i], band column q is unknown colof[q]; kl, ku the widths), band row i holding columns i - kl ..
   i + ku + kl (W = 2 kl + ku + 1 entries: room for the fill of row exchanges), the entries v at their places
   bflat; Gaussian elimination with partial pivoting inside the band (LAPACK's gbtrf scheme); return 0, or 1
   if the matrix is singular */
int symspiral_spiro_band_step(int m, int kl, int ku, int nnz, const long long *bflat, const double *v,
                              const double *f, const long long *rowof, const long long *colof, double *B,
                              double *y, double *step)
{
    const int W = 2 * kl + ku + 1;
#define R(i, j) B[(long long)(i) * W + (j) - (i) + kl]
    for (long long i = 0; i < (long long)m * W; ++i) B[i] = 0.0;
    for (int i = 0; i < nnz; ++i) B[bflat[i]] += v[i];
    for (int i = 0; i < m; ++i) y[i] = -f[rowof[i]];
    for (int k = 0; k < m; ++k) {
        int last = k + kl < m - 1 ? k + kl : m - 1, right = k + ku + kl < m - 1 ? k + ku + kl : m - 1;
        int p = k;
        double best = fabs(R(k, k));
        for (int i = k + 1; i <= last; ++i) {
            double a = fabs(R(i, k));
            if (a > best) { best = a; p = i; }
        }
        if (!(best > 0.0)) return 1;
        if (p != k) {
            for (int j = k; j <= right; ++j) { double t = R(k, j); R(k, j) = R(p, j); R(p, j) = t; }
            double t = y[k]; y[k] = y[p]; y[p] = t;
        }
        double inv = 1.0 / R(k, k);
        for (int i = k + 1; i <= last; ++i) {
            double l = R(i, k) * inv;
            if (l != 0.0) {
                for (int j = k + 1; j <= right; ++j) R(i, j) -= l * R(k, j);
                y[i] -= l * y[k];
            }
        }
    }
    for (int k = m - 1; k >= 0; --k) {
        int right = k + ku + kl < m - 1 ? k + ku + kl : m - 1;
        double acc = y[k];
        for (int j = k + 1; j <= right; ++j) acc -= R(k, j) * y[j];
        y[k] = acc / R(k, k);
    }
    for (int q = 0; q < m; ++q) step[colof[q]] = y[q];
#undef R
    return 0;
}

/* libspiro's whole iteration (spiro_solve.solve_spiro, whose Python loop this is): from the unknowns x (m),
   full Newton steps, each span's turn k0 (flags first) reduced into (-2pi, 2pi] after each; the largest
   residual of every evaluation in hist (n_hist of them).  Stops when converged (<= tol), at rounding
   (below 1e-9 and not halved by the last step), on a non-finite residual, or after max_iter steps.
   Returns 0 (the caller judges hist), 1 singular step, 2 diverged (a span's turn past the quadrature's reach). */
int symspiral_spiro_newton(int n, double *ks, const double *chord, double lref, const double *gx, const double *gw,
                           const double *G, double turn_per_piece, int max_pieces, int r, const long long *ia,
                           const long long *ib, const double *wb, const double *bendrow, const long long *theta,
                           int nnz, const long long *sel, const double *sign, double *f, double *v, double *Q,
                           double *dQ, int m, const long long *where, const long long *first, double *x, int band,
                           int kl, int ku, const long long *flat, const long long *rowof, const long long *colof,
                           double *work, double *y, double *step, double tol, int max_iter, double *hist,
                           int *n_hist)
{
    const double two_pi = 6.283185307179586476925286766559;
    const double pi = 3.141592653589793238462643383280;
    int count = 0, status = 0;
    for (int it = 0; it < max_iter; ++it) {
        for (int i = 0; i < m; ++i) ks[where[i]] = x[i];
        if (symspiral_spiro_eval(n, ks, chord, lref, gx, gw, G, turn_per_piece, max_pieces, r, ia, ib, wb, bendrow,
                                 theta, nnz, sel, sign, f, v, Q, dQ)) { status = 2; break; }
        double fn = 0.0;
        for (int i = 0; i < r; ++i) {
            double a = fabs(f[i]);
            if (a != a) { fn = a; break; }
            if (a > fn) fn = a;
        }
        hist[count++] = fn;
        if (!isfinite(fn) || fn <= tol || (count > 1 && fn < 1e-9 && fn >= 0.5 * hist[count - 2])) break;
        int bad = band ? symspiral_spiro_band_step(m, kl, ku, nnz, flat, v, f, rowof, colof, work, y, step)
                       : symspiral_spiro_dense_step(m, nnz, flat, v, f, work, step);
        for (int i = 0; i < m && !bad; ++i)
            if (!isfinite(step[i])) bad = 1;
        if (bad) { status = 1; break; }
        for (int i = 0; i < m; ++i) {
            x[i] += step[i];
            if (first[i]) {
                double h = 0.5 * x[i] + pi;
                x[i] = 2.0 * (h - two_pi * floor(h / two_pi) - pi);
            }
        }
    }
    for (int i = 0; i < m; ++i) ks[where[i]] = x[i];
    *n_hist = count;
    return status;
}
"""


@functools.lru_cache(maxsize=1)
def _library():
    from ..numeric.cbuild import CompilerNotFound, compile_library

    try:
        path = compile_library(_SOURCE, stem="symspiral_spiro_eval")
        lib = ctypes.CDLL(str(path))
    except (CompilerNotFound, OSError):
        return None
    P, I, D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    lib.symspiral_spiro_eval.argtypes = [I, P, P, D, P, P, P, D, I, I, P, P, P, P, P, I, P, P, P, P, P, P]
    lib.symspiral_spiro_eval.restype = I
    lib.symspiral_spiro_dense_step.argtypes = [I, I, P, P, P, P, P]
    lib.symspiral_spiro_dense_step.restype = I
    lib.symspiral_spiro_band_step.argtypes = [I, I, I, I, P, P, P, P, P, P, P, P]
    lib.symspiral_spiro_band_step.restype = I
    lib.symspiral_spiro_newton.argtypes = lib.symspiral_spiro_eval.argtypes + [
        I, P, P, P, I, I, I, P, P, P, P, P, P, D, I, P, P]
    lib.symspiral_spiro_newton.restype = I
    return lib


def spiro_eval():
    """The compiled evaluator (a ctypes function; arguments as in ``_SOURCE``), or None where no C
    compiler builds it."""
    lib = _library()
    return None if lib is None else lib.symspiral_spiro_eval


def spiro_dense_step():
    """The compiled dense Newton step (assembly and LU with partial pivoting), or None."""
    lib = _library()
    return None if lib is None else lib.symspiral_spiro_dense_step


def spiro_newton():
    """The compiled whole iteration (``symspiral_spiro_newton`` in ``_SOURCE``), or None."""
    lib = _library()
    return None if lib is None else lib.symspiral_spiro_newton


def spiro_band_step():
    """The compiled band Newton step (assembly, band LU with partial pivoting, reordering), or None."""
    lib = _library()
    return None if lib is None else lib.symspiral_spiro_band_step
