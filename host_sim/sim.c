/* Closed-loop runner; see sim.h. */
#include "sim.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_cfgbuf.h"
#include "ctl_config.h"
#include "ctl_tick.h"
#include "bed.h"
#include "hal_can_sim.h"
#include "hal_clock.h"
#include "hal_flash.h"
#include "hal_sys_sim.h"
#include "svc_loop.h"
#include "sup_supervisor.h"

static void s_range_msg(const prm_def_t *d, prm_err_t e, const char *value,
                        char *err, size_t errlen)
{
    snprintf(err, errlen, "%s = %s: %s; valid range [%g, %g] %s%s", d->key,
             value, prm_strerror(e), (double)d->min, (double)d->max, d->unit,
             d->integer ? " (whole number)" : "");
}

int sim_setup_set(sim_setup_t *su, const char *key, const char *value,
                  char *err, size_t errlen)
{
    const prm_def_t *def = NULL;
    float *slot = NULL;
    int i = prm_find(ctl_param_defs, CTL_P_COUNT, key);
    if (i >= 0) {
        def = &ctl_param_defs[i];
        slot = &su->ctl.v[i];
    } else if ((i = prm_find(plant_param_defs, PL_P_COUNT, key)) >= 0) {
        def = &plant_param_defs[i];
        slot = &su->plant.v[i];
    } else {
        snprintf(err, errlen, "%s: unknown parameter key (see 'sma_sim params')", key);
        return -1;
    }
    char *end = NULL;
    errno = 0;
    const double v = strtod(value, &end);
    if (end == value || *end != '\0' || errno == ERANGE) {
        snprintf(err, errlen, "%s = '%s': not a number; valid range [%g, %g] %s",
                 key, value, (double)def->min, (double)def->max, def->unit);
        return -1;
    }
    const prm_err_t e = prm_check(def, (float)v);
    if (e != PRM_OK) {
        s_range_msg(def, e, value, err, errlen);
        return -1;
    }
    *slot = (float)v;
    return 0;
}

/* sim_board_wave's refusal, as validation and the run report it. */
static const char s_bwave_range_msg[] =
    "board_wave: amplitude or offset beyond +-512, or period below one tick or above 2^31 ticks";

int sim_setup_validate(const sim_setup_t *su, char *err, size_t errlen)
{
    ctl_cfg_t cfg;
    int bad = -1;
    prm_err_t e = ctl_config_compile(&su->ctl, &cfg, &bad);
    if (e != PRM_OK) {
        char v[32];
        snprintf(v, sizeof v, "%g", (double)su->ctl.v[bad]);
        s_range_msg(&ctl_param_defs[bad], e, v, err, errlen);
        return -1;
    }
    sim_bwave_t bw;
    if (sim_board_wave(&su->scn, (double)cfg.rate_hz, &bw) != 0) {
        snprintf(err, errlen, "%s", s_bwave_range_msg);
        return -1;
    }
    /* Every mid-run change must name a controller key and leave a set that
     * the board's path takes (ctl_cfgbuf_apply, the run's own call: valid
     * at the rate it names and at the running one), so a scenario cannot
     * fail half-way through a run. */
    ctl_params_t live = su->ctl;
    ctl_cfgbuf_t scratch;
    e = ctl_cfgbuf_init(&scratch, &live, &bad);
    for (int i = 0; e == PRM_OK && i < su->scn.nchange; ++i) {
        const scn_change_t *ch = &su->scn.change[i];
        const int idx = prm_find(ctl_param_defs, CTL_P_COUNT, ch->key);
        if (idx < 0) {
            snprintf(err, errlen, "change at %g s: %s: unknown controller parameter key",
                     ch->t, ch->key);
            return -1;
        }
        live.v[idx] = ch->value;
        e = ctl_cfgbuf_apply(&scratch, &live, &bad);
        if (e != PRM_OK) {
            char v[32];
            snprintf(v, sizeof v, "%g", (double)live.v[bad]);
            char m[400];
            s_range_msg(&ctl_param_defs[bad], e, v, m, sizeof m);
            snprintf(err, errlen, "change at %g s: %s", ch->t, m);
            return -1;
        }
    }
    e = plant_params_validate(&su->plant, &bad);
    if (e != PRM_OK) {
        char v[32];
        snprintf(v, sizeof v, "%g", (double)su->plant.v[bad]);
        s_range_msg(&plant_param_defs[bad], e, v, err, errlen);
        if (e == PRM_E_INCONSISTENT) {
            /* Name the relation that failed (the row's help says it). */
            const size_t used = strlen(err);
            snprintf(err + used, errlen > used ? errlen - used : 0, " (%s)",
                     plant_param_defs[bad].help);
        }
        return -1;
    }
    return 0;
}

