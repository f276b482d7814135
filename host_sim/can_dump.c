/* candump log writer; see can_dump.h. */
#include "can_dump.h"

#include <math.h>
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

int can_dump_open(can_dump_t *d, const char *path, const char *iface,
                  unsigned node, int fd, double rate_hz)
{
    memset(d, 0, sizeof *d);
    d->iface = iface != NULL ? iface : "can0";
    sma_streamer_init(&d->st, (uint8_t)node, (uint8_t)(fd ? 1 : 0),
                      (uint32_t)lround(rate_hz));
    d->f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    return d->f != NULL ? 0 : -1;
}

void can_dump_sink(void *ctx, const sim_tick_t *tk)
{
    can_dump_t *d = ctx;
    sma_frame_t fr[SMA_STREAM_MAX_FRAMES];
    sma_board_status_t bs;
    const tlm_snapshot_t *t = tk->tlm;
    bs.fault = t->fault;
    bs.state = (uint8_t)(t->fault ? SMA_STATE_FAULT
                                  : (t->mode != 0U ? SMA_STATE_RUNNING : SMA_STATE_ARMED));
    const double cs = tk->t_s * 100.0;
    bs.uptime_cs = cs > 0.0 ? (uint32_t)fmod(floor(cs + 0.5), 16777216.0) : 0U;
    bs.isr_load_hp = 0U;   /* not measured on the host */
    const int n = sma_stream_tick(&d->st, t, &bs, fr);
    char line[256];
    for (int i = 0; i < n; ++i) {
        if (can_dump_format(line, sizeof line, tk->t_s, d->iface, &fr[i]) < 0 ||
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
