/* Compiler hints, in one place: which side of a test the tick takes almost
 * always, and which functions it almost never calls. With GCC the likely
 * side is laid out as the fall-through (a taken branch refills the
 * Cortex-M4's pipeline, 2-4 cycles: docs/firmware.md "ISR cost"), and a
 * cold function is kept out of line so that its caller keeps its values in
 * registers instead of saving them for code it skips. Other compilers get
 * the plain test and an ordinary function. The value of CTL_LIKELY(c) and
 * CTL_UNLIKELY(c) is c as a Boolean (0 or 1). */
#ifndef CTL_COMPILER_H
#define CTL_COMPILER_H

#if defined(__GNUC__)
#define CTL_LIKELY(c) (__builtin_expect(((c) ? 1 : 0), 1) != 0)
#define CTL_UNLIKELY(c) (__builtin_expect(((c) ? 1 : 0), 0) != 0)
#define CTL_COLD __attribute__((cold, noinline))
#else
#define CTL_LIKELY(c) (((c) ? 1 : 0) != 0)
#define CTL_UNLIKELY(c) (((c) ? 1 : 0) != 0)
#define CTL_COLD
#endif

#endif
