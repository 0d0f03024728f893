/* The span kernel ws_span of a family whose chord has no closed form: the chord and its Jacobian by
   composite Gauss-Legendre quadrature of the derived integrand, inside C.  Included (expanded) by
   the generated kernels of such a family after the functions it calls:
       ws_node(t, a, b, L, out[9])    g = L (cos th, sin th) at t, dg/d(a, b, L) (2 x 3, row-major), th(t)
       ws_node_g(t, a, b, L, out[2])  g alone
       ws_end(a, b, L, out[4])        th(1) and its derivatives with respect to (a, b, L)
   and the rules WS_Q16_X/W, WS_Q8_X/W (numpy's leggauss(16) and leggauss(8) mapped to [0, 1]).

   Panels per span: one to start; a level is accepted when the 8-node rule on the same panels agrees
   with the 16-node rule to 1e-9 of the chord (for an analytic integrand the n-node error falls like
   r^(-2n), so the 16-node error is then of the order of the square of that, below 1e-16 of the chord)
   and the heading, sampled at the 16-node nodes, turns by at most 4 radians per panel (so the two
   rules cannot agree by accident on an unresolved integrand); otherwise the panels are doubled, up
   to WS_MAX_PANELS.  A span past that, or with a non-finite chord, gets NaN residuals: the line
   search rejects such a trial step, and at the start the caller takes the general path, which names
   the span (symspiral.codegen.kernels.MAX_PANELS). */

#define WS_MAX_PANELS 4096
#define WS_AGREE 1e-9
#define WS_PANEL_TURN 4.0

/* chord z (2) and dz (2 x 3: d/d(a, b, L), row-major) of the canonical span; 0, or -1 when not resolved */
static int ws_chord(double a, double b, double L, double phi1, double *z, double *dz)
{
    double o[9], g[2];
    for (int64_t P = 1; P <= WS_MAX_PANELS; P *= 2) {
        const double h = 1.0 / (double)P;
        double zx = 0.0, zy = 0.0, d[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, ex = 0.0, ey = 0.0;
        double var = 0.0, prev = 0.0;
        for (int64_t p = 0; p < P; ++p) {
            const double t0 = (double)p * h;
            for (int k = 0; k < 16; ++k) {
                ws_node(t0 + h * WS_Q16_X[k], a, b, L, o);
                const double w = h * WS_Q16_W[k];
                zx += w * o[0];
                zy += w * o[1];
                for (int c = 0; c < 6; ++c) d[c] += w * o[2 + c];
                var += fabs(o[8] - prev);
                prev = o[8];
            }
            for (int k = 0; k < 8; ++k) {
                ws_node_g(t0 + h * WS_Q8_X[k], a, b, L, g);
                const double w = h * WS_Q8_W[k];
                ex += w * g[0];
                ey += w * g[1];
            }
        }
        var += fabs(phi1 - prev);
        if (!isfinite(zx + zy + ex + ey + var)) return -1;
        const double scale = fabs(zx) > fabs(zy) ? fabs(zx) : fabs(zy);
        const double err = fabs(zx - ex) > fabs(zy - ey) ? fabs(zx - ex) : fabs(zy - ey);
        if (err <= WS_AGREE * scale && var <= WS_PANEL_TURN * (double)P) {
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
