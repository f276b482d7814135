/* Self-test of the float check (CTest fw_float_check_selftest, expected to
 * FAIL the check): a root that reaches one soft-float helper (double) and
 * one FPU instruction (float) through a call chain. Never flashed. */
#include <stdint.h>

volatile double g_probe_d;
volatile float g_probe_f;
int32_t probe_root(int32_t x);
void probe_start(void);

static __attribute__((noinline)) int32_t s_leaf(int32_t x)
{
    g_probe_d = g_probe_d * 1.5 + (double)x;   /* __aeabi_dmul, __aeabi_dadd */
    g_probe_f = g_probe_f * 0.5f;               /* vmul.f32 */
    return (int32_t)g_probe_d;
}

__attribute__((used, noinline)) int32_t probe_root(int32_t x)
{
    return s_leaf(x) + 1;
}

void probe_start(void)
{
    (void)probe_root(3);
    for (;;) {
    }
}
