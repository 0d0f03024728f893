/* The whole square G2 solve of a spiral spline in one call: cubic C2 start, Newton with band LU,
   line search and polish.  Included after the generated kernels (whole_solve_kernels_*.c), which
   define
       ws_span(rows, cols, a, b, L, theta_a, theta_b, dx, dy -> out[18])   span residuals and Jacobian
       ws_heading(t, a, b, L -> out[1])                                    heading th(t) - theta_a
       ws_c_tangent / ws_c_radius / ws_c_curvature / ws_c_merge            constraint rows
   The semantics are those of symspiral.interpolate (backend "numpy") for the cases it covers:
   interpolate._cubic_start, numeric.cubic (scipy's CubicSpline, not-a-knot or clamped),
   System.evaluate's row scaling and numeric.newton.newton's stopping rule, line search and polish.
   Unknowns are interleaved per point: (radii of the point's knots, theta_i, ds_i), so a span's five
   unknowns are adjacent columns and the band is 3/3 without constraints.  A closed contour keeps that
   order; its seam rows tie point n's two unknowns to point 0's, and they are border columns beside the
   band (ws_bordered_solve). */

#include <stdlib.h>
#include <string.h>
#include <time.h>

/* CPU time spent in each phase of the last solves (seconds, summed): checks and layout, cubic start, rows
   and band layout, Newton; read by _phase_times() */
#if defined(_MSC_VER)
#define WS_TLS __declspec(thread)
#else
#define WS_TLS __thread
#endif
/* per thread: solves on other threads (the GIL released) neither race on them nor add to them */
static WS_TLS double g_phase[4];
static WS_TLS int64_t g_count[3]; /* evaluations, Newton steps (LU solves), of those re-solves (ws_step) */
static int g_timing = 0;
static double ws_now(void) {
    if (!g_timing) return 0.0;
    struct timespec t; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

enum { ST_CONVERGED = 0, ST_CAP = 1, ST_NO_DESCENT = 2, ST_SINGULAR = 3, ST_NONFINITE = 4, ST_NOT_HANDLED = 5 };
enum { NH_NONE = 0, NH_POINTS = 1, NH_TURNING = 2, NH_END_SIDE = 3, NH_CONSTRAINT = 4, NH_COUNT = 5,
       NH_SINGULAR_START = 6, NH_MULTIPLICITY = 7, NH_SIZE = 8, NH_MEMORY = 9 };
enum { C_TANGENT = 0, C_RADIUS = 1, C_CURVATURE = 2, C_MERGE = 3, C_SEAM_TANGENT = 4, C_SEAM_RADIUS = 5,
       C_SEAM_CURVATURE = 6 };
/* END_CLOSED: a closed contour, points[n] = points[0], the seam's two rows instead of end tangents */
enum { END_CUBIC = 0, END_GIVEN = 1, END_FREE = 2, END_CLOSED = 3 };

#define WS_PI 3.141592653589793
#define WS_TWO_PI 6.283185307179586
#define WS_EPS 2.220446049250313e-16

/* ------------------------------------------------------------------ work buffers
   A solve's scratch memory lives in a Work, never in globals, so solves on two threads do not share it.
   g_work is kept across the calls that hold the GIL (solve_one, and solve_many when it is free); a call
   that finds it taken (another thread is inside solve_many with the GIL released) uses its own Work. */
typedef struct {
    double *d;
    size_t dcap;
    int64_t *i;
    size_t icap;
    double *band;
    size_t bcap;
} Work;
static Work g_work = {NULL, 0, NULL, 0, NULL, 0};
static int g_work_busy = 0; /* read and set only with the GIL held */

static void ws_work_free(Work *w)
{
    free(w->d);
    free(w->i);
    free(w->band);
    w->d = NULL; w->i = NULL; w->band = NULL;
    w->dcap = w->icap = w->bcap = 0;
}

static int ws_reserve(Work *w, size_t nd, size_t ni)
{
    if (nd > w->dcap) {
        double *p = (double *)realloc(w->d, nd * sizeof(double));
        if (!p) return -1;
        w->d = p;
        w->dcap = nd;
    }
    if (ni > w->icap) {
        int64_t *p = (int64_t *)realloc(w->i, ni * sizeof(int64_t));
        if (!p) return -1;
        w->i = p;
        w->icap = ni;
    }
    return 0;
}

/* the band buffer at least nb doubles; its contents are not kept where it grows (a fresh block: realloc's
   copy would touch as many fresh pages as the old block had) */
static int ws_band_reserve(Work *w, size_t nb)
{
    if (nb > w->bcap) {
        free(w->band);
        w->band = (double *)malloc(nb * sizeof(double));
        w->bcap = w->band ? nb : 0;
        if (!w->band) return -1;
    }
    return 0;
}

/* the band ws_solve_one reserves before its setup, whose points (px, py) it holds at [2 np1, 4 np1) until
   the rows' layout: the plain layouts' band (N unknowns, at most 13 doubles each: ldab + nb), so that
   these grow it no more (the thin entry's framed points at [0, 2 np1) stay until the first loop) */
static size_t ws_band_start(int64_t N, int64_t np1)
{
    const size_t a = (size_t)(13 * N), b = (size_t)(4 * np1);
    return a > b ? a : b;
}

/* ------------------------------------------------------------------ numpy's rounding helpers */
static double ws_mod(double a, double b) /* numpy's floor modulo */
{
    double m = fmod(a, b);
    if (m != 0.0) {
        if ((b < 0) != (m < 0)) m += b;
    } else {
        m = copysign(0.0, b);
    }
    return m;
}

static double ws_wrap(double a) { return ws_mod(a + WS_PI, WS_TWO_PI) - WS_PI; }

/* ------------------------------------------------------------------ the cubic C2 interpolant */
/* LAPACK dgtsv (Gaussian elimination with partial pivoting) for two right-hand sides bx, by. */
static int ws_gtsv(int64_t n, double *dl, double *d, double *du, double *bx, double *by)
{
    for (int64_t i = 0; i < n - 1; ++i) {
        if (fabs(d[i]) >= fabs(dl[i])) {
            if (d[i] == 0.0) return -1;
            double fact = dl[i] / d[i];
            d[i + 1] -= fact * du[i];
            bx[i + 1] -= fact * bx[i];
            by[i + 1] -= fact * by[i];
            if (i < n - 2) dl[i] = 0.0;
        } else {
            double fact = d[i] / dl[i];
            d[i] = dl[i];
            double temp = d[i + 1];
            d[i + 1] = du[i] - fact * temp;
            if (i < n - 2) {
                dl[i] = du[i + 1];
                du[i + 1] = -fact * dl[i];
            }
            du[i] = temp;
            temp = bx[i]; bx[i] = bx[i + 1]; bx[i + 1] = temp - fact * bx[i + 1];
            temp = by[i]; by[i] = by[i + 1]; by[i + 1] = temp - fact * by[i + 1];
        }
    }
    if (d[n - 1] == 0.0) return -1;
    bx[n - 1] /= d[n - 1];
    by[n - 1] /= d[n - 1];
    if (n > 1) {
        bx[n - 2] = (bx[n - 2] - du[n - 2] * bx[n - 1]) / d[n - 2];
        by[n - 2] = (by[n - 2] - du[n - 2] * by[n - 1]) / d[n - 2];
    }
    for (int64_t i = n - 3; i >= 0; --i) {
        bx[i] = (bx[i] - du[i] * bx[i + 1] - dl[i] * bx[i + 2]) / d[i];
        by[i] = (by[i] - du[i] * by[i + 1] - dl[i] * by[i + 2]) / d[i];
    }
    return 0;
}

/* 3x3 solve with partial pivoting (LU, multipliers by the pivot's reciprocal), two right-hand sides. */
static int ws_solve3(double A[3][3], double *bx, double *by)
{
    int piv[3] = {0, 1, 2};
    for (int k = 0; k < 3; ++k) {
        int p = k;
        for (int r = k + 1; r < 3; ++r) if (fabs(A[r][k]) > fabs(A[p][k])) p = r;
        if (A[p][k] == 0.0) return -1;
        if (p != k) {
            for (int c = 0; c < 3; ++c) { double t = A[k][c]; A[k][c] = A[p][c]; A[p][c] = t; }
            int t = piv[k]; piv[k] = piv[p]; piv[p] = t;
            double u = bx[k]; bx[k] = bx[p]; bx[p] = u;
            u = by[k]; by[k] = by[p]; by[p] = u;
        }
        double rinv = 1.0 / A[k][k];
        for (int r = k + 1; r < 3; ++r) {
            A[r][k] *= rinv;
            for (int c = k + 1; c < 3; ++c) A[r][c] -= A[r][k] * A[k][c];
            bx[r] -= A[r][k] * bx[k];
            by[r] -= A[r][k] * by[k];
        }
    }
    for (int k = 2; k >= 0; --k) {
        for (int c = k + 1; c < 3; ++c) { bx[k] -= A[k][c] * bx[c]; by[k] -= A[k][c] * by[c]; }
        bx[k] /= A[k][k];
        by[k] /= A[k][k];
    }
    (void)piv;
    return 0;
}

typedef struct {
    int64_t n;              /* spans */
    const double *u;        /* knot parameters, n + 1 */
    const double *c0x, *c1x, *c2x, *c0y, *c1y, *c2y;  /* PPoly coefficients (x^3, x^2, x^1) per span */
} Cubic;

/* one span's coefficients, held in registers while the span is sampled */
typedef struct { double c0x, c1x, c2x, c0y, c1y, c2y; } Coef;

static inline Coef ws_coef(const Cubic *C, int64_t i)
{
    Coef k = {C->c0x[i], C->c1x[i], C->c2x[i], C->c0y[i], C->c1y[i], C->c2y[i]};
    return k;
}

/* first and second derivative at local parameter s, as scipy's PPoly evaluates them */
static inline void ws_d1(Coef k, double s, double *dx, double *dy)
{
    double z = s * s;
    *dx = ((0.0 + k.c2x * 1.0 * 1.0) + k.c1x * s * 2.0) + k.c0x * z * 3.0;
    *dy = ((0.0 + k.c2y * 1.0 * 1.0) + k.c1y * s * 2.0) + k.c0y * z * 3.0;
}

/* Whether the quadratic q(s) = c + 2 b s + 3 a s^2 is above m on all of [0, h] (exactly: its ends and,
   when inside, its vertex) */
static inline int ws_quad_above(double a, double b, double c, double h, double m)
{
    if (!(c > m) || !(c + 2.0 * b * h + 3.0 * a * h * h > m)) return 0;
    if (a > 0.0) {
        const double v = -b / (3.0 * a); /* the vertex, a minimum */
        if (v > 0.0 && v < h && !(c + 2.0 * b * v + 3.0 * a * v * v > m)) return 0;
    }
    return 1;
}

/* Whether every sample ws_d1(k, s) of a span from u_i of length du (the unwrap's s = (u_i + (j / 16) du)
   - u_i, j < 16) has dx > 0, every one dy > 0, or every one dy < 0: the exact derivative kept beyond a
   margin (1e-12 of the sum of its terms' sizes, a few thousand times the rounding of ws_d1 and of these
   tests) on all of [0, h], h = du + 4 u (|u_i| + du), which holds the samples (s >= 0; u_i + t rounded
   moves s by at most u |u_i + t|).  Not finite: 0. */
static inline int ws_span_side(Coef k, double ui, double du)
{
    const double h = du + 4.440892098500626e-16 * (fabs(ui) + du);
    const double mx = 1e-12 * (fabs(k.c2x) + 2.0 * fabs(k.c1x) * h + 3.0 * fabs(k.c0x) * h * h);
    const double my = 1e-12 * (fabs(k.c2y) + 2.0 * fabs(k.c1y) * h + 3.0 * fabs(k.c0y) * h * h);
    if (!(h > 0.0) || !isfinite(mx) || !isfinite(my)) return 0;
    return ws_quad_above(k.c0x, k.c1x, k.c2x, h, mx) || ws_quad_above(k.c0y, k.c1y, k.c2y, h, my) ||
           ws_quad_above(-k.c0y, -k.c1y, -k.c2y, h, my);
}

static inline void ws_d2(Coef k, double s, double *dx, double *dy)
{
    *dx = (0.0 + k.c1x * 1.0 * 2.0) + k.c0x * s * 6.0;
    *dy = (0.0 + k.c1y * 1.0 * 2.0) + k.c0y * s * 6.0;
}

/* Gauss-Legendre nodes and weights of numeric.cubic (numpy's leggauss(10)); defined by the generator */
/* WS_GL_X[10], WS_GL_W[10] */

/* Cubic start values at the points: tangent angle (unwrapped over 16 samples per span), signed
   curvature, span lengths.  clamp: 0 not-a-knot, 1 clamped to the angles a0, a1, 2 periodic (a
   closed contour, points[n] = points[0]).
   Work: 18 (n + 1) doubles.  Returns 0, or -1 when the tridiagonal system is singular. */
static int ws_cubic_start(int64_t n, const double *px, const double *py, const double *chord,
                          int clamp, double a0, double a1, double *theta, double *kap, double *ds, double *w)
{
    const int64_t np1 = n + 1;
    double *u = w, *h = u + np1, *sx = h + np1, *sy = sx + np1, *sxx = sy + np1, *syy = sxx + np1;
    double *dl = syy + np1, *d = dl + np1, *du = d + np1;
    double *c0x = du + np1, *c1x = c0x + np1, *c0y = c1x + np1, *c1y = c0y + np1;
    u[0] = 0.0;
    for (int64_t i = 0; i < n; ++i) u[i + 1] = u[i] + chord[i];
    for (int64_t i = 0; i < n; ++i) {
        h[i] = u[i + 1] - u[i];
        sx[i] = (px[i + 1] - px[i]) / h[i];
        sy[i] = (py[i + 1] - py[i]) / h[i];
    }
    /* slopes (first derivatives at the knots) sxx, syy */
    if (clamp == 2) {
        /* periodic: the C2 conditions at every knot, cyclically (h_-1 = h_n-1), a cyclic tridiagonal
           system solved by Sherman-Morrison on two tridiagonal solves */
        const int64_t m = n;
        double *cdl = c0x + np1 * 4, *cd = cdl + np1, *cdu = cd + np1, *z = cdu + np1, *z2 = z + np1;
        for (int64_t i = 0; i < m; ++i) {
            const double hp = i > 0 ? h[i - 1] : h[m - 1];
            const double spx = i > 0 ? sx[i - 1] : sx[m - 1], spy = i > 0 ? sy[i - 1] : sy[m - 1];
            d[i] = 2.0 * (hp + h[i]);
            if (i + 1 < m) du[i] = hp;   /* entry (i, i + 1) */
            if (i > 0) dl[i - 1] = h[i]; /* entry (i, i - 1) */
            sxx[i] = 3.0 * (h[i] * spx + hp * sx[i]);
            syy[i] = 3.0 * (h[i] * spy + hp * sy[i]);
        }
        const double a_0 = h[0], c_m = h[m - 2]; /* row 0's entry at column m-1, row m-1's at column 0 */
        const double gam = -d[0];
        d[0] -= gam;
        d[m - 1] -= a_0 * c_m / gam;
        for (int64_t i = 0; i < m; ++i) {
            cd[i] = d[i];
            if (i + 1 < m) { cdl[i] = dl[i]; cdu[i] = du[i]; }
            z[i] = 0.0;
            z2[i] = 0.0;
        }
        z[0] = gam;
        z[m - 1] = c_m;
        if (ws_gtsv(m, dl, d, du, sxx, syy)) return -1;
        if (ws_gtsv(m, cdl, cd, cdu, z, z2)) return -1;
        const double den = 1.0 + z[0] + a_0 * z[m - 1] / gam;
        const double fx = (sxx[0] + a_0 * sxx[m - 1] / gam) / den, fy = (syy[0] + a_0 * syy[m - 1] / gam) / den;
        for (int64_t i = 0; i < m; ++i) {
            sxx[i] -= fx * z[i];
            syy[i] -= fy * z[i];
        }
        sxx[n] = sxx[0];
        syy[n] = syy[0];
    } else if (np1 == 3 && !clamp) {
        double A[3][3] = {{1.0, 1.0, 0.0}, {h[1], 2.0 * (h[0] + h[1]), h[0]}, {0.0, 1.0, 1.0}};
        sxx[0] = 2.0 * sx[0];
        sxx[1] = 3.0 * (h[0] * sx[1] + h[1] * sx[0]);
        sxx[2] = 2.0 * sx[1];
        syy[0] = 2.0 * sy[0];
        syy[1] = 3.0 * (h[0] * sy[1] + h[1] * sy[0]);
        syy[2] = 2.0 * sy[1];
        if (ws_solve3(A, sxx, syy)) return -1;
    } else {
        /* scipy's banded (3, n) matrix: upper A[0, 1:], diagonal A[1], lower A[2, :-1] */
        for (int64_t i = 1; i < n; ++i) {
            d[i] = 2.0 * (h[i - 1] + h[i]);
            du[i] = h[i - 1];       /* A[0, i + 1] = dx[i - 1]: entry (i, i + 1) */
            dl[i - 1] = h[i];       /* A[2, i - 1] = dx[i]: entry (i, i - 1) */
            sxx[i] = 3.0 * (h[i] * sx[i - 1] + h[i - 1] * sx[i]);
            syy[i] = 3.0 * (h[i] * sy[i - 1] + h[i - 1] * sy[i]);
        }
        if (clamp) {
            d[0] = 1.0; du[0] = 0.0;
            sxx[0] = cos(a0); syy[0] = sin(a0);
            d[n] = 1.0; dl[n - 1] = 0.0;
            sxx[n] = cos(a1); syy[n] = sin(a1);
        } else {
            double dd = u[2] - u[0];
            d[0] = h[1]; du[0] = dd;
            sxx[0] = ((h[0] + 2.0 * dd) * h[1] * sx[0] + h[0] * h[0] * sx[1]) / dd;
            syy[0] = ((h[0] + 2.0 * dd) * h[1] * sy[0] + h[0] * h[0] * sy[1]) / dd;
            dd = u[n] - u[n - 2];
            d[n] = h[n - 2]; dl[n - 1] = dd;
            sxx[n] = (h[n - 1] * h[n - 1] * sx[n - 2] + (2.0 * dd + h[n - 1]) * h[n - 2] * sx[n - 1]) / dd;
            syy[n] = (h[n - 1] * h[n - 1] * sy[n - 2] + (2.0 * dd + h[n - 1]) * h[n - 2] * sy[n - 1]) / dd;
        }
        if (ws_gtsv(np1, dl, d, du, sxx, syy)) return -1;
    }
    /* CubicHermiteSpline's coefficients */
    for (int64_t i = 0; i < n; ++i) {
        double tx = (sxx[i] + sxx[i + 1] - 2.0 * sx[i]) / h[i];
        double ty = (syy[i] + syy[i + 1] - 2.0 * sy[i]) / h[i];
        c0x[i] = tx / h[i];
        c1x[i] = (sx[i] - sxx[i]) / h[i] - tx;
        c0y[i] = ty / h[i];
        c1y[i] = (sy[i] - syy[i]) / h[i] - ty;
    }
    Cubic C = {n, u, c0x, c1x, sxx, c0y, c1y, syy};
    /* tangent angles: np.unwrap over 16 samples per span and the end, every 16th kept.  A
       correction needs |a_k - a_(k-1)| >= pi, impossible when two consecutive derivative vectors lie
       in one open half-plane x > 0, y > 0 or y < 0 (both raw angles then within an interval of
       length pi): atan2 is evaluated only at the knots and around the other sample pairs. */
    double prev = 0.0, corr = 0.0, pgx = 0.0, pgy = 0.0;
    int have_prev = 0; /* prev holds atan2 of the previous sample */
    for (int64_t i = 0; i <= n; ++i) {
        int64_t nsamp = i < n ? 16 : 1;
        const Coef cf = ws_coef(&C, i < n ? i : n - 1);
        const double ui = u[i], du = i < n ? u[i + 1] - u[i] : 0.0;
        /* a span whose 16 samples all lie in one of those half-planes (ws_span_side): its 15 pairs after
           the first all skip, leaving have_prev 0 and the last sample as the previous one; only sample 0
           (its pair with the previous span's last) goes through the loop.  The same operations on the
           samples that matter, so the same angles to the bit; at 10^6 points the sampling had been 0.14 s
           of the start's 0.23 s. */
        int fast = i < n && ws_span_side(cf, ui, du);
        if (fast) nsamp = 1;
        for (int64_t j = 0; j < nsamp; ++j) {
            double gx, gy;
            if (i < n) {
                double uu = ui + ((double)j / 16.0) * du;
                ws_d1(cf, uu - ui, &gx, &gy);
            } else {
                ws_d1(cf, u[n] - u[n - 1], &gx, &gy);
            }
            int first = i == 0 && j == 0;
            int skip = !first && ((gx > 0 && pgx > 0) || (gy > 0 && pgy > 0) || (gy < 0 && pgy < 0));
            if (!skip && !first) {
                if (!have_prev) prev = atan2(pgy, pgx);
                double a = atan2(gy, gx);
                double dd = a - prev;
                double ddmod = ws_mod(dd + WS_PI, WS_TWO_PI) - WS_PI;
                if (ddmod == -WS_PI && dd > 0) ddmod = WS_PI;
                double pc = ddmod - dd;
                if (fabs(dd) < WS_PI) pc = 0.0;
                corr += pc;
                prev = a;
                have_prev = 1;
            } else if (first) {
                prev = atan2(gy, gx);
                have_prev = 1;
            } else {
                have_prev = 0;
            }
            if (j == 0) {
                if (!have_prev) { prev = atan2(gy, gx); have_prev = 1; }
                theta[i] = prev + corr;
            }
            pgx = gx;
            pgy = gy;
        }
        if (fast) { /* the skipped pairs' end state: sample 15, no atan2 held */
            ws_d1(cf, (ui + (15.0 / 16.0) * du) - ui, &pgx, &pgy);
            have_prev = 0;
        }
    }
    /* curvature at the knots */
    for (int64_t i = 0; i <= n; ++i) {
        int64_t sp = i < n ? i : n - 1;
        double s = i < n ? 0.0 : u[n] - u[n - 1];
        double gx, gy, qx, qy;
        const Coef cf = ws_coef(&C, sp);
        ws_d1(cf, s, &gx, &gy);
        ws_d2(cf, s, &qx, &qy);
        kap[i] = (gx * qy - gy * qx) / pow(hypot(gx, gy), 3.0);
    }
    /* span lengths, 10-point Gauss-Legendre */
    for (int64_t i = 0; i < n; ++i) {
        double hh = 0.5 * (u[i + 1] - u[i]), m = 0.5 * (u[i] + u[i + 1]), acc = 0.0, ui = u[i];
        const Coef cf = ws_coef(&C, i);
        for (int k = 0; k < 10; ++k) {
            double q = hh * WS_GL_X[k] + m, gx, gy;
            ws_d1(cf, q - ui, &gx, &gy);
            acc += sqrt(gx * gx + gy * gy) * WS_GL_W[k]; /* np.hypot to rounding: no overflow at unit speed */
        }
        ds[i] = hh * acc;
    }
    return 0;
}

/* ------------------------------------------------------------------ band LU (dgbsv storage) */
#include "band_lu.h"

/* ------------------------------------------------------------------ bordered band LU (closed contours)
   A closed contour's matrix is banded except in its last nb columns (the unknowns of point n = point 0,
   which the seam's rows tie to point 0's at the top): A = [band | border].  Gaussian elimination with
   partial pivoting on all of A, in place: columns j < M = n - nb in dgbsv storage (ab, ldab = 2 kl + ku + 1,
   as symspiral_band_solve; entries in columns >= M never stored there), the border columns dense,
   bd[q * n + i] = A(i, M + q).  Nonzeros of a band column lie in rows <= j + kl, so the pivot search over
   those rows is partial pivoting over the whole column: the LU of A itself (no low-rank update that a
   singular band part could break), O(n (kl (kl + ku) + nb kl)).  The right-hand side b is eliminated
   along.  Returns 0, or j + 1 when pivot j is zero or not finite. */
#if defined(__GNUC__)
#define WS_INLINE static inline __attribute__((always_inline))
#else
#define WS_INLINE static inline
#endif
#define BB(i, j) ab[kv + (i) - (j) + (j) * ldab]
#define BD(i, q) bd[(q) * n + (i)]
/* the back substitution of ws_bordered_lu's factors */
WS_INLINE void ws_bordered_back(int64_t n, int64_t kl, int64_t ku, int64_t nb, const double *restrict ab,
                                const double *restrict bd, double *restrict b)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1, M = n - nb;
    for (int64_t j = n - 1; j >= M; --j) {
        double s = b[j];
        for (int64_t c = nb - 1; c > j - M; --c) s -= BD(j, c) * b[M + c];
        b[j] = s / BD(j, j - M);
    }
    for (int64_t j = M - 1; j >= 0; --j) {
        double s = b[j];
        for (int64_t q = nb - 1; q >= 0; --q) s -= BD(j, q) * b[M + q];
        const int64_t cmax = j + kv < M - 1 ? j + kv : M - 1;
        for (int64_t c = cmax; c > j; --c) s -= BB(j, c) * b[c];
        b[j] = s / BB(j, j);
    }
}
WS_INLINE int ws_bordered_lu(int64_t n, int64_t kl, int64_t ku, int64_t nb, double *restrict ab,
                             double *restrict bd, double *restrict b, unsigned char *restrict piv)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1, M = n - nb;
    for (int64_t j = 0; j < M; ++j) {
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j;
        const int64_t cmax = j + kv < M - 1 ? j + kv : M - 1; /* band columns the row operations span */
        int64_t p = 0;
        double amax = fabs(BB(j, j));
        for (int64_t r = 1; r <= km; ++r)
            if (fabs(BB(j + r, j)) > amax) { amax = fabs(BB(j + r, j)); p = r; }
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);
        if (piv) piv[j] = (unsigned char)p; /* the row swaps, for ws_bordered_resolve */
        if (p) {
            for (int64_t c = j; c <= cmax; ++c) { double t = BB(j, c); BB(j, c) = BB(j + p, c); BB(j + p, c) = t; }
            for (int64_t q = 0; q < nb; ++q) { double t = BD(j, q); BD(j, q) = BD(j + p, q); BD(j + p, q) = t; }
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;
        }
        const double piv = BB(j, j);
        /* over the whole width kv (entries beyond the fill so far are zeros, left unchanged); away from
           the ends the trip counts are the constants kl and kv, which the compiler unrolls */
        if (km == kl && cmax == j + kv) {
            for (int64_t r = 1; r <= kl; ++r) {
                const double l = BB(j + r, j) / piv;
                BB(j + r, j) = l;
                for (int64_t c = j + 1; c <= j + kv; ++c) BB(j + r, c) -= l * BB(j, c);
                for (int64_t q = 0; q < nb; ++q) BD(j + r, q) -= l * BD(j, q);
                b[j + r] -= l * b[j];
            }
        } else {
            for (int64_t r = 1; r <= km; ++r) {
                const double l = BB(j + r, j) / piv;
                BB(j + r, j) = l;
                for (int64_t c = j + 1; c <= cmax; ++c) BB(j + r, c) -= l * BB(j, c);
                for (int64_t q = 0; q < nb; ++q) BD(j + r, q) -= l * BD(j, q);
                b[j + r] -= l * b[j];
            }
        }
    }
    for (int64_t q = 0; q < nb; ++q) { /* the trailing nb x nb block, dense */
        const int64_t j = M + q;
        int64_t p = j;
        double amax = fabs(BD(j, q));
        for (int64_t r = j + 1; r < n; ++r)
            if (fabs(BD(r, q)) > amax) { amax = fabs(BD(r, q)); p = r; }
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);
        if (piv) piv[j] = (unsigned char)(p - j); /* < nb */
        if (p != j) {
            for (int64_t c = q; c < nb; ++c) { double t = BD(j, c); BD(j, c) = BD(p, c); BD(p, c) = t; }
            double t = b[j]; b[j] = b[p]; b[p] = t;
        }
        const double piv = BD(j, q);
        for (int64_t r = j + 1; r < n; ++r) {
            const double l = BD(r, q) / piv;
            BD(r, q) = l;
            for (int64_t c = q + 1; c < nb; ++c) BD(r, c) -= l * BD(j, c);
            b[r] -= l * b[j];
        }
    }
    ws_bordered_back(n, kl, ku, nb, ab, bd, b);
    return 0;
}

/* Another right-hand side b with the factors ws_bordered_lu left in ab, bd and its row swaps piv: the same
   operations on b as in the factorization, then the same back substitution (the closed contours' chord
   steps, ws_step) */
