/* The thesis's plant (docs/plant.md): per wire F = G(P + H X) (eq. 7.5-7.6) with
 * G(s) = K/(T s + 1) (eq. 4.15) and the strain -> power model
 * H(s) = K_h e^{-sL}(T1 s + 1)/(T2 s + 1) (eq. 7.3), the pendulum joint
 * (eq. 7.7) and the kinematics X = r theta (eq. 7.9).
 *
 * Signs are physical: the thesis's H maps strain to the *change in heating
 * power needed to hold tension*, negative for a stretch; as an input to G a
 * stretch therefore acts like extra power, raising the tension by about
 * K K_h = 0.44 N per mm at low frequency. The left wire shortens as theta
 * grows, the right one lengthens.
 *
 * At its defaults this is the thesis's model and nothing else: the force
 * is G(P + H X) with P = I^2 Rnom. What the model leaves out is added
 * beside it without touching that path:
 *  - no push: F = max(0, z - slack). Inert while the wire is not
 *    shortened (P >= 0 and z(0) = 0 keep the zero-order-hold state
 *    z >= 0); it acts only where the linear model would have a shortened
 *    wire push (pulley free, slide);
 *  - slack, opt-in (plant.twoway > 0, default 0): a cold wire grows slack
 *    by the bed's two-way effect (6.3.1) with time constant tau, which
 *    heating takes up again; a bed effect G(s) does not have, so off unless
 *    a scenario studies it (docs/plant.md, "Slack");
 *  - resistance: R falls from Rcold to Rhot with the thermally lagged
 *    power, like fig. 6.12's heating branch, so rapid heating (eq. 6.3) is
 *    exercised. It is an output only: the force path uses Rnom, as G was
 *    identified (4.2.2). No hysteresis or R-phase here: that is the
 *    thermal plant.
 */
#include "plant.h"

#include <math.h>
#include <string.h>

void plant_thesis_init(plant_thesis_t *pl, const plant_params_t *p,
                       double rate_hz)
{
    memset(pl, 0, sizeof *pl);
    pl->prm = *p;
    const double dt = 1.0 / rate_hz;
    pl->dt = dt;
    pl->k = p->v[PL_P_K];
    pl->alpha_g = exp(-dt / p->v[PL_P_T]);
    pl->alpha_r = pl->alpha_g;
    pl->alpha_h = exp(-dt / p->v[PL_P_HT2]);
    pl->hk = p->v[PL_P_HK];
    pl->h_ratio = (double)p->v[PL_P_HT1] / (double)p->v[PL_P_HT2];
    pl->alpha_tw = exp(-dt / p->v[PL_P_TWOWAY_TAU]);
    pl->inv_twoway_p = 1.0 / p->v[PL_P_TWOWAY_P];
    int d = (int)lround(p->v[PL_P_HL] * rate_hz);
    pl->delay = d < 0 ? 0 : (d >= PLANT_DELAY_MAX ? PLANT_DELAY_MAX - 1 : d);
    for (int ch = 0; ch < 2; ++ch) {
        pl->out.r_ohm[ch] = p->v[PL_P_RCOLD];
        pl->slack[ch] = p->v[PL_P_TWOWAY];
        /* G(s) has no temperature or phase: NaN in the CSV. */
        pl->out.temp_c[ch] = NAN;
        pl->out.xi[ch] = NAN;
    }
}

/* R(P): smooth fall from Rcold to Rhot as the lagged power rises. */
static double s_resistance(const plant_params_t *p, double p_lag)
{
    const double u = p_lag > 0.0 ? p_lag / p->v[PL_P_RPHALF] : 0.0;
    const float n = p->v[PL_P_RN];
    double x;
    if (n == 8.0f) {
        /* The default exponent, without pow() in the 5 kHz loop. */
        const double u2 = u * u, u4 = u2 * u2;
        x = u4 * u4;
    } else {
        x = pow(u, n);
    }
    return p->v[PL_P_RHOT] + (p->v[PL_P_RCOLD] - p->v[PL_P_RHOT]) / (1.0 + x);
}

void plant_thesis_step(plant_thesis_t *pl, const plant_in_t *in)
{
    const plant_params_t *p = &pl->prm;
    const double r = p->v[PL_P_RADIUS];
    const int free_pulley = p->v[PL_P_PULLEY] > 0.5f;
    /* Wire length changes: stretch positive. */
    double x[2];
    x[0] = in->slide_m + (free_pulley ? -r * pl->theta : 0.0);
    x[1] = free_pulley ? r * pl->theta : 0.0;

    const int rd = (pl->xpos - pl->delay + PLANT_DELAY_MAX) % PLANT_DELAY_MAX;
    double f[2];
    for (int ch = 0; ch < 2; ++ch) {
        pl->xhist[ch][pl->xpos] = x[ch];
        const double xd = pl->xhist[ch][rd];
        /* Lead-lag (T1 s + 1)/(T2 s + 1) = T1/T2 + (1 - T1/T2)/(T2 s + 1). */
        /* The lag's output is the mean of its state before and after the
         * zero-order-hold update: either one alone shifts the lag by half a
         * sample and moves the zero to T1 (1 -+ dt / 2 T2), 0.6 % at
         * 5 kHz; the mean is exact to second order. */
        const double w_old = pl->w[ch];
        pl->w[ch] = pl->alpha_h * pl->w[ch] + (1.0 - pl->alpha_h) * xd;
        const double h = pl->hk * (pl->h_ratio * xd +
                                   (1.0 - pl->h_ratio) * 0.5 * (w_old + pl->w[ch]));

        const double pw = in->i_a[ch] * in->i_a[ch] * p->v[PL_P_RNOM];
        pl->out.p_w[ch] = pw;
        /* Exact zero-order-hold step of K/(T s + 1). */
        pl->z[ch] = pl->alpha_g * pl->z[ch] + (1.0 - pl->alpha_g) * pl->k * (pw + h);
        pl->p_lag[ch] = pl->alpha_r * pl->p_lag[ch] + (1.0 - pl->alpha_r) * pw;

        /* Two-way effect: a cold wire (lagged power well below twoway_p)
         * tends to the full slack, a warm one to none, with the smooth
         * weight 1 / (1 + (P / twoway_p)^2). */
        const double u = pl->p_lag[ch] * pl->inv_twoway_p;
        const double cold = 1.0 / (1.0 + u * u);
        const double target = p->v[PL_P_TWOWAY] * cold;
        pl->slack[ch] = pl->alpha_tw * pl->slack[ch] + (1.0 - pl->alpha_tw) * target;

        const double ft = pl->z[ch] - pl->slack[ch];
        f[ch] = ft > 0.0 ? ft : 0.0;
        pl->out.f_n[ch] = f[ch];
        pl->out.r_ohm[ch] = s_resistance(p, pl->p_lag[ch]);
    }
    pl->xpos = (pl->xpos + 1) % PLANT_DELAY_MAX;

    if (free_pulley) {
        /* I theta'' + c theta' + m g xcm sin(theta) = (FL - FR) r (eq. 7.7),
         * semi-implicit Euler (the joint's ~20 rad/s is slow next to dt). */
        const double torque = (f[0] - f[1]) * r;
        const double grav = p->v[PL_P_MASS] * 9.81 * p->v[PL_P_XCM] * sin(pl->theta);
        const double acc = (torque - p->v[PL_P_DAMPING] * pl->omega - grav) /
                           p->v[PL_P_INERTIA];
        pl->omega += acc * pl->dt;
        pl->theta += pl->omega * pl->dt;
    }
    pl->out.theta_rad = pl->theta;
    pl->out.omega_rad_s = pl->omega;
}
