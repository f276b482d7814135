/* candump log writer and reader; see can_dump.h. */
#include "can_dump.h"

#include <math.h>
#include <string.h>
#include <time.h>

int can_dump_format(char *buf, size_t n, int64_t t_us, const char *iface,
                    const svc_frame_t *f)
{
    static const char hex[] = "0123456789ABCDEF";
    if (f->len > 64U || (!f->fd && f->len > 8U) || t_us < 0) {
        return -1;
    }
    int k = snprintf(buf, n, "(%010lld.%06lld) %s %03X#%s", (long long)(t_us / 1000000),
                     (long long)(t_us % 1000000), iface, (unsigned)(f->id & 0x7ffU),
                     f->fd ? "#1" : "");
    if (k < 0 || (size_t)k + 2U * f->len + 1U > n) {
        return -1;
    }
    for (unsigned i = 0; i < f->len; ++i) {
        buf[k++] = hex[f->data[i] >> 4];
        buf[k++] = hex[f->data[i] & 15U];
    }
    buf[k] = '\0';
    return k;
}

int can_dump_parse_start(const char *s, int64_t *start_us)
{
    int64_t sec = 0, us = 0;
    int nsec = 0, nfrac = 0;
    const char *p = s;
    for (; *p >= '0' && *p <= '9'; ++p, ++nsec) {
        if (nsec >= 10) {
            return -1;
        }
        sec = sec * 10 + (*p - '0');
    }
    if (nsec == 0) {
        return -1;
    }
    if (*p == '.') {
        for (++p; *p >= '0' && *p <= '9'; ++p, ++nfrac) {
            if (nfrac >= 6) {
                return -1;
            }
            us = us * 10 + (*p - '0');
        }
        if (nfrac == 0) {
            return -1;
        }
        for (int i = nfrac; i < 6; ++i) {
            us *= 10;
        }
    }
    if (*p != '\0' || sec > CAN_DUMP_START_MAX_S) {
        return -1;
    }
    *start_us = sec * 1000000 + us;
    return 0;
}

int64_t can_dump_now_us(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_REALTIME, &ts) != 0) {
        return 0;
    }
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)(ts.tv_nsec / 1000);
}

int can_dump_open(can_dump_t *d, const char *path, const char *iface, int64_t start_us)
{
    memset(d, 0, sizeof *d);
    d->iface = iface != NULL ? iface : "can0";
    d->start_us = start_us;
    d->f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    return d->f != NULL ? 0 : -1;
}

void can_dump_write(can_dump_t *d, double t_s, const svc_frame_t *fr, int n)
{
    char line[256];
    /* Whole microseconds, added as integers: a double holds epoch seconds
     * to about 0.2 us only. */
    const int64_t t_us = d->start_us + (int64_t)llround(t_s * 1e6);
    for (int i = 0; i < n; ++i) {
        if (can_dump_format(line, sizeof line, t_us, d->iface, &fr[i]) < 0 ||
            fprintf(d->f, "%s\n", line) < 0) {
            d->error = 1;
        } else {
            d->frames++;
        }
    }
}

int can_dump_close(can_dump_t *d)
{
    if (d->f == NULL) {
        return -1;
    }
    if (fflush(d->f) != 0 || ferror(d->f)) {
        d->error = 1;
    }
    if (d->f != stdout && fclose(d->f) != 0) {
        d->error = 1;
    }
    d->f = NULL;
    return d->error ? -1 : 0;
}

static int s_hex(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

int can_dump_parse(const char *line, double *t_s, svc_frame_t *f)
{
    char iface[32];
    char body[300];
    while (*line == ' ' || *line == '\t') {
        ++line;
    }
    if (*line == '\0' || *line == '\n' || *line == '#') {
        return 0;
    }
    if (sscanf(line, "(%lf) %31s %299s", t_s, iface, body) != 3) {
        return -1;
    }
    const char *hash = strchr(body, '#');
    if (hash == NULL || hash == body) {
        return -1;
    }
    const size_t idlen = (size_t)(hash - body);
    if (idlen == 8U) {
        return 0; /* 29-bit id: not this protocol's */
    }
    if (idlen != 3U) {
        return -1;
    }
    uint32_t id = 0U;
    for (size_t i = 0; i < idlen; ++i) {
        const int h = s_hex(body[i]);
        if (h < 0) {
            return -1;
        }
        id = (id << 4) | (uint32_t)h;
    }
    if (id > 0x7ffU) {
        return -1;
    }
    const char *d = hash + 1;
    memset(f, 0, sizeof *f);
    f->id = id;
    if (*d == 'R' || *d == 'r') {
        return 0;
    }
    if (*d == '#') {
        if (s_hex(d[1]) < 0) {
            return -1;
        }
        f->fd = 1U;
        d += 2;
    }
    const size_t n = strlen(d);
    const size_t max = f->fd ? 64U : 8U;
    if (n % 2U != 0U || n / 2U > max) {
        return -1;
    }
    for (size_t i = 0; i < n / 2U; ++i) {
        const int hi = s_hex(d[2U * i]);
        const int lo = s_hex(d[2U * i + 1U]);
        if (hi < 0 || lo < 0) {
            return -1;
        }
        f->data[i] = (uint8_t)((hi << 4) | lo);
    }
    f->len = (uint8_t)(n / 2U);
    return 1;
}