WS_INLINE void ws_bordered_resolve(int64_t n, int64_t kl, int64_t ku, int64_t nb, const double *restrict ab,
                                   const double *restrict bd, const unsigned char *restrict piv, double *restrict b)
{
    const int64_t kv = kl + ku, ldab = 2 * kl + ku + 1, M = n - nb;
    for (int64_t j = 0; j < M; ++j) {
        const int64_t km = kl < n - 1 - j ? kl : n - 1 - j, p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        for (int64_t r = 1; r <= km; ++r) b[j + r] -= BB(j + r, j) * b[j];
    }
    for (int64_t q = 0; q < nb; ++q) {
        const int64_t j = M + q, p = j + piv[j];
        if (p != j) { double t = b[j]; b[j] = b[p]; b[p] = t; }
        for (int64_t r = j + 1; r < n; ++r) b[r] -= BD(r, q) * b[j];
    }
    ws_bordered_back(n, kl, ku, nb, ab, bd, b);
}
/* The closed contour's layout (ws_solve_one: kl 4, ku 2, nb 2; the seam's rows at 0 and 1, span i's rows at
   3 i + 2 .. 3 i + 4 with their nonzeros in columns 3 i .. 3 i + 4): the extents of ws_bordered_lu's
   operations, as symspiral_band_fixed43s takes the open not-a-knot layout's.  Before column j is
   eliminated the rows with a nonzero in it lie at positions j .. L(j), L(j) = 3 floor(j / 3) + 4 (span
   floor(j / 3)'s rows, and span floor(j / 3) - 1's last two where j mod 3 < 2; a row swap exchanges two
   rows with nonzeros in the pivot column, so none leaves that range), and every such row ends at or before
   column L(j) as well (a row operation of column j' < j leaves the row's last nonzero at most the pivot
   row's, L(j') <= L(j)).  So column j's pivot search and row operations take km = L(j) - j = 4, 3, 2 rows
   (j mod 3 = 0, 1, 2) and the band columns j + 1 .. L(j), U's row j has L(j) - j band terms, instead of 4
   rows and 6 columns: the operations left out only add or subtract products with zeros, so the results are
   ws_bordered_lu's (at most the sign of a zero differs).  At the end both are clipped to the last row and
   the last band column.  At 10^6 points the full width had been 17 % of the closed solve's CPU time. */
/* Those extents leave entries only at i - j = -4 .. 4 (U's row j ends at L(j) <= j + 4, column j's rows at
   L(j) <= j + 4; the rows' entries as placed: span i's rows 3 i + 2 .. 3 i + 4 in columns 3 i .. 3 i + 4, the
   seam's on the diagonal), so these functions keep the band in a compact storage: A(i, j) at
   ab[WS_CL_KV + i - j + j WS_CL_LDAB], 9 doubles a column instead of dgbsv's 11 (ws_bordered_lu's kv 6: its
   rows i - j = -6, -5 only ever hold zeros here).  At 10^6 points 48 MB less fresh memory, the same
   operations on the same doubles. */
#define WS_CL_KV 4
#define WS_CL_LDAB 9
#define WS_CL_COLUMN(KM, W)                                                                    \
    do {                                                                                       \
        int64_t p = 0;                                                                         \
        double amax = fabs(BB(j, j));                                                          \
        for (int64_t r = 1; r <= (KM); ++r)                                                    \
            if (fabs(BB(j + r, j)) > amax) { amax = fabs(BB(j + r, j)); p = r; }               \
        if (amax == 0.0 || !isfinite(amax)) return (int)(j + 1);                               \
        if (piv) piv[j] = (unsigned char)p;                                                    \
        if (p) {                                                                               \
            for (int64_t c = j; c <= j + (W); ++c) {                                           \
                double t = BB(j, c); BB(j, c) = BB(j + p, c); BB(j + p, c) = t;                \
            }                                                                                  \
            for (int64_t q = 0; q < 2; ++q) { double t = BD(j, q); BD(j, q) = BD(j + p, q); BD(j + p, q) = t; } \
            double t = b[j]; b[j] = b[j + p]; b[j + p] = t;                                    \
        }                                                                                      \
        const double pv = BB(j, j);                                                            \
        for (int64_t r = 1; r <= (KM); ++r) {                                                  \
            const double l = BB(j + r, j) / pv;                                                \
            BB(j + r, j) = l;                                                                  \
            for (int64_t c = j + 1; c <= j + (W); ++c) BB(j + r, c) -= l * BB(j, c);           \
            for (int64_t q = 0; q < 2; ++q) BD(j + r, q) -= l * BD(j, q);                      \
            b[j + r] -= l * b[j];                                                              \
        }                                                                                      \
    } while (0)
/* the band rows' extents L(j) - j, clipped: rows (km) and band columns (w) of column j */
#define WS_CL_KM(j) (4 - (j) % 3 < n - 1 - (j) ? 4 - (j) % 3 : n - 1 - (j))
#define WS_CL_W(j) ((j) + 4 - (j) % 3 < M - 1 ? 4 - (j) % 3 : M - 1 - (j))
/* the back substitution of ws_bordered_lu_closed's factors (ws_bordered_back's, U's row j over its extent) */
WS_INLINE void ws_bordered_back_closed(int64_t n, const double *restrict ab, const double *restrict bd,
                                       double *restrict b)
{
    const int64_t kv = WS_CL_KV, ldab = WS_CL_LDAB, M = n - 2;
    for (int64_t j = n - 1; j >= M; --j) {
        double s = b[j];
        for (int64_t c = 1; c > j - M; --c) s -= BD(j, c) * b[M + c];
        b[j] = s / BD(j, j - M);
    }
    for (int64_t j = M - 1; j >= 0; --j) {
        double s = b[j];
        s -= BD(j, 1) * b[M + 1];
        s -= BD(j, 0) * b[M];
        for (int64_t c = j + WS_CL_W(j); c > j; --c) s -= BB(j, c) * b[c];
        b[j] = s / BB(j, j);
    }
}
WS_INLINE int ws_bordered_lu_closed(int64_t n, double *restrict ab, double *restrict bd, double *restrict b,
                                    unsigned char *restrict piv)
{
    const int64_t kv = WS_CL_KV, ldab = WS_CL_LDAB, M = n - 2;
    int64_t j = 0;
    for (; j + 4 <= M - 1 && j + 4 <= n - 1; ) { /* whole blocks of three columns: extents 4, 3, 2 as constants */
        WS_CL_COLUMN(4, 4);
        ++j;
        WS_CL_COLUMN(3, 3);
        ++j;
        WS_CL_COLUMN(2, 2);
        ++j;
    }
    for (; j < M; ++j) { /* the last columns, clipped */
        const int64_t km = WS_CL_KM(j), w = WS_CL_W(j);
        WS_CL_COLUMN(km, w);
    }
    for (int64_t q = 0; q < 2; ++q) { /* the trailing 2 x 2 block, dense (ws_bordered_lu's) */
        const int64_t jj = M + q;
        int64_t p = jj;
        double amax = fabs(BD(jj, q));
        for (int64_t r = jj + 1; r < n; ++r)
            if (fabs(BD(r, q)) > amax) { amax = fabs(BD(r, q)); p = r; }
        if (amax == 0.0 || !isfinite(amax)) return (int)(jj + 1);
        if (piv) piv[jj] = (unsigned char)(p - jj);
        if (p != jj) {
            for (int64_t c = q; c < 2; ++c) { double t = BD(jj, c); BD(jj, c) = BD(p, c); BD(p, c) = t; }
            double t = b[jj]; b[jj] = b[p]; b[p] = t;
        }
        const double pv = BD(jj, q);
        for (int64_t r = jj + 1; r < n; ++r) {
            const double l = BD(r, q) / pv;
            BD(r, q) = l;
            for (int64_t c = q + 1; c < 2; ++c) BD(r, c) -= l * BD(jj, c);
            b[r] -= l * b[jj];
        }
    }
    ws_bordered_back_closed(n, ab, bd, b);
    return 0;
}
/* another right-hand side with ws_bordered_lu_closed's factors (ws_bordered_resolve's, over the extents) */
WS_INLINE void ws_bordered_resolve_closed(int64_t n, const double *restrict ab, const double *restrict bd,
                                          const unsigned char *restrict piv, double *restrict b)
{
    const int64_t kv = WS_CL_KV, ldab = WS_CL_LDAB, M = n - 2;
    for (int64_t j = 0; j < M; ++j) {
        const int64_t km = WS_CL_KM(j), p = piv[j];
        if (p) { double t = b[j]; b[j] = b[j + p]; b[j + p] = t; }
        for (int64_t r = 1; r <= km; ++r) b[j + r] -= BB(j + r, j) * b[j];
    }
    for (int64_t q = 0; q < 2; ++q) {
        const int64_t j = M + q, p = j + piv[j];
        if (p != j) { double t = b[j]; b[j] = b[p]; b[p] = t; }
        for (int64_t r = j + 1; r < n; ++r) b[r] -= BD(r, q) * b[j];
    }
    ws_bordered_back_closed(n, ab, bd, b);
}
#undef WS_CL_COLUMN
#undef WS_CL_KM
#undef WS_CL_W
#undef BB
#undef BD

/* closed contours: ws_solve_one's layout is the only one with nb 2 (kl 4, ku 2; ws_bordered_lu_closed);
   any other shape the general loops */
static int ws_bordered_solve(int64_t n, int64_t kl, int64_t ku, int64_t nb, double *ab, double *bd, double *b,
                             unsigned char *piv)
{
    if (kl == 4 && ku == 2 && nb == 2) return ws_bordered_lu_closed(n, ab, bd, b, piv);
    return ws_bordered_lu(n, kl, ku, nb, ab, bd, b, piv);
}

static void ws_bordered_resolve_any(int64_t n, int64_t kl, int64_t ku, int64_t nb, const double *ab,
                                    const double *bd, const unsigned char *piv, double *b)
{
    if (kl == 4 && ku == 2 && nb == 2) ws_bordered_resolve_closed(n, ab, bd, piv, b);
    else ws_bordered_resolve(n, kl, ku, nb, ab, bd, piv, b);
}

/* ------------------------------------------------------------------ one problem */
typedef struct {
    int64_t n, K, N, R, nc, nnz, kl, ku, ldab, nb; /* nb: border columns (closed: point n's two), else 0 */
    const double *dpx, *dpy, *inv;
    const int64_t *ka, *kb, *crho, *cth, *cds;
    const int64_t *rptr;                          /* rows: their entries */
    const int32_t *rcol;                          /* the entries' columns (int32, N < 2^31: half the memory) */
    const int64_t *rpos, *ckind;                  /* band position; constraint kinds */
    const double *cpar;                           /* constraint parameters */
    const char *lock;
    double *X, *out;                              /* span kernel arguments (7, n), outputs (18, n) */
    double *ab;
    double *bd;                                   /* the border columns (N, nb), when nb > 0 */
    int fixed_spans; /* single knots, span i's rows adjacent, a fixed-width band: ws_span_entries */
    struct WsFactors *lu; /* the last band factorization (ws_step), per solve */
    /* single knots in ws_solve_one's closed-form layouts (open plain or not-a-knot, closed): the span rows'
       entries are not stored in rptr / rcol (span i's columns are 3 i .. 3 i + 4, its entries v[15 i ..]),
       except the closed contour's last span's, which the loop of ws_step reads */
    int lean_rows;
    /* the not-a-knot ends' closed-form layout (kl 4): its columns before j4 are of a kl 3 band
       (symspiral_band_fixed43s); 0 otherwise */
    int64_t j4;
    /* the not-a-knot layout's band in symspiral_band_43c's compact storage (j4 > 0, n large): 1; else 0 */
    int c43;
    /* ws_step's chord steps from rows below this (WS_REUSE_BELOW; a closed contour's: tol, its polish
       only, so that Newton's steps stay full and ws_finish_needed's quadratic contraction holds) */
    double reuse_below;
    /* WS_MIXED (kind="auto" on data that inflect): each span's turning sign (+-1 a log-spiral span, 0 a
       clothoid span) and, per knot, 1 where its unknown is a radius (no clothoid span touches it), 0 where
       it is a curvature (core.constraints.Layout.for_families); NULL otherwise */
    const double *msign, *mrho;
} Prob;
#ifdef WS_MIXED
static WS_TLS const double *g_mix_sign = NULL; /* the span signs of the solve in progress (ws_py_solve_mixed) */
static WS_TLS int g_mix_skip = 0; /* bit 0 (1): end 0 (n) has no tangent row, its merge is one of the user's */
#endif

/* The band factors ws_step left in Prob.ab: their row swaps, and max_i |f_i| where the Jacobian was taken */
typedef struct WsFactors {
    unsigned char *piv;
    double r;
    int valid;
} WsFactors;

#define WS_CHUNK 128 /* spans per kernel call: its arguments and outputs stay in the L1 cache */
/* the kernel's arguments of m spans of single knots, interleaved columns (span q's 3 q .. 3 q + 4, x from
   the first span's), by argument: rho_a, rho_b, ds, theta_a, theta_b, dpx, dpy, m each */
WS_INLINE void ws_pack_lean(int64_t m, const double *restrict x, const double *restrict dpx,
                            const double *restrict dpy, double *restrict X)
{
    for (int64_t q = 0; q < m; ++q) {
        const double *xi = x + 3 * q;
        X[q] = xi[0];
        X[m + q] = xi[3];
        X[2 * m + q] = xi[2];
        X[3 * m + q] = xi[1];
        X[4 * m + q] = xi[4];
        X[5 * m + q] = dpx[q];
        X[6 * m + q] = dpy[q];
    }
}
/* the kernel's arguments of spans i0 .. i0 + m - 1 at x, by argument as ws_pack_lean's: the full evaluation
   and the line search's rows-only trials pack them alike */
WS_INLINE void ws_pack_chunk(const Prob *P, const double *restrict x, int64_t i0, int64_t m, double *restrict X)
{
    if (P->lean_rows) { /* single knots, interleaved: span i's columns 3 i .. 3 i + 4 (no index reads) */
        ws_pack_lean(m, x + 3 * i0, P->dpx + i0, P->dpy + i0, X);
        return;
    }
    for (int64_t q = 0; q < m; ++q) {
        const int64_t i = i0 + q;
        X[q] = x[P->crho[P->ka[i]]];
        X[m + q] = x[P->crho[P->kb[i]]];
        X[2 * m + q] = x[P->cds[i]];
        X[3 * m + q] = x[P->cth[i]];
        X[4 * m + q] = x[P->cth[i + 1]];
        X[5 * m + q] = P->dpx[i];
        X[6 * m + q] = P->dpy[i];
    }
}
/* constraint c's row at x (its columns cols): the value, then its partial derivatives, in co[0 ..] (the
   generated ws_c_* kernels); shared by the full evaluation and the line search's rows-only trials */
static inline void ws_constraint_value(const Prob *P, int64_t c, const double *x, const int32_t *cols, double *co)
{
    const double prm = P->cpar[c];
    switch (P->ckind[c]) {
    case C_TANGENT:
        ws_c_tangent(1, 1, x + cols[0], 0, 0, &prm, 0, 0, co);
        break;
    case C_RADIUS:
        ws_c_radius(1, 1, x + cols[0], 0, 0, &prm, 0, 0, co);
        break;
    case C_CURVATURE:
        ws_c_curvature(1, 1, x + cols[0], 0, 0, &prm, 0, 0, co);
        break;
    case C_SEAM_TANGENT:
        ws_c_seam_tangent(1, 1, x + cols[0], 0, 0, x + cols[1], 0, 0, &prm, 0, 0, co);
        break;
    case C_SEAM_RADIUS:
        ws_c_seam_radius(1, 1, x + cols[0], 0, 0, x + cols[1], 0, 0, co);
        break;
    case C_SEAM_CURVATURE:
        ws_c_seam_curvature(1, 1, x + cols[0], 0, 0, x + cols[1], 0, 0, &prm, 0, 0, co);
        break;
    default:
        ws_c_merge(1, 1, x + cols[0], 0, 0, x + cols[1], 0, 0, x + cols[2], 0, 0, x + cols[3], 0, 0,
                   x + cols[4], 0, 0, co);
    }
}

static inline void ws_ratio_row(double a, double T, double *worst);
/* Span i's three rows in ws_evaluate_impl and ws_evaluate_mixed: each row's sum_j |J_ij| |x_j| (vi its 15
   entries, xs[c * stride] the unknowns of its five columns) into the round-off floor's *mx and, with ratio,
   its rounding ratio (ws_rounding_ratio's T, with the points' rounding on the chord rows) into *worst, the
   truncation estimate tr's into *tworst with trunc */
WS_INLINE void ws_span_sums(const Prob *P, int64_t i, const double *vi, const double *xs, int64_t stride,
                            const double *f, const double *tr, int ratio, int trunc, double *mx, double *worst,
                            double *tworst)
{
    const double inv = P->inv[i];
    for (int e = 0; e < 3; ++e) {
        double sum = 0.0;
        for (int c = 0; c < 5; ++c) sum += fabs(vi[5 * e + c]) * fabs(xs[c * stride]);
        if (sum > *mx && isfinite(sum)) *mx = sum; /* an infinite entry: no rounding floor, tol alone judges */
        if (ratio) {
            if (e == 0) sum += fabs(P->dpx[i]) * inv + 1.0;
            if (e == 1) sum += fabs(P->dpy[i]) * inv + 1.0;
            ws_ratio_row(fabs(f[3 * i + e]), sum, worst);
            if (trunc) ws_ratio_row(0.5 * fabs(tr[e]), sum, tworst);
        }
    }
}

/* The constraint rows 3 n .. R - 1 of ws_evaluate_impl and ws_evaluate_mixed (one loop for every module): each
   row's value into f, its entries into v, its sum_j |J_ij| |x_j| into the round-off floor's *mx and, with ratio,
   its rounding ratio into *worst (the truncation estimate's into *tworst with trunc), in row order */
WS_INLINE void ws_constraint_rows(const Prob *P, const double *restrict x, double *restrict f, double *restrict v,
                                  const double *unit, int ratio, const double *dstep, int trunc, double *mx,
                                  double *worst, double *tworst)
{
    double co[6];
    for (int64_t c = 0; c < P->nc; ++c) {
        const int64_t r = 3 * P->n + c, e = P->rptr[r];
        const int32_t *cols = P->rcol + e;
        ws_constraint_value(P, c, x, cols, co);
        f[r] = co[0];
        double sum = 0.0, tr = 0.0;
        for (int64_t k = 0; k < P->rptr[r + 1] - e; ++k) {
            if (trunc) tr += (co[1 + k] - v[e + k]) * dstep[cols[k]];
            v[e + k] = co[1 + k];
            sum += fabs(co[1 + k]) * fabs(x[cols[k]]);
        }
        if (sum > *mx && isfinite(sum)) *mx = sum;
        if (ratio) {
            double F = 0.0;
            for (int64_t k = 0; k < P->rptr[r + 1] - e; ++k) F += fabs(co[1 + k]) * unit[e + k - P->rptr[3 * P->n]];
            ws_ratio_row(fabs(f[r]), F > sum ? F : sum, worst);
            if (trunc) ws_ratio_row(0.5 * fabs(tr), F > sum ? F : sum, tworst);
        }
    }
}
#ifdef WS_MIXED
/* ws_evaluate_impl of a spline whose spans mix the clothoid (ws_span) and the log spiral (ws_span_ls): each
   chunk's spans gathered by family, each family's kernel on its own, the rows in span order.  A log-spiral
   span's knot that is a curvature (next to a clothoid span) enters its kernel as the radius 1/kappa, its
   Jacobian column times -rho^2 (d rho / d kappa), as core.system.System.evaluate does; the round-off
   floor and the rows' sums take the unknowns themselves.  Single knots (the mixed solve's layouts). */
static double ws_evaluate_mixed(const Prob *P, const double *restrict x, double *restrict f, double *restrict v,
                                const double *unit, double *ratio, const double *dstep, double *trunc)
{
    double worst = 0.0, tworst = 0.0;
    g_count[0]++;
    const int64_t n = P->n;
    double mx = 0.0;
    double XL[7 * WS_CHUNK], XC[7 * WS_CHUNK], OL[18 * WS_CHUNK], OC[18 * WS_CHUNK];
    int64_t pos[WS_CHUNK];
    for (int64_t i0 = 0; i0 < n; i0 += WS_CHUNK) {
        const int64_t m = n - i0 < WS_CHUNK ? n - i0 : WS_CHUNK;
        int64_t ml = 0, mc = 0;
        for (int64_t q = 0; q < m; ++q) {
            const int64_t i = i0 + q, ja = P->ka[i], jb = P->kb[i];
            const double a = x[P->crho[ja]], b = x[P->crho[jb]];
            double *X;
            int64_t k;
            if (P->msign[i] != 0.0) { /* a log spiral: radii */
                X = XL; k = ml++;
                X[k] = P->mrho[ja] != 0.0 ? a : 1.0 / a;
                X[WS_CHUNK + k] = P->mrho[jb] != 0.0 ? b : 1.0 / b;
            } else {
                X = XC; k = mc++;
                X[k] = a;
                X[WS_CHUNK + k] = b;
            }
            pos[q] = k;
            X[2 * WS_CHUNK + k] = x[P->cds[i]];
            X[3 * WS_CHUNK + k] = x[P->cth[i]];
            X[4 * WS_CHUNK + k] = x[P->cth[i + 1]];
            X[5 * WS_CHUNK + k] = P->dpx[i];
            X[6 * WS_CHUNK + k] = P->dpy[i];
        }
        if (ml)
            ws_span_ls(1, ml, XL, 0, 1, XL + WS_CHUNK, 0, 1, XL + 2 * WS_CHUNK, 0, 1, XL + 3 * WS_CHUNK, 0, 1,
                       XL + 4 * WS_CHUNK, 0, 1, XL + 5 * WS_CHUNK, 0, 1, XL + 6 * WS_CHUNK, 0, 1, OL);
        if (mc)
            ws_span(1, mc, XC, 0, 1, XC + WS_CHUNK, 0, 1, XC + 2 * WS_CHUNK, 0, 1, XC + 3 * WS_CHUNK, 0, 1,
                    XC + 4 * WS_CHUNK, 0, 1, XC + 5 * WS_CHUNK, 0, 1, XC + 6 * WS_CHUNK, 0, 1, OC);
        for (int64_t q = 0; q < m; ++q) {
            const int64_t i = i0 + q, k = pos[q];
            const int ls = P->msign[i] != 0.0;
            const double *o = ls ? OL : OC;
            const double *X = ls ? XL : XC;
            const int64_t mm = ls ? ml : mc;
            const double inv = P->inv[i];
            f[3 * i] = o[k] * inv;
            f[3 * i + 1] = o[mm + k] * inv;
            f[3 * i + 2] = o[2 * mm + k];
            double J[15]; /* d rows / d (knot a, knot b, ds, theta_a, theta_b), the chord rows scaled */
            for (int e = 0; e < 3; ++e)
                for (int c = 0; c < 5; ++c) J[5 * e + c] = o[(3 + 5 * e + c) * mm + k];
            if (ls) {
                if (P->mrho[P->ka[i]] == 0.0) { const double r = X[k]; for (int e = 0; e < 3; ++e) J[5 * e] *= -(r * r); }
                if (P->mrho[P->kb[i]] == 0.0) {
                    const double r = X[WS_CHUNK + k];
                    for (int e = 0; e < 3; ++e) J[5 * e + 1] *= -(r * r);
                }
            }
            for (int c = 0; c < 10; ++c) J[c] *= inv;
            const int64_t cols[5] = {P->crho[P->ka[i]], P->crho[P->kb[i]], P->cds[i], P->cth[i], P->cth[i + 1]};
            double *vi = v + 15 * i;
            double tr[3] = {0.0, 0.0, 0.0};
            if (trunc)
                for (int e = 0; e < 3; ++e)
                    for (int c = 0; c < 5; ++c) tr[e] += (J[5 * e + c] - vi[5 * e + c]) * dstep[cols[c]];
            for (int c = 0; c < 15; ++c) vi[c] = J[c];
            const double xs[5] = {x[cols[0]], x[cols[1]], x[cols[2]], x[cols[3]], x[cols[4]]};
            ws_span_sums(P, i, vi, xs, 1, f, tr, ratio != NULL, trunc != NULL, &mx, &worst, &tworst);
        }
    }
    ws_constraint_rows(P, x, f, v, unit, ratio != NULL, dstep, trunc != NULL, &mx, &worst, &tworst);
    if (ratio) *ratio = worst;
    if (trunc) *trunc = tworst;
    return 16.0 * WS_EPS * mx;
}
#endif
/* f(x) and the Jacobian's entries v; returns the round-off floor 16 eps max_i sum_j |J_ij| |x_j|.  With
   ratio (ws_evaluate_ratio): also *ratio = ws_rounding_ratio(P, x, f, v, unit), from the same sums while
   the entries are in the cache (the same operations in the same order, so the same value) */
WS_INLINE double ws_evaluate_impl(const Prob *P, const double *restrict x, double *restrict f,
                                  double *restrict v, const double *unit, double *ratio, const double *dstep,
                                  double *trunc)
{
#ifdef WS_MIXED
    return ws_evaluate_mixed(P, x, f, v, unit, ratio, dstep, trunc);
#endif
    double worst = 0.0, tworst = 0.0;
    g_count[0]++;
#ifdef WS_QUAD_TARGET
    ws_quad_loose = 0; /* set by a span accepted above u: this evaluation's rows then are not at u */
#endif
    const int64_t n = P->n;
    double mx = 0.0;
    double *X = P->X, *o = P->out;
    for (int64_t i0 = 0; i0 < n; i0 += WS_CHUNK) {
        const int64_t m = n - i0 < WS_CHUNK ? n - i0 : WS_CHUNK;
        ws_pack_chunk(P, x, i0, m, X);
        ws_span(1, m, X, 0, 1, X + m, 0, 1, X + 2 * m, 0, 1, X + 3 * m, 0, 1, X + 4 * m, 0, 1, X + 5 * m, 0, 1,
                X + 6 * m, 0, 1, o);
        for (int64_t q = 0; q < m; ++q) {
            const int64_t i = i0 + q;
            const double inv = P->inv[i];
            f[3 * i] = o[q] * inv;
            f[3 * i + 1] = o[m + q] * inv;
            f[3 * i + 2] = o[2 * m + q];
            double *vi = v + 15 * i;
            double tr[3] = {0.0, 0.0, 0.0}; /* the rows' truncation estimate (the finish's a-priori stop) */
            if (trunc) {
                double sc[5]; /* the step's entries in the row order of vi: rho_a, rho_b, ds, theta_a, theta_b */
                if (P->lean_rows) {
                    const double *si = dstep + 3 * i;
                    sc[0] = si[0]; sc[1] = si[3]; sc[2] = si[2]; sc[3] = si[1]; sc[4] = si[4];
                } else {
                    sc[0] = dstep[P->crho[P->ka[i]]]; sc[1] = dstep[P->crho[P->kb[i]]]; sc[2] = dstep[P->cds[i]];
                    sc[3] = dstep[P->cth[i]]; sc[4] = dstep[P->cth[i + 1]];
                }
                for (int e = 0; e < 3; ++e) {
                    tr[e] = (o[(3 + 5 * e) * m + q] * (e < 2 ? inv : 1.0) - vi[5 * e]) * sc[0];
                    for (int c = 1; c < 5; ++c) tr[e] += (o[(3 + 5 * e + c) * m + q] * (e < 2 ? inv : 1.0) - vi[5 * e + c]) * sc[c];
                }
            }
            for (int c = 0; c < 5; ++c) {
                vi[c] = o[(3 + c) * m + q] * inv;
                vi[5 + c] = o[(8 + c) * m + q] * inv;
                vi[10 + c] = o[(13 + c) * m + q];
            }
            ws_span_sums(P, i, vi, X + q, m, f, tr, ratio != NULL, trunc != NULL, &mx, &worst, &tworst);
        }
    }
    ws_constraint_rows(P, x, f, v, unit, ratio != NULL, dstep, trunc != NULL, &mx, &worst, &tworst);
    if (ratio) *ratio = worst;
    if (trunc) *trunc = tworst;
    return 16.0 * WS_EPS * mx;
}

static double ws_evaluate(const Prob *P, const double *restrict x, double *restrict f, double *restrict v)
{
    return ws_evaluate_impl(P, x, f, v, NULL, NULL, NULL, NULL);
}

static double ws_evaluate_ratio(const Prob *P, const double *restrict x, double *restrict f, double *restrict v,
                                const double *unit, double *ratio, const double *dstep, double *trunc)
{
    return ws_evaluate_impl(P, x, f, v, unit, ratio, dstep, trunc);
}

