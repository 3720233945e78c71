#!/usr/bin/env python3
"""A closed-loop steering controller for sandswim (protocol 1, stdlib only).

The built-in traveling wave (examples/wave_controller.py) plus a bias b added to every joint:
a body bent by b on every joint swims along an arc, so b steers. The controller measures the
robot's heading (the state's `heading_rad`, the root link's x axis), averages it over the last
wave period (the wave makes the head yaw back and forth at the gait frequency; the mean over
one period is the direction of travel), and sets

    b = clip(-gain * wrap(mean_heading - target), -max_bias, +max_bias)

a proportional heading controller. The bias changes by at most max_bias per wave period (no
jerks) and is multiplied by the ramp-in r(t) like the wave.

    theta_i(t) = r(t) * (theta0 * sin(2*pi*f*t - 2*pi*xi*i/N) + b(t)),  i = 0 at the head

    python3 steer_controller.py --amplitude 1.0 --frequency 1.0 --periods 1.0 --ramp 0.5
        --gain 1.0 --max-bias 0.3 --target-deg 0 [--open-loop]

`--open-loop` keeps b = 0 (the plain wave) for comparison. The sign of `gain` depends on the
medium (which way a bent body turns); configs/steer.toml gives the one that steers there. Each
period's mean heading and bias go to stderr (controller.log).
"""
import argparse
import collections
import json
import math
import sys


def ramp(t, ramp_s):
    if ramp_s <= 0.0 or t >= ramp_s:
        return 1.0, 0.0
    s = max(t / ramp_s, 0.0)
    return 3.0 * s * s - 2.0 * s * s * s, (6.0 * s - 6.0 * s * s) / ramp_s


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--amplitude", type=float, required=True, help="theta0 (rad)")
    p.add_argument("--frequency", type=float, default=1.0, help="f (Hz)")
    p.add_argument("--periods", type=float, default=1.0, help="periods on the body xi")
    p.add_argument("--ramp", type=float, default=0.5, help="ramp-in time (s)")
    p.add_argument("--gain", type=float, default=1.0, help="bias per heading error (rad/rad)")
    p.add_argument("--max-bias", type=float, default=0.3, help="largest bias (rad)")
    p.add_argument("--target-deg", type=float, default=0.0, help="heading to hold (deg)")
    p.add_argument("--open-loop", action="store_true", help="no steering (b = 0)")
    a = p.parse_args()

    def send(msg):
        sys.stdout.write(json.dumps(msg) + "\n")
        sys.stdout.flush()

    period = 1.0 / a.frequency
    target = math.radians(a.target_deg)
    window = collections.deque()  # (time, unwrapped heading) over the last period
    unwrapped = None
    bias = 0.0
    last_t = None
    next_report = period
    n = 0
    for line in sys.stdin:
        msg = json.loads(line)
        kind = msg["type"]
        if kind == "hello":
            n = len(msg["joints"])
            send({"type": "ready"})
        elif kind == "state":
            t = msg["time_s"]
            h = msg["heading_rad"]
            unwrapped = h if unwrapped is None else unwrapped + wrap(h - unwrapped)
            window.append((t, unwrapped))
            while window and window[0][0] < t - period:
                window.popleft()
            mean = sum(x for _, x in window) / len(window)
            if not a.open_loop and last_t is not None and t >= a.ramp:
                want = max(-a.max_bias, min(a.max_bias, -a.gain * wrap(mean - target)))
                step = a.max_bias * (t - last_t) / period
                bias += max(-step, min(step, want - bias))
            last_t = t
            if t >= next_report:
                print(f"t {t:.3f} s: mean heading {math.degrees(mean):.2f} deg, "
                      f"bias {bias:.4f} rad", file=sys.stderr)
                next_report += period
            w = 2.0 * math.pi * a.frequency
            r, dr = ramp(t, a.ramp)
            th = a.amplitude
            pos, vel = [], []
            for i in range(n):
                phase = w * t - 2.0 * math.pi * a.periods * i / n
                pos.append(r * (th * math.sin(phase) + bias))
                vel.append(dr * (th * math.sin(phase) + bias) + r * th * w * math.cos(phase))
            send({"type": "targets", "tick": msg["tick"], "position_rad": pos,
                  "velocity_rad_s": vel})
        elif kind == "bye":
            break


if __name__ == "__main__":
    main()
