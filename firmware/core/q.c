/* Fixed-point helpers that are too large to inline (see q.h). */
#include "q.h"

/* |x| as uint64: exact for every int64, INT64_MIN included (2^63). */
static uint64_t s_mag(int64_t x)
{
    return (x < 0) ? (uint64_t)(-(x + 1)) + 1U : (uint64_t)x;
}

int32_t q_div_sym(int64_t a, int64_t b)
{
    /* Magnitudes, round half away from zero on the remainder, then sign
     * and saturate. b == 0 (ub == 0) gives the saturated sign of a. */
    const uint64_t ua = s_mag(a);
    const uint64_t ub = s_mag(b);
    if (ub == 0U) {
        return a >= 0 ? INT32_MAX : INT32_MIN;
    }
    const int neg = (a < 0) != (b < 0);
    uint64_t q, r;
    if (ub < ((uint64_t)1 << 24) && ua < ((uint64_t)1 << 56)) {
        /* The tick's case (R = V / I: ua < 2^55, I < 1 A): long division
         * in 32-bit words, the top 32 bits of ua and then three 8-bit
         * digits; each remainder is < ub < 2^24, so (r << 8) + digit fits
         * 32 bits. A top quotient >= 2^8 means q >= 2^32: saturated. Four
         * UDIVs instead of a 64-bit library division. */
        const uint32_t d = (uint32_t)ub;
        const uint32_t top = (uint32_t)(ua >> 24);
        uint32_t qw = top / d;
        uint32_t rw = top - qw * d;
        if (qw >= 256U) {
            return neg ? INT32_MIN : INT32_MAX;
        }
        for (unsigned i = 0U; i < 3U; ++i) {
            const unsigned sh = 16U - 8U * i;
            const uint32_t n = (rw << 8) | (uint32_t)((ua >> sh) & 0xFFU);
            const uint32_t qd = n / d;
            rw = n - qd * d;
            qw = (qw << 8) | qd;
        }
        q = qw;
        r = rw;
    } else {
        q = ua / ub;
        r = ua % ub;
    }
    if (r >= ub - r) {
        ++q;
    }
    if (q > (uint64_t)INT32_MAX) {
        return neg ? INT32_MIN : INT32_MAX;
    }
    return neg ? -(int32_t)q : (int32_t)q;
}
