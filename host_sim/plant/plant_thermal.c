/* Thermo-electromechanical wire model; see plant_thermal.h and
 * docs/plant.md ("thermal plant").
 *
 * Per wire and tick (dt = 1/rate):
 *  1. Joule power P = I^2 R with R the wire's present resistance.
 *  2. Heat balance m c dT/dt = P - h A (T - Ta) - e sb A (T^4 - Ta^4)
 *     + m dH dxi/dt (forward transformation releases heat; h may rise
 *     linearly with T - Ta in free convection, thermal.h_slope), explicit in
 *     the losses (tau ~ 1 s against dt = 0.2 ms) and implicit in the
 *     latent term (linearised about the predicted state, so the stiff
 *     coupling through a steep branch cannot oscillate).
 *  3. Phase kinetics on u = T - sigma / Cs (stress-shifted temperatures).
 *     A fraction fn is narrow-hysteresis (reversible, linear over Mf..Af);
 *     for the rest (wide hysteresis) the heating branch from its anchor (u_r, xi_r) falls linearly to 0 at
 *     Af, starting at max(u_r, As); cooling branch rises linearly to 1 at
 *     Mf, starting at min(u_r, Ms). A reversal anchors a new branch at the
 *     present (u, xi), so there are no jumps, and a reversal inside the
 *     loop starts with a finite slope (minor loops respond to small
 *     signals; small cycles drift onto the line between (Mf,1) and (Af,0)).
 *  4. Constitutive law: strain = sigma (xi/Em + (1-xi)/Ea) + epsl xi
 *     (Reuss modulus; transformation strain with the two-way effect: an
 *     unloaded cooling wire lengthens); sigma = 0 when the imposed strain
 *     is shorter than the natural length (slack, no push). With the strain
 *     imposed, xi and sigma are solved together by a safeguarded Newton
 *     iteration (phi(xi) = xi - f(T - sigma(xi)/Cs), phi' >= 1).
 *  5. Resistance R = (len/A) (1+eps)^2 rho (constant volume), rho = xi rho_m
 *     + (1-xi) rho_a (1 + tcr (T-20)) + rph rho_r; the R-phase fraction rph
 *     follows a bump between Rs and Rf, scaled by the most austenite the
 *     wire has had since it was last cold, through a short lag.
 * No exp/pow per tick: the per-tick cost is a few multiplies and divides.
 */
#include "plant_thermal.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

#define TH_PI 3.14159265358979323846
#define TH_SB 5.670374419e-8 /* Stefan-Boltzmann, W/(m^2 K^4) */

void th_coef_init(th_coef_t *c, const plant_params_t *p, double rate_hz)
{
    memset(c, 0, sizeof *c);
    const double d = p->v[PL_P_TH_D];
    const double len = p->v[PL_P_TH_LEN];
    c->dt = 1.0 / rate_hz;
    c->as = p->v[PL_P_TH_AS];
    c->af = p->v[PL_P_TH_AF];
    c->ms = p->v[PL_P_TH_MS];
    c->mf = p->v[PL_P_TH_MF];
    c->inv_cs = 1.0 / ((double)p->v[PL_P_TH_CS] * 1e6);
    c->inv_ea = 1.0 / ((double)p->v[PL_P_TH_EA] * 1e9);
    c->inv_em = 1.0 / ((double)p->v[PL_P_TH_EM] * 1e9);
    c->epsl = p->v[PL_P_TH_EPSL];
    c->eps0 = p->v[PL_P_TH_EPS0];
    c->area = 0.25 * TH_PI * d * d;
    c->strand_m = 0.5 * len;
    c->inv_strand_m = 1.0 / c->strand_m;
    const double surface = TH_PI * d * len;
    const double mass = (double)p->v[PL_P_TH_DENS] * c->area * len;
    const double cp = p->v[PL_P_TH_CP];
    c->dt_over_mc = c->dt / (mass * cp);
    c->latent_k = (double)p->v[PL_P_TH_LATENT] / cp;
    const double h = p->v[PL_P_TH_FORCED] > 0.5f ? p->v[PL_P_TH_HFORCED]
                                                  : p->v[PL_P_TH_H];
    c->ha = h * surface;
    /* Free convection rises with the wire-to-room difference (thin-wire
     * correlation and the film's air conductivity, docs/plant.md); forced
     * air does not. */
    c->ha_slope = p->v[PL_P_TH_FORCED] > 0.5f ? 0.0 : (double)p->v[PL_P_TH_HSLOPE];
    c->ha_dtref = p->v[PL_P_TH_HDTREF];
    c->rad = (double)p->v[PL_P_TH_EMIS] * TH_SB * surface;
    c->ambient_c = p->v[PL_P_AMBIENT];
    const double tak = c->ambient_c + 273.15;
    c->ambient_k4 = tak * tak * tak * tak;
    c->r_geo = len / c->area;
    c->rho_a = (double)p->v[PL_P_TH_RHOA] * 1e-8; /* uOhm cm -> Ohm m */
    c->rho_m = (double)p->v[PL_P_TH_RHOM] * 1e-8;
    c->rho_r = (double)p->v[PL_P_TH_RHOR] * 1e-8;
    c->tcr = p->v[PL_P_TH_TCR];
    c->rs = p->v[PL_P_TH_RS];
    c->rf = p->v[PL_P_TH_RF];
    c->inv_rspan = 1.0 / (c->rs - c->rf);
    c->fn = p->v[PL_P_TH_FN];
    c->fwide = 1.0 - c->fn;
    c->inv_nspan = 1.0 / (c->af - c->mf);
    c->alpha_rph = c->dt / p->v[PL_P_TH_RTAU];
    if (c->alpha_rph > 1.0) {
        c->alpha_rph = 1.0;
    }
}

