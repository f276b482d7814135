/* host_sim as a virtual CAN board: the frames a board would send for each
 * control tick (the board service's streamer), written to a candump log
 * (can_dump_*) and/or a SocketCAN interface (can_sock_*, can_sock.c). */
#ifndef CAN_DUMP_H
#define CAN_DUMP_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "sim.h"
#include "svc_stream.h"

/* One frame as a candump log line without the newline, as candump -l
 * writes it: "(SSSSSSSSSS.UUUUUU) iface ID#DATA" (classic) or
 * "(...) iface ID##FDATA" (FD, F = flags nibble, 1 = bit-rate switch);
 * t_us is the time stamp in microseconds (epoch time in a log). Returns
 * the length, or -1. */
int can_dump_format(char *buf, size_t n, int64_t t_us, const char *iface,
                    const svc_frame_t *f);

/* Time stamps are epoch seconds, as candump -l's: tools that read candump
 * logs (log2asc, python-can, smactl) take the first stamp for the date of
 * the recording, and log2asc misreads a log that starts near 0. */
#define CAN_DUMP_START_MAX_S 9999999999LL /* candump -l's 10-digit seconds */

typedef struct {
    FILE *f;
    const char *iface;     /* interface name written in the log */
    int64_t start_us;      /* the stamp of simulated time 0 (epoch microseconds) */
    long frames;           /* frames written */
    int error;
} can_dump_t;

/* "SECONDS[.UUUUUU]" (epoch seconds, at most 6 decimals, at most
 * CAN_DUMP_START_MAX_S) into microseconds: 0, or -1 for anything else. */
int can_dump_parse_start(const char *s, int64_t *start_us);

/* The wall clock now, in epoch microseconds: a log's default start. */
int64_t can_dump_now_us(void);

/* Open path for writing ("-" = stdout), simulated time 0 stamped
 * start_us. Returns 0, or -1 (errno set) with nothing to close but d->f
 * if non-NULL. */
int can_dump_open(can_dump_t *d, const char *path, const char *iface, int64_t start_us);

/* Append n frames sent at simulated time t_s (stamped start_us + t_s). */
void can_dump_write(can_dump_t *d, double t_s, const svc_frame_t *fr, int n);

/* Flush and close; 0, or -1 if any write failed. */
int can_dump_close(can_dump_t *d);

/* One candump log line (-L format, as can_dump_format writes it and
 * candump -L prints it) back into a frame: 1, 0 for a line that holds no
 * data frame (empty, a remote or error frame, an extended id), -1 for a
 * malformed line. *t_s gets the time stamp. */
int can_dump_parse(const char *line, double *t_s, svc_frame_t *f);

#endif