#if defined(WS_SPAN_ROWS) && !defined(WS_MIXED) && !defined(WS_QUAD_TARGET)
#define WS_TRIAL_ROWS 1
/* f(x) alone: ws_evaluate_impl's rows, the same doubles (the span rows from ws_span_rows, the generated span
   kernel's statements that they use; the constraint rows' values from their kernels), no Jacobian entries.
   For the line search's trials after its first (ws_newton): a refused trial needs its rows only; an
   accepted one is evaluated in full again. */
static void ws_rows(const Prob *P, const double *restrict x, double *restrict f)
{
    const int64_t n = P->n;
    double *X = P->X, *o = P->out;
    for (int64_t i0 = 0; i0 < n; i0 += WS_CHUNK) {
        const int64_t m = n - i0 < WS_CHUNK ? n - i0 : WS_CHUNK;
        ws_pack_chunk(P, x, i0, m, X);
        ws_span_rows(1, m, X, 0, 1, X + m, 0, 1, X + 2 * m, 0, 1, X + 3 * m, 0, 1, X + 4 * m, 0, 1, X + 5 * m, 0, 1,
                     X + 6 * m, 0, 1, o);
        for (int64_t q = 0; q < m; ++q) {
            const int64_t i = i0 + q;
            const double inv = P->inv[i];
            f[3 * i] = o[q] * inv;
            f[3 * i + 1] = o[m + q] * inv;
            f[3 * i + 2] = o[2 * m + q];
        }
    }
    double co[6];
    for (int64_t c = 0; c < P->nc; ++c) { /* ws_constraint_rows' values */
        const int64_t r = 3 * P->n + c;
        const int32_t *cols = P->rcol + P->rptr[r];
        ws_constraint_value(P, c, x, cols, co);
        f[r] = co[0];
    }
}
#endif

static double ws_maxabs(const double *f, int64_t m)
{
    double r = 0.0;
    int bad = 0;
    for (int64_t i = 0; i < m; ++i) {
        const double a = fabs(f[i]);
        r = r > a ? r : a;  /* (x86's maxsd, no branch; a NaN here is dropped by the next finite row) */
        bad |= a != a;      /* so a NaN row is remembered apart: the largest is then NaN */
    }
    return bad ? NAN : r;
}

static double ws_norm2(const double *f, int64_t m)
{
    double s = 0.0;
    for (int64_t i = 0; i < m; ++i) s += f[i] * f[i];
    return sqrt(s);
}

/* The span rows' entries (spans i0 .. i1 - 1) into the band (A(i, j) at ab[kv + i - j + j ldab], kv and ldab
   constants: dgbsv storage's kl + ku and 2 kl + ku + 1, or a closed contour's compact WS_CL_KV, WS_CL_LDAB)
   and their right-hand sides,
   where the knots are single and span i's three rows are adjacent band rows (P->fixed_spans): span i's
   unknowns are then the columns rho_i = 3 i, theta_i = 3 i + 1, ds_i = 3 i + 2, rho_i+1, theta_i+1, and its
   entries v[15 i ..] are in the row order (rho_a, rho_b, ds, theta_a, theta_b) of ws_solve_one's rows. */
WS_INLINE void ws_span_entries(int64_t i0, int64_t i1, const int64_t kv, const int64_t ldab,
                               const int64_t *restrict rpos, const double *restrict f, const double *restrict v,
                               double *restrict ab, double *restrict b)
{
    for (int64_t i = i0; i < i1; ++i) {
        const int64_t r = rpos[3 * i], c = 3 * i;
        const double *vi = v + 15 * i;
        for (int q = 0; q < 3; ++q) {
            double *a = ab + kv + r + q; /* A(r + q, j) at a[j (ldab - 1)] */
            b[r + q] = -f[3 * i + q];
            a[c * (ldab - 1)] = vi[5 * q];
            a[(c + 3) * (ldab - 1)] = vi[5 * q + 1];
            a[(c + 2) * (ldab - 1)] = vi[5 * q + 2];
            a[(c + 1) * (ldab - 1)] = vi[5 * q + 3];
            a[(c + 4) * (ldab - 1)] = vi[5 * q + 4];
        }
    }
}

/* ws_span_entries into a band not yet zeroed (N columns): each run of WS_ZERO_SPANS spans first clears the
   band columns its entries reach (span i's reach column 3 i + 4), so the band is written once while in the
   cache instead of a memset of all of it and a second pass (at 10^6 points 288 MB; the memset alone had
   cost 0.13 s).  The same band as memset and ws_span_entries. */
#define WS_ZERO_SPANS 256
WS_INLINE void ws_span_entries_zeroed(int64_t n, int64_t N, const int64_t kv, const int64_t ldab,
                                      const int64_t *restrict rpos, const double *restrict f,
                                      const double *restrict v, double *restrict ab, double *restrict b)
{
    int64_t z = 0; /* columns [0, z) cleared */
    for (int64_t i0 = 0; i0 < n; i0 += WS_ZERO_SPANS) {
        const int64_t m = n - i0 < WS_ZERO_SPANS ? n - i0 : WS_ZERO_SPANS;
        int64_t z1 = 3 * (i0 + m) + 2;
        if (z1 > N) z1 = N;
        memset(ab + z * ldab, 0, (size_t)((z1 - z) * ldab) * sizeof(double));
        z = z1;
        ws_span_entries(i0, i0 + m, kv, ldab, rpos, f, v, ab, b);
    }
    if (N > z) memset(ab + z * ldab, 0, (size_t)((N - z) * ldab) * sizeof(double));
}

/* ws_span_entries_zeroed into symspiral_band_43c's compact storage (N columns, T = symspiral_43c_t(N, j4)):
   the spans whose columns are all compact (3 i >= H, 3 i + 4 < T) by ws_span_entries at the compact
   columns' fixed stride, the others entry by entry (the same entries, the same band) */
WS_INLINE void ws_span_entries_43c(int64_t i0, int64_t i1, int64_t T, const int64_t *restrict rpos,
                                   const double *restrict f, const double *restrict v, double *restrict ab,
                                   double *restrict b)
{
    for (int64_t i = i0; i < i1; ++i) {
        const int64_t r = rpos[3 * i], c = 3 * i;
        const double *vi = v + 15 * i;
        for (int q = 0; q < 3; ++q) {
            b[r + q] = -f[3 * i + q];
            ab[symspiral_43c_at(r + q, c, T)] = vi[5 * q];
            ab[symspiral_43c_at(r + q, c + 3, T)] = vi[5 * q + 1];
            ab[symspiral_43c_at(r + q, c + 2, T)] = vi[5 * q + 2];
            ab[symspiral_43c_at(r + q, c + 1, T)] = vi[5 * q + 3];
            ab[symspiral_43c_at(r + q, c + 4, T)] = vi[5 * q + 4];
        }
    }
}
WS_INLINE void ws_span_entries_43c_zeroed(int64_t n, int64_t N, int64_t j4, const int64_t *restrict rpos,
                                          const double *restrict f, const double *restrict v,
                                          double *restrict ab, double *restrict b)
{
    const int64_t T = symspiral_43c_t(N, j4), H = SYMSPIRAL_43C_H;
    const int64_t c0 = (H + 2) / 3, c1 = T >= 5 ? (T - 5) / 3 + 1 : 0; /* spans [c0, c1): compact columns only */
    int64_t z = 0;
    for (int64_t i0 = 0; i0 < n; i0 += WS_ZERO_SPANS) {
        const int64_t m = n - i0 < WS_ZERO_SPANS ? n - i0 : WS_ZERO_SPANS, i1 = i0 + m;
        int64_t z1 = 3 * i1 + 2;
        if (z1 > N) z1 = N;
        const int64_t a = symspiral_43c_col(z, T);
        memset(ab + a, 0, (size_t)(symspiral_43c_col(z1, T) - a) * sizeof(double));
        z = z1;
        const int64_t lo = i0 > c0 ? i0 : (c0 < i1 ? c0 : i1), hi = i1 < c1 ? i1 : (c1 > lo ? c1 : lo);
        ws_span_entries_43c(i0, lo, T, rpos, f, v, ab, b);
        ws_span_entries(lo, hi, 4, 8, rpos, f, v, ab + 4 * H, b); /* A(i, j) at ab[4 H + 4 + i - j + 8 j] */
        ws_span_entries_43c(hi, i1, T, rpos, f, v, ab, b);
    }
    if (N > z) {
        const int64_t a = symspiral_43c_col(z, T);
        memset(ab + a, 0, (size_t)(symspiral_43c_col(N, T) - a) * sizeof(double));
    }
}

/* A step from an iterate whose rows are all below WS_REUSE_BELOW (max_i |f_i|, the rows scaled as Newton's
   tolerance: the polish and the rounding-level finish) reuses the band factors of the last step when these
   were taken at rows below WS_REUSE_FACTORS_BELOW: a chord step, the iterative refinement of a linear solve
   with its factors kept.  Its residual is about |J_old - J_new| |step|, the last step's relative change of
   the Jacobian (the iterate moved from rows <= 1e-2 to rows <= 1e-10 in that step, so the linear model held
   to far better than that) times rows of 1e-10 or less: rounding level, as a Newton step's, and a finish
   that sees no lower rows stops (ws_finish keeps the better iterate).  Seen: at 10^6 points with not-a-knot
   ends the finish's step (after one Newton step from 1.3e-4 to 1.1e-12) changed no unknown by more than one
   ulp against a fresh factorization, and cost two triangular sweeps instead of a memset, a scatter and an
   LU of 3 * 10^6 unknowns (0.79x the solve); at 10,000 points the same doubles. */
#define WS_REUSE_BELOW 1e-10
#define WS_REUSE_FACTORS_BELOW 1e-2

/* Newton step J step = -f; 0, or 1 when singular (or not finite) */
static int ws_step(const Prob *P, const double *f, const double *v, double *step)
{
    g_count[1]++;
    const int64_t N = P->N, ldab = P->ldab, kv = ldab - 1 - P->kl; /* kl + ku, or WS_CL_KV (closed) */
    double *ab = P->ab, *b = step; /* solved in place */
    WsFactors *lu = P->lu;
    const double rnow = lu ? ws_maxabs(f, P->R) : 0.0;
    if (lu && lu->valid && rnow <= P->reuse_below && lu->r <= WS_REUSE_FACTORS_BELOW) {
        g_count[2]++;
        for (int64_t r = 0; r < P->R; ++r) b[P->rpos[r]] = -f[r];
        if (P->nb) ws_bordered_resolve_any(N, P->kl, P->ku, P->nb, ab, P->bd, lu->piv, b);
        else if (P->c43) symspiral_band_43c_resolve(N, P->j4, ab, lu->piv, b);
        else if (P->j4 > 0) symspiral_band_fixed43s_resolve(N, P->j4, ab, lu->piv, b);
        else symspiral_band_fixed_resolve(N, P->kl, 3, ab, lu->piv, b);
        for (int64_t j = 0; j < N; ++j)
            if (!isfinite(b[j])) return 1;
        return 0;
    }
    if (!P->fixed_spans && !P->nb) memset(ab, 0, (size_t)(N * ldab) * sizeof(double));
    int info;
    if (P->nb) {  /* a closed contour: the band and point n's border columns */
        const int64_t M = N - P->nb;
        double *bd = P->bd;
        memset(bd, 0, (size_t)(N * P->nb) * sizeof(double));
        int64_t r0 = 0;
        if (P->lean_rows) { /* kl 4, ku 2, nb 2 */
            /* single knots (ws_solve_one's closed layout): spans 0 .. n - 2 reach only band columns, at the
               open layout's fixed columns, rows 3 i + 2 ..; span n - 1 (point n's columns) and the seam's
               rows by the loop below */
            ws_span_entries_zeroed(P->n - 1, M, WS_CL_KV, WS_CL_LDAB, P->rpos, f, v, ab, b);
            r0 = 3 * (P->n - 1);
        } else {
            memset(ab, 0, (size_t)(N * ldab) * sizeof(double));
        }
        for (int64_t r = r0; r < P->R; ++r) {
            const int64_t i = P->rpos[r];
            b[i] = -f[r];
            for (int64_t e = P->rptr[r]; e < P->rptr[r + 1]; ++e) {
                const int64_t j = P->rcol[e];
                if (j < M) ab[kv + i - j + j * ldab] = v[e];
                else bd[(j - M) * N + i] = v[e];
            }
        }
        info = ws_bordered_solve(N, P->kl, P->ku, P->nb, ab, bd, b, lu ? lu->piv : NULL);
        if (lu) { /* its factors kept */
            lu->valid = info == 0;
            lu->r = rnow;
        }
    } else {
        int64_t r0 = 0;
        if (P->fixed_spans) { /* the span rows by their fixed columns (the same entries as the loop below) */
            if (P->c43) ws_span_entries_43c_zeroed(P->n, N, P->j4, P->rpos, f, v, ab, b);
            else if (P->kl == 3) ws_span_entries_zeroed(P->n, N, 6, 10, P->rpos, f, v, ab, b);
            else ws_span_entries_zeroed(P->n, N, 7, 12, P->rpos, f, v, ab, b);
            r0 = 3 * P->n;
        }
        const int64_t T = P->c43 ? symspiral_43c_t(N, P->j4) : 0;
        for (int64_t r = r0; r < P->R; ++r) {
            const int64_t i = P->rpos[r];
            b[i] = -f[r];
            for (int64_t e = P->rptr[r]; e < P->rptr[r + 1]; ++e) {
                const int64_t j = P->rcol[e];
                ab[P->c43 ? symspiral_43c_at(i, j, T) : kv + i - j + j * ldab] = v[e];
            }
        }
        if (lu) { /* a fixed-width band (kl 3 or 4, ku 3): its factors kept */
            info = P->kl == 3 ? symspiral_band_fixed(N, 3, 3, ab, b, lu->piv)
                   : P->c43 ? symspiral_band_43c(N, P->j4, ab, b, lu->piv)
                   : P->j4 > 0 ? symspiral_band_fixed43s(N, P->j4, ab, b, lu->piv)
                   : symspiral_band_fixed(N, 4, 3, ab, b, lu->piv);
            lu->valid = info == 0;
            lu->r = rnow;
        } else {
            info = P->ku != 3 || P->kl < 3 || P->kl > 4 ? symspiral_band_solve(N, P->kl, P->ku, ab, b)
                   : P->kl == 3 ? symspiral_band_solve33(N, ab, b)
                   : P->c43 ? symspiral_band_43c(N, P->j4, ab, b, NULL)
                   : P->j4 > 0 ? symspiral_band_fixed43s(N, P->j4, ab, b, NULL) : symspiral_band_solve43(N, ab, b);
        }
    }
    if (info) return 1;
    for (int64_t j = 0; j < N; ++j)
        if (!isfinite(b[j])) {
            if (lu) lu->valid = 0; /* factors of a Jacobian whose step is not finite: not reused */
            return 1;
        }
    return 0;
}

typedef struct {
    int64_t status, reason, iterations, hlen;
    double residual;
} Outcome;

/* a batch entry's record of one set's outcome: info (status, reason, iterations, history length), residual */
static void ws_put_outcome(const Outcome *o, int64_t *info, double *residual)
{
    info[0] = o->status;
    info[1] = o->reason;
    info[2] = o->iterations;
    info[3] = o->hlen;
    *residual = o->residual;
}

/* ------------------------------------------------------------------ the rounding-level finish
   Declared and quadrature families (the generated kernels define WS_FINISH), and the held log spiral
   and clothoid (merged not-a-knot ends; given, cubic or closed ends where the history does not show
   Newton's last step final, ws_finish_needed): Newton's global stopping rule, max_i |f_i| <= max(tol, 16 eps max_i sum_j |J_ij| |x_j|),
   can leave single rows above their own rounding level, which symspiral.verify judges row by row:
       |f_i| <= 4 u T_i,  T_i = sum_j |J_ij| |x_j| + M_i,  u = 2^-53,
   M_i = |dx|/c + 1 and |dy|/c + 1 on a span's chord rows (the points' rounding, verdict._row_terms), and
   on constraint rows T_i >= sum_j |J_ij| s_j with s_j the unknown's unit (the mean chord for lengths, its
   inverse for curvatures, 1 for angles: System.column_scale).  ws_finish takes full Newton steps (the same
   band LU) while max_i |f_i| / (u T_i) exceeds WS_FINISH_LEVEL and each step lowers it, at most
   WS_FINISH_STEPS (symspiral.verify.polish.finish, done here: no second evaluation from Python).  The level
   is 1, not the verdict's 4: the double-precision rows carry their own rounding error of about u T_i, which
   the verdict's exact evaluation does not share.  O(n): one pass over the rows per evaluation. */
#define WS_FINISH_LEVEL 1.0
#define WS_FINISH_MERGE_LEVEL 2.0 /* held families' merged ends: half the verdict's 4 */
#define WS_FINISH_HELD_LEVEL 2.0  /* held families without merges (given, cubic or closed ends): the same */
#define WS_FINISH_STEPS 3
#define WS_STALL_STEPS 12 /* core.solver.STALL_STEPS */

/* max_i |f_i| / (u T_i) at x (f, v its rows and Jacobian entries); unit: s_j of the constraint rows'
   entries, in their order (from rptr[3 n]) */
/* the running maximum of |f_i| / (u T_i) with row i's a = |f_i| and T (the division only where the row
   can raise it; a zero row counts 0, a row with T = 0 or not finite infinity) */
static inline void ws_ratio_row(double a, double T, double *worst)
{
    const double U = 1.1102230246251565e-16; /* 2^-53 */
    if (a == 0.0 || a <= *worst * U * T) return;
    const double ratio = T > 0.0 ? a / (U * T) : INFINITY;
    if (!(ratio <= *worst)) *worst = isnan(ratio) ? INFINITY : ratio;
}

/* a span's three rows share its five columns (ws_solve_one's row layout: rows 3 i .. 3 i + 2, entries
   15 i + 5 q + c): |x| of them is read once per span, and the units only on constraint rows */
static double ws_rounding_ratio(const Prob *P, const double *x, const double *f, const double *v, const double *unit)
{
    double worst = 0.0;
    for (int64_t i = 0; i < P->n; ++i) {
        const double *vi = v + 15 * i; /* = v + rptr[3 i] */
        double ax[5];
        if (P->lean_rows) { /* columns rho_i, rho_i+1, ds_i, theta_i, theta_i+1 */
            ax[0] = fabs(x[3 * i]);
            ax[1] = fabs(x[3 * i + 3]);
            ax[2] = fabs(x[3 * i + 2]);
            ax[3] = fabs(x[3 * i + 1]);
            ax[4] = fabs(x[3 * i + 4]);
        } else {
            const int32_t *cols = P->rcol + P->rptr[3 * i];
            for (int c = 0; c < 5; ++c) ax[c] = fabs(x[cols[c]]);
        }
        double T[3];
        for (int q = 0; q < 3; ++q) {
            double t = 0.0;
            for (int c = 0; c < 5; ++c) t += fabs(vi[5 * q + c]) * ax[c];
            T[q] = t;
        }
        T[0] += fabs(P->dpx[i]) * P->inv[i] + 1.0; /* the points' rounding on the chord rows */
        T[1] += fabs(P->dpy[i]) * P->inv[i] + 1.0;
        for (int q = 0; q < 3; ++q) ws_ratio_row(fabs(f[3 * i + q]), T[q], &worst);
    }
    for (int64_t r = 3 * P->n; r < P->R; ++r) {
        double T = 0.0, F = 0.0;
        for (int64_t e = P->rptr[r]; e < P->rptr[r + 1]; ++e) {
            const int64_t j = P->rcol[e];
            T += fabs(v[e]) * fabs(x[j]);
            F += fabs(v[e]) * unit[e - P->rptr[3 * P->n]];
        }
        ws_ratio_row(fabs(f[r]), F > T ? F : T, &worst);
    }
    return worst;
}

/* The finish's a-priori stop.  After a full Newton step s from x (J(x) s = -f(x), a fresh factorization),
   Taylor's theorem with J's change along the step gives the new rows to second order,
       f(x + s) = f(x) + J(x) s + (1/2) (J(x + s) - J(x)) s + O(|s|^3) = (1/2) (J(x + s) - J(x)) s + O(|s|^3),
   Newton's quadratic contraction row by row.  ws_evaluate_impl forms that estimate t_i while it overwrites
   J(x)'s entries with J(x + s)'s, and its ratio max_i |t_i| / (u T_i) (the rows' own rounding unit, as
   ws_rounding_ratio's).  Below WS_FINISH_TRUNC the iterate's exact rows are its doubles' rounding: a further
   step would only trade one rounding of the double rows for another (seen at 10^6 points, not-a-knot ends:
   the estimate 1.1e-5 after the step from the converged start, ratio 2.4e3 -> 3.02; the chord step after it
   3.02 -> 2.97, and more 2.89, 2.88: 0.2 s for nothing).  The linear solve's own rounding adds rows of about
   u |L| |U| |s|, small against u T_i = u sum_j |J_ij| |x_j| when the step is small against the unknowns
   (WS_FINISH_SMALL_STEP, relative to max(|x_j|, the column's unit)).  Chord steps (old factors) are not
   judged: their rows also hold (J(x) - J_old) s.  The held log spiral and clothoid only: a declared family's
   finish keeps chasing its rows' rounding to its level 1 (WS_FINISH_LEVEL). */
#define WS_FINISH_TRUNC 0.1
#define WS_RATIO_SPANS 256 /* ws_newton: the finish's first ratio from the evaluations, from these spans */
#define WS_FINISH_SMALL_STEP 1e-6

/* max_j |s_j| / max(|x_j|, unit_j): unit lc for lengths, uk for knot values, 1 for angles */
static double ws_step_size(const Prob *P, const double *x, const double *s, double lc, double uk)
{
    double r = 0.0;
    for (int64_t j = 0; j <= P->K; ++j) {
        const int64_t c = P->crho[j];
#ifdef WS_MIXED
        const double a = fabs(s[c]) / fmax(fabs(x[c]), P->mrho[j] != 0.0 ? lc : uk);
#else
        const double a = fabs(s[c]) / fmax(fabs(x[c]), uk);
#endif
        if (!(a <= r)) r = a;
    }
    for (int64_t i = 0; i <= P->n; ++i) {
        const int64_t c = P->cth[i];
        const double a = fabs(s[c]) / fmax(fabs(x[c]), 1.0);
        if (!(a <= r)) r = a;
        if (i == P->n) break;
        const int64_t d = P->cds[i];
        const double b = fabs(s[d]) / fmax(fabs(x[d]), lc);
        if (!(b <= r)) r = b;
    }
    return r;
}

/* whether every |s_j| <= lim max(|x_j|, unit_j) (ws_step_size's measure, without its divisions, stopping
   at the first unknown above it): Newton's last step judged small in ws_newton */
static int ws_step_small(const Prob *P, const double *x, const double *s, double lc, double uk, double lim)
{
    for (int64_t j = 0; j <= P->K; ++j) {
        const int64_t c = P->crho[j];
#ifdef WS_MIXED
        if (!(fabs(s[c]) <= lim * fmax(fabs(x[c]), P->mrho[j] != 0.0 ? lc : uk))) return 0;
#else
        if (!(fabs(s[c]) <= lim * fmax(fabs(x[c]), uk))) return 0;
#endif
    }
    for (int64_t i = 0; i <= P->n; ++i) {
        const int64_t c = P->cth[i];
        if (!(fabs(s[c]) <= lim * fmax(fabs(x[c]), 1.0))) return 0;
        if (i == P->n) break;
        const int64_t d = P->cds[i];
        if (!(fabs(s[d]) <= lim * fmax(fabs(x[d]), lc))) return 0;
    }
    return 1;
}

/* the finish on Newton's converged iterate *x (rows *f, entries *v; *xt the spare iterate, swapped with it
   on each accepted step; a trial's rows and entries are evaluated into *f, *v, which a refused trial leaves
   holding its values: the finish's caller reads only *x after it; *ft, *vt are not used).  Newton's figures (iterations, residual history) stay those
   of its converged iterate, as after the finish in Python; the steps are counted in g_count. */
/* predict (the held families without merges): also stop after an accepted step when quadratic
   contraction says the next would not take the ratio below the level -- the step cut the largest residual
   from r to r', so the next leaves about (r'/r)^2 of the rows' remaining truncation: q' (r'/r)^2 <= level.
   A step from an iterate already at the global floor (a converged start, 10^6 points: ratio 15, from the
   cubic's truncation, to 2.7, the double rows' own rounding) is then the only one. */
/* the units of the constraint rows' entries only (a few; an array of N had been 24 MB at 10^6 points), by
   each row's kind: its columns are knot values, lengths (a merge's last two) or angles; the mean chord lc
   and the knot values' unit uk in *lc, *uk.  NULL when out of memory (the caller then has no finish). */
static double *ws_units(const Prob *P, double *lc_out, double *uk_out)
{
    const int64_t n = P->n, e0 = P->rptr[3 * n], ne = P->rptr[P->R] - e0;
    double *unit = (double *)malloc((size_t)(ne > 0 ? ne : 1) * sizeof(double));
    if (!unit) return NULL;
    double lc = 0.0;
    for (int64_t i = 0; i < n; ++i) lc += 1.0 / P->inv[i]; /* the chords' lengths */
    lc /= (double)n;
#ifdef WS_CURVATURE_KNOTS
    const double uk = 1.0 / lc;
#else
    const double uk = lc;
#endif
    for (int64_t c = 0; c < P->nc; ++c) {
        const int64_t k = P->ckind[c], a = P->rptr[3 * n + c] - e0, b = P->rptr[3 * n + c + 1] - e0;
        for (int64_t e = a; e < b; ++e)
#ifdef WS_MIXED /* a merge's knots are of one kind (the not-a-knot ends'); single knots: knot j at column 3 j */
            unit[e] = k == C_TANGENT || k == C_SEAM_TANGENT ? 1.0 /* the seam's two knots: one kind */
                      : (e - a >= 3 || P->mrho[P->rcol[P->rptr[3 * n + c]] / 3] != 0.0 ? lc : uk);
#else
            unit[e] = k == C_TANGENT || k == C_SEAM_TANGENT ? 1.0 : (k == C_MERGE && e - a >= 3 ? lc : uk);
#endif
    }
    *lc_out = lc;
    *uk_out = uk;
    return unit;
}

/* known: ws_rounding_ratio at *x when its evaluation computed it (ws_evaluate_ratio, the same value), with
   the units it took (unit_in, lc, uk from ws_units); NAN and NULL otherwise (ws_finish then takes its own) */
static void ws_finish(const Prob *P, double **x, double **f, double **v, double **xt, double **ft, double **vt,
                      double *step, double level, int predict, double known, const double *unit_in, double lc,
                      double uk)
{
    (void)ft;
    (void)vt;
    const int64_t N = P->N;
    double *own = unit_in ? NULL : ws_units(P, &lc, &uk);
    if (!unit_in && !own) return; /* no finish rather than no solve */
    const double *unit = unit_in ? unit_in : own;
    double best = isnan(known) ? ws_rounding_ratio(P, *x, *f, *v, unit) : known;
    double rmax = ws_maxabs(*f, P->R);
    for (int k = 0; k < WS_FINISH_STEPS && best > level; ++k) {
        const int64_t chord0 = g_count[2];
        if (ws_step(P, *f, *v, step)) break;
        const int full = g_count[2] == chord0; /* a Newton step (a fresh factorization), not a chord step */
        int moved = 0;
        for (int64_t j = 0; j < N; ++j) {
            (*xt)[j] = (*x)[j] + step[j];
            moved |= (*xt)[j] != (*x)[j];
        }
        if (!moved) break; /* the step is below every unknown's half ulp: the doubles are final */
        double q, tq = INFINITY; /* the trial's rows in *f, *v: a refused one ends the finish, which reads them no more */
        ws_evaluate_ratio(P, *xt, *f, *v, unit, &q, full ? step : NULL, full ? &tq : NULL);
        if (!(q < best)) break; /* no lower (or not finite): keep what there is */
        double *t = *x; *x = *xt; *xt = t;
        /* a step that does not halve the ratio met the double rows' own rounding (a Newton step from a
           converged iterate contracts far more); more steps would chase it (declared families, seen: ratios
           1.24, 1.11, 1.01 at 1,000 points; 2.5, 1.53, 1.53 at 10,000; the log spiral's merged ends at
           1,000,000 points: 3.02, 2.97, 2.89, 2.88, the floor of the rows' own rounding there above the level,
           three LU solves for nothing).  The step is kept: it lowered the ratio. */
        if (q > 0.5 * best) break;
#ifndef WS_FINISH
        /* a full Newton step whose rows' truncation is far below their rounding (WS_FINISH_TRUNC): final */
        if (full && tq <= WS_FINISH_TRUNC && ws_step_size(P, t, step, lc, uk) <= WS_FINISH_SMALL_STEP) break;
#endif
        const double rnew = ws_maxabs(*f, P->R);
        if (predict && rmax > 0.0 && q * (rnew / rmax) * (rnew / rmax) <= level) break;
        best = q;
        rmax = rnew;
    }
    free(own);
}

