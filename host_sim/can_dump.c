/* candump log writer and reader; see can_dump.h. */
#include "can_dump.h"

#include <string.h>

int can_dump_format(char *buf, size_t n, double t_s, const char *iface,
                    const sma_frame_t *f)
{
    static const char hex[] = "0123456789ABCDEF";
    if (f->len > 64U || (!f->fd && f->len > 8U)) {
        return -1;
    }
    int k = snprintf(buf, n, "(%.6f) %s %03X#%s", t_s, iface, (unsigned)(f->id & 0x7ffU),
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

int can_dump_open(can_dump_t *d, const char *path, const char *iface)
{
    memset(d, 0, sizeof *d);
    d->iface = iface != NULL ? iface : "can0";
    d->f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    return d->f != NULL ? 0 : -1;
}

void can_dump_write(can_dump_t *d, double t_s, const sma_frame_t *fr, int n)
{
    char line[256];
    for (int i = 0; i < n; ++i) {
        if (can_dump_format(line, sizeof line, t_s, d->iface, &fr[i]) < 0 ||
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

int can_dump_parse(const char *line, double *t_s, sma_frame_t *f)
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
