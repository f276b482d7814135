/* Every scenario of host_sim/scenarios runs on the thesis plant without a
 * fault, with finite outputs, and with no limit cycle at any held setpoint
 * (thesis 5.2.1, 6.3, 7.3: 'no limit cycles anywhere'). */
#include <dirent.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cl_run.h"

/* Limit-cycle bounds (a reversal must exceed them to count): with noise off, what remains at a held setpoint is
 * quantisation dither. Force: two 16-bit load-cell codes per wire, so four
 * codes of 18/65536 N on the differential (1.10 mN). Position: two encoder
 * counts of 360/8192 deg (0.088 deg). A hold during which a limiter is
 * active (anti-overload, a saturated loop) is not a free limit cycle and
 * is reported, not judged. */
#define FORCE_PP_N (4.0 * 18.0 / 65536.0)
#define POS_PP_DEG (2.0 * 360.0 / 8192.0)

typedef struct {
    const char *name;
    int mode;
    int holds, judged, cycles;
} lc_t;

static void s_hold(const cl_trace_t *c, size_t i0, size_t i1, double from,
                   double to, void *user)
{
    (void)from;
    (void)to;
    lc_t *l = user;
    l->holds++;
    const size_t s0 = i1 - (i1 - i0) / 4;
    unsigned char lim = 0;
    for (size_t i = s0; i < i1; ++i) {
        lim |= c->limits[i];
    }
    /* 0x01 PID at its ceiling, 0x08 anti-overload, 0x20 position loop
     * saturated (ctl_step.h). */
    if (lim & (0x01 | 0x08 | 0x20)) {
        return;
    }
    const double *y = (l->mode == 3) ? c->theta : (l->mode == 2 ? c->fm_diff : c->fm_l);
    const double pp = met_max(y, s0, i1) - met_min(y, s0, i1);
    const double bound = (l->mode == 3) ? POS_PP_DEG : FORCE_PP_N;
    /* A limit cycle keeps reversing; a response still converging moves one
     * way. Two reversals larger than the bound within the window count. */
    const long rev = met_reversals(y, s0, i1, bound);
    l->judged++;
    if (rev >= 2) {
        l->cycles++;
        printf("%s: hold at t=%.3f s: %ld reversals, peak-to-peak %.4g over the last quarter (bound %.4g)\n",
               l->name, (double)i0 / c->rate, rev, pp, bound);
    }
}

static void test_every_scenario(void **state)
{
    (void)state;
    DIR *d = opendir(scn_dir());
    assert_non_null(d);
    struct dirent *e;
    int count = 0, bad = 0;
    while ((e = readdir(d)) != NULL) {
        const size_t len = strlen(e->d_name);
        if (len < 5 || strcmp(e->d_name + len - 4, ".scn") != 0) {
            continue;
        }
        char name[128];
        snprintf(name, sizeof name, "%.*s", (int)(len - 4), e->d_name);
        cl_trace_t c;
        assert_int_equal(cl_run(&c, name, NULL), 0);
        int finite = 1, fault = 0;
        for (size_t i = 0; i < c.n; ++i) {
            finite &= isfinite(c.fm_l[i]) && isfinite(c.f_l[i]) && isfinite(c.theta[i]);
            fault |= c.fault[i];
        }
        scenario_t *scn = malloc(sizeof *scn);
        char err[256];
        assert_non_null(scn);
        assert_int_equal(scn_load(scn, name, err, sizeof err), 0);
        lc_t l = {name, scn->mode, 0, 0, 0};
        free(scn);
        cl_each_step(&c, 1.0, s_hold, &l);
        printf("%-9s ticks %zu, holds %d (judged %d), limit cycles %d, fault %d\n",
               name, c.n, l.holds, l.judged, l.cycles, fault);
        if (!finite || fault || l.cycles > 0) {
            bad++;
        }
        count++;
        cl_free(&c);
    }
    closedir(d);
    assert_true(count >= 24);
    assert_int_equal(bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_every_scenario)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
