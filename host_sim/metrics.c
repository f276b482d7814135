/* Metrics; see metrics.h. */
#include "metrics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

met_step_t met_step(const double *y, size_t i0, size_t i1, double y0,
                    double target, double frac, double steady_s, double rate_hz)
{
    met_step_t m = {-1.0, 0.0, 0.0, 0.0};
    const double step = target - y0;
    const double sgn = step >= 0.0 ? 1.0 : -1.0;
    const double level = y0 + frac * step;
    for (size_t i = i0; i < i1; ++i) {
        if (sgn * (y[i] - level) >= 0.0) {
            m.rise_s = (double)(i - i0) / rate_hz;
            break;
        }
    }
    double peak = 0.0;
    for (size_t i = i0; i < i1; ++i) {
        const double beyond = sgn * (y[i] - target);
        if (beyond > peak) {
            peak = beyond;
        }
    }
    m.overshoot = step != 0.0 ? peak / fabs(step) : 0.0;
    size_t ns = (size_t)(steady_s * rate_hz);
    size_t s0 = (i1 > i0 + ns) ? i1 - ns : i0;
    double lo = INFINITY, hi = -INFINITY, err = 0.0;
    for (size_t i = s0; i < i1; ++i) {
        const double e = fabs(target - y[i]);
        if (e > err) {
            err = e;
        }
        lo = y[i] < lo ? y[i] : lo;
        hi = y[i] > hi ? y[i] : hi;
    }
    m.steady_err = err;
    m.steady_pp = (i1 > s0) ? hi - lo : 0.0;
    return m;
}

double met_max_abs_diff(const double *a, const double *b, size_t i0, size_t i1)
{
    double m = 0.0;
    for (size_t i = i0; i < i1; ++i) {
        const double d = fabs(a[i] - b[i]);
        m = d > m ? d : m;
    }
    return m;
}

double met_max(const double *y, size_t i0, size_t i1)
{
    double m = -INFINITY;
    for (size_t i = i0; i < i1; ++i) {
        m = y[i] > m ? y[i] : m;
    }
    return m;
}

double met_min(const double *y, size_t i0, size_t i1)
{
    double m = INFINITY;
    for (size_t i = i0; i < i1; ++i) {
        m = y[i] < m ? y[i] : m;
    }
    return m;
}

typedef struct {
    double b0, b1, b2, a1, a2;
} sos_t;

static void s_sos_pass(const sos_t *c, double *y, size_t n, int reverse)
{
    /* Start in the steady state of the first sample (no edge transient). */
    const size_t first = reverse ? n - 1 : 0;
    double x1 = y[first], x2 = y[first], y1 = y[first], y2 = y[first];
    for (size_t k = 0; k < n; ++k) {
        const size_t i = reverse ? n - 1 - k : k;
        const double x = y[i];
        const double v = c->b0 * x + c->b1 * x1 + c->b2 * x2 - c->a1 * y1 - c->a2 * y2;
        x2 = x1;
        x1 = x;
        y2 = y1;
        y1 = v;
        y[i] = v;
    }
}

int met_zero_phase(double *y, size_t n, double wc_rad_s, double rate_hz)
{
    const double pi = 3.14159265358979323846;
    if (y == NULL || n < 2 || !(wc_rad_s > 0.0) || !(rate_hz > 0.0) ||
        wc_rad_s >= pi * rate_hz) {
        return -1;
    }
    const double k = tan(wc_rad_s / (2.0 * rate_hz));
    const double q[2] = {1.0 / (2.0 * cos(pi / 8.0)), 1.0 / (2.0 * cos(3.0 * pi / 8.0))};
    sos_t sos[2];
    for (int s = 0; s < 2; ++s) {
        const double norm = 1.0 / (1.0 + k / q[s] + k * k);
        sos[s].b0 = k * k * norm;
        sos[s].b1 = 2.0 * sos[s].b0;
        sos[s].b2 = sos[s].b0;
        sos[s].a1 = 2.0 * (k * k - 1.0) * norm;
        sos[s].a2 = (1.0 - k / q[s] + k * k) * norm;
    }
    /* Point-symmetric reflection, 30/wc long, so ramps at the ends pass. */
    size_t pad = (size_t)(30.0 / wc_rad_s * rate_hz);
    if (pad > n - 1) {
        pad = n - 1;
    }
    const size_t m = n + 2 * pad;
    double *buf = malloc(m * sizeof *buf);
    if (buf == NULL) {
        return -1;
    }
    for (size_t i = 0; i < pad; ++i) {
        buf[pad - 1 - i] = 2.0 * y[0] - y[i + 1];
        buf[pad + n + i] = 2.0 * y[n - 1] - y[n - 2 - i];
    }
    memcpy(buf + pad, y, n * sizeof *y);
    for (int s = 0; s < 2; ++s) {
        s_sos_pass(&sos[s], buf, m, 0);
    }
    for (int s = 0; s < 2; ++s) {
        s_sos_pass(&sos[s], buf, m, 1);
    }
    memcpy(y, buf + pad, n * sizeof *y);
    free(buf);
    return 0;
}

long met_slope_sign_changes(const double *y, size_t i0, size_t i1, double eps)
{
    long changes = 0;
    int last = 0;
    for (size_t i = i0 + 1; i < i1; ++i) {
        const double d = y[i] - y[i - 1];
        const int s = d > eps ? 1 : (d < -eps ? -1 : 0);
        if (s != 0) {
            if (last != 0 && s != last) {
                ++changes;
            }
            last = s;
        }
    }
    return changes;
}

long met_reversals(const double *y, size_t i0, size_t i1, double h)
{
    /* A reversal is counted when y moves back by more than h from the
     * extreme it reached since the previous reversal (hysteresis h keeps
     * one-LSB dither from counting as chatter). */
    if (i1 <= i0) {
        return 0;
    }
    long n = 0;
    int dir = 0;
    const double y0 = y[i0];
    double ext = y0;
    for (size_t i = i0 + 1; i < i1; ++i) {
        if (dir == 0) {
            if (y[i] > y0 + h || y[i] < y0 - h) {
                dir = y[i] > y0 ? 1 : -1;
                ext = y[i];
            }
        } else if (dir == 1) {
            if (y[i] > ext) {
                ext = y[i];
            } else if (y[i] < ext - h) {
                dir = -1;
                ext = y[i];
                ++n;
            }
        } else {
            if (y[i] < ext) {
                ext = y[i];
            } else if (y[i] > ext + h) {
                dir = 1;
                ext = y[i];
                ++n;
            }
        }
    }
    return n;
}
