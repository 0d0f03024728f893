/* The span kernel ws_span of a family whose chord has no closed form: the chord and its Jacobian by
   composite Gauss-Legendre quadrature of the derived integrand, inside C.  Included (expanded) by
   the generated kernels of such a family after the functions it calls:
       ws_node(t, a, b, L, out[9])    g = L (cos th, sin th) at t, dg/d(a, b, L) (2 x 3, row-major), th(t)
       ws_node_g(t, a, b, L, out[2])  g alone
       ws_end(a, b, L, out[4])        th(1) and its derivatives with respect to (a, b, L)
   and the rules WS_Q16_X/W, WS_Q8_X/W, WS_Q4_X/W (numpy's leggauss(16), (8) and (4) mapped to [0, 1]).

   Panels per span: one to start, doubled up to 64; then meshes graded geometrically towards both ends
   (ws_grade); then doubled up to WS_MAX_PANELS, until a level is accepted.  A level is accepted when the
   predicted error of its 16-node sums is below u = 2^-53 of the chord (WS_ACCEPT; of a quarter of the
   span length where the chord is shorter, as the general path's rule; a fraction of the residual on an
   inexact Newton step's trials far from the solution: ws_quad_target), and the heading,
   sampled at the 16-node nodes, turns by at most 4 radians per panel (so the rules cannot agree by
   accident on an unresolved integrand).  The prediction assumes no law of convergence of its own: on
   each panel the 4-, 8- and 16-node rules give e8 = |Q16 - Q8| and e4 = |Q16 - Q4|, the observed
   contraction r = e8 / e4 of the error from 4 to 8 nodes is taken for the step from 8 to 16 nodes,
   and the panel's 16-node error is predicted e8 r (at most e8).  For an integrand analytic around the
   panel (error rho^(-2n)) the true error e8 r^2 is below that; near a singularity just past the span's
   end (a radius root, where the curvature nearly blows up: lac, declared radius families) the
   contraction is slow and the rule agreeing 8- and 16-node sums to 1e-9 of the chord had accepted
   16-node errors of 1e-14 of it (146 u: the verdict's 55.7 u T, tests/test_quadrature_acceptance.py).
   A panel whose 8-node (or 4-node) sum already agrees with its 16-node one to the sums' rounding
   (WS_NOISE h |L|) adds nothing, and in the first case takes no 4-node sum (the gentle spans of dense
   samples: the cost of the prediction only where it is needed).  The panels' sums are added compensated (Neumaier), so
   thousands of panels add no more than one rounding.  A span past WS_MAX_PANELS, or with a non-finite
   chord, gets NaN residuals: the line search rejects such a trial step, and at the start the caller
   takes the general path, which names the span (symspiral.codegen.kernels.MAX_PANELS) or grades its
   mesh towards the root (evaluation.graded_nodes).

   A polynomial heading (the kernels define WS_HEADING_POLY, its degree m in t, and
       ws_hcoef(a, b, L, out[m + 1])  th(t) - th(0) = sum_k c_k s^k,  s = 2t - 1,
   the tables WS_QN_X/W: the n-node rules mapped to [0, 1] for n = 1 .. WS_QN_MAX, rule n at n(n-1)/2,
   and WS_QB_R/C/D: for each radius rho_j of a few Bernstein ellipses, R_j = (rho_j + 1/rho_j)/2,
   C_j = ln(32/15) - ln(rho_j^2 - 1) - ln(eps), D_j = 2 ln rho_j, eps = 2^-63: whole_solve._BOUND_EPS)
   takes one rule whose error is bounded a priori, before any node is evaluated: on the ellipse E_rho around [0, 1] (in s, foci -1
   and 1) |s| <= R, so |th(z) - th(t_mid)| <= S = sum_{k>=1} |c_k| R^k, and |L exp(i th)| <= L e^S since
   th is real on the real axis; the (n + 1)-node Gauss-Legendre error of a function analytic in E_rho
   and bounded there by M is at most (64/15) M rho^(-2n) / (rho^2 - 1) on [-1, 1] (Trefethen,
   Approximation Theory and Approximation Practice, Theorem 19.3), half that on [0, 1].  So n + 1 nodes
   with n >= (S + C_j) / D_j for some j give an error below eps L, far below the rows' rounding
   (u = 2^-53 of L).  Spans whose bound asks for more than WS_QN_MAX nodes take the panels above. */

