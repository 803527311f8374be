#!/usr/bin/env python3
"""A vrl tracker node in Python on vrl_bridge (python/vrl_bridge.py: the session, sequence
numbers, versions and clock): it plays the motion tracker (the measurement computer) of the real
stage. A lab replaces `Tracker.capture` by the frames of
its own tracker, mapped to the robot's frame in metres.

    python3 examples/tracker_bridge.py --port 0         # prints "vrl-node: ready tracker ENDPOINT"
    vrl up --env real --out runs/py --external tracker=ENDPOINT

Needs pyzmq and protobuf (Debian's python3-zmq and python3-protobuf, which /usr/bin/python3
has; any other Python 3.11 or later: pip install -r examples/requirements.txt), and protoc
(Debian's protobuf-compiler) to generate the message module. The python3 first on a PATH
may lack them: run it as `/usr/bin/python3 examples/tracker_bridge.py` then.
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
    sys.exit(f"tracker_bridge.py: {e.name} is not installed for {sys.executable}: use Debian's "
             "/usr/bin/python3 or pip install -r examples/requirements.txt")
try:
    import vrl_bridge
except ImportError:  # run from vrl's source tree
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
    import vrl_bridge

pb = vrl_bridge.pb


class Tracker:
    """Two markers sampled at rate_hz with Gaussian noise and dropouts, delivered after latency_s."""

    def __init__(self, cfg, seed):
        tr = cfg.get("tracker", {})
        self.period = 1.0 / tr.get("rate_hz", 200.0)
        self.noise = tr.get("noise_std_m", 1e-4)
        self.latency = tr.get("latency_s", 0.01)
        self.dropout = tr.get("dropout_prob", 0.01)
        self.rng = random.Random(seed)
        self.restart()

    def restart(self):
        self.pending = []  # captured, not yet sent: (t, seq, hand, tip), oldest first
        self.t0 = None
        self.k = 0
        self.seq = 0

    def marker(self, xyz):
        if self.rng.random() < self.dropout:
            return pb.Marker(x_m=math.nan, y_m=math.nan, z_m=math.nan, visible=False)
        x, y, z = (v + self.rng.gauss(0.0, self.noise) for v in xyz)
        return pb.Marker(x_m=x, y_m=y, z_m=z, visible=True)

    def capture(self, t, hand, tip):
        """Offered the true markers at time t (simulation); captures on the tracker's own schedule."""
        if self.t0 is None:
            self.t0, self.k = t, 0
        if t + 1e-9 < self.t0 + self.k * self.period:
            return
        self.seq += 1
        self.pending.append((t, self.seq, self.marker(hand), self.marker(tip)))
        self.k = math.floor((t + 1e-9 - self.t0) / self.period) + 1

    def delivered(self, now):
        """Every frame delivered (capture + latency) by `now`, oldest first; each only once."""
        out = [f for f in self.pending if f[0] + self.latency <= now + 1e-9]
        self.pending = self.pending[len(out):]
        return out


class TrackerBridge(vrl_bridge.Handler):
    """What vrl_bridge asks of a tracker beyond a session's and a trial's start: each TrackerInput."""

    def request(self, body, d, rep):
        if body != "tracker_input":
            return False
        for i, t in enumerate(d.truth_t_s):
            self.piece.capture(t, d.truth_hand_m[3 * i:3 * i + 3], d.truth_tip_m[3 * i:3 * i + 3])
        out = rep.tracker_frames
        out.period, out.t_s = d.period, d.t_s
        for t, seq, hand, tip in self.piece.delivered(d.t_s):
            out.frames.add(t_capture_s=t, frame_seq=seq, hand=hand, tip=tip)
        out.source_stamp_s = time.monotonic()  # the bridge's own clock, as its Welcome's
        return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=47813)
    args = ap.parse_args()
    vrl_bridge.Bridge("tracker", "python tracker bridge", TrackerBridge(Tracker), args.host, args.port).serve()


if __name__ == "__main__":
    main()