/* The slopes of a tick's two candidate branches (s_kin_wide: the one the
 * wire is on, and the one a reversal would start), each a division worked
 * out once a tick when first needed: the branch state does not change
 * until s_commit, and the solve evaluates the kinetics two or three times
 * (the same quotient of the same operands, so the same double). */
typedef struct {
    double k[2];
    bool ok[2];
} slopes_t;

static double s_slope(slopes_t *sl, int i, double num, double den)
{
    if (!sl->ok[i]) {
        sl->k[i] = num / den;
        sl->ok[i] = true;
    }
    return sl->k[i];
}

/* Heating branch from (ur, xr): xi and dxi/du at u. */
static double s_heat(const th_coef_t *c, double ur, double xr, double u,
                     double *dxi, slopes_t *sl, int i)
{
    const double a = ur > c->as ? ur : c->as;
    *dxi = 0.0;
    if (u <= a) {
        return xr;
    }
    if (u >= c->af || !(c->af - a > 1e-9)) {
        return 0.0;
    }
    const double k = s_slope(sl, i, xr, c->af - a);
    *dxi = -k;
    return xr - k * (u - a);
}

/* Cooling branch from (ur, xr). */
static double s_cool(const th_coef_t *c, double ur, double xr, double u,
                     double *dxi, slopes_t *sl, int i)
{
    const double b = ur < c->ms ? ur : c->ms;
    *dxi = 0.0;
    if (u >= b) {
        return xr;
    }
    if (u <= c->mf || !(b - c->mf > 1e-9)) {
        return 1.0;
    }
    const double k = s_slope(sl, i, 1.0 - xr, b - c->mf);
    *dxi = -k;
    return xr + k * (b - u);
}

/* The wide-hysteresis part at u given its branch state: continue the
 * present branch, or (past the extreme) the branch a reversal starts. */
static double s_kin_wide(const th_coef_t *c, const th_wire_t *w, double u,
                         double *dxi, slopes_t *sl)
{
    if (w->dir > 0) {
        return u >= w->u_ext ? s_heat(c, w->u_r, w->xi_r, u, dxi, sl, 0)
                             : s_cool(c, w->u_ext, w->xi_ext, u, dxi, sl, 1);
    }
    return u <= w->u_ext ? s_cool(c, w->u_r, w->xi_r, u, dxi, sl, 0)
                         : s_heat(c, w->u_ext, w->xi_ext, u, dxi, sl, 1);
}

/* Whole kinetics: a narrow-hysteresis fraction fn (reversible, spread
 * over Mf..Af: the near-diagonal of a Preisach distribution; what makes
 * small signals respond anywhere in the transformation range) plus the
 * wide-hysteresis rest. */
static double s_kin(const th_coef_t *c, const th_wire_t *w, double u,
                    double *dxi, slopes_t *sl)
{
    double dw;
    const double xw = s_kin_wide(c, w, u, &dw, sl);
    double xn, dn;
    if (u <= c->mf) {
        xn = 1.0;
        dn = 0.0;
    } else if (u >= c->af) {
        xn = 0.0;
        dn = 0.0;
    } else {
        xn = (c->af - u) * c->inv_nspan;
        dn = -c->inv_nspan;
    }
    *dxi = c->fwide * dw + c->fn * dn;
    return c->fwide * xw + c->fn * xn;
}

