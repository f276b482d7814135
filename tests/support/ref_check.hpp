// Minimal self-contained check counter for the C++/Eigen reference tests.
// Every check prints on failure with the values involved; ref_summary()
// prints the final "N passed, M failed" line and gives the exit status.
#ifndef REF_CHECK_HPP
#define REF_CHECK_HPP

#include <cstdarg>
#include <cstdio>

namespace ref {

struct counters {
    int passed = 0;
    int failed = 0;
};

inline counters &tally()
{
    static counters c;
    return c;
}

#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
inline bool check_impl(bool ok, const char *file, int line, const char *fmt,
                       ...)
{
    if (ok) {
        ++tally().passed;
        return true;
    }
    ++tally().failed;
    std::fprintf(stdout, "FAIL %s:%d: ", file, line);
    va_list ap;
    va_start(ap, fmt);
    std::vfprintf(stdout, fmt, ap);
    va_end(ap);
    std::fputc('\n', stdout);
    return false;
}

inline int summary()
{
    std::printf("%d passed, %d failed\n", tally().passed, tally().failed);
    return tally().failed > 0 ? 1 : 0;
}

} // namespace ref

// REF_CHECK(cond, "format", args...): counts one check; on failure prints
// the location, the condition text and the formatted values.
#define REF_CHECK(cond, ...) \
    ::ref::check_impl((cond), __FILE__, __LINE__, "(" #cond ") " __VA_ARGS__)

#endif