/* Whether the finish can change the converged iterate's exact rows (0: skip it).  Newton's last step,
   taken from residual r1 = hist[hl - 2] after r0 = hist[hl - 3], contracts quadratically: the rows at
   the new iterate are about C r1^2 with C <= r1 / r0^2 (a damped step reduces less, so C is not
   underestimated); when r1^3 / r0^2 is below WS_FINISH_FINAL (a thousandth of u, rows scaled to order
   1), the iterate is the solution rounded to doubles and its double rows show only their own rounding,
   which the finish's steps would chase (seen: 1 to 3 steps at ratios 1.0 to 1.5 that no step lowers
   for long, 1,000 points).  The last step must have cut the residual a thousandfold (a full step, not
   a damped one, which contracts only linearly).  A last step on the factors of the step before (chord:
   ws_step below WS_REUSE_BELOW) contracts linearly too: its rows are about |J_old - J| |s|, with the
   Jacobian's change C r0 since the factors were taken, i.e. r1^2 / r0 (the contraction r1 / r0 of the
   step before, continued), which the rule takes instead of r1^3 / r0^2 (seen: 2.5e-6, 6.8e-11, 3.8e-15,
   a chord step, judged final by the quadratic rule at 5e-20, left 7.7 u T).  Fewer than three residuals:
   no estimate, the finish decides.  numeric.newton.last_step_final is the same rule. */
#define WS_FINISH_FINAL 1e-19
static int ws_finish_needed(const double *hist, int64_t hl, int chord)
{
    if (hl < 3) return 1;
    const double r0 = hist[hl - 3], r1 = hist[hl - 2], r2 = hist[hl - 1];
    if (!(r0 > 0.0) || !(r1 < r0) || !(r2 <= 1e-3 * r1)) return 1;
    const double q = r1 / r0;
    return !((chord ? q : q * q) * r1 <= WS_FINISH_FINAL);
}

#if defined(WS_CURVATURE_KNOTS) && !defined(WS_FINISH)
/* ------------------------------------------------------------------ the minimal G1 clothoids (the held clothoid)
   The general path's start on clothoid spans (core.start.clothoid_g1_start over
   numeric.g1_clothoid.g1_clothoid, Bertolazzi and Frego 2015; the derivation is in that module's
   docstring): per span, the chord on the x-axis (length r, direction phi), the end tangents relative to
   it phi_0, phi_1 in (-pi, pi], delta = phi_1 - phi_0, sigma = phi_1 + phi_0; the heading
   phi_0 + delta t - A t (1 - t) on t in [0, 1]; A the root of g(A) = int_0^1 sin(heading) dt of least
   |A|, bracketed by 0 and 3 sigma (the guess) and found by Newton safeguarded by bisection; then
   L = r / int_0^1 cos(heading) dt, kappa_0 = (delta - A) / L, kappa_1 = (delta + A) / L.  The same
   40-node Gauss-Legendre rule, iteration cap and stopping test; sums in another order (not the bit). */
#define WS_G1_NODES 40

/* Gauss-Legendre nodes t and weights w of m points on [0, 1] (weights sum to 1): Newton on the Legendre
   polynomial P_m from Tricomi's estimate cos(pi (k + 3/4) / (m + 1/2)) of its k-th largest root, P_m and
   P_m' by the three-term recurrence; the roots' symmetry fills the other half. */
static void ws_legendre(int m, double *t, double *w)
{
    for (int k = 0; k < (m + 1) / 2; ++k) {
        double z = cos(WS_PI * (k + 0.75) / (m + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = z; /* P_0, P_1 */
            for (int j = 2; j <= m; ++j) {
                const double p2 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
                p0 = p1;
                p1 = p2;
            }
            dp = m * (z * p1 - p0) / (z * z - 1.0); /* P_m'(z) from P_m, P_(m-1) */
            const double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) <= 1e-17) break;
        }
        const double wk = 1.0 / ((1.0 - z * z) * dp * dp); /* half of 2 / ((1 - z^2) P_m'(z)^2) */
        t[k] = 0.5 * (1.0 - z);
        t[m - 1 - k] = 0.5 * (1.0 + z);
        w[k] = w[m - 1 - k] = wk;
    }
}

static double ws_wrap_pi(double a) { return WS_PI - ws_mod(WS_PI - a, WS_TWO_PI); } /* to (-pi, pi] */

/* One span's minimal G1 clothoid: chord (dx, dy), tangent angles ta, tb.  Returns 1 and k0, k1, L, turn
   (theta_b - theta_a of the clothoid, in (-2 pi, 2 pi)) where the fit is finite with L > 0, else 0. */
static int ws_g1_fit(double dx, double dy, double ta, double tb, const double *T, const double *W,
                     double *k0, double *k1, double *L, double *turn)
{
    const double r = hypot(dx, dy), phi = atan2(dy, dx);
    const double f0 = ws_wrap_pi(ta - phi), f1 = ws_wrap_pi(tb - phi);
    const double d = f1 - f0, sig = f1 + f0;
    double A = 0.0;
    if (sig != 0.0) { /* sigma = 0: the circular arc, A = 0 */
        double lo = 0.0, hi = 3.0 * sig;
        const double glo = sig > 0 ? 1.0 : -1.0; /* the sign of g(0) */
        A = hi;
        for (int it = 0; it < 64; ++it) {
            double y = 0.0, yp = 0.0;
            for (int k = 0; k < WS_G1_NODES; ++k) {
                const double q = T[k] * (T[k] - 1.0), h = f0 + d * T[k] + A * q;
                y += W[k] * sin(h);
                yp += W[k] * q * cos(h);
            }
            const double sy = y > 0 ? 1.0 : (y < 0 ? -1.0 : 0.0);
            double l = lo, hh = A; /* keep g(lo) g(hi) <= 0 */
            if (sy == glo) { l = A; hh = hi; }
            double an = A - y / yp;
            if (!(isfinite(an) && (an - l) * (an - hh) <= 0)) an = 0.5 * (l + hh);
            lo = l;
            hi = hh;
            const int done = fabs(an - A) <= 1e-14 * (fabs(A) > 1.0 ? fabs(A) : 1.0) || y == 0.0;
            A = an;
            if (done) break;
        }
    }
    double X = 0.0;
    for (int k = 0; k < WS_G1_NODES; ++k) X += W[k] * cos(f0 + d * T[k] + A * T[k] * (T[k] - 1.0));
    *L = r / X;
    *k0 = (d - A) / *L;
    *k1 = (d + A) / *L;
    *turn = d;
    return isfinite(*k0) && isfinite(*k1) && isfinite(*L) && *L > 0;
}

/* x's arclengths and knot curvatures from every span's minimal G1 clothoid between its points with x's
   tangent angles there (an open spline of single knots: knot i at point i); a knot between two spans
   takes the mean of their two fits.  Where x's turning over a span differs from the fit's by whole
   turns, the angles from that span's end on move by those turns (core.start.clothoid_g1_start).
   acc: 2 (n + 1) doubles of scratch. */
static void ws_g1_start(int64_t n, const double *dpx, const double *dpy, const int64_t *crho, const int64_t *cth,
                        const int64_t *cds, double *x, double *acc)
{
    double T[WS_G1_NODES], W[WS_G1_NODES];
    ws_legendre(WS_G1_NODES, T, W);
    double *ksum = acc, *kcnt = acc + n + 1;
    for (int64_t j = 0; j <= n; ++j) ksum[j] = kcnt[j] = 0.0;
    double ta = x[cth[0]], turns = 0.0; /* the unshifted angle at the span's start; whole turns so far */
    for (int64_t i = 0; i < n; ++i) {
        const double tb = x[cth[i + 1]];
        double k0, k1, L, turn;
        const int ok = ws_g1_fit(dpx[i], dpy[i], ta, tb, T, W, &k0, &k1, &L, &turn);
        if (ok) {
            turns += nearbyint((turn - (tb - ta)) / WS_TWO_PI);
            x[cds[i]] = L;
            ksum[i] += k0;
            ksum[i + 1] += k1;
            kcnt[i] += 1.0;
            kcnt[i + 1] += 1.0;
        }
        x[cth[i + 1]] = tb + WS_TWO_PI * turns;
        ta = tb;
    }
    for (int64_t j = 0; j <= n; ++j)
        if (kcnt[j] > 0) x[crho[j]] = ksum[j] / kcnt[j];
}
#define WS_G1_RETRY 1
#ifdef WS_MIXED
static double ws_sign(double a) { return a > 0 ? 1.0 : (a < 0 ? -1.0 : 0.0); }
/* core.start.clothoid_g1_start on the clothoid spans of a mixed spline (sgn[i] == 0): their arclengths
   and knot curvatures from each one's minimal G1 clothoid (ws_g1_fit), the mean of two fits at a knot
   between two clothoid spans, the angles after a span whose fit turns by whole turns more moved by
   those turns; a curvature knot next to a log-spiral span keeps its start where the fit has the other
   sign (that span's radius cannot pass through zero).  closed: the contour's winding is kept (where the
   fits' whole turns do not sum to zero, a span whose fit has some keeps its start, and no angle moves).
   acc: 2 (n + 1) doubles of scratch, 6 n + 2 when closed. */
static void ws_g1_start_mixed(int64_t n, int closed, const double *dpx, const double *dpy, const int64_t *crho,
                              const int64_t *cth, const int64_t *cds, const double *sgn, const double *mrho,
                              double *x, double *acc)
{
    const double *T = WS_G1_T, *W = WS_G1_W; /* the held rule (ws_legendre's Newton costs 0.4 ms a call) */
    double *ksum = acc, *kcnt = acc + n + 1;
    for (int64_t j = 0; j <= n; ++j) ksum[j] = kcnt[j] = 0.0;
    double *fit4 = acc + 2 * (n + 1); /* closed: each span's fit (k0, k1, L, whole turns; NaN L: none) */
    int wound = 0;                     /* closed: the fits' whole turns sum to more than zero */
    if (closed) {
        double total = 0.0;
        for (int64_t i = 0; i < n; ++i) {
            double *q = fit4 + 4 * i, turn;
            const double ta = x[cth[i]], tb = x[cth[i + 1]];
            if (sgn[i] == 0.0 && ws_g1_fit(dpx[i], dpy[i], ta, tb, T, W, q, q + 1, q + 2, &turn)) {
                q[3] = nearbyint((turn - (tb - ta)) / WS_TWO_PI);
                total += q[3];
            } else q[2] = NAN;
        }
        wound = total != 0.0;
    }
    double ta = x[cth[0]], turns = 0.0;
    for (int64_t i = 0; i < n; ++i) {
        const double tb = x[cth[i + 1]];
        double k0, k1, L, turn;
        int ok;
        if (closed) { /* the fits above, their whole turns where they sum to zero (the winding is kept) */
            const double *q = fit4 + 4 * i;
            ok = !isnan(q[2]) && !(wound && q[3] != 0.0);
            k0 = q[0]; k1 = q[1]; L = q[2]; turn = tb - ta + WS_TWO_PI * q[3];
        } else ok = sgn[i] == 0.0 && ws_g1_fit(dpx[i], dpy[i], ta, tb, T, W, &k0, &k1, &L, &turn);
        if (ok) {
            turns += closed ? fit4[4 * i + 3] : nearbyint((turn - (tb - ta)) / WS_TWO_PI);
            x[cds[i]] = L;
            ksum[i] += k0;
            ksum[i + 1] += k1;
            kcnt[i] += 1.0;
            kcnt[i + 1] += 1.0;
        }
        x[cth[i + 1]] = tb + WS_TWO_PI * turns;
        ta = tb;
    }
    for (int64_t j = 0; j <= n; ++j) {
        if (!(kcnt[j] > 0) || mrho[j] != 0.0) continue;
        const double fit = ksum[j] / kcnt[j];
        const int near = (j >= 1 && sgn[j - 1] != 0.0) || (j < n && sgn[j] != 0.0);
        if (near && ws_sign(fit) != ws_sign(x[crho[j]])) continue;
        x[crho[j]] = fit;
    }
}
#endif
#endif

#ifdef WS_QUAD_TARGET
/* The quadrature's target for the trial evaluations of a step from an iterate of residual r (rows scaled
   to order 1, the chord rows by the chord): WS_QUAD_FORCING r min(1, r) of the chord, at least its u, a
   thousandth of the residual a quadratic step predicts.  An inexact Newton step: the rows and entries its
   trial is judged by, and the next step is computed from, are off by a small fraction eta of that
   iterate's residual (ws_newton re-evaluates them where eta would exceed WS_QUAD_ETA), the forcing term of
   an inexact Newton method (Dembo, Eisenstat and Steihaug 1982), which converges like Newton's (linearly
   at rate about eta, faster as eta falls with r); from r ~ 3e-7 on the target is u, every evaluation at
   full accuracy, so a solve that starts there (a dense cubic start) is unchanged.  Far iterates (a span
   whose radius root lies just past its end, resolved to u only on many panels) cost what their accuracy
   needs, not what a converged iterate's does. */
#define WS_QUAD_FORCING 1e-3
#define WS_QUAD_ETA 1e-2
static double ws_quad_trial_target(double r)
{
    const double t = WS_QUAD_FORCING * r * (r < 1.0 ? r : 1.0);
    return t > WS_ACCEPT ? t : WS_ACCEPT; /* also a NaN residual: full accuracy */
}
#endif

#ifdef WS_MIXED
/* set by the open mixed entry (ws_py_solve_mixed), whose caller judges a stalled run lost whatever followed
   (core.fast._mixed_lost with options._stalled): such a run ends at its first stalled step */
static WS_TLS int g_mix_watch = 0;
#endif
/* 0: the open mixed run's stall stop switched off, each run going on as before it (tests: the full run's
   verdict against the watched one's, _watch_hook) */
static int g_watch_on = 1;

/* numeric.newton.newton on a square system; x holds the start and receives the last iterate */
#ifdef WS_MIXED
/* core.solver._watch's rules on the iterate x that the general Newton applies on the way (fast._mixed_lost
   applies them to the result only, and the stall rule to the history): a span longer than LOOP_RATIO (100)
   chords, or a radius knot next to a log-spiral span under COLLAPSE (1e-9) times the mean chord.  The
   general run ends there and its fallbacks follow; a mixed run that went on could converge to another
   spline (seen: STIX glyph outlines, a span at 1995 chords after 3 steps, then a mixed spline the general
   path never reaches). */
static int ws_watched(const Prob *P, const double *x)
{
    double mean = 0.0;
    for (int64_t i = 0; i < P->n; ++i) {
        const double chord = 1.0 / P->inv[i];
        if (x[P->cds[i]] > 100.0 * chord) return 1;
        mean += chord;
    }
    mean /= (double)P->n;
    for (int64_t j = 0; j <= P->K; ++j)
        if (P->mrho[j] != 0.0 && P->lock[P->crho[j]] && fabs(x[P->crho[j]]) < 1e-9 * mean) return 1;
    return 0;
}
#endif
static void ws_newton(const Prob *P, double *x, double tol, int64_t maxiter, double *hist, double *w, Outcome *res)
{
    const int64_t N = P->N, R = P->R, nnz = P->nnz;
    /* the spares ft, vt last: a solve with no polish step never touches them (at 10^6 points the buffers
       before them overlap the cubic start's dead work; ft between them had been 24 MB more fresh memory) */
    double *f = w, *xt = f + R, *step = xt + N, *v = step + N, *ft = v + nnz, *vt = ft + R;
    double *const x_out = x;  /* iterates alternate between x and xt by pointer swaps */
    /* the held families' merged ends from WS_RATIO_SPANS spans: each evaluation also takes the finish's
       first rounding ratio (ws_evaluate_ratio, the value ws_rounding_ratio gives) while its entries are in
       the cache, rat for (x, f, v) and ratt for the polish's trial; the finish then skips that pass over the
       rows (at 10,000 points 7 % of the solve's time) */
    int merge_rows = 0;
    for (int64_t c = 0; c < P->nc; ++c) merge_rows |= P->ckind[c] == C_MERGE;
    double lc = 0.0, uk = 0.0, rat = NAN, ratt = NAN;
    /* with those ratios: the truncation ratio of the last accepted step where it was a full Newton step on
       fresh factors (ws_evaluate_ratio's trunc, as in ws_finish), else infinity */
    double tq_last = INFINITY;
    int chord_last = 0; /* the last accepted step reused the factors of the one before (ws_finish_needed) */
#ifdef WS_FINISH
    double *unit = NULL;
#else
    double *unit = merge_rows && P->n >= WS_RATIO_SPANS ? ws_units(P, &lc, &uk) : NULL;
#endif
#define WS_EV(xx, ff, vv, rr) (unit ? ws_evaluate_ratio(P, xx, ff, vv, unit, rr, NULL, NULL) : (*(rr) = NAN, ws_evaluate(P, xx, ff, vv)))
#ifdef WS_QUAD_TARGET
    ws_quad_target = WS_ACCEPT; /* set before the first evaluation: no earlier call's target carries over */
#endif
    double fl = WS_EV(x, f, v, &rat), flt;
    int64_t it = 0, hl = 0;
#ifdef WS_QUAD_TARGET
    double acc_x = WS_ACCEPT; /* the quadrature target x's rows and entries (f, v) were evaluated at */
#endif
#ifdef WS_CURVATURE_KNOTS
    int merged = 0; /* merge rows (the not-a-knot ends): a stall ends the iteration (below) */
    for (int64_t c = 0; c < P->nc; ++c) merged |= P->ckind[c] == C_MERGE;
#endif
    double r;
    int status;
    while (1) {
        r = ws_maxabs(f, R);
        double target = tol > fl ? tol : fl;
#ifdef WS_QUAD_TARGET
        ws_quad_target = WS_ACCEPT; /* the polish and finish below: full accuracy */
        /* x evaluated as the trial of an inexact step, at its predecessor's target acc_x: again at its own
           target where acc_x exceeds WS_QUAD_ETA of its residual (a step that contracted far more than
           quadratically), and at u where it may have converged (its rows' error is about acc_x times a
           span's L / chord, 16 a margin): the convergence test, polish and finish then see full-accuracy
           rows.  A non-finite row there (a span resolved at the loose target but not on WS_MAX_PANELS
           panels at u) ends the solve as non-finite.  At most twice, the second pass at u. */
        for (int pass = 0; acc_x > WS_ACCEPT && (acc_x > WS_QUAD_ETA * r || r <= target + 16.0 * acc_x); ++pass) {
            ws_quad_target = pass || r <= target + 16.0 * acc_x ? WS_ACCEPT : ws_quad_trial_target(r);
            fl = WS_EV(x, f, v, &rat);
            acc_x = ws_quad_loose ? ws_quad_target : WS_ACCEPT;
            r = isfinite(ws_norm2(f, R)) ? ws_maxabs(f, R) : NAN;
            target = tol > fl ? tol : fl;
            ws_quad_target = WS_ACCEPT;
        }
#endif
        hist[hl++] = r;
        if (!isfinite(r)) { status = ST_NONFINITE; break; }
#ifdef WS_MIXED
        if (ws_watched(P, x)) { status = ST_NO_DESCENT; break; } /* open or closed: the caller restarts the general path */
#endif
        if (r <= target) {
            for (int k = 0; k < 3; ++k) {  /* polish: full steps while each at least halves the residual */
                if (r <= fl || it >= maxiter) break;
                const int64_t chord1 = g_count[2];
                if (ws_step(P, f, v, step)) break;
                for (int64_t j = 0; j < N; ++j) xt[j] = x[j] + step[j];
                flt = WS_EV(xt, ft, vt, &ratt);
                double rt = ws_maxabs(ft, R);
                if (!(rt <= 0.5 * r)) break;
                double *t = x; x = xt; xt = t;
                t = f; f = ft; ft = t;
                t = v; v = vt; vt = t;
                rat = ratt;
                chord_last = g_count[2] != chord1;
                tq_last = INFINITY; /* the trial's entries went to vt: no truncation estimate */
                r = rt;
                ++it;
                hist[hl++] = r;  /* the floor stays the one at the first converged iterate, as in newton() */
            }
#ifdef WS_FINISH
            if (ws_finish_needed(hist, hl, chord_last)) ws_finish(P, &x, &f, &v, &xt, &ft, &vt, step, WS_FINISH_LEVEL, 0, NAN, NULL, 0, 0);
#else
            /* the held log spiral and clothoid.  Newton's global rule, max_i |f_i| <= 16 eps max_i T_i
               (32 u times the largest row's T), is 8 times the verdict's 4 u T_i on the rows of the largest
               T and more on rows of small T: the tangent row of a span near theta = 0 of a 20-turn spiral
               (theta up to 126) was left at 886 u T_i (1,000 points, cubic ends), a converged start at
               15 u T_i (the 10^6-point closed ellipse, no Newton step), and the last quadratic step of
               small solves (2.9e-8 -> 5.2e-15) at 6 to 9 u T_i (perturbed Kuroda Fig. 3 data).  Merged
               ends (not-a-knot): the finish as it was (merge rows seen at 38 u T_i, 1,000 points).
               Otherwise: skipped where the history shows Newton's last step already final
               (ws_finish_needed, O(1)); then one pass over the rows (ws_rounding_ratio, O(n), no LU)
               and an LU step only where a row is above the level. */
            /* Newton's last step was full, on fresh factors, and its rows' truncation far below their rounding
               (the finish's own a-priori stop, WS_FINISH_TRUNC and WS_FINISH_SMALL_STEP, judged on that step):
               the iterate's exact rows are its doubles' rounding, final as after such a step of the finish
               (seen at 10,000 points, 20-turn log spiral: from the start's rows 3.5e-11 the step's truncation
               ratio ~1e-9, the iterate at ratio 2.7; the finish's chord step took it to 2.1, an evaluation and
               two triangular sweeps for a rounding) */
            const int final = merge_rows && tq_last <= WS_FINISH_TRUNC &&
                              ws_step_small(P, xt, step, lc, uk, WS_FINISH_SMALL_STEP);
            if (merge_rows) {
                if (!final) ws_finish(P, &x, &f, &v, &xt, &ft, &vt, step, WS_FINISH_MERGE_LEVEL, 0, rat, unit, lc, uk);
            } else if (ws_finish_needed(hist, hl, chord_last))
                ws_finish(P, &x, &f, &v, &xt, &ft, &vt, step, WS_FINISH_HELD_LEVEL, 1, NAN, NULL, 0, 0);
#endif
            free(unit);
            if (x != x_out) memcpy(x_out, x, (size_t)N * sizeof(double));
            res->status = ST_CONVERGED;
            res->iterations = it;
            res->hlen = hl;
            res->residual = r;
            return;
        }
        if (it >= maxiter) { status = ST_CAP; break; }
#ifdef WS_MIXED
        /* the open mixed run (g_mix_watch): stalled as core.options._stalled says, the caller's verdict is
           already that of the whole run (a stalled history is lost whatever follows), so it ends here */
        if (g_mix_watch && g_watch_on && hl > WS_STALL_STEPS && r > 1e-8 && r > 0.9 * hist[hl - 1 - WS_STALL_STEPS]) {
            status = ST_CAP;
            break;
        }
#endif
#ifdef WS_CURVATURE_KNOTS
        /* merged clothoid ends (not-a-knot): a stalled Newton ends here, as the general path's watch
           (core.solver._watch: the residual not 10 % lower over 12 steps) would end it; the caller then
           solves from its own start, not from this iterate, so nothing is lost by stopping early */
        if (merged && hl > WS_STALL_STEPS && r > 1e-8 && r > 0.9 * hist[hl - 1 - WS_STALL_STEPS]) {
            status = ST_CAP;
            break;
        }
#endif
        const int64_t chord0 = g_count[2];
#ifdef WS_QUAD_TARGET
        ws_quad_target = ws_quad_trial_target(r); /* this step's trials (above: the forcing term) */
#endif
        if (ws_step(P, f, v, step)) {
            status = it == 0 ? ST_NOT_HANDLED : ST_SINGULAR;
            res->reason = it == 0 ? NH_SINGULAR_START : NH_NONE;
            break;
        }
        const double norm0 = ws_norm2(f, R);
        double alpha = 1.0;
        for (int64_t j = 0; j < N; ++j)
            if (P->lock[j] && step[j] * x[j] < 0) {
                double a = 0.9 * fabs(x[j]) / fabs(step[j]);
                if (a < alpha) alpha = a;
            }
        /* the trials' rows and entries overwrite x's (in f, v): after the step nothing reads x's again (a
           refused trial is followed by another, no descent ends the solve), and the spare buffers ft, vt are
           then touched only by the polish (at 10^6 points 144 MB of memory not touched) */
        int accepted = 0;
        /* a full step on fresh factors: its first trial's evaluation also estimates the rows' truncation */
        const int fresh = unit && alpha == 1.0 && g_count[2] == chord0;
        double tq = INFINITY;
        while (1) {
            for (int64_t j = 0; j < N; ++j) xt[j] = x[j] + alpha * step[j];
#ifdef WS_TRIAL_ROWS
            /* a trial short of the full step (after a refused one, or alpha cut where a radius would
               change sign): its rows first (ws_rows, the same doubles), the whole evaluation where it
               is accepted.  A run heading for a pole refuses several trials a step (the merged end's radius
               limits alpha, then halvings); a full first step (a run that converges) is evaluated at once. */
            if (alpha < 1.0) {
                ws_rows(P, xt, f);
                double nt = ws_norm2(f, R);
                if (isfinite(nt) && nt <= (1.0 - 1e-4 * alpha) * norm0) {
                    flt = WS_EV(xt, f, v, &rat);
                    tq = INFINITY;
                    accepted = 1;
                    break;
                }
                alpha *= 0.5;
                if (alpha < 0.000244140625 * 0.999 || alpha < 1e-12) break;
                continue;
            }
#endif
            if (fresh && alpha == 1.0) flt = ws_evaluate_ratio(P, xt, f, v, unit, &rat, step, &tq);
            else {
                flt = WS_EV(xt, f, v, &rat);
                tq = INFINITY;
            }
            double nt = ws_norm2(f, R);
            if (isfinite(nt) && nt <= (1.0 - 1e-4 * alpha) * norm0) { accepted = 1; break; }
            alpha *= 0.5;
            if (alpha < 0.000244140625 * 0.999 || alpha < 1e-12) break;
        }
        if (!accepted) { status = ST_NO_DESCENT; break; }
        tq_last = tq;
        chord_last = g_count[2] != chord0;
        ++it;
        double *t = x; x = xt; xt = t;
        fl = flt;
#ifdef WS_QUAD_TARGET
        acc_x = ws_quad_loose ? ws_quad_target : WS_ACCEPT; /* the accepted trial's: the last evaluation */
#endif
    }
#ifdef WS_QUAD_TARGET
    ws_quad_target = WS_ACCEPT;
    if (acc_x > WS_ACCEPT) { /* the reported residual at full accuracy (f, v: x's again) */
        WS_EV(x, f, v, &rat);
        hist[hl - 1] = isfinite(ws_norm2(f, R)) ? ws_maxabs(f, R) : NAN;
    }
#endif
#undef WS_EV
    free(unit);
    if (x != x_out) memcpy(x_out, x, (size_t)N * sizeof(double));
    res->status = status;
    res->iterations = it;
    res->hlen = hl;
    res->residual = hist[hl - 1];
}

/* whether span i's three rows are adjacent band rows, for every span */
static int ws_spans_adjacent(int64_t n, const int64_t *rpos)
{
    for (int64_t i = 0; i < n; ++i)
        if (rpos[3 * i + 1] != rpos[3 * i] + 1 || rpos[3 * i + 2] != rpos[3 * i] + 2) return 0;
    return 1;
}

/* whether the constraints are exactly the not-a-knot ends of core.fast._ends_resolved (free ends, merges of
   spans 0, 1 and n - 2, n - 1, single knots): their band rows are placed in closed form */
static int ws_nak_ends(int64_t n, int64_t end_mode, const int64_t *mult, int64_t nuser, const int64_t *cint)
{
    return end_mode == END_FREE && !mult && nuser == 2 && n >= 3 && cint[0] == C_MERGE && cint[1] == 0 &&
           cint[3] == C_MERGE && cint[4] == n - 2;
}

