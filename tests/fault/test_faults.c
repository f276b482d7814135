/* Every fault injected into host_sim's closed loop, in each mode where it
 * can occur: detected within its bound (docs/safety.md), heater output zero
 * from the detecting tick on, no automatic re-arm, clear refused while the
 * cause is present and honoured once it has gone (still disarmed until an
 * explicit arm), and every tick logged. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <unistd.h>

#include <cmocka.h>

#include "cl_run.h"
#include "ctl_filter.h"
#include "sup_supervisor.h"

/* Holds in each mode, armed and settled by t = 1 s, 3 s logged. */
static const char *const s_scn_text[] = {
    /* single */ "name = f_single\nmode = single\nduration = 4\nsettle = 1\n"
                 "set antislack.enable = 0\nset antioverload.mode = 0\nref 0 hold 1.0\n",
    /* diff */ "name = f_diff\nmode = diff\nduration = 4\nsettle = 2\nref 0 hold 2.0\n",
    /* pos */ "name = f_pos\nmode = pos\nduration = 3\nsettle = 3\nset plant.pulley = 1\n"
              "set plant.mass = 0.079\nset antioverload.fmax = 6\nref 0 hold 10\n",
    /* openloop: 4 W asked of the left wire (eq. 6.3 caps it) */
    "name = f_open\nmode = openloop\nduration = 3\nsettle = 1\nref 0 hold 4.0\n",
    /* single, a step to 6 N at 0.9 s: the loop drives single.pmax = 5 W, the
     * one mode where no resistance rule caps the power */
    "name = f_single_hot\nmode = single\nduration = 3\nsettle = 1\n"
    "set antislack.enable = 0\nset antioverload.mode = 0\nref 0 hold 1.0\nref 0.9 hold 6.0\n",
};
enum { M_SINGLE, M_DIFF, M_POS, M_OPEN, M_HOT, M_COUNT };
static char s_path[M_COUNT][64];

static int s_setup(void **state)
{
    (void)state;
    for (int m = 0; m < M_COUNT; ++m) {
        snprintf(s_path[m], sizeof s_path[m], "/tmp/sma_fault_%d_XXXXXX", m);
        const int fd = mkstemp(s_path[m]);
        if (fd < 0) {
            return -1;
        }
        FILE *f = fdopen(fd, "w");
        fputs(s_scn_text[m], f);
        fclose(f);
    }
    return 0;
}

static int s_teardown(void **state)
{
    (void)state;
    for (int m = 0; m < M_COUNT; ++m) {
        remove(s_path[m]);
    }
    return 0;
}

typedef struct {
    const char *spec;      /* --fault argument (at t = 1 s) */
    unsigned expect;       /* sup_fault_t */
    unsigned bound;        /* ticks from injection to the cut, inclusive */
    const char *extra;     /* an extra parameter, or NULL */
} case_t;

/* Bounds (ticks at 5 kHz) from sup_supervisor.c / docs/safety.md. Two are
 * computed in s_run_case: no-response (the 2 s plus the force filter's
 * settling below sup.f_resp for the step the slip causes) and the overload
 * ramp (1 tick from the reading reaching the ADC rail). */
#define S_EITHER_HOT_OR_DEAD 0xFFU

/* The rotated checks (wire open/short, supply, over-temperature, no
 * response) run every P = SUP_ROT_TICKS ticks and trip after
 * k = ceil((w - 1) / P) + 1 checks that see the condition for a debounce of
 * w ticks; the first check comes at most P - 1 ticks after the condition
 * starts, so the bound is B(w) = P k (sup_supervisor.c; w >= 2 here):
 * sup.wire_ticks 5 -> 8, sup.hot_s 0.5 s = 2500 ticks -> 2504, sup.resp_s
 * 2 s = 10000 -> 10004. The keepalive check, also rotated, sees the last
 * new sequence number up to P - 1 ticks late and times out at its first
 * turn K or more ticks after that: P ceil(K / P) + P - 1, 503 for
 * K = 500 (sup.keepalive_s 0.1 s). */
#define S_ROT(w) (SUP_ROT_TICKS * (((w) - 2U) / SUP_ROT_TICKS + 2U))
#define S_KEEPALIVE(k) (SUP_ROT_TICKS * (((k) + SUP_ROT_TICKS - 1U) / SUP_ROT_TICKS) + SUP_ROT_TICKS - 1U)

