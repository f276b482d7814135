/* The thermo-electromechanical wire model (`--plant thermal`): per wire a
 * heat balance (Joule heating at the wire's present resistance, latent
 * heat, free or forced convection and radiation to plant.ambient), phase
 * kinetics with stress-shifted transformation temperatures, separate
 * heating and cooling branches and minor loops, a constitutive law for the
 * doubled-up wire (slack: no push; the two-way effect), and a resistance
 * from phase, temperature, strain and the R-phase. Same inputs, outputs and
 * mechanics (pulley locked or free, pendulum, slide) as plant_thesis.
 * Values and sources: docs/plant.md, "thermal plant".
 */
#ifndef PLANT_THERMAL_H
#define PLANT_THERMAL_H

#include "plant.h"

/* One wire's state. */
typedef struct {
    double temp_c;  /* wire temperature */
    double xi;      /* martensite fraction */
    /* Hysteresis: present branch direction (+1 heating, -1 cooling), its
     * anchor (u, xi at the last reversal) and the extreme u reached on it;
     * u = T - sigma / Cs is the stress-shifted temperature. */
    int dir;
    double u_r, xi_r;
    double u_ext, xi_ext;   /* xi_r, xi_ext: the wide-hysteresis part */
    double rph;     /* R-phase fraction (resistance only) */
    double a_peak;  /* most austenite since the wire was last cold */
    double sigma;   /* strand stress, Pa */
    double eps;     /* strand strain from the austenite length */
    double r_ohm;   /* present resistance */
    double p_w;     /* Joule power delivered this tick, I^2 R */
} th_wire_t;

/* Coefficients derived once from the parameters. */
typedef struct {
    double dt;
    double as, af, ms, mf;   /* unloaded transformation temperatures */
    double inv_cs;           /* K/Pa */
    double inv_ea, inv_em;   /* 1/Pa */
    double epsl, eps0;
    double area;             /* strand cross-section, m^2 */
    double strand_m;         /* strand length, m */
    double inv_strand_m;     /* 1 / strand_m, 1/m (a division fewer a tick) */
    double dt_over_mc;       /* K/J */
    double latent_k;         /* latent heat / cp, K per unit xi */
    double ha;               /* convection at dT = ha_dtref, W/K */
    double ha_slope;         /* relative rise of h per K of dT, 1/K */
    double ha_dtref;         /* K */
    double rad;              /* emissivity * Stefan-Boltzmann * surface, W/K^4 */
    double ambient_c, ambient_k4;
    double r_geo;            /* len / area, 1/m */
    double rho_a, rho_m, rho_r, tcr; /* Ohm m, 1/K */
    double rs, rf, inv_rspan;
    double alpha_rph;        /* dt / rtau */
    double fn, fwide;        /* narrow-hysteresis fraction and the rest */
    double inv_nspan;        /* 1 / (Af - Mf) */
} th_coef_t;

typedef struct {
    th_coef_t c;
    th_wire_t w[2];
    double theta, omega;
    plant_params_t prm;
    plant_out_t out;
} plant_thermal_t;

void plant_thermal_init(plant_thermal_t *pl, const plant_params_t *p,
                        double rate_hz);
void plant_thermal_step(plant_thermal_t *pl, const plant_in_t *in);

/* Single-wire building blocks (also used by the calibration tests). */
void th_coef_init(th_coef_t *c, const plant_params_t *p, double rate_hz);
void th_wire_init(const th_coef_t *c, th_wire_t *w);
/* One tick with the strand strain imposed (locked / mechanism). */
void th_wire_step_strain(const th_coef_t *c, th_wire_t *w, double i_a,
                         double eps);
/* One tick with the strand stress imposed (dead load, Pa). */
void th_wire_step_stress(const th_coef_t *c, th_wire_t *w, double i_a,
                         double sigma);
/* Load-cell force of a wire: two strands. */
static inline double th_wire_force(const th_coef_t *c, const th_wire_t *w)
{
    return 2.0 * w->sigma * c->area;
}

#endif
