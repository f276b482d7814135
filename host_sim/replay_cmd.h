/* sma_sim replay: a candump log of a board's replay stream (stream TLM_RAW,
 * firmware/service/svc_rawtx.h) in, the board's snapshot of every tick out,
 * computed by rerunning the core (replay_rx.h). smactl log calls it for
 * logs that hold the replay stream. */
#ifndef REPLAY_CMD_H
#define REPLAY_CMD_H

/* argv[0] is "replay". Returns the exit status: 0, 1 run-time failure (no
 * tick replayed, a keyframe that differs from the replay, a write error),
 * 2 bad input (one line on stderr). */
int replay_cmd_main(int argc, char **argv);

#endif