/* The not-a-knot ends' start (radius knots: the log spiral's engine): the end knots' radii that zero the
   two merge rows, from the cubic's values at the two knots inside and the cubic's span lengths.  The merge
   row of spans i, i + 1 (ws_c_merge, derived from core.constraints.Merge: the knot value linear in arclength
   across both spans) is (v_m - v_a) / L_1 - (v_b - v_m) / L_2; zero at the left end for
   v_0 = v_1 - L_0 (v_2 - v_1) / L_1, at the right end for v_n = v_(n-1) + L_(n-1) (v_(n-1) - v_(n-2)) / L_(n-2).
   The cubic's end values are its least accurate (the not-a-knot cubic's curvature at an end point): its
   other rows were seen near 1e-7 at 10,000 points, 1e-11 at 10^6, while the merge rows were the start's
   largest, 1.3e-2 and 1.3e-4, the whole of the first Newton step's work (at 10^6 points the start is then
   converged: no Newton step).  A radius that would change sign (or not be finite) keeps the cubic's value.
   Then the end tangents (free at these ends: only the end span's rows hold them) zero the end spans' heading
   rows, theta_b - theta_a = h(1) with the span's derived heading ws_heading (the start's end rows 8.3e-7 ->
   2.5e-7 at 10,000 points).  Single knots, interleaved columns: knot i's value at 3 i, its angle at 3 i + 1,
   span i's length at 3 i + 2.  Not for curvature knots (the clothoid): on rough data (10-point random walks)
   it led Newton to other solutions than the general path's cubic start finds (3 of 12).  Only from
   WS_NAK_START_SPANS spans: below, Newton takes as many steps from either start (10-point sets: 4 on 87 %,
   the batch's measurement), so small splines stay those of the cubic's start to the bit.  With the refined
   radii and the solved end blocks (ws_refine_radii, ws_end_solve) it saves a step at 10,000 points (the
   20-turn log spiral: 1 against 2, benchmarks/results/scaling.md), and from about 10^5 points the start is
   converged. */
#define WS_NAK_START_SPANS 1000
/* the tests' hook (_nak_start_hook): the spans from which the not-a-knot start is taken, and whether its
   Newton outcome is then discarded as if it had failed (the fall-back to the cubic's start); set with the
   GIL held, between solves, read only */
static int64_t g_nak_start_spans = WS_NAK_START_SPANS;
static int g_nak_start_reject = 0;
#ifndef WS_CURVATURE_KNOTS
/* The knot radii of the not-a-knot start, refined past the cubic's O(h^2) curvature.  The cubic's
   second derivatives M_i at the knots solve h_(i-1) M_(i-1) + 2 (h_(i-1) + h_i) M_i + h_i M_(i+1) =
   6 (D_i - D_(i-1)) (D_i the chord slopes); the exact second derivatives leave that row the truncation
   (h_(i-1)^3 + h_i^3) f''''_i / 4 + O(h^4) (Taylor, derived in sympy: the f''' terms cancel), so away from
   the ends M_i = f''_i - (h_(i-1)^2 - h_(i-1) h_i + h_i^2) f''''_i / 12 + O(h^3), and the cubic's own
   third-derivative jump estimates f''''_i = 12 (c0_i - c0_(i-1)) / (h_(i-1) + h_i) (c0 the span's cubic
   coefficient, M_(i+1) - M_i = 6 c0_i h_i).  Hence f''_i = M_i + w_i (c0_i - c0_(i-1)),
   w_i = (h_(i-1)^2 - h_(i-1) h_i + h_i^2) / (h_(i-1) + h_i), the curvature from it and the cubic's
   slopes (O(h^4) at the knots of a smooth mesh).  Seen on the 20-turn log spiral: the curvature's relative
   error at the inner knots 1.3e-5 -> 3.5e-10 (10,000 points).  Near the ends (the not-a-knot rows' boundary
   layer, which decays by 0.27 a knot) the correction does less; at knots 1 and n - 1 it is zero (the
   third derivative is continuous there).  w: ws_cubic_start's work (its layout); a knot whose refined
   curvature changes by more than WS_REFINE_MAX relative (rough data, where f'''' is not smooth), changes
   sign or is not finite, or whose radius the circle repaired, keeps the cubic's; so does a knot whose two
   spans' lengths differ by more than WS_REFINE_MESH times the shorter (the estimate above assumes a smooth
   mesh: on random spacing, 2,000 points at sorted uniform parameters, the refined start's worst radius was
   7.8e-3 against the cubic's 1.7e-3, and one more Newton step; with the guard 1.7e-3.  A tighter
   WS_REFINE_MAX, 1e-3, did as much there but dropped the refinement of coarse smooth spirals, 1,000
   points of 40 turns: 5.6e-5 -> 5.3e-3, one more step).  WS_REFINE_MESH 0.1, not 1: on the jittered
   superellipse of bench_closed.py (10,000 points, neighbouring spans' lengths differing by 37 % at the
   median) the radii refined within a factor 2 cost one more evaluation and LU (7 and 6 against the cubic
   start's 6 and 5); within 10 % they are the cubic's counts there, the same counts on the smooth spirals,
   and on four 2,000-point random meshes as good or one step better. */
#define WS_REFINE_MAX 1e-2
#define WS_REFINE_MESH 0.1
static void ws_refine_radii(int64_t n, const double *w, const double *kpt, double sgn, double *x)
{
    const int64_t np1 = n + 1;
    const double *h = w + np1, *sxx = w + 4 * np1, *syy = w + 5 * np1;
    const double *c0x = w + 9 * np1, *c1x = c0x + np1, *c0y = c1x + np1, *c1y = c0y + np1;
    for (int64_t i = 1; i < n; ++i) {
        const double a = h[i - 1], b = h[i], wt = (a * a - a * b + b * b) / (a + b);
        const double gx = sxx[i], gy = syy[i];
        const double qx = 2.0 * c1x[i] + wt * (c0x[i] - c0x[i - 1]), qy = 2.0 * c1y[i] + wt * (c0y[i] - c0y[i - 1]);
        const double g2 = gx * gx + gy * gy;
        const double k = (gx * qy - gy * qx) / (g2 * sqrt(g2));
        if (x[3 * i] == 1.0 / kpt[i] && k * sgn > 0 && fabs(k - kpt[i]) <= WS_REFINE_MAX * fabs(kpt[i]) &&
            fabs(b - a) <= WS_REFINE_MESH * fmin(a, b))
            x[3 * i] = 1.0 / k;
    }
}

static void ws_nak_start(int64_t n, double sgn, double *x)
{
    const double v0 = x[3] - x[2] * (x[6] - x[3]) / x[5];
    const double vn = x[3 * (n - 1)] + x[3 * (n - 1) + 2] * (x[3 * (n - 1)] - x[3 * (n - 2)]) / x[3 * (n - 2) + 2];
    if (isfinite(v0) && v0 * sgn > 0) x[0] = v0;
    if (isfinite(vn) && vn * sgn > 0) x[3 * n] = vn;
    double h0, h1;
    ws_heading(1.0, x[0], x[3], x[2], &h0);
    ws_heading(1.0, x[3 * (n - 1)], x[3 * n], x[3 * (n - 1) + 2], &h1);
    if (isfinite(h0)) x[1] = x[4] - h0;
    if (isfinite(h1)) x[3 * n + 1] = x[3 * (n - 1) + 1] + h1;
}

/* The not-a-knot start's end blocks, solved.  Near the ends the cubic's curvature keeps its O(h^2) error
   (the boundary layer of ws_refine_radii: 1.3e-5 relative at knots 1 to 4 of 10,000 points, the start's
   largest rows, 2.5e-7); the rows of the first WS_END_SPANS spans and the merge row of spans 0, 1 are a
   square system in rho_0 .. rho_(m-1), theta_0 .. theta_m, ds_0 .. ds_(m-1) (m = WS_END_SPANS), rho_m
   held at the refined start's value, the same rows as the whole system's; their Newton solve (dense,
   3 m + 1 unknowns) puts the block where the whole system's solution is, up to the error of rho_m (held
   rather than solved: a solved rho_m took the block's error, 1e-7 relative at 1,000 points against 1.3e-8
   inside).  Mirrored at the right end (spans n - m .. n - 1, the merge of spans n - 2, n - 1, rho_(n-m)
   held).  Seen on the 20-turn log spiral at 10,000 points: the start's rows 2.5e-7 -> 3.5e-11
   with the refined radii, one Newton step where two were taken (the exact block ends over 8 or more spans
   were measured first; the interior's rows are then the largest).  Steps while they halve the block's
   largest row (at most WS_END_STEPS), each damped to keep the radii's sign and the lengths positive; the
   block is kept only where its rows end lower than they started, finite, else the start's values stand.
   Single knots, interleaved columns (ws_nak_start's).  Returns 0, or 1 when the block was left as it was. */
#define WS_END_SPANS 12
#define WS_END_STEPS 6
#define WS_END_N (3 * WS_END_SPANS + 1)
/* A (m x m, row-major) x = b by Gaussian elimination with partial pivoting, b overwritten by x; 0, or 1 */
static int ws_dense_solve(int m, double *A, double *b)
{
    for (int j = 0; j < m; ++j) {
        int p = j;
        double amax = fabs(A[j * m + j]);
        for (int r = j + 1; r < m; ++r)
            if (fabs(A[r * m + j]) > amax) { amax = fabs(A[r * m + j]); p = r; }
        if (!(amax > 0.0) || !isfinite(amax)) return 1;
        if (p != j) {
            for (int c = j; c < m; ++c) { double t = A[j * m + c]; A[j * m + c] = A[p * m + c]; A[p * m + c] = t; }
            double t = b[j]; b[j] = b[p]; b[p] = t;
        }
        for (int r = j + 1; r < m; ++r) {
            const double l = A[r * m + j] / A[j * m + j];
            if (l == 0.0) continue;
            for (int c = j + 1; c < m; ++c) A[r * m + c] -= l * A[j * m + c];
            b[r] -= l * b[j];
        }
    }
    for (int j = m - 1; j >= 0; --j) {
        double t = b[j];
        for (int c = j + 1; c < m; ++c) t -= A[j * m + c] * b[c];
        b[j] = t / A[j * m + j];
    }
    return 0;
}
/* the block's rows f (3 m + 1) at x and, with J, their Jacobian (row-major over the block's unknowns:
   local column of global column g: loc(g)); returns max |f| (NaN propagated as infinity) */
static double ws_end_rows(int64_t s0, int right, int64_t n, const double *dpx, const double *dpy,
                          const double *inv, const double *x, double *f, double *J)
{
    const int m = WS_END_SPANS, M = WS_END_N;
    const int64_t g0 = 3 * s0;
    double X[7 * WS_END_SPANS], o[18 * WS_END_SPANS], co[6];
    ws_pack_lean(m, x + g0, dpx + s0, dpy + s0, X);
    ws_span(1, m, X, 0, 1, X + m, 0, 1, X + 2 * m, 0, 1, X + 3 * m, 0, 1, X + 4 * m, 0, 1, X + 5 * m, 0, 1,
            X + 6 * m, 0, 1, o);
    /* the merge row: spans 0, 1 (left) or n - 2, n - 1 (right) */
    const int64_t a = right ? n - 2 : 0;
    const double *xa = x + 3 * a;
    ws_c_merge(1, 1, xa, 0, 0, xa + 3, 0, 0, xa + 6, 0, 0, xa + 2, 0, 0, xa + 5, 0, 0, co);
    if (J) for (int k = 0; k < M * M; ++k) J[k] = 0.0;
#define WS_LOC(g) (right ? ((g) == g0 ? -1 : (int)((g) - g0 - 1)) : ((g) < 3 * m ? (int)(g) : (g) == 3 * m + 1 ? 3 * m : -1))
    double r = 0.0;
    for (int q = 0; q < m; ++q) {
        const int64_t i = s0 + q, c = 3 * i;
        const int64_t cols[5] = {c, c + 3, c + 2, c + 1, c + 4}; /* rho_a, rho_b, ds, theta_a, theta_b */
        for (int e = 0; e < 3; ++e) {
            const double sc = e < 2 ? inv[i] : 1.0;
            const int row = 3 * q + e;
            f[row] = o[e * m + q] * sc;
            const double af = fabs(f[row]);
            if (!(af <= r)) r = af;
            if (J)
                for (int k = 0; k < 5; ++k) {
                    const int lc = WS_LOC(cols[k]);
                    if (lc >= 0) J[row * M + lc] = o[(3 + 5 * e + k) * m + q] * sc;
                }
        }
    }
    f[M - 1] = co[0];
    if (!(fabs(co[0]) <= r)) r = fabs(co[0]);
    if (J) {
        const int64_t mc[5] = {3 * a, 3 * a + 3, 3 * a + 6, 3 * a + 2, 3 * a + 5};
        for (int k = 0; k < 5; ++k) {
            const int lc = WS_LOC(mc[k]);
            if (lc >= 0) J[(M - 1) * M + lc] = co[1 + k];
        }
    }
#undef WS_LOC
    return isnan(r) ? INFINITY : r;
}
static int ws_end_solve(int64_t n, int right, const double *dpx, const double *dpy, const double *inv,
                        double sgn, double *x)
{
    const int m = WS_END_SPANS, M = WS_END_N;
    if (n < 4 * m) return 1;
    const int64_t s0 = right ? n - m : 0, g0 = 3 * s0;
    int64_t gl[WS_END_N]; /* the block's unknowns' global columns */
    for (int k = 0; k < M; ++k) gl[k] = right ? g0 + 1 + k : (k < 3 * m ? k : 3 * m + 1);
    double keep[WS_END_N], f[WS_END_N], J[WS_END_N * WS_END_N], dz[WS_END_N];
    for (int k = 0; k < M; ++k) keep[k] = x[gl[k]];
    const double r0 = ws_end_rows(s0, right, n, dpx, dpy, inv, x, f, J);
    double r = r0;
    if (!isfinite(r0)) return 1;
    for (int it = 0; it < WS_END_STEPS && r > 0.0; ++it) {
        for (int k = 0; k < M; ++k) dz[k] = -f[k];
        if (ws_dense_solve(M, J, dz)) break;
        double alpha = 1.0; /* radii keep their sign, lengths stay positive (ws_newton's lock) */
        for (int k = 0; k < M; ++k) {
            const int64_t g = gl[k];
            if (g % 3 == 1 || !(dz[k] * x[g] < 0)) continue;
            const double al = 0.9 * fabs(x[g]) / fabs(dz[k]);
            if (al < alpha) alpha = al;
        }
        double prev[WS_END_N];
        for (int k = 0; k < M; ++k) { prev[k] = x[gl[k]]; x[gl[k]] += alpha * dz[k]; }
        const double rt = ws_end_rows(s0, right, n, dpx, dpy, inv, x, f, J);
        if (!(rt <= 0.5 * r)) { /* no longer contracting: the iterate before */
            for (int k = 0; k < M; ++k) x[gl[k]] = prev[k];
            break;
        }
        r = rt;
    }
    int ok = r < r0;
    for (int k = 0; k < M && ok; ++k) {
        const int64_t g = gl[k];
        ok = isfinite(x[g]) && (g % 3 != 1 ? x[g] * (g % 3 == 0 ? sgn : 1.0) > 0 : 1);
    }
    if (!ok) for (int k = 0; k < M; ++k) x[gl[k]] = keep[k];
    return !ok;
}
#endif

/* ------------------------------------------------------------------ the whole solve of one spline */
/* points (np1, 2); mult (np1) or NULL; end mode and angles; constraints (kind, point, side) with
   values; u_out in symspiral.constraints.Layout order (sum(mult) + 2 n + 1 entries). */