int sim_setup_init(sim_setup_t *su, const char *scenario, char *err, size_t errlen)
{
    memset(su, 0, sizeof *su);
    ctl_params_defaults(&su->ctl);
    plant_params_defaults(&su->plant);
    if (scn_load(&su->scn, scenario, err, errlen) != 0) {
        return -1;
    }
    for (int i = 0; i < su->scn.nset; ++i) {
        char v[32];
        snprintf(v, sizeof v, "%.9g", (double)su->scn.set[i].value);
        char e2[256];
        if (sim_setup_set(su, su->scn.set[i].key, v, e2, sizeof e2) != 0) {
            snprintf(err, errlen, "%s: %s", su->scn.path, e2);
            return -1;
        }
    }
    su->duration = su->scn.duration;
    return 0;
}

int sim_board_wave(const scenario_t *scn, double rate_hz, sim_bwave_t *w)
{
    memset(w, 0, sizeof *w);
    if (scn->bwave_shape == 0U) {
        return 0;
    }
    /* Q22 holds +-512 in the mode's unit; the generator takes 1 .. 2^31
     * ticks per segment (ctl_wave_segment). */
    const double ticks = floor(scn->bwave_period_s * rate_hz + 0.5);
    if (!(fabs(scn->bwave_amp) < 512.0) || !(fabs(scn->bwave_off) < 512.0) ||
        !(ticks >= 1.0) || ticks > 2147483648.0) {
        return -1;
    }
    w->shape = scn->bwave_shape;
    w->amp_q22 = (int32_t)lround(scn->bwave_amp * 4194304.0);
    w->off_q22 = (int32_t)lround(scn->bwave_off * 4194304.0);
    w->len_ticks = (uint32_t)ticks;
    return 0;
}