/* Commit the branch state after the tick's u and xi are known. */
static void s_commit(const th_coef_t *c, th_wire_t *w, double u, double xi,
                     slopes_t *sl)
{
    double d;
    const double xw = s_kin_wide(c, w, u, &d, sl);
    if (w->dir > 0) {
        if (u < w->u_ext) {
            w->dir = -1;
            w->u_r = w->u_ext;
            w->xi_r = w->xi_ext;
        }
    } else if (u > w->u_ext) {
        w->dir = 1;
        w->u_r = w->u_ext;
        w->xi_r = w->xi_ext;
    }
    w->u_ext = u;
    w->xi_ext = xw;
    w->xi = xi;
}

/* Strand stress and d sigma / d xi for an imposed strain (no push). */
static double s_sigma(const th_coef_t *c, double xi, double eps, double *dsig)
{
    const double comp = xi * c->inv_em + (1.0 - xi) * c->inv_ea;
    const double el = eps - c->epsl * xi;
    if (el <= 0.0) {
        *dsig = 0.0;
        return 0.0;
    }
    const double inv = 1.0 / comp;
    *dsig = (-c->epsl - el * (c->inv_em - c->inv_ea) * inv) * inv;
    return el * inv;
}

/* Solve xi = f(T - sigma(xi)/Cs) at temperature t and strain eps; returns
 * xi, with the stress and the total derivative dxi/dT. Starts from the
 * wire's present xi, so it usually converges in one or two steps. */
static double s_solve(const th_coef_t *c, const th_wire_t *w, double t,
                      double eps, double *sig_out, double *dxidt, slopes_t *sl)
{
    double lo = 0.0, hi = 1.0, xi = w->xi;
    double sig = 0.0, dsig = 0.0, fp = 0.0;
    for (int it = 0; it < 40; ++it) {
        sig = s_sigma(c, xi, eps, &dsig);
        const double f = s_kin(c, w, t - sig * c->inv_cs, &fp, sl);
        const double phi = xi - f;
        if (fabs(phi) < 1e-12 || hi - lo < 1e-13) {
            break;
        }
        if (phi > 0.0) {
            hi = xi;
        } else {
            lo = xi;
        }
        double nx = xi - phi / (1.0 + fp * dsig * c->inv_cs);
        if (!(nx > lo && nx < hi)) {
            nx = 0.5 * (lo + hi);
        }
        xi = nx;
    }
    *sig_out = sig;
    *dxidt = fp / (1.0 + fp * dsig * c->inv_cs);
    return xi;
}

static double s_heat_loss(const th_coef_t *c, double t)
{
    const double tk = t + 273.15;
    const double tk2 = tk * tk;
    const double dtk = t - c->ambient_c;
    /* h = h_ref (1 + slope (dT - dT_ref)), kept at or above half of h_ref
     * (a wire far below the room: a case the linear fit does not cover). */
    double g = 1.0 + c->ha_slope * (dtk - c->ha_dtref);
    g = g < 0.5 ? 0.5 : g;
    return c->ha * g * dtk + c->rad * (tk2 * tk2 - c->ambient_k4);
}

static void s_resistance(const th_coef_t *c, th_wire_t *w, double u)
{
    /* R-phase: a bump between Rs and Rf (in u), scaled by the most
     * austenite the wire has had since it was last cold below Rf (the
     * R-phase forms from austenite on cooling; a wire heated from cold
     * has none). */
    const double a = 1.0 - w->xi;
    if (a > w->a_peak) {
        w->a_peak = a;
    }
    if (u <= c->rf) {
        w->a_peak = a;
    }
    double target = 0.0;
    if (u < c->rs && u > c->rf) {
        const double x = (c->rs - u) * c->inv_rspan;
        target = 4.0 * x * (1.0 - x) * w->a_peak;
    }
    w->rph += c->alpha_rph * (target - w->rph);
    const double rho = w->xi * c->rho_m +
                       (1.0 - w->xi) * c->rho_a * (1.0 + c->tcr * (w->temp_c - 20.0)) +
                       w->rph * c->rho_r;
    const double g = 1.0 + w->eps;
    w->r_ohm = c->r_geo * g * g * rho;
}

void th_wire_init(const th_coef_t *c, th_wire_t *w)
{
    memset(w, 0, sizeof *w);
    w->temp_c = c->ambient_c;
    w->xi = 1.0;
    w->dir = -1;
    w->u_r = w->u_ext = w->temp_c;
    w->xi_r = w->xi_ext = 1.0;
    w->eps = c->epsl;
    s_resistance(c, w, w->temp_c);
}

static double s_predict(const th_coef_t *c, th_wire_t *w, double i_a)
{
    w->p_w = i_a * i_a * w->r_ohm;
    return w->temp_c + c->dt_over_mc * (w->p_w - s_heat_loss(c, w->temp_c));
}

