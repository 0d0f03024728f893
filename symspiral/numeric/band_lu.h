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

/* The same elimination for fixed small kl, ku (the compiler unrolls the constant trip counts), with the
   row operations over the whole width kv = kl + ku: entries beyond the fill so far are zeros, which the
   operations leave unchanged, so the results are those of symspiral_band_solve to the bit.  Because of
   that, the input's upper band may be wider than ku in its first kl rows: the solve is exact when every
   row i's last nonzero column is <= max(i, kl) + ku (the fill of a pivot row never passes j + kv). */
#if defined(__GNUC__)
#define SYMSPIRAL_BAND_INLINE static inline __attribute__((always_inline))
#else
#define SYMSPIRAL_BAND_INLINE static inline
#endif
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 8
#define SYMSPIRAL_UNROLL _Pragma("GCC unroll 8")
#elif defined(__clang__)
#define SYMSPIRAL_UNROLL _Pragma("unroll 8")
#else
#define SYMSPIRAL_UNROLL
#endif
#define BAF(i, j) ab[kv + (i) - (j) + (j) * ldab]
/* The back substitution of the fixed-width factors (upper band kv): the last kv rows by the loop of
   variable length, the others with kv terms, each sum in the order c = j + kv .. j + 1 (the same value) */
SYMSPIRAL_BAND_INLINE void symspiral_band_fixed_back(int64_t n, const int64_t kv, const int64_t ldab,
                                                     const double *restrict ab, double *restrict b)
{
    int64_t j = n - 1;
    for (; j >= 0 && j + kv > n - 1; --j) {
        double s = b[j];
        for (int64_t c = n - 1; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
    for (; j >= 0; --j) {
        double s = b[j];
        SYMSPIRAL_UNROLL
        for (int64_t c = j + kv; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
}
SYMSPIRAL_BAND_INLINE int symspiral_band_fixed(int64_t n, const int64_t kl, const int64_t ku, double *restrict ab,
                                               double *restrict b, unsigned char *restrict piv)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1;
    for (int64_t j = 0; j < n; ++j) {
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j, cmax = j + kv < n - 1 ? j + kv : n - 1;
        int64_t p = 0;
        double amax = fabs(BAF(j, j));
        if (km == kl) { /* the interior: constant trip counts (the same comparisons in the same order) */
            SYMSPIRAL_UNROLL
            for (int64_t r = 1; r <= kl; ++r)
                if (fabs(BAF(j + r, j)) > amax) { amax = fabs(BAF(j + r, j)); p = r; }
        } else {
            for (int64_t r = 1; r <= km; ++r)
                if (fabs(BAF(j + r, j)) > amax) { amax = fabs(BAF(j + r, j)); p = r; }
        }
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);
        if (piv) piv[j] = (unsigned char)p; /* the row swaps, for symspiral_band_fixed_resolve */
        if (p) {
            if (cmax == j + kv) {
                SYMSPIRAL_UNROLL
                for (int64_t c = j; c <= j + kv; ++c) { double t = BAF(j, c); BAF(j, c) = BAF(j + p, c); BAF(j + p, c) = t; }
            } else {
                for (int64_t c = j; c <= cmax; ++c) { double t = BAF(j, c); BAF(j, c) = BAF(j + p, c); BAF(j + p, c) = t; }
            }
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;
        }
        const double piv = BAF(j, j);
        if (km == kl && cmax == j + kv) {
            for (int64_t r = 1; r <= kl; ++r) {
                const double l = BAF(j + r, j) / piv;
                BAF(j + r, j) = l;
                SYMSPIRAL_UNROLL
                for (int64_t c = j + 1; c <= j + kv; ++c) BAF(j + r, c) -= l * BAF(j, c);
                b[j + r] -= l * b[j];
            }
        } else {
            for (int64_t r = 1; r <= km; ++r) {
                const double l = BAF(j + r, j) / piv;
                BAF(j + r, j) = l;
                for (int64_t c = j + 1; c <= cmax; ++c) BAF(j + r, c) -= l * BAF(j, c);
                b[j + r] -= l * b[j];
            }
        }
    }
    symspiral_band_fixed_back(n, kv, ldab, ab, b);
    return 0;
}

/* Another right-hand side b with the factors symspiral_band_fixed left in ab and its row swaps piv: the
   same operations on b as in the factorization, then the same back substitution. */
SYMSPIRAL_BAND_INLINE void symspiral_band_fixed_resolve(int64_t n, const int64_t kl, const int64_t ku,
                                                        const double *restrict ab, const unsigned char *restrict piv,
                                                        double *restrict b)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1;
    for (int64_t j = 0; j < n; ++j) {
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j, p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        if (km == kl) {
            SYMSPIRAL_UNROLL
            for (int64_t r = 1; r <= kl; ++r) b[j + r] -= BAF(j + r, j) * b[j];
        } else {
            for (int64_t r = 1; r <= km; ++r) b[j + r] -= BAF(j + r, j) * b[j];
        }
    }
    symspiral_band_fixed_back(n, kv, ldab, ab, b);
}
/* The not-a-knot layout's extents before j4 (symspiral_band_fixed43s): span i's rows have their nonzeros in
   columns 3 i .. 3 i + 4 (rho_i, theta_i, ds_i, rho_i+1, theta_i+1), the first merge row in columns 0 .. 6.
   The rows with a nonzero in column j (j in span i's block, 3 i <= j <= 3 i + 2) are span i's and span
   i - 1's (columns <= 3 i + 1), the merge row (block 0) and rows filled from earlier pivot rows; a row
   operation of column j' leaves the row's last nonzero at most that of the pivot row.  By induction every
   row with a nonzero in column j ends at or before E(j) = max(3 floor(j / 3) + 4, 6), and so do U's row j
   and the pivot row's swap: column j's row operations span columns j + 1 .. E(j) (6, 5, 4 in block 0,
   then 4, 3, 2) instead of j + 1 .. j + 6, the back substitution E(j) - j terms.  The operations left out
   subtract products with zeros (at most the sign of a zero differs), so the results are those of the full
   width, and of symspiral_band_fixed(n, 4, 3). */
#define SYMSPIRAL_43S_WIDTH(j) ((j) < 3 ? 6 - (j) : 4 - (j) % 3)
/* back substitution of row j with W upper terms, in the order c = j + W .. j + 1 */
#define SYMSPIRAL_43S_BACK(W)                                         \
    do {                                                              \
        double s = b[j];                                              \
        SYMSPIRAL_UNROLL                                              \
        for (int64_t c = j + (W); c > j; --c) s -= BAF(j, c) * b[c];  \
        b[j] = s / BAF(j, j);                                         \
    } while (0)
/* the back substitution of symspiral_band_fixed43s's factors: rows before j4 with their E(j) - j terms */
SYMSPIRAL_BAND_INLINE void symspiral_band_fixed43s_back(int64_t n, int64_t j4, const double *restrict ab,
                                                        double *restrict b)
{
    const int64_t kv = 7, ldab = 12;
    if (j4 > n - kv - 1) j4 = n - kv - 1; /* as the factorization's */
    if (j4 < 0) j4 = 0;
    int64_t j = n - 1;
    if (n >= kv) { /* the last kv rows: 0 .. 6 terms, as constants (the same sums, c = n - 1 .. j + 1) */
        SYMSPIRAL_43S_BACK(0); --j;
        SYMSPIRAL_43S_BACK(1); --j;
        SYMSPIRAL_43S_BACK(2); --j;
        SYMSPIRAL_43S_BACK(3); --j;
        SYMSPIRAL_43S_BACK(4); --j;
        SYMSPIRAL_43S_BACK(5); --j;
        SYMSPIRAL_43S_BACK(6); --j;
    }
    for (; j >= 0 && j + kv > n - 1; --j) {
        double s = b[j];
        for (int64_t c = n - 1; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
    for (; j >= j4; --j) {
        double s = b[j];
        SYMSPIRAL_UNROLL
        for (int64_t c = j + kv; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
    for (; j >= 3; --j) /* the widths 4, 3, 2 of a block as constants */
        switch (j % 3) {
        case 0: SYMSPIRAL_43S_BACK(4); break;
        case 1: SYMSPIRAL_43S_BACK(3); break;
        default: SYMSPIRAL_43S_BACK(2);
        }
    for (; j >= 0; --j) {
        const int64_t w = SYMSPIRAL_43S_WIDTH(j);
        double s = b[j];
        for (int64_t c = j + w; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
}

/* kl 4, ku 3 storage (ldab 12) whose columns before j4 are of a kl 3 band: there the entry 4 rows below the
   diagonal is a structural zero when its column is eliminated (a row r with an entry in column j <= r - 4
   has its first column at j4 or after; the steps before only change rows up to j + 3), so are the pivot
   rows' entries past column j + 6 (their last column <= r + 3, and the fill of pivot rows before stays
   within it) and U's seventh superdiagonal.  Those columns take 3 rows, 7 columns per row operation and 6
   back-substitution terms instead of 4, 8 and 7: the operations left out only add or subtract products
   with those zeros, so the results are symspiral_band_fixed(n, 4, 3)'s (at most the sign of a zero
   differs).  The not-a-knot ends' layout: j4 = 3 (spans) - 6, the last merge row's first column. */
/* one column j of the kl 3 part: the pivot among rows j .. j + 3, the swap over columns j .. j + W, the row
   operations over columns j + 1 .. j + W; a zero or not finite pivot returns */
#define SYMSPIRAL_43S_COLUMN(W) SYMSPIRAL_43S_COLUMN_K(3, W)
/* the same with KM rows below the diagonal (the last columns: symspiral_band_fixed's km, cmax - j as constants) */
#define SYMSPIRAL_43S_COLUMN_K(KM, W)                                                           \
    do {                                                                                        \
        int64_t p = 0;                                                                          \
        double amax = fabs(BAF(j, j));                                                          \
        SYMSPIRAL_UNROLL                                                                        \
        for (int64_t r = 1; r <= (KM); ++r)                                                     \
            if (fabs(BAF(j + r, j)) > amax) { amax = fabs(BAF(j + r, j)); p = r; }              \
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);                                \
        if (piv) piv[j] = (unsigned char)p;                                                     \
        if (p) {                                                                                \
            SYMSPIRAL_UNROLL                                                                    \
            for (int64_t c = j; c <= j + (W); ++c) {                                            \
                double t = BAF(j, c); BAF(j, c) = BAF(j + p, c); BAF(j + p, c) = t;             \
            }                                                                                   \
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;                                     \
        }                                                                                       \
        const double pv = BAF(j, j);                                                            \
        for (int64_t r = 1; r <= (KM); ++r) {                                                   \
            const double l = BAF(j + r, j) / pv;                                                \
            BAF(j + r, j) = l;                                                                  \
            SYMSPIRAL_UNROLL                                                                    \
            for (int64_t c = j + 1; c <= j + (W); ++c) BAF(j + r, c) -= l * BAF(j, c);          \
            b[j + r] -= l * b[j];                                                               \
        }                                                                                       \
    } while (0)
/* the steps from the whole blocks of three columns on, shared by symspiral_band_fixed43s and its compact
   storage symspiral_band_43c (BAF their addressing, BACK their back substitution) */
#define SYMSPIRAL_43S_REST(BACK)                                                                                         \
    for (; j + 3 <= j4; ) {                                                                                              \
        SYMSPIRAL_43S_COLUMN(4);                                                                                         \
        ++j;                                                                                                             \
        SYMSPIRAL_43S_COLUMN(3);                                                                                         \
        ++j;                                                                                                             \
        SYMSPIRAL_43S_COLUMN(2);                                                                                         \
        ++j;                                                                                                             \
    }                                                                                                                    \
    for (; j < j4; ++j) {                                                                                                \
        const int64_t w = SYMSPIRAL_43S_WIDTH(j);                                                                        \
        SYMSPIRAL_43S_COLUMN(w);                                                                                         \
    }                                                                                                                    \
    if (j4 == n - kv - 1) { /* the last kv + 1 columns (the layout's own j4 = n - 8): km = min(4, n - 1 - j) rows,       \
                               cmax - j = n - 1 - j columns, as constants */                                             \
        j = j4;                                                                                                          \
        SYMSPIRAL_43S_COLUMN_K(4, 7); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(4, 6); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(4, 5); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(4, 4); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(3, 3); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(2, 2); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(1, 1); ++j;                                                                               \
        SYMSPIRAL_43S_COLUMN_K(0, 0);                                                                                    \
        BACK(n, j4, ab, b);                                                                                              \
        return 0;                                                                                                        \
    }                                                                                                                    \
    for (int64_t j = j4; j < n; ++j) { /* symspiral_band_fixed(n, 4, 3)'s steps */                                       \
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j, cmax = j + kv < n - 1 ? j + kv : n - 1;                      \
        int64_t p = 0;                                                                                                   \
        double amax = fabs(BAF(j, j));                                                                                   \
        for (int64_t r = 1; r <= km; ++r)                                                                                \
            if (fabs(BAF(j + r, j)) > amax) { amax = fabs(BAF(j + r, j)); p = r; }                                       \
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);                                                         \
        if (piv) piv[j] = (unsigned char)p;                                                                              \
        if (p) {                                                                                                         \
            for (int64_t c = j; c <= cmax; ++c) { double t = BAF(j, c); BAF(j, c) = BAF(j + p, c); BAF(j + p, c) = t; }  \
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;                                                              \
        }                                                                                                                \
        const double pv = BAF(j, j);                                                                                     \
        for (int64_t r = 1; r <= km; ++r) {                                                                              \
            const double l = BAF(j + r, j) / pv;                                                                         \
            BAF(j + r, j) = l;                                                                                           \
            for (int64_t c = j + 1; c <= cmax; ++c) BAF(j + r, c) -= l * BAF(j, c);                                      \
            b[j + r] -= l * b[j];                                                                                        \
        }                                                                                                                \
    }                                                                                                                    \
    BACK(n, j4, ab, b);                                                                                                  \
    return 0;
SYMSPIRAL_BAND_INLINE int symspiral_band_fixed43s(int64_t n, int64_t j4, double *restrict ab, double *restrict b,
                                                  unsigned char *restrict piv)
{
    const int64_t kl = 4, ku = 3, kv = kl + ku, ldab = 2 * kl + ku + 1;
    if (j4 > n - kv - 1) j4 = n - kv - 1; /* the columns of full width only */
    if (j4 < 0) j4 = 0;
    int64_t j = 0;
    /* block 0, then whole blocks of three columns (widths 4, 3, 2: constants the compiler unrolls), then
       the columns left before j4 */
    if (j4 >= 3) { /* block 0: widths 6, 5, 4 */
        SYMSPIRAL_43S_COLUMN(6);
        ++j;
        SYMSPIRAL_43S_COLUMN(5);
        ++j;
        SYMSPIRAL_43S_COLUMN(4);
        ++j;
    }
    for (; j < 3 && j < j4; ++j) {
        const int64_t w = SYMSPIRAL_43S_WIDTH(j);
        SYMSPIRAL_43S_COLUMN(w);
    }
    SYMSPIRAL_43S_REST(symspiral_band_fixed43s_back);
}

/* symspiral_band_fixed43s on a compact storage (the engine's not-a-knot layout at scale, ws_step): before
   column j4 the entries it reads or writes lie at i - j = -4 .. 3 (L's three rows below the diagonal;
   U's row j ends at E(j) <= j + 4 past block 0), so those columns keep 8 doubles instead of dgbsv's 12.
   Columns 0 .. H - 1 (block 0's rows reach column 6, i - j = -6) and j4 .. n - 1 (the full width of
   symspiral_band_fixed(n, 4, 3)'s last steps) keep dgbsv's 12 (kv 7); columns H .. j4 - 1 hold A(i, j) at
   8 (j - H) + 4 + i - j after the first 12 H doubles, 12 H + 8 (T - H) + 12 (n - T) doubles in all
   (T = j4, clipped as symspiral_band_fixed43s clips it; SYMSPIRAL_43C_MIN at least).  The same steps in
   the same order as symspiral_band_fixed43s, so the same doubles; only the addresses differ.  At 10^6
   points 96 MB less fresh memory. */
#undef BAF /* defined per section below */
#define SYMSPIRAL_43C_H 7
#define SYMSPIRAL_43C_MIN 16 /* T at least this, so that the compact columns hold whole blocks */
/* the j4 symspiral_band_fixed43s takes for n columns (its clip) */
SYMSPIRAL_BAND_INLINE int64_t symspiral_43c_t(int64_t n, int64_t j4)
{
    if (j4 > n - 8) j4 = n - 8;
    return j4 < 0 ? 0 : j4;
}
/* the first double of column j */
SYMSPIRAL_BAND_INLINE int64_t symspiral_43c_col(int64_t j, int64_t T)
{
    const int64_t H = SYMSPIRAL_43C_H;
    return j < H ? 12 * j : (j < T ? 12 * H + 8 * (j - H) : 12 * H + 8 * (T - H) + 12 * (j - T));
}
/* A(i, j)'s index */
SYMSPIRAL_BAND_INLINE int64_t symspiral_43c_at(int64_t i, int64_t j, int64_t T)
{
    return symspiral_43c_col(j, T) + (j >= SYMSPIRAL_43C_H && j < T ? 4 : 7) + i - j;
}
/* the storage's doubles for n columns */
SYMSPIRAL_BAND_INLINE int64_t symspiral_43c_size(int64_t n, int64_t j4)
{
    return symspiral_43c_col(n, symspiral_43c_t(n, j4));
}
/* any column (BAG) and a compact column's, am = ab + 4 H + 4 (BAC) */
#define BAG(i, j) ab[symspiral_43c_at((i), (j), T)]
#define BAC(i, j) am[(i) - (j) + 8 * (j)]
SYMSPIRAL_BAND_INLINE void symspiral_band_43c_back(int64_t n, int64_t j4, const double *restrict ab,
                                                   double *restrict b)
{
    const int64_t kv = 7, T = symspiral_43c_t(n, j4);
    const double *restrict am = ab + 4 * SYMSPIRAL_43C_H + 4;
    j4 = T;
    int64_t j = n - 1;
#define BAF BAG
    if (n >= kv) {
        SYMSPIRAL_43S_BACK(0); --j;
        SYMSPIRAL_43S_BACK(1); --j;
        SYMSPIRAL_43S_BACK(2); --j;
        SYMSPIRAL_43S_BACK(3); --j;
        SYMSPIRAL_43S_BACK(4); --j;
        SYMSPIRAL_43S_BACK(5); --j;
        SYMSPIRAL_43S_BACK(6); --j;
    }
    for (; j >= 0 && j + kv > n - 1; --j) {
        double s = b[j];
        for (int64_t c = n - 1; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
    for (; j >= j4; --j) {
        double s = b[j];
        for (int64_t c = j + kv; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
    for (; j >= 3 && j + 4 >= T; --j) /* rows reading a column at or after T */
        switch (j % 3) {
        case 0: SYMSPIRAL_43S_BACK(4); break;
        case 1: SYMSPIRAL_43S_BACK(3); break;
        default: SYMSPIRAL_43S_BACK(2);
        }
#undef BAF
#define BAF BAC
    for (; j >= 9; --j) /* rows of compact columns only (H <= j, j + 4 < T) */
        switch (j % 3) {
        case 0: SYMSPIRAL_43S_BACK(4); break;
        case 1: SYMSPIRAL_43S_BACK(3); break;
        default: SYMSPIRAL_43S_BACK(2);
        }
#undef BAF
#define BAF BAG
    for (; j >= 3; --j)
        switch (j % 3) {
        case 0: SYMSPIRAL_43S_BACK(4); break;
        case 1: SYMSPIRAL_43S_BACK(3); break;
        default: SYMSPIRAL_43S_BACK(2);
        }
    for (; j >= 0; --j) {
        const int64_t w = SYMSPIRAL_43S_WIDTH(j);
        double s = b[j];
        for (int64_t c = j + w; c > j; --c) s -= BAF(j, c) * b[c];
        b[j] = s / BAF(j, j);
    }
#undef BAF
}
/* symspiral_band_fixed43s's steps on the compact storage; n columns with T = symspiral_43c_t(n, j4) at least
   SYMSPIRAL_43C_MIN (the caller's choice of storage) */
SYMSPIRAL_BAND_INLINE int symspiral_band_43c(int64_t n, int64_t j4, double *restrict ab, double *restrict b,
                                             unsigned char *restrict piv)
{
    const int64_t kl = 4, kv = 7, T = symspiral_43c_t(n, j4);
    double *restrict am = ab + 4 * SYMSPIRAL_43C_H + 4;
    j4 = T;
    int64_t j = 0;
#define BAF BAG
    SYMSPIRAL_43S_COLUMN(6); /* block 0: widths 6, 5, 4 (j4 >= 3) */
    ++j;
    SYMSPIRAL_43S_COLUMN(5);
    ++j;
    SYMSPIRAL_43S_COLUMN(4);
    ++j;
    for (; j < 9; ) { /* blocks 1, 2: columns before H among those they reach */
        SYMSPIRAL_43S_COLUMN(4);
        ++j;
        SYMSPIRAL_43S_COLUMN(3);
        ++j;
        SYMSPIRAL_43S_COLUMN(2);
        ++j;
    }
#undef BAF
#define BAF BAC
    for (; j + 3 <= j4 && j + 4 < T; ) { /* blocks that reach compact columns only */
        SYMSPIRAL_43S_COLUMN(4);
        ++j;
        SYMSPIRAL_43S_COLUMN(3);
        ++j;
        SYMSPIRAL_43S_COLUMN(2);
        ++j;
    }
#undef BAF
#define BAF BAG
    SYMSPIRAL_43S_REST(symspiral_band_43c_back);
#undef BAF
}
/* another right-hand side with symspiral_band_43c's factors (symspiral_band_fixed43s_resolve's steps) */
SYMSPIRAL_BAND_INLINE void symspiral_band_43c_resolve(int64_t n, int64_t j4, const double *restrict ab,
                                                      const unsigned char *restrict piv, double *restrict b)
{
    const int64_t kl = 4, T = symspiral_43c_t(n, j4), H = SYMSPIRAL_43C_H;
    const double *restrict am = ab + 4 * H + 4;
    j4 = T;
    int64_t j = 0;
    for (; j < H; ++j) {
        const int64_t p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        for (int64_t r = 1; r <= 3; ++r) b[j + r] -= BAG(j + r, j) * b[j];
    }
    for (; j < j4; ++j) { /* compact columns (H <= j < T = j4) */
        const int64_t p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        SYMSPIRAL_UNROLL
        for (int64_t r = 1; r <= 3; ++r) b[j + r] -= BAC(j + r, j) * b[j];
    }
    for (; j < n; ++j) {
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j, p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        for (int64_t r = 1; r <= km; ++r) b[j + r] -= BAG(j + r, j) * b[j];
    }
    symspiral_band_43c_back(n, j4, ab, b);
}
#undef BAG
#undef BAC
#define BAF(i, j) ab[kv + (i) - (j) + (j) * ldab]
#undef SYMSPIRAL_43S_COLUMN
#undef SYMSPIRAL_43S_COLUMN_K

/* another right-hand side with symspiral_band_fixed43s's factors (the same j4) */
SYMSPIRAL_BAND_INLINE void symspiral_band_fixed43s_resolve(int64_t n, int64_t j4, const double *restrict ab,
                                                           const unsigned char *restrict piv, double *restrict b)
{
    const int64_t kl = 4, ku = 3, kv = kl + ku, ldab = 2 * kl + ku + 1;
    if (j4 > n - kv - 1) j4 = n - kv - 1;
    if (j4 < 0) j4 = 0;
    for (int64_t j = 0; j < j4; ++j) {
        const int64_t p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        SYMSPIRAL_UNROLL
        for (int64_t r = 1; r <= 3; ++r) b[j + r] -= BAF(j + r, j) * b[j];
    }
    for (int64_t j = j4; j < n; ++j) {
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j, p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        for (int64_t r = 1; r <= km; ++r) b[j + r] -= BAF(j + r, j) * b[j];
    }
    symspiral_band_fixed43s_back(n, j4, ab, b);
}
#undef SYMSPIRAL_43S_BACK
#undef SYMSPIRAL_43S_WIDTH
#undef BAF

/* kl = ku = 3 (ldab 10): the interleaved square layout with end tangents */
SYMSPIRAL_BAND_API int symspiral_band_solve33(int64_t n, double *restrict ab, double *restrict b)
{
    return symspiral_band_fixed(n, 3, 3, ab, b, 0);
}

/* kl = 4, ku = 3 (ldab 12): the not-a-knot ends (a merge row in place of each end tangent; at the right end
   the merge row sits four rows below its first column) */
SYMSPIRAL_BAND_API int symspiral_band_solve43(int64_t n, double *restrict ab, double *restrict b)
{
    return symspiral_band_fixed(n, 4, 3, ab, b, 0);
}

/* symspiral_band_solve43 keeping its row swaps in piv (n bytes), and another right-hand side solved with
   the factors it left (the engine's chord steps, ws_step) */
SYMSPIRAL_BAND_API int symspiral_band_factor43(int64_t n, double *restrict ab, double *restrict b,
                                               unsigned char *restrict piv)
{
    return symspiral_band_fixed(n, 4, 3, ab, b, piv);
}

SYMSPIRAL_BAND_API void symspiral_band_resolve43(int64_t n, const double *restrict ab,
                                                 const unsigned char *restrict piv, double *restrict b)
{
    symspiral_band_fixed_resolve(n, 4, 3, ab, piv, b);
}
#endif