#define WS_MAX_PANELS 4096
/* a level's predicted error (below) against the chord: 2^-53 = u, the rows' unit roundoff.  The verdict
   (symspiral.verify) passes a chord row at |f_i| <= 4 u T_i with T_i >= 1 + |dx|/c (rows divided by the
   chord c) and the finish stops the double rows near 1 u T_i, so a truncation of at most u of the chord
   keeps the exact rows within the bound (a 1e-14 error was 60 u T and more) */
#define WS_ACCEPT 1.1102230246251565e-16
/* the panel sums' rounding: terms of w h |L| at most, adding up to h |L|: up to 16 eps h |L| (eps = 2^-52).
   A panel whose 8- (or 4-) and 16-node sums agree to that has its 16-node error below theirs, itself at
   that rounding: it adds nothing to the prediction.  Not less: a difference of rounding alone, taken for
   an error, adds up over the P panels to eps |L| and more, above the acceptance at any P (seen: spans of
   the lac:2 fits doubled to 4,096 panels, the fits 3.5 times slower, at a threshold of 4 eps h |L|) */
#define WS_NOISE 3.552713678800501e-15
#define WS_PANEL_TURN 4.0
/* the level's target against the chord, per thread (the batch solves on threads): WS_ACCEPT unless the
   engine's Newton loop asks for less on a far iterate's trial evaluations (ws_newton: an inexact Newton
   step, the target a small fraction of the iterate's residual), and WS_ACCEPT again for every evaluation
   whose rows are judged (convergence, polish, finish, the reported residual) */
#if defined(_MSC_VER)
#define WS_QUAD_TLS __declspec(thread)
#else
#define WS_QUAD_TLS __thread
#endif
#define WS_QUAD_TARGET 1
static WS_QUAD_TLS double ws_quad_target = WS_ACCEPT;
/* set when a span's level was accepted above u of its chord (the looser target used); the engine clears it
   before each evaluation, so an evaluation whose spans all met u (a priori rules, gentle spans) counts as
   one at u and needs no second one */
static WS_QUAD_TLS int ws_quad_loose = 0;

#ifdef WS_HEADING_POLY
/* the fewest nodes (at most WS_QN_MAX) of one rule with the a priori bound below eps L; 0 when none */
static int ws_poly_order(double a, double b, double L)
{
    double c[WS_HEADING_POLY + 1];
    ws_hcoef(a, b, L, c);
    double best = INFINITY;
    for (int j = 0; j < WS_QB_COUNT; ++j) {
        double S = 0.0, Rk = 1.0;
        for (int k = 1; k <= WS_HEADING_POLY; ++k) {
            Rk *= WS_QB_R[j];
            S += fabs(c[k]) * Rk;
        }
        const double n = (S + WS_QB_C[j]) / WS_QB_D[j];
        if (n < best) best = n;
    }
    if (!(best <= (double)(WS_QN_MAX - 1))) return 0; /* also a NaN coefficient */
    const int n = (int)ceil(best);
    return (n < 0 ? 0 : n) + 1; /* nodes: one more than the theorem's n */
}

/* whether th is monotone on the span: th'(s) = sum_k k c_k s^(k-1) keeps the sign of c_1 on [-1, 1]
   when |c_1| exceeds sum_{k>=2} k |c_k| (with a margin for the coefficients' rounding); then the
   sampled total variation of span_turning is |th(1) - th(0)| */
static int ws_heading_monotone(double a, double b, double L)
{
    double c[WS_HEADING_POLY + 1];
    ws_hcoef(a, b, L, c);
    double rest = 0.0;
    for (int k = 2; k <= WS_HEADING_POLY; ++k) rest += (double)k * fabs(c[k]);
    return fabs(c[1]) > (1.0 + 1e-12) * rest;
}
#endif

#define WS_GRADE_LEVEL 6 /* uniform levels 1 .. 64 panels first */
#define WS_GRADE_STEP 8
#define WS_GRADE_COUNT 6 /* graded meshes J = 8 .. 48 */
/* breakpoint k (0 .. 2 J) of the mesh graded towards both ends */
static double ws_grade(int64_t k, int J)
{
    if (k == 0) return 0.0;
    if (k <= J) return ldexp(1.0, (int)(k - J - 1));
    if (k < 2 * J) return 1.0 - ldexp(1.0, (int)(J - k - 1));
    return 1.0;
}

