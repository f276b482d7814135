/* Helpers for the thermal-plant calibration tests: one wire of the
 * thermal plant driven directly (no controller), at 5 kHz like the board. */
#ifndef TH_UTIL_H
#define TH_UTIL_H

#include <math.h>
#include <stdio.h>

#include "plant_thermal.h"

#define TH_RATE 5000.0
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define TH_RNOM 90.0 /* thesis 4.2.2: commanded power P = I^2 Rnom */

static inline void th_setup(th_coef_t *c, th_wire_t *w)
{
    plant_params_t p;
    plant_params_defaults(&p);
    th_coef_init(c, &p, TH_RATE);
    th_wire_init(c, w);
}

/* Locked wire (strand strain eps0, as the bed with the pulley locked):
 * settle at mean force f0 with a slow PI loop on the commanded power,
 * approached from below like a heated wire; returns the power held. */
static inline double th_hold_locked(const th_coef_t *c, th_wire_t *w, double f0,
                                    double seconds)
{
    double integ = 0.0, p = 0.0;
    const long n = (long)(seconds * TH_RATE);
    for (long k = 0; k < n; ++k) {
        const double e = f0 - th_wire_force(c, w);
        integ += 2.0 * e / TH_RATE;
        p = 2.0 * e + integ;
        p = p < 0.0 ? 0.0 : (p > 6.0 ? 6.0 : p);
        th_wire_step_strain(c, w, sqrt(p / TH_RNOM), c->eps0);
    }
    return p;
}

#endif