static const case_t s_single[] = {
    {"wire_open_left@1", SUP_F_WIRE_OPEN, S_ROT(5U), NULL},
    {"wire_short_left@1", SUP_F_WIRE_SHORT, S_ROT(5U), NULL},
    {"loadcell_open_left@1", SUP_F_LC_OPEN, 1, NULL},
    {"loadcell_short_left@1", SUP_F_LC_SHORT, 1, NULL},
    {"adc_stale@1", SUP_F_ADC_STALE, 3, NULL},
    {"adc_stuck@1", SUP_F_ADC_STUCK, 501, NULL},
    {"overforce@1", SUP_F_OVERFORCE, 1, NULL},
    {"estop@1", SUP_F_ESTOP, 1, NULL},
    {"limit_switch@1", SUP_F_LIMIT, 1, NULL},
    {"keepalive_lost@1", SUP_F_KEEPALIVE, S_KEEPALIVE(500U), "sup.keepalive_s=0.1"},
    {"bus_off@1", SUP_F_BUS_OFF, 1, NULL},
    {"isr_overrun@1", SUP_F_ISR_OVERRUN, 1, NULL},
    /* A slipped wire in single mode is driven at 5 W with no resistance
     * rule: it overheats before the no-response time runs out, and either
     * detection is the right one (S_EITHER_HOT_OR_DEAD). */
    {"wire_slip_left@1", S_EITHER_HOT_OR_DEAD, 0 /* computed */, NULL},
};
static const case_t s_diff[] = {
    {"wire_open_right@1", SUP_F_WIRE_OPEN, S_ROT(5U), NULL},
    {"wire_short_left@1", SUP_F_WIRE_SHORT, S_ROT(5U), NULL},
    {"loadcell_open_right@1", SUP_F_LC_OPEN, 1, NULL},
    {"loadcell_short_right@1", SUP_F_LC_SHORT, 1, NULL},
    {"adc_stale@1", SUP_F_ADC_STALE, 3, NULL},
    {"overforce@1", SUP_F_OVERFORCE, 1, NULL},
    {"estop@1", SUP_F_ESTOP, 1, NULL},
    {"keepalive_lost@1", SUP_F_KEEPALIVE, S_KEEPALIVE(500U), "sup.keepalive_s=0.1"},
    {"bus_off@1", SUP_F_BUS_OFF, 1, NULL},
    {"isr_overrun@1", SUP_F_ISR_OVERRUN, 1, NULL},
    {"wire_slip_left@1", SUP_F_NO_RESPONSE, 0 /* computed */, NULL},
};
static const case_t s_pos[] = {
    {"encoder_glitch@1", SUP_F_ENC_GLITCH, 1, NULL},
    {"wire_open_left@1", SUP_F_WIRE_OPEN, S_ROT(5U), NULL},
    {"loadcell_open_left@1", SUP_F_LC_OPEN, 1, NULL},
    {"limit_switch@1", SUP_F_LIMIT, 1, NULL},
    {"estop@1", SUP_F_ESTOP, 1, NULL},
    {"adc_stale@1", SUP_F_ADC_STALE, 3, NULL},
};
/* Over-temperature can occur only where no resistance rule caps the power
 * (eq. 6.3 holds a wire that reads hot at exactly Plo = sup.p_hot in the
 * diff, pos and openloop modes): single mode's constant 5 W ceiling. */
static const case_t s_open[] = {
    {"wire_open_left@1", SUP_F_WIRE_OPEN, S_ROT(5U), NULL},
    {"supply_low@1", SUP_F_SUPPLY, S_ROT(5U), "sup.vsup_max=30"},
};
static const case_t s_hot[] = {
    {"overtemp_left@1", SUP_F_OVERTEMP, S_ROT(2500U), NULL},
};

