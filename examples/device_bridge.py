#!/usr/bin/env python3
"""A vrl device node in Python on vrl_bridge (python/vrl_bridge.py: the session, sequence
numbers, versions and clock): it plays the haptic device of the virtual stage. A lab replaces
`Device.sample` by reads from its own device.

    python3 examples/device_bridge.py --port 0          # prints "vrl-node: ready device ENDPOINT"
    vrl up --env virtual --out runs/py --external device=ENDPOINT

Needs pyzmq and protobuf (Debian's python3-zmq and python3-protobuf, which /usr/bin/python3
has; any other Python 3.11 or later: pip install -r examples/requirements.txt), and protoc
(Debian's protobuf-compiler) to generate the message module. The python3 first on a PATH
may lack them: run it as `/usr/bin/python3 examples/device_bridge.py` then.
"""
import argparse
import math
import os
import random
import sys
import time

try:
    import zmq  # noqa: F401
    import google.protobuf  # noqa: F401  (the generated module imports it)
except ImportError as e:
    sys.exit(f"device_bridge.py: {e.name} is not installed for {sys.executable}: use Debian's "
             "/usr/bin/python3 or pip install -r examples/requirements.txt")
try:
    import vrl_bridge
except ImportError:  # run from vrl's source tree
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
    import vrl_bridge

pb = vrl_bridge.pb


class Device:
    """A noisy position sensor sampling the hand at rate_hz, delivering after latency_s."""

    def __init__(self, cfg, seed):
        dev = cfg.get("device", {})
        self.period = 1.0 / dev.get("rate_hz", 1000.0)
        self.noise = dev.get("noise_std_m", 2e-5)
        self.resolution = dev.get("resolution_m", 2.3e-5)
        self.latency = dev.get("latency_s", 0.001)
        self.rng = random.Random(seed)
        self.restart()

    def restart(self):
        self.readings = []  # (t, seq, x, y, z), oldest first
        self.t0 = None
        self.k = 0
        self.seq = 0

    def measure(self, v):
        v += self.rng.gauss(0.0, self.noise)
        return round(v / self.resolution) * self.resolution if self.resolution > 0 else v

    def sample(self, t, x, z):
        if self.t0 is None:
            self.t0, self.k = t, 0
        if t + 1e-9 < self.t0 + self.k * self.period:
            return
        self.seq += 1
        self.readings.append((t, self.seq, self.measure(x), self.measure(0.0), self.measure(z)))
        self.readings = self.readings[-200:]
        self.k = math.floor((t + 1e-9 - self.t0) / self.period) + 1

    def latest(self, now):
        for r in reversed(self.readings):
            if r[0] + self.latency <= now + 1e-9:
                return r
        return None


class DeviceBridge(vrl_bridge.Handler):
    """What vrl_bridge asks of a device beyond a session's and a trial's start: each DeviceInput."""

    def request(self, body, d, rep):
        if body != "device_input":
            return False
        device, out = self.piece, rep.device_reading
        for t, x, z in zip(d.truth_t_s, d.truth_x_m, d.truth_z_m):
            device.sample(t, x, z)
            # the newest reading after each sample, for the virtual space's 1 kHz fit
            s = device.latest(t)
            out.stream_t_capture_s.append(s[0] if s else 0.0)
            out.stream_seq.append(s[1] if s else 0)
            out.stream_x_m.append(s[2] if s else float("nan"))
            out.stream_valid.append(s is not None)
        r = device.latest(d.t_s)
        out.period = d.period
        out.source_stamp_s = time.monotonic()  # the bridge's own clock, as its Welcome's
        if r is None:
            out.valid = False
            out.x_m = out.y_m = out.z_m = float("nan")
        else:
            out.t_capture_s, out.reading_seq, out.x_m, out.y_m, out.z_m = r
            out.valid = True
        return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=47811)
    args = ap.parse_args()
    vrl_bridge.Bridge("device", "python device bridge", DeviceBridge(Device), args.host, args.port).serve()


if __name__ == "__main__":
    main()
