#!/usr/bin/env python3
"""Writes frame-signal.csv, the example measured signal of sweeps/file.toml.

A stand-in for an accelerometer record on a truck frame at the powertrain: vertical (z0),
roll (roll0) and pitch (pitch0) acceleration, 4096 samples at 500 Hz (8.19 s). Each channel is
a sum of cosines at the record's own frequencies j/T (so the record is periodic and its double
integration clean), amplitudes from a road-like spectrum falling as 1/f² above 2 Hz with the
body (1.6 Hz) and wheel-hop (11 Hz) bumps, random phases from a fixed seed; standard library
only. Run from this folder: python3 make_frame_signal.py
"""
import math
import random

N, FS = 4096, 500.0
T = N / FS
rng = random.Random(2026)


def accel_psd(f, scale):
    """One-sided acceleration PSD ((m/s²)²/Hz), a smooth stand-in for a measured one."""
    body = 1.0 / (1.0 + ((f - 1.6) / 0.5) ** 2)
    hop = 0.6 / (1.0 + ((f - 11.0) / 2.0) ** 2)
    return scale * (0.05 + body + hop) / (1.0 + (f / 25.0) ** 4)


channels = {"z0": 0.4, "roll0": 0.05, "pitch0": 0.03}
series = {}
for name, scale in channels.items():
    x = [0.0] * N
    for j in range(1, int(40.0 * T) + 1):
        f = j / T
        a = math.sqrt(2.0 * accel_psd(f, scale) / T)
        phi = 2.0 * math.pi * rng.random()
        w = 2.0 * math.pi * f
        for n in range(N):
            x[n] += a * math.cos(w * n / FS + phi)
    series[name] = x

with open("frame-signal.csv", "w") as out:
    out.write("t_s," + ",".join(channels) + "\n")
    for n in range(N):
        out.write(f"{n / FS:.4f}," + ",".join(f"{series[c][n]:.6e}" for c in channels) + "\n")