static void s_run_case(int mode, const case_t *k)
{
    char fault[64];
    snprintf(fault, sizeof fault, "fault=%s", k->spec);
    const char *sets[4] = {fault, k->extra, NULL, NULL};
    if (k->extra != NULL && strcmp(k->extra, "sup.vsup_max=30") == 0) {
        sets[2] = "sup.vsup_min=18";
    }
    cl_trace_t c;
    assert_int_equal(cl_run(&c, s_path[mode], sets), 0);
    /* Every tick reached the sink: nothing recorded is lost. */
    assert_true(c.n + 1U == c.cap);
    const size_t i_f = cl_idx(&c, 1.0);
    /* Running normally before the fault. */
    assert_int_equal(c.fault[i_f - 1], 0);
    size_t i_d = c.n;
    for (size_t i = i_f; i < c.n; ++i) {
        if (c.fault[i] != 0U) {
            i_d = i;
            break;
        }
    }
    const unsigned ticks = (unsigned)(i_d - i_f + 1U);
    unsigned bound = k->bound;
    if (k->expect == SUP_F_NO_RESPONSE || k->expect == S_EITHER_HOT_OR_DEAD) {
        /* The reading falls from F0 to 0 through the 600 rad/s filter,
         * which rings (a 4th-order Butterworth overshoots ~11 %); the
         * no-response time starts once it stays below sup.f_resp. The
         * bound adds the filter's own settling for this step, computed
         * with the core's filter. */
        ctl_filter_coef_t fc;
        ctl_filter_state_t fs;
        assert_int_equal(ctl_filter_design(&fc, 600.0, c.rate), 0);
        const double f0 = c.fm_l[i_f - 1];
        ctl_filter_reset(&fs, (int32_t)(f0 * 4194304.0));
        unsigned last = 0U;
        for (unsigned n = 1U; n < 5000U; ++n) {
            const double y = ctl_filter_step(&fs, &fc, 0) / 4194304.0;
            if (y >= 0.05) {
                last = n;
            }
        }
        bound = S_ROT(10000U) + last + 1U;
    }
    if (k->expect == SUP_F_OVERFORCE) {
        /* From the tick the unfiltered reading reaches the ADC's +9 N rail
         * (the loop backs off as the pull grows, so this is later than
         * (9 - F0) / 50 s): the trip must come within 1 tick of it. */
        size_t i_r = i_f;
        while (i_r < c.n && c.fraw_l[i_r] < 9.0 - 18.0 / 65536.0 * 1.5) {
            ++i_r;
        }
        bound = (unsigned)(i_r - i_f) + 1U;
    }
    printf("  %-26s -> %-15s after %5u ticks (bound %u)\n", k->spec,
           sup_fault_name(i_d < c.n ? c.fault[i_d] : 0U), ticks, bound);
    assert_true(i_d < c.n);
    if (k->expect == S_EITHER_HOT_OR_DEAD) {
        assert_true(c.fault[i_d] == SUP_F_NO_RESPONSE || c.fault[i_d] == SUP_F_OVERTEMP);
    } else {
        assert_int_equal(c.fault[i_d], k->expect);
    }
    assert_true(ticks <= bound);
    /* Heaters at zero from the detecting tick to the end: latched, no
     * automatic re-arm. */
    for (size_t i = i_d; i < c.n; ++i) {
        if (c.p_l[i] != 0.0 || c.p_r[i] != 0.0 || c.i_l[i] != 0.0 || c.i_r[i] != 0.0) {
            fail_msg("%s: heater power at tick %zu after detection", k->spec, i - i_d);
        }
    }
    cl_free(&c);
}

static void s_mode(int mode, const case_t *cases, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        s_run_case(mode, &cases[i]);
    }
}

static void test_single_mode(void **state) { (void)state; s_mode(M_SINGLE, s_single, sizeof s_single / sizeof s_single[0]); }
static void test_diff_mode(void **state) { (void)state; s_mode(M_DIFF, s_diff, sizeof s_diff / sizeof s_diff[0]); }
static void test_pos_mode(void **state) { (void)state; s_mode(M_POS, s_pos, sizeof s_pos / sizeof s_pos[0]); }
static void test_openloop_mode(void **state) { (void)state; s_mode(M_OPEN, s_open, sizeof s_open / sizeof s_open[0]); }
static void test_single_hot(void **state) { (void)state; s_mode(M_HOT, s_hot, sizeof s_hot / sizeof s_hot[0]); }

/* Clear: refused while the cause is present, honoured once it has gone,
 * and the board stays disarmed until an explicit arm. */
static void test_clear_and_rearm(void **state)
{
    (void)state;
    /* The limit switch is asserted from 1.0 to 1.5 s. */
    const char *sets[] = {"fault=limit_switch@1:0.5", "fault=clear@1.2", "fault=clear@1.7",
                          "fault=arm@2.2", NULL};
    cl_trace_t c;
    assert_int_equal(cl_run(&c, s_path[M_DIFF], sets), 0);
    const size_t at12 = cl_idx(&c, 1.25), at17 = cl_idx(&c, 1.75), at22 = cl_idx(&c, 2.25);
    assert_int_equal(c.fault[at12], SUP_F_LIMIT);        /* clear refused */
    assert_int_equal(c.fault[at17], 0);                  /* cleared */
    assert_true(c.p_l[at17] == 0.0 && c.p_r[at17] == 0.0); /* still disarmed */
    for (size_t i = cl_idx(&c, 1.0) + 1; i < cl_idx(&c, 2.2); ++i) {
        assert_true(c.i_l[i] == 0.0 && c.i_r[i] == 0.0);
    }
    assert_true(c.p_l[at22] + c.p_r[at22] > 0.0);         /* running again */
    cl_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_single_mode), cmocka_unit_test(test_diff_mode),
        cmocka_unit_test(test_pos_mode), cmocka_unit_test(test_openloop_mode),
        cmocka_unit_test(test_single_hot),
        cmocka_unit_test(test_clear_and_rearm),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
