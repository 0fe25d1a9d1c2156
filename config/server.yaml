# config/server.yaml: the real-time server's configuration (rtbush-server), an example with
# every key at its default. Paths are relative to this file. SI units unless a key says
# otherwise (_s seconds, _hz hertz, _rad radians, _kmh km/h). Every key can be overridden on
# the command line (rtbush-server --help lists them). The loader is server/load (libcyaml);
# the numbers feed the LCM-free core in server/rt (rb_timing.h, rb_input.h, rb_policy.h,
# rb_rtpriv.h), whose headers say what each one does in detail.

server:
  # Tick rate. The simulated step is 1 / rate_hz and never changes with the wall clock: a late
  # tick is a late tick, and a skipped tick is simulated time lost, not a longer step.
  rate_hz: 1000
  # Integrator substeps per tick: auto (from the stable-step check at start-up) or an integer
  # >= 1. A configured count whose substep is above the stable step is refused at start-up.
  substeps: auto
  # Stages of a stabilized (rkc) integrator table: auto (from the stable-step check) or an
  # integer >= 2. Ignored by the explicit tables.
  stages: auto
  # Loop mode: realtime (absolute deadlines on CLOCK_MONOTONIC, clock_nanosleep TIMER_ABSTIME),
  # asfast (no sleeping: batch runs and tests) or lockstep (one tick per received driver input:
  # deterministic driver- and hardware-in-the-loop runs; equal inputs give equal streams).
  mode: realtime
  # The scenario run at start and after a reset: vehicle, road, initial speed, settling.
  scenario: scenarios/lane_change_90.yaml
  # Model variant: ideal, bushing or compliant ("" = the scenario's, else the vehicle's own).
  variant: bushing
  # Variants a running car may be switched to with SIM_CONTROL SET_VARIANT (argument: the
  # name), at a tick boundary: to ideal joints the state is projected onto them, to bushings
  # they start from zero deformation (the switch's jumps and energy change go to SIM_STATUS
  # message). Each is compiled and set up at start (a moment more); "" turns switching off.
  switch_variants: ideal,bushing
  # Initial speed (km/h) at the start and after a reset; omit (or null) to keep the
  # scenario's own speed.
  initial_speed_kmh: 90
  # Every tire with this relaxation length (m): contact deflections as states, a spring-damper
  # at standstill (server/engine/rb_tire.h); null keeps the vehicle file's tires (the paper's
  # steady-state tire).
  tire_relaxation_length: null
  # lockstep: the longest wait for an input before the loop checks SIM_CONTROL again (s).
  lockstep_wait_s: 0.1

lcm:
  # LCM provider URL. ttl=0 keeps multicast on this host (tests and the demo also run inside a
  # private network namespace); raise the ttl only on a trusted simulator network.
  url: "udpm://239.255.76.67:7667?ttl=0"
  # Prefix of every channel (DRIVER_INPUT, VEHICLE_STATE, BUSHING_LOADS, TIMING, SIM_CONTROL,
  # SIM_STATUS), so several servers can share one bus: "CAR1." gives CAR1.VEHICLE_STATE.
  channel_prefix: "CAR1."
  # Receive DRIVER_INPUT and SIM_CONTROL on a thread of their own, which only queues them; the
  # tick then decodes and validates them without a system call (LCM's own dispatch costs three
  # per message: at 100 times the input rate that was half the tick). auto: on in realtime mode
  # unless the URL is memq://; off: received inside the tick (lockstep always is). A full queue
  # (1024 messages) drops the newest and counts them in SIM_STATUS.dropped_queue_full.
  receive_thread: auto

# Publication rate per channel (Hz). A channel publishes every k-th tick, k = round(rate_hz /
# channel rate), at least 1 (at most the tick rate); 0 never publishes it. SIM_STATUS also goes
# out at every change of state and last before the server exits.
publish:
  VEHICLE_STATE: 1000
  BUSHING_LOADS: 100
  TIMING: 10
  SIM_STATUS: 2
  # the steering system's hand-wheel torque for force-feedback wheels (a car with a steering:
  # section, config/vehicles/eps_car.yaml; nothing is published otherwise)
  STEERING_FEEDBACK: 1000
  # motion platforms and image generators: the motion at the cueing reference point and the
  # wheels' states (docs/motion.md)
  MOTION_CUE: 1000
  ROAD_STATE: 1000 # only for a scenario on an OpenDRIVE road (docs/roads.md)

# The motion-cue outputs (MOTION_CUE, docs/motion.md)
motion:
  # the cueing reference point, chassis frame from the chassis' centre of mass (m): the driver's
  # head of a small left-hand-drive car (MC1)
  reference_point: [-0.45, 0.37, 0.65]
  # "HOST:PORT" (an IPv4 address): MOTION_CUE also as the fixed UDP packet of docs/motion.md,
  # for software that does not speak LCM ("" off)
  udp: ""

