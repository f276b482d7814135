/* The metrics `sma_sim run` prints after a run: for every held setpoint of
 * the scenario, rise time (0 -> 98 %), overshoot and steady error of the
 * measured (filtered) signal the thesis reports; plus peak wire forces,
 * the lowest passive-wire force and the largest current. */
#ifndef SUMMARY_H
#define SUMMARY_H

#include <stdio.h>

#include "sim.h"

typedef struct {
    size_t n, cap;
    double rate;
    double *ref;    /* the scenario's reference */
    double *y;      /* measured controlled variable (fm or fm_l - fm_r or theta) */
    double *fl, *fr;
    double *il, *ir;
    int mode;
} summary_t;

int summary_init(summary_t *s, const sim_setup_t *su);
void summary_sink(void *ctx, const sim_tick_t *tk);
void summary_print(const summary_t *s, const sim_setup_t *su, FILE *out);
void summary_free(summary_t *s);

#endif