long sim_run(const sim_setup_t *su, sim_sink_fn sink, void *ctx, char *err,
             size_t errlen)
{
    if (sim_setup_validate(su, err, errlen) != 0) {
        return -1;
    }
    if (su->plant_kind != SIM_PLANT_THESIS && su->plant_kind != SIM_PLANT_THERMAL) {
        snprintf(err, errlen, "plant: expected thesis or thermal");
        return -1;
    }
    flt_plan_t *faults = malloc(sizeof *faults);
    svc_t *svc = malloc(sizeof *svc);
    if (faults == NULL || svc == NULL) {
        free(faults);
        free(svc);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    *faults = su->faults;
    /* The board's bring-up, as firmware/app/main.c does it over hal/sim:
     * the tick wrapper's state and the parameter set (validated and
     * compiled, handed to the tick through the double buffer), then the
     * board service. */
    int bad = -1;
    if (app_init(&su->ctl, flt_boot_flags(faults), &bad) != PRM_OK) {
        free(faults);
        free(svc);
        snprintf(err, errlen, "parameter set does not compile");
        return -1;
    }
    const double rate = (double)isr_ctl_cfgbuf_current(&g_app.cfg)->rate_hz;
    sim_bwave_t bw;
    if (sim_board_wave(&su->scn, rate, &bw) != 0) {
        free(faults);
        free(svc);
        snprintf(err, errlen, "%s", s_bwave_range_msg);
        return -1;
    }
    hal_can_sim_reset();
    hal_sys_sim_reset();
    svc_boot_t boot;
    memset(&boot, 0, sizeof boot);
    boot.node = su->node;
    boot.can_mode = su->canfd != 0U ? HAL_CAN_FD_1M_5M : HAL_CAN_CLASSIC_1M;
    boot.rate_hz = (uint32_t)lround(rate);
    boot.params = &su->ctl;
    boot.store.page[0] = HAL_FLASH_CFG_PAGE0;
    boot.store.page[1] = HAL_FLASH_CFG_PAGE1;
    boot.info = su->cfg_info;
    boot.uncal = su->uncalibrated ? 1U : 0U;
    svc_init(svc, &boot);
    /* Cycles of the core clock per tick: the service's watch reads time. */
    const double cycles_per_tick = (double)HAL_SYSCLK_HZ / rate;

    /* The bed is large; keep it off the stack. */
    sim_bed_t bed;
    const int thermal = su->plant_kind == SIM_PLANT_THERMAL;
    if (sim_bed_init(&bed, thermal, &su->plant, rate, su->seed) != 0) {
        sim_bed_free(&bed);
        free(faults);
        free(svc);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    const plant_out_t *po = bed.po;
    const double v_range = bed.v_range;

    const long n_settle = lround(su->scn.settle * rate);
    const long n_run = lround(su->duration * rate);
    ctl_raw_t raw;
    ctl_out_t out;
    svc_cmd_t *bd = &svc->cmd;
    /* A scenario's board_wave is loaded at power-up, as a laptop would send
     * it: one segment, played forever from the first tick. */
    long logged = 0;
    if (bw.shape != 0U &&
        ctl_wave_load_one(&bd->wave, bw.shape, bw.amp_q22, bw.off_q22, bw.len_ticks) !=
            CTL_WAVE_OK) {
        snprintf(err, errlen, "board_wave: refused by the generator");
        logged = -1;
    }
    ctl_cmd_t *cmd = &bd->cmd;
    ctl_params_t *live = &bd->live;
    int next_change = 0;
    for (long k = -n_settle; logged >= 0 && k < n_run; ++k) {
        const double t = (double)k / rate;
        const double ref = scn_eval(&su->scn.ref, t);
        const double slide_m = scn_eval(&su->scn.slide, t) * 1e-3;
        /* The scenario drives mode and reference until the bus sets them. */
        if (bd->mode_set == 0U && su->board_boot == 0U) {
            cmd->mode = su->scn.mode;
        }
        if (bd->ref_set == 0U && su->board_boot == 0U) {
            /* Round to Q22 (|ref| is far inside the int32 range of Q22). */
            const double rq = ref * 4194304.0;
            cmd->ref_q22 = (int32_t)(rq >= 0.0 ? rq + 0.5 : rq - 0.5);
        }

        sim_bed_sample(&bed, &raw);
        flt_raw(faults, t, rate, bed.i_cmd, v_range, &raw);
        uint8_t req = (uint8_t)SUP_REQ_NONE;
        uint8_t bus_off = 0U;
        flt_cmd(faults, t, rate, su->bus == 0U, cmd, &req, &bus_off);
        hal_can_sim_set_bus_off(bus_off);
        if (req != (uint8_t)SUP_REQ_NONE) {
            (void)svc_cmd_request(bd, req);
        }
        /* Mid-run parameter changes (scenario 'change' lines) take the
         * board's path: main loop compiles, the next tick sees it whole. */
        while (next_change < su->scn.nchange && su->scn.change[next_change].t <= t) {
            const scn_change_t *ch = &su->scn.change[next_change++];
            const int idx = prm_find(ctl_param_defs, CTL_P_COUNT, ch->key);
            live->v[idx] = ch->value;
            if (ctl_cfgbuf_apply(&g_app.cfg, live, &bad) != PRM_OK) {
                snprintf(err, errlen, "change at %g s: %s rejected", ch->t, ch->key);
                logged = -1;
                break;
            }
        }
        if (logged < 0) {
            break;
        }
        /* The virtual operator arms the board once, right after power-up
         * (the supervisor takes it when its boot ticks are over); on a bus
         * the operator is whoever sends ARM. */
        if (k == -n_settle + 1 && su->bus == 0U) {
            (void)svc_cmd_request(bd, (uint8_t)SUP_REQ_ARM);
        }
        svc_publish(svc);
        hal_sys_sim_set_cycles((uint32_t)fmod((double)(k + n_settle) * cycles_per_tick, 4294967296.0));
        isr_app_tick(&raw, &out);
        sim_bed_drive(&bed, &out);
        flt_currents(faults, t, bed.i_a);

        const app_tlm_t *rec = g_app.last_rec;
        uint32_t tick_gen;
        const ctl_cfg_t *tick_cfg = ctl_cfgbuf_current_gen(&g_app.cfg, &tick_gen);
        /* With the board's generator playing, the reference is the one it
         * produced this tick (what the controller tracked). */
        const double ref_used = (bw.shape != 0U) ? (double)rec->cmd.ref_q22 / 4194304.0 : ref;
        sim_tick_t tk = {t, ref_used, slide_m, po, &rec->tlm, &out, &rec->raw, &g_app.core,
                         &rec->cmd, tick_cfg, rec->cfg_generation, svc};
        if (k >= 0) {
            /* What the bed and the board hold at this tick, before the
             * plant moves on; a bus link hands the board its received
             * frames here, before the main loop's pass. */
            if (sink != NULL) {
                sink(ctx, &tk);
            }
            svc_service(svc);
            if (su->after_pass != NULL) {
                su->after_pass(su->after_ctx, &tk);
            }
            ++logged;
        } else {
            /* The settle time is the bed reaching its start before the
             * board's log begins: the main loop only hands the operator's
             * requests on (svc_discard), it streams nothing. */
            svc_discard(svc);
        }
        sim_bed_step(&bed, slide_m);
    }
    sim_bed_free(&bed);
    free(faults);
    free(svc);
    return logged;
}
