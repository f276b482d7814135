/* Fixed-point helpers that are too large to inline (see q.h). */
#include "q.h"

/* Integer square root: the bit-by-bit method (one result bit per pass,
 * no division), starting at the highest even bit not above x's top bit. */
uint32_t q_isqrt32(uint32_t x)
{
    uint32_t res = 0U;
    if (x == 0U) {
        return 0U;
    }
    const unsigned top = 31U - (unsigned)__builtin_clz(x);
    uint32_t bit = (uint32_t)1 << (top & ~1U);
    while (bit != 0U) {
        if (x >= res + bit) {
            x -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return res;
}

/* |x| as uint64: exact for every int64, INT64_MIN included (2^63). */
static uint64_t s_mag(int64_t x)
{
    return (x < 0) ? (uint64_t)(-(x + 1)) + 1U : (uint64_t)x;
}

int32_t q_div_round(int64_t a, int64_t b)
{
    /* Magnitudes, round half away from zero on the remainder, then sign
     * and saturate. b == 0 (ub == 0) gives the saturated sign of a. */
    const uint64_t ua = s_mag(a);
    const uint64_t ub = s_mag(b);
    if (ub == 0U) {
        return a >= 0 ? INT32_MAX : INT32_MIN;
    }
    uint64_t q = ua / ub;
    const uint64_t r = ua % ub;
    if (r >= ub - r) {
        ++q;
    }
    const int neg = (a < 0) != (b < 0);
    if (q > (uint64_t)INT32_MAX) {
        return neg ? INT32_MIN : INT32_MAX;
    }
    return neg ? -(int32_t)q : (int32_t)q;
}