timing:
  # Work budget per tick as a fraction of the period: a tick whose work (receive, input, step,
  # publish) takes longer is an overrun.
  budget_fraction: 0.8
  # Ticks per window of the TIMING window_* figures (then the window resets); default one
  # second of ticks.
  window_ticks: 1000
  # Histograms: largest value resolved (s; longer ticks land in an overflow bin, their maximum
  # stays exact) and resolution 2^-sub_bits (6: 1.6 % wide bins).
  histogram_max_s: 10
  histogram_sub_bits: 6
  # Write the JSON timing report here at exit ("" = none; --timing-report FILE.json).
  report: ""

overrun:
  # What the loop does about late ticks, and how it answers overruns. A list of:
  #   warn     count and publish only; every missed tick still runs, back to back
  #   catchup  run at most catchup_max missed ticks back to back, then skip the rest
  #   skip     drop missed ticks at once (counted and published)
  #   degrade  on overruns shed optional work (see below), recover after a quiet period
  #   fault    stop stepping when the leaky bucket of overruns overflows (see below)
  # At most one of warn / catchup / skip (default catchup); degrade and fault add to it.
  # Every late, catch-up and skipped tick is counted on TIMING and reported (warnings).
  policies: [catchup]
  # catchup: missed ticks run back to back before the rest are skipped.
  catchup_max: 3
  degrade:
    # Each overrun raises the level (up to max_level): 1 publishes VEHICLE_STATE and
    # BUSHING_LOADS rate_divisor times less often, 2 also drops BUSHING_LOADS. TIMING and
    # SIM_STATUS are never shed.
    max_level: 2
    rate_divisor: 4
    # After this long without an overrun the level steps down by one (s).
    quiet_s: 1.0
  fault:
    # Each overrun adds one to the bucket, one leaks out per leak_interval_s; more than
    # capacity in it puts the server in FAULT (the last good state stays published; reset on
    # SIM_CONTROL brings it back).
    capacity: 20
    leak_interval_s: 0.1

input:
  # Watchdog: no valid driver input for this long (s) and the throttle ramps to 0 and the brake
  # to max(watchdog_brake, the driver's last brake) at pedal_ramp_per_s; health = degraded.
  # Driving resumes when valid inputs return, the pedals ramping to the driver's values.
  watchdog_timeout_s: 0.2
  watchdog_brake: 0.3
  pedal_ramp_per_s: 2.0
  # Pedals up to this much outside 0..1 are clamped into it; further out is rejected (range).
  pedal_tolerance: 0.05
  # Steering-wheel lock (rad; 7.85 = 450 degrees, 28 degrees at the road wheels with the
  # car's 16:1 ratio) and what happens beyond it: clamp (to the lock) or reject.
  steer_lock_rad: 7.85
  steer_lock_mode: clamp
  # Steering-wheel rate limit (rad/s; 0 = none). The paper's fastest manoeuvre (the 60 km/h
  # lane change) needs 5.1 rad/s.
  steer_rate_limit_rad_s: 15
  # Sender restart: a seq that goes backwards is rejected, unless no input was accepted for
  # this long (s): then the sender is taken to have restarted and its stream is accepted.
  restart_gap_s: 0.2
  # Within restart_gap_s of the last accepted input, a seq more than this above it is rejected
  # (sequence): one datagram with seq INT64_MAX cannot shut the driver out. The same bound holds
  # for SIM_CONTROL from a sender the provider does not name (memq://, lockstep). With the
  # receive thread on udpm:// each SIM_CONTROL sender (address and port) has a sequence of its
  # own that only goes up: its old seq is never taken again, and its jumps bind only itself; a
  # new sender is held to the last seq accepted from anyone unless no command came for
  # restart_gap_s. Without a key a new sender can still send anything: the key is the defence
  # against replays (auth:, docs/security.md).
  max_seq_jump: 1000000

faults:
  # Numeric faults put the server in FAULT with the cause named on SIM_STATUS. A non-finite
  # state is always one; these limits add the others.
  # Largest position-level constraint violation |Phi| (m) of the ideal joints.
  max_constraint_drift: 0.01
  # Largest bushing deformation, translation (m) and rotation (rad). The bushing car's worst
  # (RB3 on the 90 km/h bumps) is 28 mm and 0.14 rad.
  max_bushing_translation: 0.05
  max_bushing_rotation: 0.5

auth:
  # Authenticated control (docs/security.md). Off by default: on a simulator's own network with
  # ttl=0 (or a private namespace) every sender is on this host, and the bus is as trusted as
  # the host. With a key file the server accepts on DRIVER_INPUT and SIM_CONTROL only envelopes
  # (signed_driver_input_t, signed_sim_control_t) whose HMAC-SHA-256 under this key checks, that
  # are fresh and that were not seen before; the rest is rejected and counted on SIM_STATUS
  # (rejected_unauthenticated, rejected_replay, rejected_stale). The clients sign with --key FILE.
  # The file: 64 hexadecimal digits (32 bytes), owned by the user running the server, mode 0600
  # or 0400 (anything else stops the server at start, naming the file); `rtbush-keygen FILE`
  # writes one. Relative to this file; "" = off (--key FILE on the command line).
  key_file: ""
  # An envelope's utime (the signer's CLOCK_REALTIME) must be within this of the server's clock,
  # either way (s). It bounds how long after a server restart (the replay windows are then lost)
  # a recorded message could be played again, so keep it short; it must cover the clock skew
  # between hosts (none on one host; NTP on a LAN: milliseconds) plus the delivery delay.
  max_age_s: 1.0