void th_wire_step_strain(const th_coef_t *c, th_wire_t *w, double i_a,
                         double eps)
{
    const double xi0 = w->xi;
    const double tp = s_predict(c, w, i_a);
    double sig, d;
    slopes_t sl = {{0.0, 0.0}, {false, false}};
    const double xi1 = s_solve(c, w, tp, eps, &sig, &d, &sl);
    /* Latent heat, implicit: dT = L (xi(T) - xi0), linearised at tp; xi
     * and sigma follow along the same linearisation (the next tick's
     * solve starts from there). */
    const double dt_lat = c->latent_k * (xi1 - xi0) / (1.0 - c->latent_k * d);
    const double t = tp + dt_lat;
    double xi = xi1 + d * dt_lat;
    xi = xi < 0.0 ? 0.0 : (xi > 1.0 ? 1.0 : xi);
    double dsig;
    sig = s_sigma(c, xi, eps, &dsig);
    w->temp_c = t;
    const double u = t - sig * c->inv_cs;
    s_commit(c, w, u, xi, &sl);
    w->sigma = sig;
    /* Actual strand strain: imposed, or the natural length when slack. */
    const double nat = c->epsl * xi;
    w->eps = eps > nat ? eps : nat;
    s_resistance(c, w, u);
}

void th_wire_step_stress(const th_coef_t *c, th_wire_t *w, double i_a,
                         double sigma)
{
    const double xi0 = w->xi;
    const double tp = s_predict(c, w, i_a);
    const double shift = sigma * c->inv_cs;
    double d;
    slopes_t sl = {{0.0, 0.0}, {false, false}};
    const double xi1 = s_kin(c, w, tp - shift, &d, &sl);
    const double t = tp + c->latent_k * (xi1 - xi0) / (1.0 - c->latent_k * d);
    const double xi = s_kin(c, w, t - shift, &d, &sl);
    w->temp_c = t;
    s_commit(c, w, t - shift, xi, &sl);
    w->sigma = sigma;
    w->eps = sigma * (xi * c->inv_em + (1.0 - xi) * c->inv_ea) + c->epsl * xi;
    s_resistance(c, w, t - shift);
}

void plant_thermal_init(plant_thermal_t *pl, const plant_params_t *p,
                        double rate_hz)
{
    memset(pl, 0, sizeof *pl);
    pl->prm = *p;
    th_coef_init(&pl->c, p, rate_hz);
    for (int ch = 0; ch < 2; ++ch) {
        th_wire_init(&pl->c, &pl->w[ch]);
        pl->out.r_ohm[ch] = pl->w[ch].r_ohm;
        pl->out.temp_c[ch] = pl->w[ch].temp_c;
        pl->out.xi[ch] = pl->w[ch].xi;
    }
}

void plant_thermal_step(plant_thermal_t *pl, const plant_in_t *in)
{
    const plant_params_t *p = &pl->prm;
    const th_coef_t *c = &pl->c;
    const double r = p->v[PL_P_RADIUS];
    const int free_pulley = p->v[PL_P_PULLEY] > 0.5f;
    /* Eyelet travel = strand length change, stretch positive (as the
     * thesis plant: the slide stretches wire 0, theta shortens it). */
    double x[2];
    x[0] = in->slide_m + (free_pulley ? -r * pl->theta : 0.0);
    x[1] = free_pulley ? r * pl->theta : 0.0;
    const double inv_l = c->inv_strand_m;
    double f[2];
    for (int ch = 0; ch < 2; ++ch) {
        th_wire_t *w = &pl->w[ch];
        th_wire_step_strain(c, w, in->i_a[ch], c->eps0 + x[ch] * inv_l);
        f[ch] = th_wire_force(c, w);
        pl->out.f_n[ch] = f[ch];
        pl->out.r_ohm[ch] = w->r_ohm;
        pl->out.p_w[ch] = w->p_w;
        pl->out.temp_c[ch] = w->temp_c;
        pl->out.xi[ch] = w->xi;
    }
    if (free_pulley) {
        /* Same joint as the thesis plant (eq. 7.7), semi-implicit Euler. */
        const double torque = (f[0] - f[1]) * r;
        const double grav = p->v[PL_P_MASS] * 9.81 * p->v[PL_P_XCM] * sin(pl->theta);
        const double acc = (torque - p->v[PL_P_DAMPING] * pl->omega - grav) /
                           p->v[PL_P_INERTIA];
        pl->omega += acc * c->dt;
        pl->theta += pl->omega * c->dt;
    }
    pl->out.theta_rad = pl->theta;
    pl->out.omega_rad_s = pl->omega;
}
