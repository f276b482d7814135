/* Interrupt masking on the Cortex-M4: PRIMASK (ARM DDI 0403E, B5.2.3: MRS
 * reads it, CPSID i sets it, MSR writes it back); see hal_irq.h. With
 * SMA_HAL_FAKE (host tests) fake_primask (tests/fakes) stands for the
 * register. */
#include "hal_irq.h"

#include "stm32g4_regs.h"

#if defined(SMA_HAL_FAKE)
uint32_t hal_irq_off(void)
{
    const uint32_t prev = fake_primask;
    fake_primask = 1U;
    return prev;
}

void hal_irq_restore(uint32_t prev)
{
    fake_primask = prev & 1U;
}
#else
uint32_t hal_irq_off(void)
{
    uint32_t prev;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(prev)::"memory");
    return prev;
}

void hal_irq_restore(uint32_t prev)
{
    const uint32_t pm = prev & 1U; /* PRIMASK.PM, bit 0: the rest is reserved */
    __asm__ volatile("msr primask, %0" ::"r"(pm) : "memory");
}
#endif