control:
  # SIM_CONTROL SET_SCENARIO (docs/security.md). A scenario is prepared on a worker thread (load,
  # compile, settle, variants) while the loop ticks and publishes on in its state; the server
  # switches to it at a tick boundary and goes to READY, or keeps the old one and names the
  # cause. SIM_STATUS never quotes a file: a loader's error is published as FILE:LINE:COL only,
  # its full text goes to the server's stderr.
  # The folders SET_SCENARIO loads from (a list; relative to this file). A path is taken relative
  # to the server's working folder, else to each folder in turn; after realpath (symlinks and
  # ".." resolved) it must lie inside one of them. "/" admits every file the server can read;
  # an empty list ([]) refuses every SET_SCENARIO. At most 4 folders.
  # The scenario named at start (server.scenario, --scenario) is the operator's and not confined.
  scenario_dirs: [scenarios]
  # Whether SET_SCENARIO takes absolute paths (still confined to scenario_dirs). rtbush-driver
  # --over-lcm sends absolute ones: give its --workdir in scenario_dirs and set this true.
  absolute_paths: false
  # A preparation that takes longer than this (s) is abandoned (its settling stops at the next
  # step), with the error on SIM_STATUS; the old scenario is kept.
  prepare_timeout_s: 10
  # SET_SCENARIO opens regular files only (a FIFO, device, socket, folder, empty file or kernel
  # pseudo-file is refused before any open) of at most these sizes (bytes): the scenario,
  # vehicle and road files, and the input CSV. (config/vehicles/paper_car.yaml is 15 kB; a
  # deeply nested YAML file loads in quadratic time, 17.7 s for 200 kB: the worker, not the loop,
  # spends it, and cannot take another SET_SCENARIO meanwhile.)
  max_yaml_bytes: 262144
  max_csv_bytes: 16777216
  # With a key (auth.key_file): SIM_CONTROL envelopes whose MAC fails are checked at most this
  # many per second; beyond, envelopes are dropped unchecked until the second is over (a forged
  # flood costs the receive thread a bounded share of a core), counted in
  # SIM_STATUS.rejected_other. The check runs on the receive thread (lcm.receive_thread); in
  # lockstep on the loop thread while it waits for an input (never in the timed step), and on
  # memq:// without a receive thread in the tick (in-process senders only): the same limit and
  # counters in every mode (docs/architecture.md, server/app by concern).
  max_failed_verify_per_s: 2000

realtime:
  # Optional privileges, each tried on its own; when one is not permitted the server says why
  # and runs without it.
  # mlockall (current and future pages with CAP_IPC_LOCK or no memlock limit, else current).
  lock_memory: true
  # SCHED_FIFO priority 1..99 (needs CAP_SYS_NICE or an rtprio limit); 0 = normal scheduling.
  fifo_priority: 80
  # Pin the loop thread to this CPU; -1 = no affinity.
  cpu: 1
  # SCHED_FIFO priority of the receive thread (lcm.receive_thread) and of LCM's own read thread,
  # below fifo_priority, when the loop thread got SCHED_FIFO (else both run normally); 0 =
  # normal scheduling. They run on every CPU: the tick preempts them, everything else waits for
  # them, so that a flood of datagrams is read as fast as it comes or dropped by the kernel
  # (counted), never lost unseen inside LCM. A sender beyond what they can read keeps one CPU
  # busy (at most the kernel's real-time share, 95 % by default).
  receive_priority: 70

test:
  # Test hooks: only rtbush-server and the tests take them (server/app/rb_server_test.h); a
  # program without them refuses a non-empty value here.
  # Slow-tick hook for tests of the overrun policies: "FIRST:EXTRA_US[:EVERY[:COUNT]]" adds
  # EXTRA_US of busy work to tick FIRST (then every EVERY ticks, COUNT of them in all; 0 = no
  # limit). "" = off. Never set in production (--slow-tick).
  slow_tick: ""
  # Reliability hooks (tests/reliability). inject_nonfinite "TICK[:ENTRY]" forces a NaN into
  # state entry ENTRY (default 0) after the step of loop tick TICK (ticks run since the process
  # started), once: the server must enter FAULT with "fault: non-finite state (entry ENTRY)"
  # and recover with reset. "" = off.
  inject_nonfinite: ""
  # Tick accounting JSON written at exit ("" = none): in realtime, the releases due while
  # RUNNING (elapsed_periods, from CLOCK_MONOTONIC) against ticks run + skipped + left (taken
  # but not run: a command or a fault during the tick) + pending (due, not yet taken).
  accounting_report: ""