static void ws_solve_one(int64_t np1, const double *pts, const int64_t *mult, int64_t end_mode, double a0,
                         double a1, int64_t nuser, const int64_t *cint, const double *cval, double tol,
                         int64_t maxiter, double *u_out, double *hist, double *rowpar, Outcome *res, Work *wk)
{
    double t0 = ws_now();
    res->status = ST_NOT_HANDLED;
    res->reason = NH_NONE;
    res->iterations = 0;
    res->hlen = 0;
    res->residual = NAN;
    const int64_t n = np1 - 1;
    const int closed = end_mode == END_CLOSED;
    if (n < 2) { res->reason = NH_SIZE; return; }
    if (closed && (nuser != 0 || n < 3)) { res->reason = closed && nuser ? NH_CONSTRAINT : NH_SIZE; return; }
    int64_t K1 = 0;
    for (int64_t i = 0; i <= n; ++i) {
        int64_t m = mult ? mult[i] : 1;
        if (m != 1 && m != 2) { res->reason = NH_MULTIPLICITY; return; }
        K1 += m;
    }
    if (mult && (mult[0] != 1 || mult[n] != 1)) { res->reason = NH_MULTIPLICITY; return; }
    if (closed && K1 != np1) { res->reason = NH_MULTIPLICITY; return; }
#ifdef WS_MIXED /* an end whose merge is among the user's rows has no tangent row (g_mix_skip) */
    const int64_t nends = end_mode == END_FREE ? 0 : (end_mode == END_CUBIC ? 2 - (g_mix_skip & 1) - ((g_mix_skip >> 1) & 1) : 2);
#else
    const int64_t nends = end_mode == END_FREE ? 0 : 2;
#endif
    const int64_t K = K1 - 1, N = K1 + 2 * n + 1, nc = nuser + nends;
    const int64_t R = 3 * n + nc, nnz_max = 15 * n + 5 * nc;
    if (R != N) { res->reason = NH_COUNT; return; }
    /* memory: doubles (the cubic's work and then Newton's share one region) and ints; the band apart */
    const size_t newton_d = (size_t)(2 * (N / 8 + 2) + 25 * WS_CHUNK + 2 * R + 2 * N + 2 * nnz_max);
    const size_t cubic_d = (size_t)(18 * np1);
    size_t nd = (size_t)(5 * n + 2 * np1 + n + K1 + nc + 1 + N) + (newton_d > cubic_d ? newton_d : cubic_d) + 8;
#ifdef WS_MIXED
    nd += (size_t)K1; /* the knots' kinds */
#endif
    if (N > INT32_MAX) { res->reason = NH_SIZE; return; } /* the columns are int32 */
    size_t ni = (size_t)(n + K1 + 2 * np1 + n + (R + 1) + (nnz_max + 1) / 2 + 2 * R + nc + 1 + N + 1 + 8);
    if (ws_reserve(wk, nd, ni) || ws_band_reserve(wk, ws_band_start(N, np1))) { res->reason = NH_MEMORY; return; }
    double *dw = wk->d;
    int64_t *iw = wk->i;
    /* the points in the band, which is not written before the rows' layout, where they are read no more
       (at 10^6 points 16 MB of fresh memory less); pts may lie at [0, 2 np1) (ws_py_thin) */
    double *px = wk->band + 2 * np1;
    double *py = px + np1;
    double *dpx = dw; dw += n;
    double *dpy = dw; dw += n;
    double *inv = dw; dw += n;
    double *chd = dw; dw += n;
    double *circ = dw; dw += n;
    double *theta = dw; dw += np1;
    double *kpt = dw; dw += np1;
    double *dsc = dw; dw += n;
    double *kap = dw; dw += K1;
    double *cpar = dw; dw += nc + 1;
    double *x = dw; dw += N;
#ifdef WS_MIXED
    double *mrho = dw; dw += K1;
#endif
    double *cw = dw; /* cubic work, reused afterwards as Newton work */
    int64_t *kb = iw; iw += n;
    int64_t *crho = iw; iw += K1;
    int64_t *cth = iw; iw += np1;
    int64_t *cds = iw; iw += n;
    int64_t *kk = iw; iw += np1;
    int64_t *const ka = kk; /* span i's first knot is point i's last: k_i */
    int64_t *rptr = iw; iw += R + 1;
    int32_t *rcol = (int32_t *)iw; iw += (nnz_max + 1) / 2;
    int64_t *rpos = iw; iw += R;
    int64_t *rmin = iw; iw += R;
    int64_t *ckind = iw; iw += nc + 1;
    int64_t *cnt = iw; iw += N + 1;

    /* points: finite, no coincident neighbours, one turning direction (interpolate.check_points,
       turning_direction) */
    double scale = 0.0;
    for (int64_t i = 0; i <= n; ++i) {
        px[i] = pts[2 * i];
        py[i] = pts[2 * i + 1];
        if (!isfinite(px[i]) || !isfinite(py[i])) { res->reason = NH_POINTS; return; }
        if (fabs(px[i]) > scale) scale = fabs(px[i]);
        if (fabs(py[i]) > scale) scale = fabs(py[i]);
    }
    if (scale == 0.0) scale = 1.0;
    for (int64_t i = 0; i < n; ++i) {
        dpx[i] = px[i + 1] - px[i];
        dpy[i] = py[i + 1] - py[i];
        double c = hypot(dpx[i], dpy[i]);
        if (c <= 1e-14 * scale) { res->reason = NH_POINTS; return; }
        chd[i] = c;
        inv[i] = 1.0 / c;
    }
    double sgn = 0.0;
#ifdef WS_CURVATURE_KNOTS
    /* clothoid spans: curvature knot unknowns; inflections and straight runs allowed, no sign kept
       (interpolate's span_sign is 0, so no turning or end-side check); single knots, tangent pins and
       merges; closed contours too (the seam's curvature row instead of its radius row).  A merge of
       spans i, i + 1 is the log spiral's row on the knot curvatures, (k_m - k_a) / L_1 - (k_b - k_m) / L_2:
       the curvature's slope in arclength equal on both spans, so with G2 at the middle knot the two are
       one clothoid (kappa linear in s across it); the not-a-knot ends are merge = [0, n - 2] */
    if (mult) for (int64_t i = 0; i <= n; ++i) if (mult[i] != 1) { res->reason = NH_MULTIPLICITY; return; }
    for (int64_t q = 0; q < nuser; ++q)
        if (cint[3 * q] != C_TANGENT && cint[3 * q] != C_MERGE) { res->reason = NH_CONSTRAINT; return; }
#ifdef WS_MIXED
    /* the spans' families come with their turning signs (ws_py_solve_mixed); open or closed */
    if (!g_mix_sign) { res->reason = NH_CONSTRAINT; return; }
#endif
#else
    for (int64_t i = 0; i + 1 < n + closed; ++i) {  /* closed: the turn at point 0 = n as well */
        const int64_t i1 = i + 1 < n ? i + 1 : 0;
        double cross = dpx[i] * dpy[i1] - dpy[i] * dpx[i1];
        double sine = cross / (chd[i] * chd[i1]);
        if (!(fabs(sine) > 1e-10)) { res->reason = NH_TURNING; return; }
        double s = sine > 0 ? 1.0 : -1.0;
        if (i == 0) sgn = s;
        else if (s != sgn) { res->reason = NH_TURNING; return; }
    }
    if (end_mode == END_GIVEN) { /* interpolate._end_tangent_side_check */
        double s0 = ws_wrap(a0 - atan2(dpy[0], dpx[0])), s1 = ws_wrap(a1 - atan2(dpy[n - 1], dpx[n - 1]));
        int ok0 = !(s0 * sgn >= 0 && fabs(s0) < WS_PI / 2), ok1 = !(s1 * sgn <= 0 && fabs(s1) < WS_PI / 2);
        if (!ok0 || !ok1) { res->reason = NH_END_SIDE; return; }
    }
#endif
    /* layout: knots k_i = cumsum(m) - 1; interleaved columns per point */
    int64_t acc = -1;
    for (int64_t i = 0; i <= n; ++i) { acc += mult ? mult[i] : 1; kk[i] = acc; }
    for (int64_t i = 0; i < n; ++i) kb[i] = kk[i] + 1;
    /* a closed contour keeps this order too: point n's two columns (rho_n, theta_n) come last, the seam's
       rows tie them to point 0's, and the band solve takes them as border columns (ws_bordered_solve) */
    int64_t col = 0;
    for (int64_t i = 0; i <= n; ++i) {
        for (int64_t j = i > 0 ? kk[i - 1] + 1 : 0; j <= kk[i]; ++j) crho[j] = col++;
        cth[i] = col++;
        if (i < n) cds[i] = col++;
    }
    double t1 = ws_now();
    g_phase[0] += t1 - t0;
    /* cubic start (interpolate._cubic_start) */
    if (ws_cubic_start(n, px, py, chd, closed ? 2 : end_mode == END_GIVEN, a0, a1, theta, kpt, dsc, cw)) {
        res->reason = NH_SINGULAR_START;
        return;
    }
#ifndef WS_CURVATURE_KNOTS
    /* radii, repaired by the circle through three nearest points (interpolate._circumradius) */
    for (int64_t lo = 0; lo + 2 <= n + (closed ? 1 : 0); ++lo) {  /* closed: triples around the seam */
        const int64_t l1 = lo + 1 < n ? lo + 1 : lo + 1 - n, l2 = lo + 2 <= n ? lo + 2 : lo + 2 - n;
        double d1x = dpx[lo], d1y = dpy[lo];
        double d3x = px[l2] - px[lo], d3y = py[l2] - py[lo];
        double cross = d1x * d3y - d1y * d3x;
        circ[lo] = fabs(chd[lo] * chd[l1] * hypot(d3x, d3y) / (2.0 * cross));
    }
#endif
    int bad0 = 0, badK = 0;
#ifdef WS_CURVATURE_KNOTS
    (void)circ; (void)bad0; (void)badK;
    if (closed) {
        /* the curvature of the circle through each point and its two neighbours: the other start of a
           closed contour (the periodic cubic's curvature overshoots at the tips of elongated contours;
           the one with the smaller residual is taken below, as solver.solve does) */
        for (int64_t i = 0; i < n; ++i) {
            const int64_t a = (i + n - 1) % n, c = (i + 1) % n;
            const double ux = px[i] - px[a], uy = py[i] - py[a], vx = px[c] - px[i], vy = py[c] - py[i];
            const double wx = px[c] - px[a], wy = py[c] - py[a];
            const double cross = ux * wy - uy * wx;
            const double den = hypot(ux, uy) * hypot(vx, vy) * hypot(wx, wy);
            circ[i] = den > 0 ? 2.0 * cross / den : 0.0;
        }
    }
    for (int64_t i = 0; i < n; ++i) { kap[ka[i]] = kpt[i]; kap[kb[i]] = kpt[i + 1]; }
#ifdef WS_MIXED
    /* the knots' kinds (core.constraints.Layout.for_families: a curvature where a clothoid span touches the
       knot, else a radius) and core.start.cubic_start's repair: a knot next to a log-spiral span takes
       that span's turning sign and a finite radius, else the circle through the three nearest points */
    const double *msg = g_mix_sign;
    for (int64_t j = 0; j <= K; ++j) mrho[j] = 1.0;
    for (int64_t i = 0; i < n; ++i) if (msg[i] == 0.0) mrho[i] = mrho[i + 1] = 0.0;
    if (closed && (mrho[0] == 0.0 || mrho[K] == 0.0)) mrho[0] = mrho[K] = 0.0; /* the seam: one point, one kind */
    for (int64_t j = 0; j <= K; ++j) {
        const double need = j >= 1 && msg[j - 1] != 0.0 ? msg[j - 1] : (j < n && msg[j] != 0.0 ? msg[j] : 0.0);
        if (need == 0.0) continue;
        double cr;
        if (closed) { /* core.topology._typed_start: the circle through points j - 1, j, j + 1 (mod n) */
            const int64_t i0 = (j + n - 1) % n, i1 = j % n, i2 = (j + 1) % n;
            const double d1x = px[i1] - px[i0], d1y = py[i1] - py[i0];
            const double d3x = px[i2] - px[i0], d3y = py[i2] - py[i0];
            const double cross = d1x * d3y - d1y * d3x;
            cr = fabs(hypot(d1x, d1y) * hypot(px[i2] - px[i1], py[i2] - py[i1]) * hypot(d3x, d3y) / (2.0 * cross));
            if (!isfinite(cr)) cr = 1.0;
        } else {
            const int64_t lo = j - 1 < 0 ? 0 : (j - 1 > n - 2 ? n - 2 : j - 1);
            const double d3x = px[lo + 2] - px[lo], d3y = py[lo + 2] - py[lo];
            const double cross = dpx[lo] * d3y - dpy[lo] * d3x;
            cr = fabs(chd[lo] * chd[lo + 1] * hypot(d3x, d3y) / (2.0 * cross));
        }
        const double k = kap[j];
        const int bad = !isfinite(k) || (k * need <= 0) || (fabs(k) * 1e3 * cr < 1);
        if (bad) kap[j] = need / cr;
        if (j == 0) bad0 = bad;
        if (j == K) badK = bad;
    }
    for (int64_t j = 0; j <= K; ++j) x[crho[j]] = mrho[j] != 0.0 ? 1.0 / kap[j] : kap[j];
#else
    for (int64_t j = 0; j <= K; ++j) x[crho[j]] = kap[j];
#endif
#else
    for (int64_t i = 0; i < n; ++i)
        for (int side = 0; side < 2; ++side) {
            int64_t j = side ? kb[i] : ka[i], pt = i + side;
            int64_t lo = closed ? (pt - 1 < 0 ? n - 1 : (pt - 1 > n - 1 ? pt - 1 - n : pt - 1))
                                : (pt - 1 < 0 ? 0 : (pt - 1 > n - 2 ? n - 2 : pt - 1));
            double k = kpt[pt];
            int bad = !isfinite(k) || (k * sgn <= 0) || (fabs(k) * 1e3 * circ[lo] < 1);
            kap[j] = bad ? sgn / circ[lo] : k;
            if (j == 0) bad0 = bad;
            if (j == K) badK = bad;
        }
    for (int64_t j = 0; j <= K; ++j) x[crho[j]] = 1.0 / kap[j];
#endif
    for (int64_t i = 0; i < n; ++i) x[cds[i]] = dsc[i];
    for (int64_t i = 0; i <= n; ++i) x[cth[i]] = theta[i];
#ifdef WS_MIXED
    ws_g1_start_mixed(n, closed, dpx, dpy, crho, cth, cds, msg, mrho, x, cw); /* core.start.clothoid_g1_start */
#endif
    /* the not-a-knot ends' start (radius knots; ws_newton below starts again from the cubic's where it fails) */
    int nak_start = 0;
#ifndef WS_CURVATURE_KNOTS
    if (n >= g_nak_start_spans && ws_nak_ends(n, end_mode, mult, nuser, cint)) {
        ws_refine_radii(n, cw, kpt, sgn, x);
        ws_nak_start(n, sgn, x);
        ws_end_solve(n, 0, dpx, dpy, inv, sgn, x);
        ws_end_solve(n, 1, dpx, dpy, inv, sgn, x);
        nak_start = 1;
    }
#endif
    double t2 = ws_now();
    g_phase[1] += t2 - t1;
    /* rows: 3 per span, then the end tangents, then the user's constraints.  The closed-form layouts keep
       only the constraint rows' entries (and a closed contour's last span's): Prob.lean_rows; at 10^6 points
       the span rows' columns and offsets had been 84 MB of first-touched memory */
    const int lean = K1 == np1 && (closed || (nuser == 0 && !mult && end_mode != END_FREE) ||
                                   ws_nak_ends(n, end_mode, mult, nuser, cint));
    const int64_t i_first = lean ? (closed ? n - 1 : n) : 0;
    int64_t e = 15 * i_first;
    for (int64_t i = i_first; i < n; ++i)
        for (int q = 0; q < 3; ++q) {
            rptr[3 * i + q] = e;
            rcol[e++] = crho[ka[i]];
            rcol[e++] = crho[kb[i]];
            rcol[e++] = cds[i];
            rcol[e++] = cth[i];
            rcol[e++] = cth[i + 1];
        }
    int64_t c = 0;
    if (closed) {
        /* the seam: theta_n - theta_0 = 2 pi w and rho_n = rho_0 (core.constraints.Seam) */
        double W = WS_TWO_PI * nearbyint((theta[n] - theta[0]) / WS_TWO_PI);
        ckind[c] = C_SEAM_TANGENT; cpar[c] = W; rptr[3 * n + c] = e; rcol[e++] = cth[0]; rcol[e++] = cth[n]; ++c;
#ifdef WS_CURVATURE_KNOTS
        double mean_chord = 0.0;  /* the row's length scale (Seam's): (kappa_n - kappa_0) * mean chord */
        for (int64_t i = 0; i < n; ++i) mean_chord += chd[i];
        mean_chord /= (double)n;
        ckind[c] = C_SEAM_CURVATURE; cpar[c] = mean_chord; rptr[3 * n + c] = e; rcol[e++] = crho[0];
        rcol[e++] = crho[K];
#ifdef WS_MIXED /* core.constraints.Seam: the radius row where both seam knots are radii */
        if (mrho[0] != 0.0) { ckind[c] = C_SEAM_RADIUS; cpar[c] = 0.0; }
#endif
        ++c;
#else
        ckind[c] = C_SEAM_RADIUS; cpar[c] = 0.0; rptr[3 * n + c] = e; rcol[e++] = crho[0]; rcol[e++] = crho[K]; ++c;
#endif
    } else if (end_mode != END_FREE) {
        double e0 = a0, e1 = a1;
        if (end_mode == END_CUBIC) { /* interpolate(): the cubic's end tangents, or the end circles' */
            e0 = theta[0];
            e1 = theta[n];
            double s0 = ws_wrap(e0 - atan2(dpy[0], dpx[0])), s1 = ws_wrap(e1 - atan2(dpy[n - 1], dpx[n - 1]));
#if defined(WS_MIXED) /* core.start.end_sides_ok with each end span's sign (0: a clothoid span) */
            const double sg0 = g_mix_sign[0], sg1 = g_mix_sign[n - 1];
            int ok0 = (sg0 == 0.0 || !(s0 * sg0 >= 0 && fabs(s0) < WS_PI / 2)) && !bad0;
            int ok1 = (sg1 == 0.0 || !(s1 * sg1 <= 0 && fabs(s1) < WS_PI / 2)) && !badK;
#elif defined(WS_CURVATURE_KNOTS)
            int ok0 = 1, ok1 = 1;
            (void)s0; (void)s1;
#else
            int ok0 = !(s0 * sgn >= 0 && fabs(s0) < WS_PI / 2) && !bad0;
            int ok1 = !(s1 * sgn <= 0 && fabs(s1) < WS_PI / 2) && !badK;
#endif
            if (!(ok0 && ok1)) {
                double ang[2];
                for (int end = 0; end < 2; ++end) {
                    int64_t b = end ? n - 2 : 0;
                    double q0x = px[b], q0y = py[b], q1x = px[b + 1], q1y = py[b + 1], q2x = px[b + 2], q2y = py[b + 2];
                    double ux = q1x - q0x, uy = q1y - q0y, vx = q2x - q0x, vy = q2y - q0y;
                    double d = 2.0 * (ux * vy - uy * vx);
                    double A2 = ux * ux + uy * uy, B2 = vx * vx + vy * vy;
                    double cx = q0x + (vy * A2 - uy * B2) / d, cy = q0y + (ux * B2 - vx * A2) / d;
                    double rx = (end ? px[n] : px[0]) - cx, ry = (end ? py[n] : py[0]) - cy;
#ifdef WS_MIXED /* circle_end_tangents(p, span_sign[0] or 1, span_sign[-1] or 1) */
                    const double se0 = end ? sg1 : sg0, se = se0 != 0.0 ? se0 : 1.0;
                    ang[end] = atan2(se * rx, -se * ry);
#else
                    ang[end] = atan2(sgn * rx, -sgn * ry);
#endif
                }
                if (!ok0) e0 = ang[0];
                if (!ok1) e1 = ang[1];
            }
        }
#ifdef WS_MIXED
        const int skip0 = end_mode == END_CUBIC && (g_mix_skip & 1), skip1 = end_mode == END_CUBIC && (g_mix_skip & 2);
#else
        const int skip0 = 0, skip1 = 0;
#endif
        if (!skip0) { ckind[c] = C_TANGENT; cpar[c] = e0; rptr[3 * n + c] = e; rcol[e++] = cth[0]; ++c; }
        if (!skip1) { ckind[c] = C_TANGENT; cpar[c] = e1; rptr[3 * n + c] = e; rcol[e++] = cth[n]; ++c; }
    }
    for (int64_t q = 0; q < nuser; ++q, ++c) {
        int64_t kind = cint[3 * q], pt = cint[3 * q + 1], side = cint[3 * q + 2];
        double val = cval[q];
        ckind[c] = kind;
        cpar[c] = val;
        rptr[3 * n + c] = e;
        if (kind == C_MERGE) {
            if (!(pt >= 0 && pt < n - 1) || (mult && mult[pt + 1] != 1)) { res->reason = NH_CONSTRAINT; return; }
            int64_t a = kk[pt];
            rcol[e++] = crho[a];
            rcol[e++] = crho[a + 1];
            rcol[e++] = crho[a + 2];
            rcol[e++] = cds[pt];
            rcol[e++] = cds[pt + 1];
            continue;
        }
        if (pt < 0) pt += n + 1;
        if (pt < 0 || pt > n) { res->reason = NH_CONSTRAINT; return; }
        if (kind == C_TANGENT) {
            if (!isfinite(val)) { res->reason = NH_CONSTRAINT; return; }
            rcol[e++] = cth[pt];
            continue;
        }
        if (kind != C_RADIUS && kind != C_CURVATURE) { res->reason = NH_CONSTRAINT; return; }
        if (!isfinite(val) || val == 0.0) { res->reason = NH_CONSTRAINT; return; }
        /* Layout.radius_index */
        int64_t before = pt > 0 ? kk[pt - 1] + 1 : -1, after = pt < n ? kk[pt] : -1, j;
        if (side == 0) {
            if (before >= 0 && after >= 0 && before != after) { res->reason = NH_CONSTRAINT; return; }
            j = after >= 0 ? after : before;
        } else {
            j = side == 1 ? before : after;
            if (j < 0) { res->reason = NH_CONSTRAINT; return; }
        }
        rcol[e++] = crho[j];
    }
    rptr[R] = e;
    const int64_t nnz = e;
    /* pins: one unknown pinned twice is a dependent pair; set the start (interpolate's "fixed" rows) */
    for (c = 0; c < nc; ++c) {
        if (ckind[c] == C_MERGE || ckind[c] >= C_SEAM_TANGENT) continue;
        const int64_t jc = rcol[rptr[3 * n + c]];
        for (int64_t q = 0; q < c; ++q)
            if (ckind[q] != C_MERGE && rcol[rptr[3 * n + q]] == jc) { res->reason = NH_CONSTRAINT; return; }
        if (ckind[c] == C_TANGENT) {
            double a = cpar[c];
            a += WS_TWO_PI * nearbyint((x[jc] - a) / WS_TWO_PI);
            cpar[c] = a;
            x[jc] = a;
        } else {
            double k = ckind[c] == C_RADIUS ? 1.0 / cpar[c] : cpar[c];
            if ((k > 0 ? 1.0 : -1.0) != sgn) { res->reason = NH_CONSTRAINT; return; }
            x[jc] = 1.0 / k;
        }
    }
    /* band rows: stable order by first column (counting sort); the plain case in closed form */
    int64_t kl = 0, ku = 0;
    int fixed_layout = 0; /* the rows placed in closed form below */
    int64_t j4 = 0;       /* Prob.j4 */
    const int64_t nb = closed ? 2 : 0;  /* rho_n, theta_n: the border columns of a closed contour */
    if (closed) {
        /* the seam's knot row (rho_0 | rho_n) and tangent row (theta_0 | theta_n) first, then span i's
           rows at 3 i + 2 ...: kl 4, ku 2 in the columns before point n's */
        rpos[3 * n + 1] = 0;
        rpos[3 * n] = 1;
        for (int64_t i = 0; i < n; ++i)
            for (int64_t q = 0; q < 3; ++q) rpos[3 * i + q] = 3 * i + 2 + q;
        kl = 4;
        ku = 2;
    } else if (nuser == 0 && !mult && end_mode != END_FREE) {
        for (int64_t q = 0; q < 3; ++q) rpos[q] = q;
        for (int64_t i = 1; i < n; ++i)
            for (int64_t q = 0; q < 3; ++q) rpos[3 * i + q] = 3 * i + 1 + q;
        rpos[3 * n] = 3;
        rpos[3 * n + 1] = R - 1;
        kl = 3;
        ku = 3;
        fixed_layout = 1;
    } else if (ws_nak_ends(n, end_mode, mult, nuser, cint)) {
        /* the not-a-knot ends (core.fast._ends_resolved): the counting sort's order in closed form, span 0's
           rows, the first merge, span i's rows at 3 i + 1 .. 3 i + 3, the last merge, span n - 1's rows */
        for (int64_t q = 0; q < 3; ++q) rpos[q] = q;
        rpos[3 * n] = 3;
        for (int64_t i = 1; i < n - 1; ++i)
            for (int64_t q = 0; q < 3; ++q) rpos[3 * i + q] = 3 * i + 1 + q;
        rpos[3 * n + 1] = 3 * n - 2;
        for (int64_t q = 0; q < 3; ++q) rpos[3 * (n - 1) + q] = 3 * n - 1 + q;
        kl = 4;
        ku = 3; /* span 0's first row reaches column 4, within symspiral_band_solve43's rule */
        fixed_layout = 1;
        j4 = 3 * n - 6; /* rows 4 below their first column: the last merge's (3 n - 6) and span n - 1's last */
    } else {
        for (int64_t j = 0; j <= N; ++j) cnt[j] = 0;
        for (int64_t r = 0; r < R; ++r) {
            int64_t mn = N;
            for (int64_t q = rptr[r]; q < rptr[r + 1]; ++q) if (rcol[q] < mn) mn = rcol[q];
            rmin[r] = mn;
            cnt[mn + 1]++;
        }
        for (int64_t j = 0; j < N; ++j) cnt[j + 1] += cnt[j];
        for (int64_t r = 0; r < R; ++r) rpos[r] = cnt[rmin[r]]++;
        for (int64_t r = 0; r < R; ++r)
            for (int64_t q = rptr[r]; q < rptr[r + 1]; ++q) {
                int64_t d = rpos[r] - rcol[q];
                if (d > kl) kl = d;
                if (-d > ku) ku = -d;
            }
        /* a fixed-width solve (symspiral_band_fixed) where its rule holds: every row's last column
           <= max(row, kl) + 3, for kl 3 or 4 (the same results as the general solve, unrolled) */
        if (kl <= 4) {
            const int64_t klf = kl <= 3 ? 3 : 4;
            int fits = 1;
            for (int64_t r = 0; r < R && fits; ++r) {
                const int64_t lim = (rpos[r] > klf ? rpos[r] : klf) + 3;
                for (int64_t q = rptr[r]; q < rptr[r + 1]; ++q)
                    if (rcol[q] > lim) { fits = 0; break; }
            }
            if (fits) { kl = klf; ku = 3; }
        }
    }
    const int64_t ldab = closed ? WS_CL_LDAB : 2 * kl + ku + 1; /* closed: the compact band (ws_bordered_lu_closed) */
    /* Newton work where the cubic's was: lock, piv, X, out, f, ft, xt, step, v, vt; the band apart */
    /* the band, then the border columns (pts, px, py may lie in the band: read no more below) */
    if (ws_band_reserve(wk, (size_t)(N * (ldab + nb)))) { res->reason = NH_MEMORY; return; }
    dw = cw;
    char *lock = (char *)dw; dw += N / 8 + 2;
    for (int64_t j = 0; j < N; ++j) lock[j] = 0;
#ifndef WS_CURVATURE_KNOTS
    for (int64_t j = 0; j <= K; ++j) lock[crho[j]] = 1;
#endif
    for (int64_t i = 0; i < n; ++i) lock[cds[i]] = 1;
#ifdef WS_MIXED /* the knots of log-spiral spans keep their sign (core.system: the locked knots) */
    for (int64_t j = 0; j <= K; ++j)
        if ((j >= 1 && msg[j - 1] != 0.0) || (j < n && msg[j] != 0.0)) lock[crho[j]] = 1;
#endif
    unsigned char *piv = (unsigned char *)dw; dw += N / 8 + 2; /* the band factors' row swaps (ws_step) */
    double *X = dw; dw += 7 * WS_CHUNK;
    double *out = dw; dw += 18 * WS_CHUNK;
    double *nw = dw;
    double *ab = wk->band;
    Prob P = {n, K, N, R, nc, nnz, kl, ku, ldab, nb, dpx, dpy, inv, ka, kb, crho, cth, cds, rptr, rcol, rpos, ckind,
              cpar, lock, X, out, ab, ab + N * ldab, 0};
    P.lean_rows = lean;
    P.j4 = j4;
    P.c43 = 0;
#ifdef WS_MIXED
    P.msign = msg;
    P.mrho = mrho;
#endif
    P.reuse_below = closed ? fmin(tol, WS_REUSE_BELOW) : WS_REUSE_BELOW;
    /* the plain and the not-a-knot layouts: span i's rows at rpos[3 i] .. + 2 (checked), single knots */
    if (!closed && K1 == np1 && ku == 3 && (kl == 3 || kl == 4) && (fixed_layout || ws_spans_adjacent(n, rpos)))
        P.fixed_spans = 1;
    /* the not-a-knot layout (its rows' extents, symspiral_band_fixed43s) at 6 spans or more: the compact band */
    if (P.fixed_spans && kl == 4 && j4 > 0 && symspiral_43c_t(N, j4) >= SYMSPIRAL_43C_MIN) P.c43 = 1;
    WsFactors factors = {piv, INFINITY, 0};
#ifndef WS_FINISH
    /* the fixed-width solves and the closed contours' bordered solves keep their factors (ws_step; chord
       steps where the rows are at rounding level, WS_REUSE_BELOW), for the held log spiral and clothoid: a declared
       family's finish chases the rows' own rounding to within 1.5 u T_i, which chord steps were seen to
       end just above (1.51, a quintic at 400 points), so its steps stay full Newton steps */
    if (closed || (ku == 3 && (kl == 3 || kl == 4))) P.lu = &factors;
#else
    (void)factors;
#endif
    double t3 = ws_now();
    g_phase[2] += t3 - t2;
#ifdef WS_CURVATURE_KNOTS
    if (closed) {  /* the start with the smaller residual: the periodic cubic's or the circles' */
        double *f0 = nw, *v0 = nw + R;
        ws_evaluate(&P, x, f0, v0);
        const double r_cubic = ws_maxabs(f0, R);
#ifdef WS_MIXED /* core.start.circle_start: the curvature knots take their circles', the radii keep theirs */
        double *keep = nw + R + nnz_max; /* past f0, v0 */
        for (int64_t j = 0; j <= K; ++j) {
            keep[j] = x[crho[j]];
            if (mrho[j] == 0.0) x[crho[j]] = circ[j % n];
        }
#else
        for (int64_t j = 0; j <= K; ++j) x[crho[j]] = circ[j % n];
#endif
        ws_evaluate(&P, x, f0, v0);
        const double r_circle = ws_maxabs(f0, R);
        if (!(r_circle < r_cubic))
#ifdef WS_MIXED
            for (int64_t j = 0; j <= K; ++j) x[crho[j]] = keep[j];
#else
            for (int64_t j = 0; j <= K; ++j) x[crho[j]] = kap[j];
#endif
    }
#endif
    ws_newton(&P, x, tol, maxiter, hist, nw, res);
    if (nak_start && (g_nak_start_reject ||
                      (res->status != ST_CONVERGED && res->status != ST_NOT_HANDLED && res->status != ST_CAP))) {
        /* few or rough points, where the end knots extrapolated from the two inside ones lead Newton astray
           (seen: a 5-point uneven log spiral, which then fell back to the general path's clothoid spans):
           again from the cubic's own start, whose outcome stands */
        for (int64_t j = 0; j <= K; ++j) x[crho[j]] = 1.0 / kap[j];
        for (int64_t i = 0; i < n; ++i) x[cds[i]] = dsc[i];
        for (int64_t i = 0; i <= n; ++i) x[cth[i]] = theta[i];
        factors.valid = 0;
        ws_newton(&P, x, tol, maxiter, hist, nw, res);
    }
#if defined(WS_G1_RETRY) && !defined(WS_MIXED) /* the mixed solve starts from the G1 clothoids already */
    if (!closed && res->status != ST_CONVERGED && res->status != ST_NOT_HANDLED) {
        /* the cubic's start did not converge (rough data: random walks, near reversals): again from the
           general path's start, the minimal G1 clothoids with the cubic's tangents (ws_g1_start), the
           tangent pins put back on the branch nearest it.  Its outcome stands where it converges; else the
           first attempt's (the caller continues from that iterate, or solves from its own start).  The
           iterations and history reported are those of the solve that stands. */
        double *x1 = (double *)malloc((size_t)N * sizeof(double));
        double *h1 = (double *)malloc((size_t)(maxiter + 1) * sizeof(double));
        double *acc = (double *)malloc((size_t)(2 * (n + 1) + nc + 1) * sizeof(double));
        if (x1 && h1 && acc) {
            Outcome first = *res;
            double *cp1 = acc + 2 * (n + 1); /* the pins' parameters on the first attempt's branch */
            memcpy(cp1, cpar, (size_t)nc * sizeof(double));
            memcpy(x1, x, (size_t)N * sizeof(double));
            memcpy(h1, hist, (size_t)(maxiter + 1) * sizeof(double));
            for (int64_t j = 0; j <= K; ++j) x[crho[j]] = kap[j];
            for (int64_t i = 0; i < n; ++i) x[cds[i]] = dsc[i];
            for (int64_t i = 0; i <= n; ++i) x[cth[i]] = theta[i];
            ws_g1_start(n, dpx, dpy, crho, cth, cds, x, acc);
            factors.valid = 0; /* the first attempt's factors belong to another iterate */
            for (c = 0; c < nc; ++c)
                if (ckind[c] == C_TANGENT) {
                    const int64_t jc = rcol[rptr[3 * n + c]];
                    cpar[c] += WS_TWO_PI * nearbyint((x[jc] - cpar[c]) / WS_TWO_PI);
                    x[jc] = cpar[c];
                }
            ws_newton(&P, x, tol, maxiter, hist, nw, res);
            if (res->status != ST_CONVERGED) { /* the first attempt's outcome and iterate */
                *res = first;
                memcpy(x, x1, (size_t)N * sizeof(double));
                memcpy(hist, h1, (size_t)(maxiter + 1) * sizeof(double));
                memcpy(cpar, cp1, (size_t)nc * sizeof(double));
            }
        }
        free(x1);
        free(h1);
        free(acc);
    }
#endif
    g_phase[3] += ws_now() - t3;
    for (int64_t j = 0; j <= K; ++j) u_out[j] = x[crho[j]];
    for (int64_t i = 0; i < n; ++i) u_out[K1 + i] = x[cds[i]];
    for (int64_t i = 0; i <= n; ++i) u_out[K1 + n + i] = x[cth[i]];
    for (c = 0; c < nc; ++c) rowpar[c] = ckind[c] == C_MERGE ? NAN : cpar[c];
}

/* ------------------------------------------------------------------ Python interface */
static int ws_buf(PyObject *o, Py_buffer *b, int writable, Py_ssize_t itemsize, Py_ssize_t count, const char *what)
{
    if (PyObject_GetBuffer(o, b, (writable ? PyBUF_WRITABLE : 0) | PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (b->len < itemsize * count) {
        PyErr_Format(PyExc_ValueError, "%s: buffer too small (%zd bytes, need %zd)", what, b->len, itemsize * count);
        PyBuffer_Release(b);
        return -1;
    }
    return 0;
}

/* solve_many(points, pt_off, mult|None, end_mode, end_val, c_off, c_int, c_val, tol, maxiter,
              u_out, u_off, info, resid, hist, rowpar)
   points: doubles (all point sets back to back, x y); pt_off: int64 (S + 1) point offsets;
   mult: int64 per point or None; end_mode: int64 (S); end_val: double (2 S); c_off: int64 (S + 1)
   constraint offsets; c_int: int64 (3 per constraint: kind, point, side 0/1 before/2 after);
   c_val: double per constraint; u_out: double, spline s's unknowns at u_off[s]; info: int64 (4 S:
   status, reason, iterations, history length); resid: double (S); hist: double ((maxiter + 1) S);
   rowpar: double (2 S + constraints), spline s's at 2 s + c_off[s]: each constraint row's parameter
   as solved (end tangents first, tangent pins on the branch nearest the start; merges NaN). */
static PyObject *ws_py_solve_many(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 16) {
        PyErr_SetString(PyExc_TypeError, "solve_many takes 16 arguments");
        return NULL;
    }
    Py_buffer bp, bo, bm, be, bv, bco, bci, bcv, bu, buo, bi, br, bh, bq;
    int have_m = args[2] != Py_None;
    double tol = PyFloat_AsDouble(args[8]);
    Py_ssize_t maxiter = PyLong_AsSsize_t(args[9]);
    if (PyErr_Occurred()) return NULL;
    if (maxiter < 0) { PyErr_SetString(PyExc_ValueError, "maxiter must be >= 0"); return NULL; }
    if (ws_buf(args[1], &bo, 0, 8, 1, "pt_off") < 0) return NULL;
    Py_ssize_t S = bo.len / 8 - 1;
    const int64_t *po = (const int64_t *)bo.buf;
    int ok = S >= 0;
    int got = 1;
    PyObject *ret = NULL;
    if (ok && ws_buf(args[0], &bp, 0, 16, (Py_ssize_t)po[S], "points") == 0) got = 2; else goto done;
    if (have_m) { if (ws_buf(args[2], &bm, 0, 8, (Py_ssize_t)po[S], "mult") == 0) got = 3; else goto done; }
    if (ws_buf(args[3], &be, 0, 8, S, "end_mode") == 0) got = 4; else goto done;
    if (ws_buf(args[4], &bv, 0, 8, 2 * S, "end_val") == 0) got = 5; else goto done;
    if (ws_buf(args[5], &bco, 0, 8, S + 1, "c_off") == 0) got = 6; else goto done;
    const int64_t *co = (const int64_t *)bco.buf;
    if (ws_buf(args[6], &bci, 0, 8, 3 * co[S], "c_int") == 0) got = 7; else goto done;
    if (ws_buf(args[7], &bcv, 0, 8, co[S], "c_val") == 0) got = 8; else goto done;
    if (ws_buf(args[11], &buo, 0, 8, S + 1, "u_off") == 0) got = 9; else goto done;
    const int64_t *uo = (const int64_t *)buo.buf;
    if (ws_buf(args[10], &bu, 1, 8, uo[S], "u_out") == 0) got = 10; else goto done;
    if (ws_buf(args[12], &bi, 1, 8, 4 * S, "info") == 0) got = 11; else goto done;
    if (ws_buf(args[13], &br, 1, 8, S, "resid") == 0) got = 12; else goto done;
    if (ws_buf(args[14], &bh, 1, 8, (maxiter + 1) * S, "hist") == 0) got = 13; else goto done;
    if (ws_buf(args[15], &bq, 1, 8, 2 * S + co[S], "rowpar") == 0) got = 14; else goto done;
    {
        const double *pts = (const double *)bp.buf, *ev = (const double *)bv.buf, *cv = (const double *)bcv.buf;
        const int64_t *mu = have_m ? (const int64_t *)bm.buf : NULL, *em = (const int64_t *)be.buf;
        const int64_t *ci = (const int64_t *)bci.buf;
        double *u = (double *)bu.buf, *rs = (double *)br.buf, *hs = (double *)bh.buf, *rq = (double *)bq.buf;
        int64_t *info = (int64_t *)bi.buf;
        /* the kept Work when no other thread holds it, else one of this call's own; then the solves
           without the GIL: from here to Py_END_ALLOW_THREADS only C data (the buffers stay acquired) */
        Work own = {NULL, 0, NULL, 0, NULL, 0};
        const int kept = !g_work_busy;
        Work *wk = kept ? &g_work : &own;
        if (kept) g_work_busy = 1;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t s = 0; s < S; ++s) {
            Outcome o;
            int64_t np1 = po[s + 1] - po[s], N = uo[s + 1] - uo[s];
            int64_t K1 = 0;
            for (int64_t i = 0; i < np1; ++i) K1 += mu ? mu[po[s] + i] : 1;
            if (np1 < 3 || N != K1 + 2 * (np1 - 1) + 1) {
                o.status = ST_NOT_HANDLED; o.reason = NH_SIZE; o.iterations = 0; o.hlen = 0; o.residual = NAN;
            } else {
                ws_solve_one(np1, pts + 2 * po[s], mu ? mu + po[s] : NULL, em[s], ev[2 * s], ev[2 * s + 1],
                             co[s + 1] - co[s], ci + 3 * co[s], cv + co[s], tol, maxiter, u + uo[s],
                             hs + (maxiter + 1) * s, rq + 2 * s + co[s], &o, wk);
            }
            ws_put_outcome(&o, info + 4 * s, rs + s);
        }
        Py_END_ALLOW_THREADS
        if (kept) g_work_busy = 0;
        else ws_work_free(&own);
    }
    ret = Py_None;
    Py_INCREF(ret);
done:
    if (got >= 14) PyBuffer_Release(&bq);
    if (got >= 13) PyBuffer_Release(&bh);
    if (got >= 12) PyBuffer_Release(&br);
    if (got >= 11) PyBuffer_Release(&bi);
    if (got >= 10) PyBuffer_Release(&bu);
    if (got >= 9) PyBuffer_Release(&buo);
    if (got >= 8) PyBuffer_Release(&bcv);
    if (got >= 7) PyBuffer_Release(&bci);
    if (got >= 6) PyBuffer_Release(&bco);
    if (got >= 5) PyBuffer_Release(&bv);
    if (got >= 4) PyBuffer_Release(&be);
    if (got >= 3 && have_m) PyBuffer_Release(&bm);
    if (got >= 2) PyBuffer_Release(&bp);
    PyBuffer_Release(&bo);
    if (!ok && !PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "pt_off is empty");
    return ret;
}

