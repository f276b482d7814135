# smadrive CAN protocol: the one definition.
#
# proto/gen_proto.py turns this file into proto/generated/: sma_proto.[ch]
# (pure C11 pack/unpack) and smadrive.dbc; smactl reads it at run time.
# tests/proto/test_proto_gen.py fails when the generated files are not up
# to date (regenerate: /usr/bin/python3 proto/gen_proto.py).
# docs/protocol.md explains the design.
#
# Identifiers (11-bit, classic and FD alike): id = func << 5 | node.
#   node 0..31 (up to 32 boards on one bus); func 1..63 per message below.
#   id 0x000 (func 0, node 0) is the broadcast command every board obeys.
# Signals: Intel (little-endian) bit order, packed from bit 0 in the order
# listed unless 'start' is given; raw integers with a scale (physical =
# raw * scale); 'signed' two's complement; 'float' = IEEE-754 float32.
# 'min'/'max' (physical) on a command signal: the board refuses values
# outside (error RANGE). 'enum' names a value table: values outside it are
# refused (error ENUM). 'none' is a raw sentinel meaning "no value".

version: 1
node_bits: 5
broadcast_id: 0x000

enums:
  # state and fault follow firmware/core/sup_supervisor.h (sup_state_t, SUP_F_*)
  state:      {BOOT: 0, DISARMED: 1, ARMED: 2, RUNNING: 3, FAULT: 4, ESTOP: 5}
  mode:       {"OFF": 0, SINGLE: 1, DIFF: 2, POS: 3, OPENLOOP: 4}
  fault:      {NONE: 0, OVERFORCE: 1, LC_OPEN: 2, LC_SHORT: 3, ADC_STALE: 4, ADC_STUCK: 5,
               ENC_GLITCH: 6, WIRE_OPEN: 7, WIRE_SHORT: 8, OVERTEMP: 9, NO_RESPONSE: 10,
               LIMIT: 11, ESTOP: 12, KEEPALIVE: 13, BUS_OFF: 14, ISR_OVERRUN: 15,
               WDG_RESET: 16, HARDFAULT: 17, SUPPLY: 18}
  # Errors of the protocol layer (ACK frame). PARAM_RSP carries prm_err_t.
  proto_err:  {OK: 0, DLC: 1, UNKNOWN_ID: 2, ENUM: 3, RANGE: 4, STATE: 5, BUSY: 6}
  prm_err:    {OK: 0, UNKNOWN_KEY: 1, NOT_FINITE: 2, RANGE: 3, NOT_INTEGER: 4,
               INCONSISTENT: 5, PARSE: 6}
  command:    {KEEPALIVE: 0, ARM: 1, DISARM: 2, CLEAR_FAULTS: 3, ESTOP: 4, TARE: 5,
               CAPTURE_ARM: 6, CAPTURE_READ: 7, IDENTIFY: 8}
  param_op:   {GET: 0, SET: 1, SAVE: 2, LOAD_DEFAULTS: 3}
  # configuration store (firmware/config/cfg_store.h, docs/calibration.md)
  cfg_op:     {INFO: 0, LOAD: 1}
  cfg_status: {OK: 0, DEFAULTS: 1, FLASH: 2, INVALID: 3, REFUSED: 4, BUSY: 5}
  wave_shape: {"OFF": 0, STEP: 1, RAMP: 2, SINE: 3, TRAPEZOID: 4}
  stream:     {TLM_FORCE: 0, TLM_POWER: 1, TLM_POS: 2, TLM_FD: 3, HEARTBEAT: 4, STATUS: 5,
               TLM_RAW: 6}
  # replay stream (firmware/service/svc_rawtx.h): what a replay_blob carries
  blob_kind:  {KEYFRAME: 0, CONFIG: 1}
  # capture buffer (firmware/service/svc_capture.h): the signals it can record,
  # each as a 16-bit signed word in the unit and scale of its tlm_fd signal
  cap_sig:    {F_REF: 0, FM_L: 1, FM_R: 2, FRAW_L: 3, FRAW_R: 4, THETA: 5, THETA_REF: 6,
               P_L: 7, P_R: 8, P_DIFF: 9, I_L: 10, I_R: 11, R_L: 12, R_R: 13, NONE: 15}
  cap_trig:   {IMMEDIATE: 0, FAULT: 1, RISING: 2, FALLING: 3}
  cap_state:  {IDLE: 0, ARMED: 1, TRIGGERED: 2, DONE: 3, READING: 4}

