#!/usr/bin/env python3
"""An open-loop traveling wave as an external sandswim controller (protocol 1, stdlib only).

Reproduces the built-in `kind = "wave"` gait (src/control/wave/mod.rs):
    theta_i(t) = r(t) * theta0 * sin(2*pi*f*t - 2*pi*xi*i/N),  i = 0 at the head,
with the smoothstep ramp r(s) = 3s^2 - 2s^3, s = t/ramp, and its time derivative as the
velocity feed-forward. The arithmetic follows the Rust code term by term so that the two
agree to rounding.

    python3 wave_controller.py --amplitude 1.0 --frequency 1.0 --periods 1.0 --ramp 0.5
    [--exit-after N] [--bad-line-at N] [--nan-at N] [--hang-at N]
    [--wrong-tick-at N] [--short-at N]    (fault injection for the tests)
"""
import argparse
import json
import math
import sys
import time


def ramp(t, ramp_s):
    if ramp_s <= 0.0 or t >= ramp_s:
        return 1.0, 0.0
    s = max(t / ramp_s, 0.0)
    return 3.0 * s * s - 2.0 * s * s * s, (6.0 * s - 6.0 * s * s) / ramp_s


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--amplitude", type=float, required=True, help="theta0 (rad)")
    p.add_argument("--frequency", type=float, default=1.0, help="f (Hz)")
    p.add_argument("--periods", type=float, default=1.0, help="periods on the body xi")
    p.add_argument("--ramp", type=float, default=0.5, help="ramp-in time (s)")
    p.add_argument("--exit-after", type=int, default=None)
    p.add_argument("--bad-line-at", type=int, default=None)
    p.add_argument("--nan-at", type=int, default=None)
    p.add_argument("--hang-at", type=int, default=None)
    p.add_argument("--wrong-tick-at", type=int, default=None)
    p.add_argument("--short-at", type=int, default=None)
    a = p.parse_args()

    def send(msg):
        sys.stdout.write(json.dumps(msg) + "\n")
        sys.stdout.flush()

    n = 0
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg["type"]
        if kind == "hello":
            n = len(msg["joints"])
            print(f"hello: robot {msg['robot']}, {n} joints, {msg['rate_hz']} Hz",
                  file=sys.stderr)
            send({"type": "ready"})
        elif kind == "state":
            k = msg["tick"]
            if a.exit_after is not None and k >= a.exit_after:
                print(f"exiting at tick {k} as asked", file=sys.stderr)
                sys.exit(3)
            if a.hang_at is not None and k >= a.hang_at:
                time.sleep(3600)
            if a.bad_line_at is not None and k >= a.bad_line_at:
                sys.stdout.write("this is not json\n")
                sys.stdout.flush()
                continue
            t = msg["time_s"]
            w = 2.0 * math.pi * a.frequency
            r, dr = ramp(t, a.ramp)
            th = a.amplitude
            pos, vel = [], []
            for i in range(n):
                phase = w * t - 2.0 * math.pi * a.periods * i / n
                pos.append(r * th * math.sin(phase))
                vel.append(dr * th * math.sin(phase) + r * th * w * math.cos(phase))
            if a.nan_at is not None and k >= a.nan_at:
                pos[2] = float("nan")
            if a.short_at is not None and k >= a.short_at:
                pos.pop()
            if a.wrong_tick_at is not None and k >= a.wrong_tick_at:
                k += 1
            send({"type": "targets", "tick": k, "position_rad": pos, "velocity_rad_s": vel})
        elif kind == "bye":
            break


if __name__ == "__main__":
    main()
