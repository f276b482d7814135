/* Fixed-point helpers that are too large to inline (see q.h). */
#include "q.h"

uint32_t q_isqrt64(uint64_t x)
{
    uint64_t res = 0U;
    if (x == 0U) {
        return 0U;
    }
    /* Start at the highest even bit position not above x's top bit. */
    const unsigned top = 63U - (unsigned)__builtin_clzll(x);
    uint64_t bit = (uint64_t)1 << (top & ~1U);

    while (bit != 0U) {
        if (x >= res + bit) {
            x -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return (uint32_t)res;
}

int32_t q_div_round(int64_t a, int64_t b)
{
    if (b == 0) {
        return a >= 0 ? INT32_MAX : INT32_MIN;
    }
    if (b < 0) {
        /* -INT64_MIN is UB; clip both to the symmetric range first. */
        a = (a == INT64_MIN) ? -INT64_MAX : a;
        b = (b == INT64_MIN) ? -INT64_MAX : b;
        a = -a;
        b = -b;
    }
    const int64_t half = b / 2;
    int64_t q;
    if (a >= 0) {
        q = (a > INT64_MAX - half) ? (a / b) : ((a + half) / b);
    } else {
        q = (a < INT64_MIN + half) ? (a / b) : ((a - half) / b);
    }
    return q_sat32(q);
}
