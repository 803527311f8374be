#!/usr/bin/env python3
"""A vrl tracker node in Python, written from docs/protocol.md alone: it plays the motion tracker
(the measurement computer) of the real stage. A lab replaces `Tracker.capture` by the frames of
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
import subprocess
import sys
import tempfile
import time
import tomllib

try:
    import zmq
    import google.protobuf  # noqa: F401  (the generated module imports it)
except ImportError as e:
    sys.exit(f"tracker_bridge.py: {e.name} is not installed for {sys.executable}: use Debian's "
             "/usr/bin/python3 or pip install -r examples/requirements.txt")

PROTOCOL = 2  # the tracker's messages are new in version 2


def load_messages():
    """Generates the Python message module from proto/vrl_net.proto with protoc."""
    here = os.path.dirname(os.path.abspath(__file__))
    proto_dir = os.path.join(os.path.dirname(here), "proto")
    out = tempfile.mkdtemp(prefix="vrl-proto-")
    subprocess.check_call(["protoc", f"--python_out={out}", "-I", proto_dir, "vrl_net.proto"])
    sys.path.insert(0, out)
    import vrl_net_pb2  # noqa: E402
    return vrl_net_pb2


pb = load_messages()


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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=47813)
    args = ap.parse_args()

    ctx = zmq.Context()
    sock = ctx.socket(zmq.REP)  # a REP socket answers the learner's DEALER (empty delimiter + envelope)
    sock.setsockopt(zmq.MAXMSGSIZE, 1 << 20)
    sock.setsockopt(zmq.LINGER, 0)
    if args.port == 0:
        port = sock.bind_to_random_port(f"tcp://{args.host}")
    else:
        port = args.port
        sock.bind(f"tcp://{args.host}:{port}")
    print(f"vrl-node: ready tracker tcp://{args.host}:{port}", flush=True)

    session, last_seq, my_seq, tracker, stopped = 0, 0, 0, None, False
    while True:
        frame = sock.recv()
        req = pb.Envelope()
        rep = pb.Envelope(protocol=PROTOCOL, session=session)
        try:
            req.ParseFromString(frame)
            body = req.WhichOneof("body")
            # a Hello is read whatever its version, so that the refusal can name the ranges
            ok = body is not None and (body == "hello" or req.protocol == PROTOCOL)
        except Exception:  # a malformed frame is answered, never trusted
            ok = False
        if not ok:
            rep.refused.reason = "rejected: malformed message"
        else:
            rep.reply_to = req.seq
            if body == "hello":
                h = req.hello
                if not (h.protocol_min <= PROTOCOL <= h.protocol_max):
                    rep.refused.reason = (f"protocol version mismatch: the peer speaks versions "
                                          f"{h.protocol_min}..{h.protocol_max}, this node speaks {PROTOCOL}..{PROTOCOL}")
                elif h.expect not in (pb.ROLE_UNSPECIFIED, pb.TRACKER):
                    rep.refused.reason = f"this node is the tracker, not the {pb.Role.Name(h.expect).lower()}"
                else:
                    cfg = tomllib.loads(h.config_toml) if h.config_toml else {}
                    tracker = Tracker(cfg, h.run_seed)
                    session, last_seq, stopped = int(time.monotonic() * 1e3) << 16, req.seq, False
                    rep.session = session
                    rep.welcome.protocol = PROTOCOL
                    rep.welcome.role = pb.TRACKER
                    rep.welcome.name = "python tracker bridge"
                    rep.welcome.session = session
                    rep.welcome.server_time_s = time.monotonic()
                    print("vrl-node: state tracker ready", flush=True)
            elif body == "stop":
                stopped = True
                rep.ack.state = "stopped"
                print(f"vrl-node: state tracker stopped ({req.stop.reason})", flush=True)
            elif body == "heartbeat":
                rep.ack.state = "stopped" if stopped else "active"
            elif req.session != session or session == 0:
                rep.refused.reason = "no open session: send Hello first"
            elif req.seq <= last_seq:
                rep.refused.reason = f"duplicated or out-of-order message seq {req.seq} rejected"
            elif stopped:
                rep.refused.reason = "tracker: stopped by request; open a new session"
            elif body == "trial_start":
                last_seq = req.seq
                tracker.restart()
                rep.ack.state = "active"
            elif body == "tracker_input":
                last_seq = req.seq
                d = req.tracker_input
                for i, t in enumerate(d.truth_t_s):
                    tracker.capture(t, d.truth_hand_m[3 * i:3 * i + 3], d.truth_tip_m[3 * i:3 * i + 3])
                out = rep.tracker_frames
                out.period, out.t_s = d.period, d.t_s
                for t, seq, hand, tip in tracker.delivered(d.t_s):
                    out.frames.add(t_capture_s=t, frame_seq=seq, hand=hand, tip=tip)
                out.source_stamp_s = time.monotonic()
            else:
                rep.refused.reason = f"tracker: does not handle {body}"
        my_seq += 1
        rep.seq = my_seq
        rep.stamp_s = time.monotonic()
        sock.send(rep.SerializeToString())


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        pass