/* chord z (2) and dz (2 x 3: d/d(a, b, L), row-major) of the canonical span; 0, or -1 when not resolved */
static int ws_chord(double a, double b, double L, double phi1, double *z, double *dz)
{
    double o[9], g[2];
#ifdef WS_HEADING_POLY
    const int nq = ws_poly_order(a, b, L);
    if (nq) {
        const double *X = WS_QN_X + nq * (nq - 1) / 2, *W = WS_QN_W + nq * (nq - 1) / 2;
        double zx = 0.0, zy = 0.0, d[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (int k = 0; k < nq; ++k) {
            ws_node(X[k], a, b, L, o);
            zx += W[k] * o[0];
            zy += W[k] * o[1];
            for (int c = 0; c < 6; ++c) d[c] += W[k] * o[2 + c];
        }
        if (!isfinite(zx + zy)) return -1;
        z[0] = zx;
        z[1] = zy;
        for (int c = 0; c < 6; ++c) dz[c] = d[c];
        return 0;
    }
#endif
    /* uniform levels up to 2^WS_GRADE_LEVEL panels, then meshes graded geometrically towards both ends
       (J = WS_GRADE_STEP, 2 WS_GRADE_STEP, ..: breakpoints 2^-J .. 1/2 and 1 - 2^-2 .. 1 - 2^-J, 2 J
       panels, each as wide as its distance from the nearer end: a radius root just past an end is
       resolved on panels shrinking towards it, as the general path grades its spans), then the uniform
       levels above */
    for (int64_t lev = 0;; ++lev) {
        int64_t P;
        int J = 0;
        if (lev <= WS_GRADE_LEVEL) P = (int64_t)1 << lev;
        else if (lev <= WS_GRADE_LEVEL + WS_GRADE_COUNT) {
            J = WS_GRADE_STEP * (int)(lev - WS_GRADE_LEVEL);
            P = 2 * J;
        } else P = (int64_t)1 << (lev - WS_GRADE_COUNT);
        if (P > WS_MAX_PANELS) break;
        const double hu = 1.0 / (double)P;
        double zx = 0.0, zy = 0.0, d[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, pred = 0.0;
        double cx = 0.0, cy = 0.0; /* the panels' sum compensated (Neumaier): 1,024 panels summed plainly
                                      were seen 10 u of the chord off, their quadrature exact */
        double var = 0.0, prev = 0.0;
        int steep = 0; /* a graded panel turning by more than WS_PANEL_TURN (its own variation) */
        for (int64_t p = 0; p < P; ++p) {
            const double var0 = var;
            double t0 = (double)p * hu, h = hu;
            if (J) { /* panel p of the graded mesh: [ws_grade(p), ws_grade(p + 1)] */
                t0 = ws_grade(p, J);
                h = ws_grade(p + 1, J) - t0;
            }
            double px = 0.0, py = 0.0, qx = 0.0, qy = 0.0, rx = 0.0, ry = 0.0;
            for (int k = 0; k < 16; ++k) {
                ws_node(t0 + h * WS_Q16_X[k], a, b, L, o);
                const double w = h * WS_Q16_W[k];
                px += w * o[0];
                py += w * o[1];
                for (int c = 0; c < 6; ++c) d[c] += w * o[2 + c];
                var += fabs(o[8] - prev);
                prev = o[8];
            }
            if (J && var - var0 > WS_PANEL_TURN) steep = 1;
            for (int k = 0; k < 8; ++k) {
                ws_node_g(t0 + h * WS_Q8_X[k], a, b, L, g);
                const double w = h * WS_Q8_W[k];
                qx += w * g[0];
                qy += w * g[1];
            }
            double sx = zx + px, sy = zy + py;
            cx += fabs(zx) >= fabs(px) ? (zx - sx) + px : (px - sx) + zx;
            cy += fabs(zy) >= fabs(py) ? (zy - sy) + py : (py - sy) + zy;
            zx = sx;
            zy = sy;
            /* the panel's predicted 16-node error: e8 r, r = e8 / e4 (at most 1); none where the 8-node
               sum already agrees with the 16-node one to the panel sums' rounding; e8 itself where the
               4-node sum agrees with the 16-node one but the 8-node does not (an agreement by accident:
               no rate to read) */
            const double e8 = fmax(fabs(px - qx), fabs(py - qy));
            if (!(e8 <= WS_NOISE * h * fabs(L))) {
                for (int k = 0; k < 4; ++k) {
                    ws_node_g(t0 + h * WS_Q4_X[k], a, b, L, g);
                    const double w = h * WS_Q4_W[k];
                    rx += w * g[0];
                    ry += w * g[1];
                }
                const double e4 = fmax(fabs(px - rx), fabs(py - ry));
                pred += (e4 <= WS_NOISE * h * fabs(L) || !(e8 < e4)) ? e8 : e8 * (e8 / e4);
            }
        }
        zx += cx;
        zy += cy;
        var += fabs(phi1 - prev);
        if (!isfinite(zx + zy + pred + var)) return -1;
        double scale = fabs(zx) > fabs(zy) ? fabs(zx) : fabs(zy);
        if (scale < 0.25 * fabs(L)) scale = 0.25 * fabs(L);
        if (pred <= ws_quad_target * scale && var <= WS_PANEL_TURN * (double)P && !steep) {
            /* a level looser than u (an inexact Newton trial) has few panels, whose nodes stay far from the
               span's ends: the integrand at both ends, so that a radius root just inside the span (a curve
               not defined there: a non-finite integrand) still gives NaN rows, as the panels at u would */
            if (ws_quad_target > WS_ACCEPT) {
                if (pred > WS_ACCEPT * scale) ws_quad_loose = 1;
                double g0[2], g1[2];
                ws_node_g(0.0, a, b, L, g0);
                ws_node_g(1.0, a, b, L, g1);
                if (!isfinite(g0[0] + g0[1] + g1[0] + g1[1])) return -1;
            }
            z[0] = zx;
            z[1] = zy;
            for (int c = 0; c < 6; ++c) dz[c] = d[c];
            return 0;
        }
    }
    return -1;
}

static void ws_span(int64_t rows, int64_t cols,
    const double *restrict p_a, int64_t r_a, int64_t c_a,
    const double *restrict p_b, int64_t r_b, int64_t c_b,
    const double *restrict p_L, int64_t r_L, int64_t c_L,
    const double *restrict p_ta, int64_t r_ta, int64_t c_ta,
    const double *restrict p_tb, int64_t r_tb, int64_t c_tb,
    const double *restrict p_dx, int64_t r_dx, int64_t c_dx,
    const double *restrict p_dy, int64_t r_dy, int64_t c_dy,
    double *restrict out)
{
    const int64_t M = rows * cols;
    for (int64_t i = 0; i < rows; ++i)
        for (int64_t j = 0; j < cols; ++j) {
            const double a = p_a[i * r_a + j * c_a], b = p_b[i * r_b + j * c_b], L = p_L[i * r_L + j * c_L];
            const double ta = p_ta[i * r_ta + j * c_ta], tb = p_tb[i * r_tb + j * c_tb];
            const double dx = p_dx[i * r_dx + j * c_dx], dy = p_dy[i * r_dy + j * c_dy];
            const int64_t q = i * cols + j;
            double e[4], z[2], dz[6];
            ws_end(a, b, L, e);
            if (ws_chord(a, b, L, e[0], z, dz)) {
                for (int k = 0; k < 18; ++k) out[k * M + q] = NAN;
                continue;
            }
            const double c = cos(ta), s = sin(ta);
            out[0 * M + q] = c * z[0] - s * z[1] - dx;
            out[1 * M + q] = s * z[0] + c * z[1] - dy;
            out[2 * M + q] = ta + e[0] - tb;
            for (int k = 0; k < 3; ++k) {
                out[(3 + k) * M + q] = c * dz[k] - s * dz[3 + k];   /* row 0: d/d(a, b, L) */
                out[(8 + k) * M + q] = s * dz[k] + c * dz[3 + k];   /* row 1 */
                out[(13 + k) * M + q] = e[1 + k];                   /* row 2 */
            }
            out[6 * M + q] = -s * z[0] - c * z[1];                  /* d/d theta_a */
            out[7 * M + q] = 0.0;                                   /* d/d theta_b */
            out[11 * M + q] = c * z[0] - s * z[1];
            out[12 * M + q] = 0.0;
            out[16 * M + q] = 1.0;
            out[17 * M + q] = -1.0;
        }
}
