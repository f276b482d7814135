/* host_sim as a virtual CAN board: the frames a board would send for each
 * control tick (firmware/proto's streamer), written to a candump log
 * (can_dump_*) and/or a SocketCAN interface (can_sock_*, can_sock.c). */
#ifndef CAN_DUMP_H
#define CAN_DUMP_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "sim.h"
#include "sma_stream.h"

/* One frame as a candump log line without the newline:
 * "(seconds) iface ID#DATA" (classic) or "(seconds) iface ID##FDATA" (FD,
 * F = flags nibble, 1 = bit-rate switch). Returns the length, or -1. */
int can_dump_format(char *buf, size_t n, double t_s, const char *iface,
                    const sma_frame_t *f);

typedef struct {
    FILE *f;
    const char *iface;     /* interface name written in the log */
    long frames;           /* frames written */
    int error;
} can_dump_t;

/* Open path for writing ("-" = stdout). Returns 0, or -1 (errno set)
 * with nothing to close but d->f if non-NULL. */
int can_dump_open(can_dump_t *d, const char *path, const char *iface);

/* Append n frames sent at simulated time t_s. */
void can_dump_write(can_dump_t *d, double t_s, const sma_frame_t *fr, int n);

/* Flush and close; 0, or -1 if any write failed. */
int can_dump_close(can_dump_t *d);

/* One candump log line (-L format, as can_dump_format writes it and
 * candump -L prints it) back into a frame: 1, 0 for a line that holds no
 * data frame (empty, a remote or error frame, an extended id), -1 for a
 * malformed line. *t_s gets the time stamp. */
int can_dump_parse(const char *line, double *t_s, sma_frame_t *f);

#endif