/* solve_stack(points, mult|None, end_mode, a0, a1, c_int|None, c_val|None, tol, maxiter, u, info, resid, hist,
               rowpar)
   The sets of one length of a batch (core.batch._solve_group), all with the same options, in one call without
   the GIL.  points: G sets of n1 points, doubles (G, n1, 2), C-contiguous; mult: n1 int64 or None; c_int (nc, 3)
   int64 and c_val (nc) doubles: the constraints, the same for every set.  Each set is framed as
   core.fast._frames_stacked frames it (Frame.of: no shift where the points are finite, the power of two above
   the half extent, h; q = p / h, the same operations), solved, and where it converged its unknowns are written
   to u (G, N) in data units (knot values and lengths times h, angles as they are: the operations of
   core.batch's former numpy steps).  info (G, 4): status, reason, iterations, history length; a set with a
   point not finite or no extent is status 5 (not handled), reason 1, not solved.  resid (G); hist
   (maxiter + 1, G): entry k of set s's residual history at [k, s], so that the pages of the entries past the
   longest history are never written (a fresh array's untouched pages cost nothing; by rows of (G, maxiter + 1)
   every page was written: at 10,000 ten-point sets 4 MB for 0.5 MB of histories); rowpar (G, 2 + nc). */
static PyObject *ws_py_solve_stack(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 14) {
        PyErr_SetString(PyExc_TypeError, "solve_stack takes 14 arguments");
        return NULL;
    }
    const long long end_mode = PyLong_AsLongLong(args[2]);
    const double a0 = PyFloat_AsDouble(args[3]), a1 = PyFloat_AsDouble(args[4]), tol = PyFloat_AsDouble(args[7]);
    const Py_ssize_t maxiter = PyLong_AsSsize_t(args[8]);
    if (PyErr_Occurred()) return NULL;
    if (maxiter < 0) { PyErr_SetString(PyExc_ValueError, "maxiter must be >= 0"); return NULL; }
    const int have_m = args[1] != Py_None, have_c = args[5] != Py_None;
    Py_buffer bp, bm, bci, bcv, bu, bi, br, bh, bq;
    int got = 0;
    PyObject *ret = NULL;
    if (PyObject_GetBuffer(args[0], &bp, PyBUF_ND | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0) return NULL;
    got = 1;
    const char *fmt = bp.format ? bp.format : "B";
    if (bp.ndim != 3 || bp.shape[2] != 2 || bp.shape[1] < 3 || bp.itemsize != 8 ||
        !(strcmp(fmt, "d") == 0 || strcmp(fmt, "=d") == 0)) {
        PyErr_SetString(PyExc_ValueError, "solve_stack: points must be float64 (G, n1 >= 3, 2), C-contiguous");
        goto done;
    }
    const Py_ssize_t G = bp.shape[0], np1 = bp.shape[1];
    if (have_m) { if (ws_buf(args[1], &bm, 0, 8, np1, "mult") == 0) got = 2; else goto done; }
    got = 2;
    Py_ssize_t nuser = 0;
    if (have_c) {
        if (PyObject_GetBuffer(args[6], &bcv, PyBUF_C_CONTIGUOUS) < 0) goto done;
        got = 3;
        nuser = bcv.len / 8;
        if (ws_buf(args[5], &bci, 0, 8, 3 * nuser, "c_int") == 0) got = 4; else goto done;
    }
    got = 4;
    const int64_t *mu = have_m ? (const int64_t *)bm.buf : NULL;
    int64_t K1 = 0;
    for (Py_ssize_t i = 0; i < np1; ++i) K1 += mu ? mu[i] : 1;
    const Py_ssize_t N = K1 + 2 * (np1 - 1) + 1, nrow = 2 + nuser;
    if (ws_buf(args[9], &bu, 1, 8, G * N, "u") == 0) got = 5; else goto done;
    if (ws_buf(args[10], &bi, 1, 8, 4 * G, "info") == 0) got = 6; else goto done;
    if (ws_buf(args[11], &br, 1, 8, G, "resid") == 0) got = 7; else goto done;
    if (ws_buf(args[12], &bh, 1, 8, (maxiter + 1) * G, "hist") == 0) got = 8; else goto done;
    if (ws_buf(args[13], &bq, 1, 8, nrow * G, "rowpar") == 0) got = 9; else goto done;
    {
        const double *P = (const double *)bp.buf;
        const int64_t *ci = have_c ? (const int64_t *)bci.buf : NULL;
        const double *cv = have_c ? (const double *)bcv.buf : NULL;
        double *u = (double *)bu.buf, *rs = (double *)br.buf, *hs = (double *)bh.buf, *rq = (double *)bq.buf;
        int64_t *info = (int64_t *)bi.buf;
        double *q = (double *)malloc((size_t)(2 * np1 + maxiter + 1) * sizeof(double));
        if (!q) { PyErr_NoMemory(); goto done; }
        double *hq = q + 2 * np1; /* one set's history, then written to its column of hist */
        Work own = {NULL, 0, NULL, 0, NULL, 0};
        const int kept = !g_work_busy;
        Work *wk = kept ? &g_work : &own;
        if (kept) g_work_busy = 1;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t s = 0; s < G; ++s) {
            const double *p = P + 2 * np1 * s;
            Outcome o;
            o.status = ST_NOT_HANDLED; o.reason = NH_POINTS; o.iterations = 0; o.hlen = 0; o.residual = NAN;
            int finite = 1;
            for (Py_ssize_t k = 0; k < 2 * np1; ++k) finite &= isfinite(p[k]) != 0;
            double lo0 = p[0], hi0 = p[0], lo1 = p[1], hi1 = p[1];
            for (Py_ssize_t i = 1; i < np1 && finite; ++i) {
                const double x = p[2 * i], y = p[2 * i + 1];
                if (x < lo0) lo0 = x;
                if (x > hi0) hi0 = x;
                if (y < lo1) lo1 = y;
                if (y > hi1) hi1 = y;
            }
            if (finite && (hi0 - lo0 > 0 || hi1 - lo1 > 0)) {
                /* _frames_of_bounds: the half extents, the larger (the first where equal), 2^(e + 1) */
                const double e0 = hi0 / 2 - lo0 / 2, e1 = hi1 / 2 - lo1 / 2;
                const double extent = e0 >= e1 ? e0 : e1;
                int ex;
                frexp(extent, &ex);
                const double h = ldexp(1.0, ex + 1);
                for (Py_ssize_t k = 0; k < 2 * np1; ++k) q[k] = (p[k] - 0.0) / h;
                double *us = u + N * s;
                ws_solve_one(np1, q, mu, end_mode, a0, a1, nuser, ci, cv, tol, maxiter, us, hq, rq + nrow * s, &o, wk);
                const int64_t hl = o.hlen < maxiter + 1 ? o.hlen : maxiter + 1;
                for (int64_t k = 0; k < hl; ++k) hs[k * G + s] = hq[k];
                if (o.status == ST_CONVERGED)
                    for (Py_ssize_t j = 0; j < K1 + np1 - 1; ++j) us[j] = us[j] * h; /* knot values, lengths */
            }
            ws_put_outcome(&o, info + 4 * s, rs + s);
        }
        Py_END_ALLOW_THREADS
        if (kept) g_work_busy = 0;
        else ws_work_free(&own);
        free(q);
    }
    ret = Py_None;
    Py_INCREF(ret);
done:
    if (got >= 9) PyBuffer_Release(&bq);
    if (got >= 8) PyBuffer_Release(&bh);
    if (got >= 7) PyBuffer_Release(&br);
    if (got >= 6) PyBuffer_Release(&bi);
    if (got >= 5) PyBuffer_Release(&bu);
    if (got >= 4 && have_c) PyBuffer_Release(&bci);
    if (got >= 3 && have_c) PyBuffer_Release(&bcv);
    if (got >= 2 && have_m) PyBuffer_Release(&bm);
    PyBuffer_Release(&bp);
    return ret;
}

/* build_splines(cls, names, values, each, out, where): the result objects of a batch in one call (the GIL
   held; core.batch._build).  For k < C = len(where): obj = object.__new__(cls), then for every q in order
   obj.<names[q]> = values[q][k] where each[q], else values[q] (one object all share), set as
   object.__setattr__ sets it (so the attributes sit where the dataclass __init__ puts them: the instance's
   own values, no dict made), and out[where[k]] = obj.  values[q] with each[q]: a list of C items.  The
   dataclass __init__ and its checks are not run: the caller has made and checked the values for the whole
   stack at once.  Per object one allocation and no Python call; the values are shared references. */
static PyObject *ws_py_build_splines(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "build_splines takes 6 arguments");
        return NULL;
    }
    PyObject *cls = args[0], *names = args[1], *vals = args[2], *each = args[3], *out = args[4], *where = args[5];
    if (!PyType_Check(cls) || !PyTuple_Check(names) || !PyTuple_Check(vals) || !PyTuple_Check(each) ||
        !PyList_Check(out) || !PyList_Check(where) || PyTuple_GET_SIZE(names) != PyTuple_GET_SIZE(vals) ||
        PyTuple_GET_SIZE(names) != PyTuple_GET_SIZE(each)) {
        PyErr_SetString(PyExc_TypeError, "build_splines(type, names, values, each: tuples of one length, list, list)");
        return NULL;
    }
    const Py_ssize_t C = PyList_GET_SIZE(where), F = PyTuple_GET_SIZE(names), S = PyList_GET_SIZE(out);
    if (F > 64) {
        PyErr_SetString(PyExc_ValueError, "build_splines: at most 64 names");
        return NULL;
    }
    char per[64];
    for (Py_ssize_t q = 0; q < F; ++q) {
        PyObject *v = PyTuple_GET_ITEM(vals, q);
        const int e = PyObject_IsTrue(PyTuple_GET_ITEM(each, q));
        if (e < 0) return NULL;
        per[q] = (char)e;
        if (!PyUnicode_Check(PyTuple_GET_ITEM(names, q)) || (e && (!PyList_Check(v) || PyList_GET_SIZE(v) != C))) {
            PyErr_SetString(PyExc_ValueError, "build_splines: every name a str, every value of each a list of len(where) items");
            return NULL;
        }
    }
    /* the indices read once (a setattr may run Python code, a data descriptor's __set__: the lists are
       re-checked inside the loop, so that one changed meanwhile gives an error, not a read past its end) */
    Py_ssize_t *idx = (Py_ssize_t *)malloc((size_t)(C > 0 ? C : 1) * sizeof(Py_ssize_t));
    if (!idx) return PyErr_NoMemory();
    for (Py_ssize_t k = 0; k < C; ++k) {
        idx[k] = PyLong_AsSsize_t(PyList_GET_ITEM(where, k));
        if (idx[k] == -1 && PyErr_Occurred()) { free(idx); return NULL; }
        if (idx[k] < 0 || idx[k] >= S) {
            free(idx);
            PyErr_SetString(PyExc_IndexError, "build_splines: an index of where is outside out");
            return NULL;
        }
    }
    PyObject *empty = PyTuple_New(0);
    if (!empty) { free(idx); return NULL; }
    int bad = 0;
    for (Py_ssize_t k = 0; k < C && !bad; ++k) {
        PyObject *obj = PyBaseObject_Type.tp_new((PyTypeObject *)cls, empty, NULL);
        if (!obj) { bad = 1; break; }
        for (Py_ssize_t q = 0; q < F && !bad; ++q) {
            PyObject *v = PyTuple_GET_ITEM(vals, q);
            if (per[q]) {
                if (PyList_GET_SIZE(v) <= k) {
                    PyErr_SetString(PyExc_RuntimeError, "build_splines: a list of values changed size");
                    bad = 1;
                    break;
                }
                v = PyList_GET_ITEM(v, k);
            }
            Py_INCREF(v); /* held across the setattr, which may run Python code */
            bad = PyObject_GenericSetAttr(obj, PyTuple_GET_ITEM(names, q), v) < 0;
            Py_DECREF(v);
        }
        if (!bad && PyList_GET_SIZE(out) <= idx[k]) {
            PyErr_SetString(PyExc_RuntimeError, "build_splines: out changed size");
            bad = 1;
        }
        if (bad) { Py_DECREF(obj); break; }
        PyList_SetItem(out, idx[k], obj); /* steals obj */
    }
    Py_DECREF(empty);
    free(idx);
    if (bad) return NULL;
    Py_RETURN_NONE;
}

/* row_tuples(values, lengths, rows) -> list: for each r of rows (int64), the tuple of the first lengths[r]
   floats of row r of values (doubles, C-contiguous, len(lengths) rows of equal width): the batch's residual
   histories, tuple(values[r, :lengths[r]].tolist()) each, without the lists in between, and not tracked by
   the cyclic garbage collector (tuples of floats hold no references it could follow). */
static PyObject *ws_py_row_tuples(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "row_tuples takes 3 arguments");
        return NULL;
    }
    Py_buffer bv, bl, br;
    if (PyObject_GetBuffer(args[1], &bl, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    if (PyObject_GetBuffer(args[2], &br, PyBUF_C_CONTIGUOUS) < 0) { PyBuffer_Release(&bl); return NULL; }
    if (PyObject_GetBuffer(args[0], &bv, PyBUF_C_CONTIGUOUS) < 0) {
        PyBuffer_Release(&bl); PyBuffer_Release(&br); return NULL;
    }
    PyObject *ret = NULL;
    const Py_ssize_t R = bl.len / 8, C = br.len / 8;
    const Py_ssize_t W = R > 0 ? bv.len / 8 / R : 0;
    const int64_t *len = (const int64_t *)bl.buf, *rows = (const int64_t *)br.buf;
    const double *v = (const double *)bv.buf;
    if (bl.itemsize != 8 || br.itemsize != 8 || bv.itemsize != 8 || W * R * 8 != bv.len) {
        PyErr_SetString(PyExc_ValueError, "row_tuples(doubles (R, W), int64 (R,), int64 rows)");
        goto done;
    }
    for (Py_ssize_t k = 0; k < C; ++k)
        if (rows[k] < 0 || rows[k] >= R || len[rows[k]] < 0 || len[rows[k]] > W) {
            PyErr_SetString(PyExc_IndexError, "row_tuples: a row or a length outside the values");
            goto done;
        }
    ret = PyList_New(C);
    if (!ret) goto done;
    for (Py_ssize_t k = 0; k < C; ++k) {
        const Py_ssize_t r = (Py_ssize_t)rows[k], m = (Py_ssize_t)len[r];
        PyObject *t = PyTuple_New(m);
        if (!t) { Py_CLEAR(ret); goto done; }
        for (Py_ssize_t j = 0; j < m; ++j) {
            PyObject *x = PyFloat_FromDouble(v[r * W + j]);
            if (!x) { Py_DECREF(t); Py_CLEAR(ret); goto done; }
            PyTuple_SET_ITEM(t, j, x);
        }
        /* floats only: never part of a reference cycle, so not for the cyclic collector to traverse (it
           would untrack the tuple itself on its first pass over it, after visiting it) */
        PyObject_GC_UnTrack(t);
        PyList_SET_ITEM(ret, k, t);
    }
done:
    PyBuffer_Release(&bv);
    PyBuffer_Release(&br);
    PyBuffer_Release(&bl);
    return ret;
}

/* stack_points(sets, ndarray, float64, out) -> bool: the batch's list of point arrays copied into out (doubles
   (S, n1, 2), C-contiguous) in one pass, where every item is an array of type ndarray itself (no subclass), of
   dtype float64 (the very dtype object given: native byte order), of shape (n1, 2); else False, out unused
   (the caller stacks them another way).  The arrays are read by numpy's array struct, whose leading fields
   (data, nd, dimensions, strides, base, descr) numpy keeps fixed for compiled extensions (numpy's
   PyArray_DATA and the like read them directly); with the GIL held.  In place of a Python pass reading each
   set's dtype and shape and a concatenate converting each set again. */
typedef struct {
    PyObject_HEAD
    char *data;
    int nd;
    Py_intptr_t *dimensions;
    Py_intptr_t *strides;
    PyObject *base;
    PyObject *descr;
} WsArrayHead;

static PyObject *ws_py_stack_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "stack_points takes 4 arguments");
        return NULL;
    }
    PyObject *sets = args[0], *type = args[1], *f8 = args[2];
    if (!PyList_Check(sets) || !PyType_Check(type)) {
        PyErr_SetString(PyExc_TypeError, "stack_points(list, ndarray type, float64 dtype, out)");
        return NULL;
    }
    Py_buffer bo;
    if (PyObject_GetBuffer(args[3], &bo, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_ND) < 0) return NULL;
    const Py_ssize_t S = PyList_GET_SIZE(sets);
    int ok = bo.ndim == 3 && bo.itemsize == 8 && bo.shape[0] == S && bo.shape[2] == 2;
    const Py_ssize_t n1 = ok ? bo.shape[1] : 0;
    double *q = (double *)bo.buf;
    for (Py_ssize_t s = 0; s < S && ok; ++s) {
        PyObject *o = PyList_GET_ITEM(sets, s);
        if (Py_TYPE(o) != (PyTypeObject *)type) { ok = 0; break; }
        const WsArrayHead *a = (const WsArrayHead *)o;
        if (a->descr != f8 || a->nd != 2 || a->dimensions[0] != n1 || a->dimensions[1] != 2) { ok = 0; break; }
        const Py_intptr_t s0 = a->strides[0], s1 = a->strides[1];
        double *qs = q + 2 * n1 * s;
        if (s0 == 16 && s1 == 8) {
            memcpy(qs, a->data, (size_t)(16 * n1));
        } else {
            for (Py_ssize_t i = 0; i < n1; ++i) {
                memcpy(qs + 2 * i, a->data + i * s0, 8);
                memcpy(qs + 2 * i + 1, a->data + i * s0 + s1, 8);
            }
        }
    }
    PyBuffer_Release(&bo);
    return PyBool_FromLong(ok);
}

/* solve_one(points, mult|None, end_mode, a0, a1, c_int|None, c_val|None, tol, maxiter, u_out, hist, rowpar)
   -> (status, reason, iterations, history length, residual); rowpar: 2 + constraints doubles */