messages:
  # ---------------------------------------------------------------- board -> laptop
  - name: heartbeat
    func: 0x01
    dir: tx
    dlc: 8
    rate_hz: 10
    doc: board state at 10 Hz (always on)
    signals:
      - {name: state, bits: 8, enum: state}
      - {name: mode, bits: 8, enum: mode}
      - {name: fault, bits: 8, enum: fault, doc: latched fault code}
      - {name: limits, bits: 8, doc: "limit flags (CTL_LIM_*): bit0 PID_SAT, 1 RAPID_L, 2 RAPID_R, 3 ANTIOVERLOAD, 4 ANTISLACK, 5 POS_SAT, 7 UNCAL (no stored calibration: arming refused)"}
      - {name: uptime, bits: 24, scale: 0.01, unit: s}
      - {name: isr_load, bits: 8, scale: 0.5, unit: "%", doc: control ISR time / tick period}

  - name: ack
    func: 0x02
    dir: tx
    dlc: 4
    doc: answer to every command frame (and to malformed ones)
    signals:
      - {name: req_func, bits: 8, doc: function code of the frame answered}
      - {name: err, bits: 8, enum: proto_err}
      - {name: detail, bits: 16, doc: "signal index (ENUM, RANGE) or received DLC (DLC); TARE refused with RANGE: cal_err_t << 8 | load-cell channel"}

  - name: param_rsp
    func: 0x03
    dir: tx
    dlc: 8
    doc: answer to param_req; err is the ctl_params code (prm_err_t)
    signals:
      - {name: key, bits: 8, doc: index in the ctl_params table}
      - {name: op, bits: 2, enum: param_op}
      - {name: err, bits: 3, enum: prm_err}
      - {name: pad, bits: 3}
      - {name: bad_key, bits: 8, doc: "INCONSISTENT: index of the key blamed (255 none)"}
      - {name: key_hash8, bits: 8, doc: "low byte of the request's key_hash (echo: matches the answer to the key asked for)"}
      - {name: value, float: true, unit: "", doc: value now in force}

  - name: config_rsp
    func: 0x04
    dir: tx
    dlc: 8
    doc: "answer to config_req: the store's live record and the result of the last save or load (param SAVE stores the live set; LOAD_DEFAULTS does not touch the store)"
    signals:
      - {name: op, bits: 4, enum: cfg_op}
      - {name: status, bits: 4, enum: cfg_status, doc: "last save/load: FLASH = erase/program failed (the previous record stands), INVALID = the set fails validation, REFUSED = uncalibrated board and no cal.* value set, BUSY = armed"}
      - {name: live_slot, bits: 8, none: 255, doc: "slot 0 or 1 holding the live record"}
      - {name: layout, bits: 8, doc: record layout version (CFG_LAYOUT_VERSION)}
      - {name: calibrated, bits: 1, doc: "1: a stored calibration is live (0: compiled defaults, arming refused)"}
      - {name: migrated, bits: 7, doc: "keys defaulted or ignored when the record was loaded (saturates at 127)"}
      - {name: seq, bits: 32, doc: sequence number of the live record (0 none)}

  - name: status
    func: 0x05
    dir: tx
    dlc: 8
    rate_hz: 1
    doc: "the board's receive and telemetry counters at 1 Hz (stream STATUS): malformed frames are ignored and counted here, never acted on"
    signals:
      - {name: rx_ok, bits: 16, doc: "command frames obeyed (wraps)"}
      - {name: rx_refused, bits: 16, doc: "frames refused: wrong length, unknown id, out-of-range value, wrong state (answered with the reason; wraps)"}
      - {name: rx_ignored, bits: 16, doc: "frames not for this board or board -> laptop ids (wraps)"}
      - {name: tlm_dropped, bits: 16, doc: "telemetry lost on the board: records the main loop could not take in time (ring full) plus frames the CAN controller could not queue (TX FIFO full) (wraps)"}

  - name: capture_info
    func: 0x06
    dir: tx
    dlc: 8
    doc: "capture buffer state: sent on every change (armed, triggered, done) and before a readout"
    signals:
      - {name: state, bits: 3, enum: cap_state}
      - {name: nch, bits: 3, doc: signals per sample (1..3)}
      - {name: pad, bits: 2}
      - {name: n_samples, bits: 16, doc: samples per signal in the buffer (done) or its depth}
      - {name: pre, bits: 16, doc: "samples before the trigger: sample 'pre' is the trigger tick"}
      - {name: tick0, bits: 24, doc: low 24 bits of the control tick of sample 0}

  - name: capture_data
    func: 0x07
    dir: tx
    dlc: 8
    doc: "capture readout (CAPTURE_READ), paced: 3 words of the sample-major stream (sample 0 signal 0, sample 0 signal 1, ...) per frame; seq = frame index, so a gap is a lost frame (read again)"
    signals:
      - {name: seq, bits: 16, doc: "frame index in this readout (word index / 3)"}
      - {name: w0, bits: 16, signed: true}
      - {name: w1, bits: 16, signed: true}
      - {name: w2, bits: 16, signed: true}

  # The board's identity (docs/protocol.md "Boards on a bus"): the answer to
  # command IDENTIFY, node-addressed or broadcast, is these three frames in
  # this order, classic-CAN sized (19 bytes of identity do not fit two).
  - name: identify
    func: 0x0B
    dir: tx
    dlc: 8
    doc: "answer to IDENTIFY (1 of 3): firmware version (the tree's VERSION), protocol version, build id"
    signals:
      - {name: ver_major, bits: 8}
      - {name: ver_minor, bits: 8}
      - {name: ver_patch, bits: 8}
      - {name: proto, bits: 8, doc: "protocol.yaml version the firmware was generated from"}
      - {name: build_id, bits: 32, doc: "the first 4 bytes of the image's GNU build-id as one number, byte 0 the most significant (printed %08x: readelf -n's first 8 hex digits); host_sim: its executable's"}

  - name: uid_lo
    func: 0x1A
    dir: tx
    dlc: 8
    doc: "answer to IDENTIFY (2 of 3): the MCU's 96-bit unique ID, words 0 and 1 (RM0440 \"Device electronic signature\": U_ID[31:0] wafer X, Y; U_ID[63:32] wafer number, lot number)"
    signals:
      - {name: w0, bits: 32, doc: "U_ID[31:0]"}
      - {name: w1, bits: 32, doc: "U_ID[63:32]"}

  - name: uid_hi
    func: 0x1B
    dir: tx
    dlc: 4
    doc: "answer to IDENTIFY (3 of 3): the unique ID's word 2"
    signals:
      - {name: w2, bits: 32, doc: "U_ID[95:64] (lot number)"}

  # classic-CAN decimated streams (divider set with stream_rate), 8 bytes each
  - name: tlm_force
    func: 0x08
    dir: tx
    dlc: 8
    doc: forces (decimated, classic CAN)
    signals:
      - {name: seq, bits: 8, doc: "counts frames of this stream (wraps)"}
      - {name: f_ref, bits: 16, signed: true, scale: 2^-11, unit: N}
      - {name: fm_l, bits: 16, signed: true, scale: 2^-11, unit: N}
      - {name: fm_r, bits: 16, signed: true, scale: 2^-11, unit: N}
      - {name: limits, bits: 8}

  - name: tlm_power
    func: 0x09
    dir: tx
    dlc: 8
    doc: powers (decimated, classic CAN)
    signals:
      - {name: seq, bits: 8}
      - {name: p_l, bits: 14, scale: 2^-8, unit: W}
      - {name: p_r, bits: 14, scale: 2^-8, unit: W}
      - {name: p_diff, bits: 14, signed: true, scale: 2^-7, unit: W}
      - {name: mode, bits: 3, enum: mode}
      - {name: fault, bits: 5, enum: fault}
      - {name: pad, bits: 6}

  - name: tlm_pos
    func: 0x0A
    dir: tx
    dlc: 8
    doc: angle and resistances (decimated, classic CAN)
    signals:
      - {name: seq, bits: 8}
      - {name: theta, bits: 16, signed: true, scale: 2^-7, unit: deg}
      - {name: theta_ref, bits: 16, signed: true, scale: 2^-7, unit: deg}
      - {name: r_l, bits: 12, scale: 2^-4, unit: ohm, none: 4095}
      - {name: r_r, bits: 12, scale: 2^-4, unit: ohm, none: 4095}

  # CAN FD: every controller signal of every tick, two ticks per 64-byte frame
  - name: tlm_fd
    func: 0x0C
    dir: tx
    dlc: 64
    fd: true
    doc: full-rate telemetry, 2 ticks per frame (CAN FD)
    signals:
      - {name: seq, bits: 16, doc: "counts frames of this stream (wraps); a gap = lost frames"}
      - {name: mode, bits: 3, enum: mode}
      - {name: fault, bits: 5, enum: fault}
      - {name: tick, bits: 8, doc: low 8 bits of the first tick's counter}
    samples:
      count: 2
      start: 32
      stride: 240
      signals:
        - {name: f_ref, bits: 15, signed: true, scale: 2^-10, unit: N}
        - {name: fm_l, bits: 15, signed: true, scale: 2^-10, unit: N}
        - {name: fm_r, bits: 15, signed: true, scale: 2^-10, unit: N}
        - {name: fraw_l, bits: 15, signed: true, scale: 2^-10, unit: N}
        - {name: fraw_r, bits: 15, signed: true, scale: 2^-10, unit: N}
        - {name: theta, bits: 15, signed: true, scale: 2^-7, unit: deg}
        - {name: theta_ref, bits: 15, signed: true, scale: 2^-7, unit: deg}
        - {name: r_l, bits: 13, scale: 2^-5, unit: ohm, none: 8191}
        - {name: r_r, bits: 13, scale: 2^-5, unit: ohm, none: 8191}
        - {name: pmax_l, bits: 11, scale: 2^-5, unit: W}
        - {name: pmax_r, bits: 11, scale: 2^-5, unit: W}
        - {name: p_l, bits: 13, scale: 2^-7, unit: W}
        - {name: p_r, bits: 13, scale: 2^-7, unit: W}
        - {name: p_diff, bits: 14, signed: true, scale: 2^-7, unit: W}
        - {name: p_as, bits: 9, scale: 2^-4, unit: W}
        - {name: p_ao, bits: 10, signed: true, scale: 2^-4, unit: W}
        - {name: i_l, bits: 11, scale: 2^-10, unit: A}
        - {name: i_r, bits: 11, scale: 2^-10, unit: A}
        - {name: limits, bits: 6}

  # CAN FD: the control core's inputs of every tick, 3 ticks per frame; the
  # laptop reruns the board's own core on them and gets every signal of
  # every tick exactly (docs/protocol.md "Replay stream")
  - name: tlm_raw
    func: 0x0D
    dir: tx
    dlc: 64
    fd: true
    doc: "full-rate core inputs (stream TLM_RAW, CAN FD): 3 ticks per frame, replayed on the laptop"
    signals:
      - {name: seq, bits: 16, doc: "counts frames of this stream (wraps); a gap = lost frames"}
      - {name: tick, bits: 16, doc: "low 16 bits of the first sample's tick (a keyframe has all 32)"}
    samples:
      count: 3
      start: 32
      stride: 160
      signals:
        - {name: lc_l, bits: 16, doc: left load-cell ADC code}
        - {name: lc_r, bits: 16, doc: right load-cell ADC code}
        - {name: v_l, bits: 16, doc: left wire-voltage ADC code}
        - {name: v_r, bits: 16, doc: right wire-voltage ADC code}
        - {name: vsup, bits: 16, doc: supply ADC code}
        - {name: enc, bits: 32, signed: true, doc: encoder count (32-bit extended)}
        - {name: status, bits: 3, doc: "SUP_ST_*: stale conversion, ISR overrun"}
        - {name: ka, bits: 1, doc: "1: the command's keepalive count is one more than the previous tick's (instead of a replay_cmd)"}
        - {name: din, bits: 4, doc: "SUP_DIN_*: e-stop, limit switches"}
        - {name: ref, bits: 32, signed: true, scale: 2^-22, unit: "", doc: "the reference the tick tracked (N, deg or W; the generator's when it plays)"}
        - {name: cfg_gen, bits: 8, doc: "low 8 bits of the generation of the parameter set the tick used"}

  - name: replay_cmd
    func: 0x0E
    dir: tx
    dlc: 12
    fd: true
    doc: "stream TLM_RAW: the command the ticks are handed from 'tick' on, sent when it changes (the reference is in every tlm_raw sample)"
    signals:
      - {name: tick, bits: 32, doc: first tick handed this command}
      - {name: mode, bits: 8, enum: mode}
      - {name: req, bits: 8, doc: "supervisor request (sup_req_t), acted on when req_seq changes"}
      - {name: req_seq, bits: 8}
      - {name: link, bits: 8, doc: "SUP_LINK_*: bus-off, uncalibrated"}
      - {name: keepalive_seq, bits: 32}

  - name: replay_blob
    func: 0x0F
    dir: tx
    dlc: 64
    fd: true
    doc: "stream TLM_RAW: one 60-byte part of a keyframe (the core's whole state before a tick, its parameter set and command) or of a new parameter set; a new blob number abandons an unfinished blob"
    signals:
      - {name: blob, bits: 8, doc: "blob number (wraps)"}
      - {name: part, bits: 8, doc: "part index, 0 .. nparts - 1, sent in order"}
      - {name: nparts, bits: 8}
      - {name: kind, bits: 8, enum: blob_kind}
    samples:
      count: 60
      start: 32
      stride: 8
      signals:
        - {name: b, bits: 8}

  # ---------------------------------------------------------------- laptop -> board
  - name: bcast
    func: 0x00
    dir: rx
    dlc: 1
    broadcast: true
    doc: "broadcast command (id 0x000): every board obeys (KEEPALIVE, DISARM, ESTOP; IDENTIFY, which every board answers)"
    signals:
      - {name: cmd, bits: 8, enum: command}

  - name: command
    func: 0x10
    dir: rx
    dlc: 1
    doc: "arm, disarm, clear faults, e-stop, tare, keepalive, capture, identify (answered by identify, uid_lo, uid_hi instead of an ACK)"
    signals:
      - {name: cmd, bits: 8, enum: command}

  - name: set_mode
    func: 0x11
    dir: rx
    dlc: 1
    signals:
      - {name: mode, bits: 8, enum: mode}

  - name: setpoint
    func: 0x12
    dir: rx
    dlc: 4
    doc: reference in the mode's unit (N, deg or W)
    signals:
      - {name: ref, bits: 32, signed: true, scale: 2^-16, unit: "", min: -180, max: 180}

  - name: waveform
    func: 0x13
    dir: rx
    dlc: 8
    doc: "one segment of the board's waveform generator; seg 0 restarts a sequence"
    signals:
      - {name: shape, bits: 4, enum: wave_shape}
      - {name: seg, bits: 4, min: 0, max: 15}
      - {name: amplitude, bits: 16, signed: true, scale: 2^-8, unit: "", min: -100, max: 100}
      - {name: offset, bits: 16, signed: true, scale: 2^-8, unit: "", min: -100, max: 100}
      - {name: period, bits: 16, scale: 0.001, unit: s, min: 0.001, max: 65.535}
      - {name: repeat, bits: 8, doc: "times to repeat the sequence, 0 = forever"}

  - name: param_req
    func: 0x14
    dir: rx
    dlc: 8
    doc: "parameter get / set by key index and key-name hash; validated by ctl_params (answered by param_rsp)"
    signals:
      - {name: key, bits: 8, doc: index in the ctl_params table}
      - {name: op, bits: 8, enum: param_op}
      - {name: key_hash, bits: 16, doc: "FNV-1a of the key name xor-folded to 16 bits (svc_key_hash16): the board answers UNKNOWN_KEY when it is not the hash of its own key at that index (a laptop with another firmware's table)"}
      - {name: value, float: true}

  - name: stream_rate
    func: 0x15
    dir: rx
    dlc: 4
    doc: "stream divider: rate = ctl.rate_hz / div (0 = off)"
    signals:
      - {name: stream, bits: 8, enum: stream}
      - {name: pad, bits: 8}
      - {name: div, bits: 16, min: 0, max: 65535}

  - name: config_req
    func: 0x16
    dir: rx
    dlc: 1
    doc: "configuration store: INFO reports the live slot; LOAD reloads the newest valid record, discarding unsaved changes (answered by config_rsp)"
    signals:
      - {name: op, bits: 8, enum: cfg_op}

  - name: sweep
    func: 0x17
    dir: rx
    dlc: 8
    doc: "one spot frequency of the board's frequency-response sweep (firmware/core/ctl_sweep.h, thesis 4.2.2): point 0 restarts a schedule; record 0 ends it: after points it starts them around the present setpoint (a + b sin wt, a = setpoint), at point 0 it stops the sweep"
    signals:
      - {name: point, bits: 4, min: 0, max: 15}
      - {name: settle, bits: 12, doc: "cycles played before the recorded ones (the wait for steady state)"}
      - {name: freq, bits: 16, scale: 0.01, unit: Hz, doc: "spot frequency; played as rate / round(rate / f); at most rate / 4"}
      - {name: amplitude, bits: 16, scale: 2^-12, unit: "", doc: "b in the mode's unit (W in open loop)"}
      - {name: record, bits: 16, doc: "recorded cycles; 0 ends the schedule"}

  - name: capture_cfg
    func: 0x18
    dir: rx
    dlc: 8
    doc: "capture buffer setup, used by the next CAPTURE_ARM: up to 3 signals (NONE ends the list; a RISING/FALLING trigger watches sig0), trigger, pre-trigger share, decimation and readout pace; refused (STATE) while armed or reading"
    signals:
      - {name: sig0, bits: 4, enum: cap_sig, doc: first signal; the level trigger watches it}
      - {name: sig1, bits: 4, enum: cap_sig}
      - {name: sig2, bits: 4, enum: cap_sig}
      - {name: trigger, bits: 4, enum: cap_trig}
      - {name: level, bits: 16, signed: true, doc: "RISING/FALLING level, raw in sig0's scale"}
      - {name: pre_pct, bits: 8, min: 0, max: 100, unit: "%", doc: share of the buffer before the trigger}
      - {name: div, bits: 8, min: 1, max: 255, doc: "record every div-th tick (1 = full rate)"}
      - {name: pace, bits: 8, min: 1, max: 255, doc: "readout: one capture_data frame every pace ticks"}
