/* Banded LU with partial pivoting and the solve, in place: the one band solver of symspiral, used by
   the whole-solve engine (codegen/whole_solve_engine.c, expanded into its source) and by the ctypes
   path of numeric/band.py (compiled on its own).

   LAPACK dgbsv storage, column-major, ldab = 2 kl + ku + 1, A(i, j) at ab[kl + ku + i - j + j*ldab];
   rows 0..kl-1 hold the fill-in.  The right-hand side is eliminated along.  Each returns 0, or j + 1
   when pivot j is zero or not finite.  SYMSPIRAL_BAND_API (default: static) sets the linkage. */
#ifndef SYMSPIRAL_BAND_LU_H
#define SYMSPIRAL_BAND_LU_H
#include <math.h>
#include <stdint.h>
#ifndef SYMSPIRAL_BAND_API
#define SYMSPIRAL_BAND_API static
#endif

#define BA(i, j) ab[kv + (i) - (j) + (j) * ldab]
SYMSPIRAL_BAND_API int symspiral_band_solve(int64_t n, int64_t kl, int64_t ku, double *restrict ab, double *restrict b)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1;
    int64_t ju = 0;
    for (int64_t j = 0; j < n; ++j) {
        int64_t km = kl < n - 1 - j ? kl : n - 1 - j;
        int64_t p = 0;
        double amax = fabs(BA(j, j));
        for (int64_t r = 1; r <= km; ++r)
            if (fabs(BA(j + r, j)) > amax) { amax = fabs(BA(j + r, j)); p = r; }
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);
        int64_t jl = j + ku + p < n - 1 ? j + ku + p : n - 1;
        if (jl > ju) ju = jl;
        if (p) {
            for (int64_t c = j; c <= ju; ++c) { double t = BA(j, c); BA(j, c) = BA(j + p, c); BA(j + p, c) = t; }
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;
        }
        const double piv = BA(j, j);
        for (int64_t r = 1; r <= km; ++r) {
            const double l = BA(j + r, j) / piv;
            BA(j + r, j) = l;
            for (int64_t c = j + 1; c <= ju; ++c) BA(j + r, c) -= l * BA(j, c);
            b[j + r] -= l * b[j];
        }
    }
    for (int64_t j = n - 1; j >= 0; --j) {
        double s = b[j];
        int64_t cmax = j + kv < n - 1 ? j + kv : n - 1;
        for (int64_t c = cmax; c > j; --c) s -= BA(j, c) * b[c];  /* b[j + 1], just found, last */
        b[j] = s / BA(j, j);
    }
    return 0;
}
#undef BA

/* The same elimination for kl = ku = 3 with the row operations over the whole band width kl + ku
   (entries beyond the fill so far are zeros, which the operations leave unchanged): fixed trip
   counts the compiler unrolls. */
#define BA3(i, j) ab[6 + (i) - (j) + (j) * 10]
SYMSPIRAL_BAND_API int symspiral_band_solve33(int64_t n, double *restrict ab, double *restrict b)
{
    for (int64_t j = 0; j < n; ++j) {
        const int64_t km = 3 < n - 1 - j ? 3 : n - 1 - j, cmax = j + 6 < n - 1 ? j + 6 : n - 1;
        int64_t p = 0;
        double amax = fabs(BA3(j, j));
        for (int64_t r = 1; r <= km; ++r)
            if (fabs(BA3(j + r, j)) > amax) { amax = fabs(BA3(j + r, j)); p = r; }
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);
        if (p) {
            for (int64_t c = j; c <= cmax; ++c) { double t = BA3(j, c); BA3(j, c) = BA3(j + p, c); BA3(j + p, c) = t; }
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;
        }
        const double piv = BA3(j, j);
        if (km == 3 && cmax == j + 6) {
            for (int64_t r = 1; r <= 3; ++r) {
                const double l = BA3(j + r, j) / piv;
                BA3(j + r, j) = l;
                for (int64_t c = j + 1; c <= j + 6; ++c) BA3(j + r, c) -= l * BA3(j, c);
                b[j + r] -= l * b[j];
            }
        } else {
            for (int64_t r = 1; r <= km; ++r) {
                const double l = BA3(j + r, j) / piv;
                BA3(j + r, j) = l;
                for (int64_t c = j + 1; c <= cmax; ++c) BA3(j + r, c) -= l * BA3(j, c);
                b[j + r] -= l * b[j];
            }
        }
    }
    for (int64_t j = n - 1; j >= 0; --j) {
        double s = b[j];
        const int64_t cmax = j + 6 < n - 1 ? j + 6 : n - 1;
        for (int64_t c = cmax; c > j; --c) s -= BA3(j, c) * b[c];
        b[j] = s / BA3(j, j);
    }
    return 0;
}
#undef BA3
#endif