static PyObject *ws_py_solve_one(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 12) {
        PyErr_SetString(PyExc_TypeError, "solve_one takes 12 arguments");
        return NULL;
    }
    long long end_mode = PyLong_AsLongLong(args[2]);
    double a0 = PyFloat_AsDouble(args[3]), a1 = PyFloat_AsDouble(args[4]), tol = PyFloat_AsDouble(args[7]);
    Py_ssize_t maxiter = PyLong_AsSsize_t(args[8]);
    if (PyErr_Occurred()) return NULL;
    if (maxiter < 0) { PyErr_SetString(PyExc_ValueError, "maxiter must be >= 0"); return NULL; }
    Py_buffer bp, bm, bci, bcv, bu, bh, bq;
    int have_m = args[1] != Py_None, have_c = args[5] != Py_None;
    if (PyObject_GetBuffer(args[0], &bp, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    Py_ssize_t np1 = bp.len / 16;
    int got = 1;
    PyObject *ret = NULL;
    Py_ssize_t nuser = 0;
    if (have_m) { if (ws_buf(args[1], &bm, 0, 8, np1, "mult") == 0) got = 2; else goto done; }
    if (have_c) {
        if (PyObject_GetBuffer(args[6], &bcv, PyBUF_C_CONTIGUOUS) < 0) goto done;
        got = 3;
        nuser = bcv.len / 8;
        if (ws_buf(args[5], &bci, 0, 8, 3 * nuser, "c_int") == 0) got = 4; else goto done;
    }
    got = 4;
    if (PyObject_GetBuffer(args[10], &bh, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) goto done;
    got = 5;
    if (bh.len < 8 * (maxiter + 1)) { PyErr_SetString(PyExc_ValueError, "hist: buffer too small"); goto done; }
    if (PyObject_GetBuffer(args[9], &bu, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) goto done;
    got = 6;
    if (PyObject_GetBuffer(args[11], &bq, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) goto done;
    got = 7;
    if (bq.len < 8 * (2 + nuser)) { PyErr_SetString(PyExc_ValueError, "rowpar: buffer too small"); goto done; }
    {
        const int64_t *mu = have_m ? (const int64_t *)bm.buf : NULL;
        int64_t K1 = 0;
        for (Py_ssize_t i = 0; i < np1; ++i) K1 += mu ? mu[i] : 1;
        Outcome o;
        if (np1 < 3 || bu.len != 8 * (K1 + 2 * (np1 - 1) + 1)) {
            o.status = ST_NOT_HANDLED; o.reason = NH_SIZE; o.iterations = 0; o.hlen = 0; o.residual = NAN;
        } else {  /* with the GIL held: the kept Work, unless a solve_many without the GIL has it */
            Work own = {NULL, 0, NULL, 0, NULL, 0};
            Work *wk = g_work_busy ? &own : &g_work;
            ws_solve_one(np1, (const double *)bp.buf, mu, end_mode, a0, a1, nuser,
                         have_c ? (const int64_t *)bci.buf : NULL, have_c ? (const double *)bcv.buf : NULL, tol,
                         maxiter, (double *)bu.buf, (double *)bh.buf, (double *)bq.buf, &o, wk);
            if (wk == &own) ws_work_free(&own);
        }
        ret = Py_BuildValue("(LLLLd)", (long long)o.status, (long long)o.reason, (long long)o.iterations,
                            (long long)o.hlen, o.residual);
    }
done:
    if (got >= 7) PyBuffer_Release(&bq);
    if (got >= 6) PyBuffer_Release(&bu);
    if (got >= 5) PyBuffer_Release(&bh);
    if (got >= 4 && have_c) PyBuffer_Release(&bci);
    if (got >= 3 && have_c) PyBuffer_Release(&bcv);
    if (got >= 2 && have_m) PyBuffer_Release(&bm);
    PyBuffer_Release(&bp);
    return ret;
}

#ifdef WS_MIXED
/* solve_mixed(points, sign, end_mode, skip, c_int, c_val, tol, maxiter, u, hist, rowpar): solve_one of a
   spline whose span i is a log spiral turning sign[i] (+-1) or a clothoid (sign[i] == 0), single knots;
   skip: bit 0 (1) where end_mode is 0 (the cubic's ends) and end 0 (n) takes a merge among c_int instead
   of its tangent row.  The unknowns come back in core.constraints.Layout order (radius or curvature per
   knot as Layout.for_families makes them). */
static PyObject *ws_py_solve_mixed(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 11) {
        PyErr_SetString(PyExc_TypeError, "solve_mixed takes 11 arguments");
        return NULL;
    }
    long long skip = PyLong_AsLongLong(args[3]);
    if (PyErr_Occurred()) return NULL;
    Py_buffer bp, bs;
    if (PyObject_GetBuffer(args[0], &bp, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    const Py_ssize_t n = bp.len / 16 - 1;
    PyBuffer_Release(&bp);
    if (ws_buf(args[1], &bs, 0, 8, n > 0 ? n : 0, "sign") != 0) return NULL;
    PyObject *zero = PyFloat_FromDouble(0.0);
    if (!zero) { PyBuffer_Release(&bs); return NULL; }
    PyObject *a[12] = {args[0], Py_None, args[2], zero, zero, args[4], args[5], args[6], args[7], args[8], args[9],
                       args[10]};
    g_mix_sign = (const double *)bs.buf;
    g_mix_skip = (int)skip;
    g_mix_watch = 1;
    PyObject *ret = ws_py_solve_one(self, a, 12);
    g_mix_watch = 0;
    g_mix_sign = NULL;
    g_mix_skip = 0;
    Py_DECREF(zero);
    PyBuffer_Release(&bs);
    return ret;
}
#endif

/* ------------------------------------------------------------------ the thin entry
   thin(points, closed, tol, maxiter, out) -> status or (n, iterations, residual, history, flag, par0, par1)
   interpolate(points) (closed = 0: log spirals, not-a-knot ends; in the clothoid's module
   interpolate(points, kind="clothoid")) or interpolate(points, closed=True) (closed = 1, this module's
   family) in one call: the points read (float64, (n1, 2), any strides), the
   solve frame of core.problem.Frame.of (no shift, the power of two above the half extent: q = p / h), the
   solve, the unknowns in data units and the loop screens.  The same floating-point operations as
   core.fast's Python steps (tests/test_thin.py checks the splines are equal to the bit).
   out (doubles): open, 3 n + 2: rho | ds | theta (n spans), or 4 n + 3: kappa | ds | theta | rho (curvature
   knots: the clothoid's interpolate(points, kind="clothoid")); closed, 6 (n + 1): the closed points
   (n + 1, 2) | rho or kappa (n + 1) | ds (n) | theta (n + 1) | rho (n + 1, curvature knots).
   Returns an int where the Python steps decline: -1 points not a float64 (n1, 2) array or out too
   small, 5 not handled (too few points, not finite, no extent, or the solve's own checks), 6 a span
   near a loop on a curvature-knot spline, open or closed (interpolate solves it again: the general path), and
   the solve's status where it did not converge.  flag: 1 where a span may loop or the data turn back
   at a point (interpolate's _warn_loops then measures), else 0.  par0, par1: the end tangents (open,
   3 points), the seam's winding and the data's mean chord (closed). */
static double *g_thin = NULL; /* the thin entry's scratch, used with the GIL held */
static size_t g_thin_cap = 0;

/* numpy's pairwise summation of a contiguous double array (add.reduce: its identity 0 plus the pairwise
   sum of the whole), so that a mean here is numpy's mean to the bit (a test compares them) */
static double ws_pairwise(const double *a, int64_t n)
{
    if (n < 8) {
        double r = 0.0;
        for (int64_t i = 0; i < n; ++i) r += a[i];
        return r;
    }
    if (n <= 128) {
        double r[8];
        for (int j = 0; j < 8; ++j) r[j] = a[j];
        int64_t i = 8;
        for (; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; ++j) r[j] += a[i + j];
        double s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) s += a[i];
        return s;
    }
    int64_t n2 = n / 2;
    n2 -= n2 % 8;
    return ws_pairwise(a, n2) + ws_pairwise(a + n2, n - n2);
}

static double ws_np_sum(const double *a, int64_t n) { return 0.0 + ws_pairwise(a, n); }

/* core.fast._pole_knot on a failed open run with merged ends (n >= 3 spans; chl the lengths of the framed
   points' n chords, rho the last iterate's radii, solve frame; h its residual history of hl entries): the
   residual not halved over the last `steps` steps and above 1e-8, and the end radius of smaller magnitude
   (knot 0 on a tie) below `radius` mean chords (numpy's mean of the chords' hypot: ws_np_sum); that knot,
   else -1.  The same comparisons on the same doubles as the Python (tests/test_trial_rows.py compares the
   verdicts). */
static int64_t ws_pole_knot(int64_t n, const double *chl, const double *rho, const double *h, int64_t hl,
                            double radius, Py_ssize_t steps)
{
    if (steps < 0 || hl <= steps || !(h[hl - 1] > 0.5 * h[hl - 1 - steps]) || !(h[hl - 1] > 1e-8)) return -1;
    const double mean = ws_np_sum(chl, n) / (double)n;
    const int64_t j = fabs(rho[n]) < fabs(rho[0]) ? n : 0; /* Python's min over (0, n): the first on a tie */
    return fabs(rho[j]) < radius * mean ? j : -1;
}

/* a tuple of m Python floats (a residual history), or NULL with the exception set */
static PyObject *ws_float_tuple(const double *x, int64_t m)
{
    PyObject *t = PyTuple_New(m);
    if (!t) return NULL;
    for (int64_t k = 0; k < m; ++k) {
        PyObject *v = PyFloat_FromDouble(x[k]);
        if (!v) { Py_DECREF(t); return NULL; }
        PyTuple_SET_ITEM(t, k, v);
    }
    return t;
}

/* the band ws_solve_one takes for the thin entry's n1 points, or more: 3 n1 + 2 unknowns at most, 13 doubles
   each at most (ldab + nb); at least the framed points' 2 (n1 + 1) and the chords' n1 (ws_py_thin) */
static size_t ws_thin_band(int64_t n1, long closed)
{
    (void)closed;
    return ws_band_start(3 * n1 + 2, n1 + 1); /* ws_solve_one's N <= 3 n1 + 2, np1 <= n1 + 1 */
}

static PyObject *ws_py_thin(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5 && nargs != 6 && nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "thin takes 5, 6 or 8 arguments");
        return NULL;
    }
    /* a sixth argument, true: a run that did not converge (status 1 to 4) comes back as the list
       [status, iterations, residual, history tuple], its last iterate left in out in solve-frame units
       (radii, lengths, headings), for the caller's pole screen (core.fast.interpolate_thin).  With a
       seventh and eighth (core.options.POLE_RADIUS, POLE_STEPS), open and at least 4 spans, the list's
       fifth item is that screen's verdict (ws_pole_knot: the merged end knot 0 or n at its pole, or -1) */
    const int tell = nargs >= 6 && PyObject_IsTrue(args[5]) == 1;
    const long closed = PyLong_AsLong(args[1]);
    const double tol = PyFloat_AsDouble(args[2]);
    const Py_ssize_t maxiter = PyLong_AsSsize_t(args[3]);
    const double pole_radius = nargs == 8 ? PyFloat_AsDouble(args[6]) : NAN;
    const Py_ssize_t pole_steps = nargs == 8 ? PyLong_AsSsize_t(args[7]) : -1;
    if (PyErr_Occurred()) return NULL;
    if (maxiter < 0) { PyErr_SetString(PyExc_ValueError, "maxiter must be >= 0"); return NULL; }
#if defined(WS_CURVATURE_KNOTS) && defined(WS_FINISH)
    /* a declared curvature family: its merge is not its arc (core.fast.interpolate_compiled declines it) */
    if (!closed) return PyLong_FromLong(ST_NOT_HANDLED);
#endif
    Py_buffer bp, bo;
    if (PyObject_GetBuffer(args[0], &bp, PyBUF_STRIDES | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        return PyLong_FromLong(-1);
    }
    const char *fmt = bp.format ? bp.format : "B";
    if (bp.ndim != 2 || bp.shape[1] != 2 || bp.itemsize != 8 || !(strcmp(fmt, "d") == 0 || strcmp(fmt, "=d") == 0)) {
        PyBuffer_Release(&bp);
        return PyLong_FromLong(-1);
    }
    if (PyObject_GetBuffer(args[4], &bo, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) {
        PyBuffer_Release(&bp);
        return NULL;
    }
    PyObject *ret = NULL;
    Work own = {NULL, 0, NULL, 0, NULL, 0};
    Work *wk = &own;
    const int64_t n1 = bp.shape[0];
    const Py_ssize_t s0 = bp.strides[0], s1 = bp.strides[1];
    double *out = (double *)bo.buf;
    const int64_t cap = bo.len / 8;
#ifdef WS_CURVATURE_KNOTS
    const int64_t open_size = 4 * n1 - 1; /* kappa | ds | theta | rho */
#else
    const int64_t open_size = 3 * n1 - 1;
#endif
    if (cap < (closed ? 6 * (n1 + 1) : open_size)) { ret = PyLong_FromLong(-1); goto done; }
    if (n1 < 3) { ret = PyLong_FromLong(ST_NOT_HANDLED); goto done; }
    {
        /* scratch: the history here; the framed points (n1 + 1, 2) before the solve and the chords' lengths
           (n1) after it in the Work's band, which ws_solve_one reserves at least this large (ws_band_reserve)
           and overwrites only after its first loop has copied the points (at 10^6 points 24 MB of fresh
           memory less) */
        const size_t need = (size_t)(maxiter + 1 + 8);
        if (need > g_thin_cap) {
            double *q = (double *)realloc(g_thin, need * sizeof(double));
            if (!q) { ret = PyErr_NoMemory(); goto done; }
            g_thin = q;
            g_thin_cap = need;
        }
        wk = g_work_busy ? &own : &g_work;
        if (ws_band_reserve(wk, ws_thin_band(n1, closed))) { ret = PyErr_NoMemory(); goto done; }
        double *q = wk->band, *hist = g_thin;
        const char *base = (const char *)bp.buf;
#define PX(i) (*(const double *)(base + (i) * s0))
#define PY(i) (*(const double *)(base + (i) * s0 + s1))
        for (int64_t i = 0; i < n1; ++i)
            if (!isfinite(PX(i)) || !isfinite(PY(i))) { ret = PyLong_FromLong(ST_NOT_HANDLED); goto done; }
        /* closed: a repeated first point closes nothing more */
        const int64_t m = closed && PX(0) == PX(n1 - 1) && PY(0) == PY(n1 - 1) ? n1 - 1 : n1;
        const int64_t n = closed ? m : n1 - 1; /* spans */
        if (n < (closed ? 3 : 2)) { ret = PyLong_FromLong(ST_NOT_HANDLED); goto done; }
        /* Frame.of: the extremes of the points (closed: without the repeated one) */
        double lo0 = PX(0), hi0 = PX(0), lo1 = PY(0), hi1 = PY(0);
        for (int64_t i = 1; i < m; ++i) {
            const double x = PX(i), y = PY(i);
            if (x < lo0) lo0 = x;
            if (x > hi0) hi0 = x;
            if (y < lo1) lo1 = y;
            if (y > hi1) hi1 = y;
        }
        if (!(hi0 - lo0 > 0 || hi1 - lo1 > 0)) { ret = PyLong_FromLong(ST_NOT_HANDLED); goto done; }
        const double e0 = hi0 / 2 - lo0 / 2, e1 = hi1 / 2 - lo1 / 2;
        const double extent = e1 > e0 ? e1 : e0; /* Python's max(e0, e1) */
        if (!(extent < 0x1p1022)) { ret = PyLong_FromLong(ST_NOT_HANDLED); goto done; }
        int ex;
        frexp(extent, &ex);
        const double h = ldexp(1.0, ex + 1);
        for (int64_t i = 0; i < m; ++i) { q[2 * i] = PX(i) / h; q[2 * i + 1] = PY(i) / h; }
        if (closed) { q[2 * n] = PX(0) / h; q[2 * n + 1] = PY(0) / h; }
        /* the data points of the spline: the given ones (open), closed by point 0 (closed) */
        double *pc = out;
        double *u = closed ? out + 2 * (n + 1) : out;
        if (closed) {
            for (int64_t i = 0; i < n; ++i) { pc[2 * i] = PX(i); pc[2 * i + 1] = PY(i); }
            pc[2 * n] = PX(0);
            pc[2 * n + 1] = PY(0);
        }
        double rowpar[4];
        Outcome o;
        if (closed)
            ws_solve_one(n + 1, q, NULL, END_CLOSED, 0.0, 0.0, 0, NULL, NULL, tol, maxiter, u, hist, rowpar, &o, wk);
        else if (n >= 3) { /* not-a-knot: no end tangents, spans 0, 1 and n - 2, n - 1 merged (core.fast._ends_resolved) */
            const int64_t ci[6] = {C_MERGE, 0, 0, C_MERGE, n - 2, 0};
            const double cv[2] = {0.0, 0.0};
            ws_solve_one(n + 1, q, NULL, END_FREE, 0.0, 0.0, 2, ci, cv, tol, maxiter, u, hist, rowpar, &o, wk);
        } else /* three points: the cubic's end tangents */
            ws_solve_one(n + 1, q, NULL, END_CUBIC, 0.0, 0.0, 0, NULL, NULL, tol, maxiter, u, hist, rowpar, &o, wk);
        double *chl = wk->band; /* the band is dead after the solve (ws_thin_band: >= n1 doubles) */
        if (o.status != ST_CONVERGED) {
            if (tell && o.status != ST_NOT_HANDLED && o.hlen > 0) {
                PyObject *ht = ws_float_tuple(hist, o.hlen);
                if (!ht) goto done;
                if (nargs == 8) {
                    /* the framed points' chords from the data (q, in the band, is overwritten by the solve):
                       the same doubles, PX(i) / h being how q was framed */
                    if (!closed && n >= 3)
                        for (int64_t i = 0; i < n; ++i)
                            chl[i] = hypot(PX(i + 1) / h - PX(i) / h, PY(i + 1) / h - PY(i) / h);
                    const int64_t j = closed || n < 3 ? -1 : ws_pole_knot(n, chl, u, hist, o.hlen, pole_radius, pole_steps);
                    ret = Py_BuildValue("[lLdNL]", (long)o.status, (long long)o.iterations, o.residual, ht, (long long)j);
                } else
                    ret = Py_BuildValue("[lLdN]", (long)o.status, (long long)o.iterations, o.residual, ht);
            } else
                ret = PyLong_FromLong((long)o.status);
            goto done;
        }
        /* data units: lengths * h; curvature knots kappa / h and rho = 1 / kappa */
        double *A = u, *ds = u + n + 1, *th = u + 2 * n + 1;
        for (int64_t i = 0; i < n; ++i) ds[i] *= h;
#ifdef WS_CURVATURE_KNOTS
        double *B = th + n + 1;
        for (int64_t i = 0; i <= n; ++i) { A[i] /= h; B[i] = 1.0 / A[i]; }
#else
        for (int64_t i = 0; i <= n; ++i) A[i] *= h;
#endif
        /* the screens, on the data (a margin of 1e-12 so that no span _warn_loops would flag passes here
           on a last-bit difference of hypot) */
        const double ratio = 2.5 * (1 - 1e-12), turn = WS_TWO_PI * (1 - 1e-12);
        int flag = 0, loop = 0;
        for (int64_t i = 0; i < n; ++i) {
            const double dx = closed ? pc[2 * i + 2] - pc[2 * i] : PX(i + 1) - PX(i);
            const double dy = closed ? pc[2 * i + 3] - pc[2 * i + 1] : PY(i + 1) - PY(i);
            chl[i] = hypot(dx, dy);
#ifdef WS_CURVATURE_KNOTS
            const double ka = fabs(A[i]), kb = fabs(A[i + 1]);
            if (ds[i] > ratio * chl[i] || ds[i] * (ka > kb ? ka : kb) > turn) loop = 1;
#else
            if (ds[i] > ratio * chl[i] || fabs(th[i + 1] - th[i]) > turn) flag = 1;
#endif
        }
        if (loop) { ret = PyLong_FromLong(6); goto done; }
#ifdef WS_CURVATURE_KNOTS
        /* open: _warn_loops's last screen (solver._any_reversal, open: the interior points), with the closed
           screen's margin; the log spiral's open path has no such screen (as before) */
        if (!closed)
            for (int64_t i = 1; i < n; ++i) {
                const double ax = PX(i) - PX(i - 1), ay = PY(i) - PY(i - 1);
                const double bx = PX(i + 1) - PX(i), by = PY(i + 1) - PY(i);
                const double cross = ax * by - ay * bx, dot = ax * bx + ay * by;
                if (dot < 0 && fabs(cross) <= 1e-10 * (1 + 1e-9) * hypot(ax, ay) * hypot(bx, by)) { flag = 1; break; }
            }
#endif
        if (closed && !flag) /* data turning back at a point (diagnostics.reversals, closed) */
            for (int64_t i = 0; i < n; ++i) {
                const int64_t a = i ? i - 1 : n - 1;
                const double ax = pc[2 * i] - pc[2 * a], ay = pc[2 * i + 1] - pc[2 * a + 1];
                const double bx = pc[2 * i + 2] - pc[2 * i], by = pc[2 * i + 3] - pc[2 * i + 1];
                const double cross = ax * by - ay * bx, dot = ax * bx + ay * by;
                if (dot < 0 && fabs(cross) <= 1e-10 * (1 + 1e-9) * hypot(ax, ay) * hypot(bx, by)) { flag = 1; break; }
            }
        PyObject *ht = ws_float_tuple(hist, o.hlen);
        if (!ht) goto done;
        double par0 = 0.0, par1 = 0.0;
        if (closed) {
            par0 = rowpar[0];
            par1 = ws_np_sum(chl, n) / (double)n; /* the seam row's mean chord, as numpy's mean */
        } else if (n < 3) {
            par0 = rowpar[0];
            par1 = rowpar[1];
        }
        ret = Py_BuildValue("(nLdNidd)", (Py_ssize_t)n, (long long)o.iterations, o.residual, ht, flag, par0, par1);
#undef PX
#undef PY
    }
done:
    ws_work_free(&own); /* a Work of this call's own (g_work was taken), else nothing */
    PyBuffer_Release(&bo);
    PyBuffer_Release(&bp);
    return ret;
}

static PyObject *ws_py_phase_times(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs == 1) g_timing = PyObject_IsTrue(args[0]);
    PyObject *r = Py_BuildValue("(ddddLL)", g_phase[0], g_phase[1], g_phase[2], g_phase[3], (long long)g_count[0],
                                (long long)g_count[1]);
    g_phase[0] = g_phase[1] = g_phase[2] = g_phase[3] = 0.0;
    g_count[0] = g_count[1] = g_count[2] = 0;
    return r;
}

/* _bordered_solve(ab, bd, b, full): the closed contour's bordered band system (kl 4, ku 2, nb 2; N = len(b)
   unknowns, ab (N - 2) * 11 in dgbsv storage and bd 2 N doubles) solved in place, by ws_bordered_lu's full
   width (full true) or by ws_bordered_lu_closed's extents on its compact storage (the band copied there and
   back, as ws_step would have filled it); returns its info (0, or j + 1 at a zero pivot).
   For the tests: both give the same doubles. */
static PyObject *ws_py_bordered_solve(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 4) { PyErr_SetString(PyExc_TypeError, "_bordered_solve(ab, bd, b, full)"); return NULL; }
    Py_buffer bb;
    if (PyObject_GetBuffer(args[2], &bb, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) return NULL;
    const Py_ssize_t N = bb.len / (Py_ssize_t)sizeof(double);
    const int full = PyObject_IsTrue(args[3]);
    if (N < 8 || full < 0) {
        PyBuffer_Release(&bb);
        if (full >= 0) PyErr_SetString(PyExc_ValueError, "_bordered_solve: at least 8 unknowns");
        return NULL;
    }
    Py_buffer ba, bd;
    if (ws_buf(args[0], &ba, 1, 8, (N - 2) * 11, "ab")) { PyBuffer_Release(&bb); return NULL; }
    if (ws_buf(args[1], &bd, 1, 8, 2 * N, "bd")) { PyBuffer_Release(&ba); PyBuffer_Release(&bb); return NULL; }
    int info;
    if (full)
        info = ws_bordered_lu(N, 4, 2, 2, (double *)ba.buf, (double *)bd.buf, (double *)bb.buf, NULL);
    else { /* dgbsv storage (ldab 11, kv 6) to the compact one and back (its rows -6, -5 left as given) */
        double *ab = (double *)ba.buf, *cab = (double *)malloc((size_t)(9 * (N - 2)) * sizeof(double));
        if (!cab) {
            PyBuffer_Release(&bd); PyBuffer_Release(&ba); PyBuffer_Release(&bb);
            return PyErr_NoMemory();
        }
        for (Py_ssize_t j = 0; j < N - 2; ++j)
            for (int o = -4; o <= 4; ++o) cab[WS_CL_KV + o + j * WS_CL_LDAB] = ab[6 + o + j * 11];
        info = ws_bordered_lu_closed(N, cab, (double *)bd.buf, (double *)bb.buf, NULL);
        for (Py_ssize_t j = 0; j < N - 2; ++j)
            for (int o = -4; o <= 4; ++o) ab[6 + o + j * 11] = cab[WS_CL_KV + o + j * WS_CL_LDAB];
        free(cab);
    }
    PyBuffer_Release(&bd);
    PyBuffer_Release(&ba);
    PyBuffer_Release(&bb);
    return PyLong_FromLong(info);
}

/* _resolves(): of the Newton steps since the last _phase_times(), those solved with kept band factors */
/* _band_43c(ab, b, b2, j4, compact): the not-a-knot layout's band system (N = len(b) unknowns, ab N * 12
   doubles in dgbsv storage, kl 4, ku 3) factored and solved in place with b, then b2 solved with the factors
   kept (the chord step), by symspiral_band_fixed43s (compact false) or by symspiral_band_43c on its compact
   storage (the band copied there and back: its entries at i - j = -4 .. 3 in the compact columns, the rest
   left as given); returns the factorization's info.  For the tests: both give the same doubles. */
static PyObject *ws_py_band_43c(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5) { PyErr_SetString(PyExc_TypeError, "_band_43c(ab, b, b2, j4, compact)"); return NULL; }
    const Py_ssize_t j4 = PyLong_AsSsize_t(args[3]);
    const int compact = PyObject_IsTrue(args[4]);
    if ((j4 == -1 && PyErr_Occurred()) || compact < 0) return NULL;
    Py_buffer bb, b2, ba;
    if (PyObject_GetBuffer(args[1], &bb, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) return NULL;
    const Py_ssize_t N = bb.len / (Py_ssize_t)sizeof(double);
    if (ws_buf(args[2], &b2, 1, 8, N, "b2")) { PyBuffer_Release(&bb); return NULL; }
    if (ws_buf(args[0], &ba, 1, 8, N * 12, "ab")) { PyBuffer_Release(&b2); PyBuffer_Release(&bb); return NULL; }
    PyObject *ret = NULL;
    double *ab = (double *)ba.buf, *cab = NULL;
    unsigned char *piv = (unsigned char *)malloc((size_t)(N > 0 ? N : 1));
    if (!piv) { PyErr_NoMemory(); goto done; }
    if (j4 <= 0 || (compact && symspiral_43c_t(N, j4) < SYMSPIRAL_43C_MIN)) {
        PyErr_SetString(PyExc_ValueError, "_band_43c: j4 > 0, and for the compact storage j4 and N - 8 >= 16");
        goto done;
    }
    int info;
    if (!compact) {
        info = symspiral_band_fixed43s(N, j4, ab, (double *)bb.buf, piv);
        if (!info) symspiral_band_fixed43s_resolve(N, j4, ab, piv, (double *)b2.buf);
    } else {
        const int64_t T = symspiral_43c_t(N, j4);
        cab = (double *)malloc((size_t)symspiral_43c_size(N, j4) * sizeof(double));
        if (!cab) { PyErr_NoMemory(); goto done; }
        for (Py_ssize_t j = 0; j < N; ++j) {
            const int full = j < SYMSPIRAL_43C_H || j >= T;
            for (int o = full ? -7 : -4; o <= (full ? 4 : 3); ++o) cab[symspiral_43c_at(j + o, j, T)] = ab[7 + o + j * 12];
        }
        info = symspiral_band_43c(N, j4, cab, (double *)bb.buf, piv);
        if (!info) symspiral_band_43c_resolve(N, j4, cab, piv, (double *)b2.buf);
        for (Py_ssize_t j = 0; j < N; ++j) {
            const int full = j < SYMSPIRAL_43C_H || j >= T;
            for (int o = full ? -7 : -4; o <= (full ? 4 : 3); ++o) ab[7 + o + j * 12] = cab[symspiral_43c_at(j + o, j, T)];
        }
    }
    ret = PyLong_FromLong(info);
done:
    free(cab);
    free(piv);
    PyBuffer_Release(&ba);
    PyBuffer_Release(&b2);
    PyBuffer_Release(&bb);
    return ret;
}

static PyObject *ws_py_resolves(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self; (void)args; (void)nargs;
    return PyLong_FromLongLong((long long)g_count[2]);
}

/* _nak_start_hook([spans, reject]): the not-a-knot start's threshold (spans) and the forced fall-back to
   the cubic's start (reject), for the tests; returns the values before */
static PyObject *ws_py_nak_start_hook(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    PyObject *r = Py_BuildValue("(Li)", (long long)g_nak_start_spans, g_nak_start_reject);
    if (!r || nargs == 0) return r;
    if (nargs != 2) { Py_DECREF(r); PyErr_SetString(PyExc_TypeError, "_nak_start_hook(spans, reject)"); return NULL; }
    const long long k = PyLong_AsLongLong(args[0]);
    const int rej = PyObject_IsTrue(args[1]);
    if ((k == -1 && PyErr_Occurred()) || rej < 0) { Py_DECREF(r); return NULL; }
    g_nak_start_spans = k < 2 ? 2 : (int64_t)k;
    g_nak_start_reject = rej;
    return r;
}

/* _watch_hook([on]): whether ws_newton's early stop on the open mixed run's stall is on;
   with an argument, set it.  Returns the value before (tests) */
static PyObject *ws_py_watch_hook(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    const int before = g_watch_on;
    if (nargs > 1) { PyErr_SetString(PyExc_TypeError, "_watch_hook([on])"); return NULL; }
    if (nargs == 1) {
        const int on = PyObject_IsTrue(args[0]);
        if (on < 0) return NULL;
        g_watch_on = on;
    }
    return PyBool_FromLong(before);
}

/* span_turning(a, b, L, samples, out): the heading's total variation over each span (radians), from
   samples + 1 points t = k / samples of ws_heading; a, b, L, out: m doubles each (the loop check's cheap
   figure, symspiral.diagnostics.span_turning's, without the chord) */
static PyObject *ws_py_span_turning(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "span_turning takes 5 arguments");
        return NULL;
    }
    Py_ssize_t samples = PyLong_AsSsize_t(args[3]);
    if (PyErr_Occurred()) return NULL;
    if (samples < 1) { PyErr_SetString(PyExc_ValueError, "samples must be >= 1"); return NULL; }
    Py_buffer ba, bb, bl, bo;
    if (PyObject_GetBuffer(args[4], &bo, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) return NULL;
    Py_ssize_t m = bo.len / 8;
    int got = 1;
    PyObject *ret = NULL;
    if (ws_buf(args[0], &ba, 0, 8, m, "a") == 0) got = 2; else goto done;
    if (ws_buf(args[1], &bb, 0, 8, m, "b") == 0) got = 3; else goto done;
    if (ws_buf(args[2], &bl, 0, 8, m, "L") == 0) got = 4; else goto done;
    {
        const double *a = (const double *)ba.buf, *b = (const double *)bb.buf, *L = (const double *)bl.buf;
        double *o = (double *)bo.buf;
        for (Py_ssize_t i = 0; i < m; ++i) {
            double prev = 0.0, var = 0.0, h;
#ifdef WS_HEADING_POLY
            if (ws_heading_monotone(a[i], b[i], L[i])) { /* the samples' sum telescopes */
                ws_heading(1.0, a[i], b[i], L[i], &h);
                o[i] = fabs(h);
                continue;
            }
#endif
            for (Py_ssize_t k = 1; k <= samples; ++k) {
                ws_heading((double)k / (double)samples, a[i], b[i], L[i], &h);
                var += fabs(h - prev);
                prev = h;
            }
            o[i] = var;
        }
    }
    ret = Py_None;
    Py_INCREF(ret);
done:
    if (got >= 4) PyBuffer_Release(&bl);
    if (got >= 3) PyBuffer_Release(&bb);
    if (got >= 2) PyBuffer_Release(&ba);
    PyBuffer_Release(&bo);
    return ret;
}

/* span(X, out): the span kernel on the rows X (7, m) = (a, b, L, theta_a, theta_b, dx, dy), C-contiguous;
   out (18, m): residuals (3), then the Jacobian (3 x 5, row-major) -- the rows ws_evaluate scales */
static PyObject *ws_py_span(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 2 && nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "span takes 2 or 3 arguments");
        return NULL;
    }
    const int rows = nargs == 3 ? PyObject_IsTrue(args[2]) : 0; /* ws_span_rows: the 3 residual rows alone */
    if (rows < 0) return NULL;
#ifndef WS_TRIAL_ROWS
    if (rows) {
        PyErr_SetString(PyExc_TypeError, "span: this module has no rows kernel");
        return NULL;
    }
#endif
    Py_buffer bx, bo;
    if (PyObject_GetBuffer(args[0], &bx, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    Py_ssize_t m = bx.len / (7 * 8);
    if (ws_buf(args[1], &bo, 1, 8, (rows ? 3 : 18) * m, "out") < 0) { PyBuffer_Release(&bx); return NULL; }
    const double *X = (const double *)bx.buf;
#ifdef WS_TRIAL_ROWS
    if (m > 0 && rows)
        ws_span_rows(1, m, X, 0, 1, X + m, 0, 1, X + 2 * m, 0, 1, X + 3 * m, 0, 1, X + 4 * m, 0, 1, X + 5 * m, 0, 1,
                     X + 6 * m, 0, 1, (double *)bo.buf);
    else
#endif
    if (m > 0)
        ws_span(1, m, X, 0, 1, X + m, 0, 1, X + 2 * m, 0, 1, X + 3 * m, 0, 1, X + 4 * m, 0, 1, X + 5 * m, 0, 1,
                X + 6 * m, 0, 1, (double *)bo.buf);
    PyBuffer_Release(&bo);
    PyBuffer_Release(&bx);
    Py_RETURN_NONE;
}

static PyMethodDef ws_methods[] = {
    {"_bordered_solve", (PyCFunction)(void (*)(void))ws_py_bordered_solve, METH_FASTCALL,
     "_bordered_solve(ab, bd, b, full): the closed layout's bordered band solve, full width or its extents (tests)."},
    {"_band_43c", (PyCFunction)(void (*)(void))ws_py_band_43c, METH_FASTCALL,
     "_band_43c(ab, b, b2, j4, compact): the not-a-knot layout's band solve and a second right-hand side, dgbsv storage or compact (tests)."},
    {"_phase_times", (PyCFunction)(void (*)(void))ws_py_phase_times, METH_FASTCALL,
     "_phase_times([on]): CPU seconds per phase (checks, cubic start, rows, Newton), evaluations and Newton steps since the last call, then reset; on: whether to time."},
    {"_resolves", (PyCFunction)(void (*)(void))ws_py_resolves, METH_FASTCALL,
     "_resolves(): the Newton steps since the last _phase_times() solved with kept band factors (no LU)."},
    {"_nak_start_hook", (PyCFunction)(void (*)(void))ws_py_nak_start_hook, METH_FASTCALL,
     "_nak_start_hook([spans, reject]): the not-a-knot start's threshold in spans and a forced fall-back to the cubic's start (tests); returns the values before."},
    {"_watch_hook", (PyCFunction)(void (*)(void))ws_py_watch_hook, METH_FASTCALL,
     "_watch_hook([on]): whether the Newton's early stop on the open mixed run's stall is on (tests); returns the value before."},
    {"solve_many", (PyCFunction)(void (*)(void))ws_py_solve_many, METH_FASTCALL, "Solve many splines."},
    {"solve_stack", (PyCFunction)(void (*)(void))ws_py_solve_stack, METH_FASTCALL,
     "solve_stack(points, mult, end_mode, a0, a1, c_int, c_val, tol, maxiter, u, info, resid, hist, rowpar): a stack of sets of one length, framed and solved (see the source)."},
    {"build_splines", (PyCFunction)(void (*)(void))ws_py_build_splines, METH_FASTCALL,
     "build_splines(cls, names, values, each, out, where): a batch's result objects (see the source)."},
    {"stack_points", (PyCFunction)(void (*)(void))ws_py_stack_points, METH_FASTCALL,
     "stack_points(sets, ndarray, float64, out) -> bool: a list of (n1, 2) float64 arrays copied into out (see the source)."},
    {"row_tuples", (PyCFunction)(void (*)(void))ws_py_row_tuples, METH_FASTCALL,
     "row_tuples(values, lengths, rows): a tuple of each row's first values (see the source)."},
    {"solve_one", (PyCFunction)(void (*)(void))ws_py_solve_one, METH_FASTCALL, "Solve one spline."},
#ifdef WS_MIXED
    {"solve_mixed", (PyCFunction)(void (*)(void))ws_py_solve_mixed, METH_FASTCALL,
     "solve_mixed(points, sign, end_mode, skip, c_int, c_val, tol, maxiter, u, hist, rowpar): solve_one of log-spiral and clothoid spans (see the source)."},
#endif
    {"thin", (PyCFunction)(void (*)(void))ws_py_thin, METH_FASTCALL,
     "thin(points, closed, tol, maxiter, out): interpolate(points) or a closed contour in one call (see the source)."},
    {"span", (PyCFunction)(void (*)(void))ws_py_span, METH_FASTCALL,
     "span(X, out[, rows]): the span kernel on rows X (7, m): residuals and Jacobian (18, m); rows: the residuals (3, m) alone."},
    {"span_turning", (PyCFunction)(void (*)(void))ws_py_span_turning, METH_FASTCALL,
     "span_turning(a, b, L, samples, out): the heading's total variation over each span."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef ws_module = {PyModuleDef_HEAD_INIT, WS_MODULE_NAME_STR, NULL, -1, ws_methods};

PyMODINIT_FUNC WS_INIT_FUNC(void)
{
    PyObject *m = PyModule_Create(&ws_module);
    if (m && PyModule_AddStringConstant(m, "build_key", WS_BUILD_KEY) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
