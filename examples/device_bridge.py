#!/usr/bin/env python3
"""A vrl device node in Python, written from docs/protocol.md alone: it plays the haptic
device of the virtual stage. A lab replaces `Device.sample` by reads from its own device.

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
import subprocess
import sys
import tempfile
import time
import tomllib

try:
    import zmq
    import google.protobuf  # noqa: F401  (the generated module imports it)
except ImportError as e:
    sys.exit(f"device_bridge.py: {e.name} is not installed for {sys.executable}: use Debian's "
             "/usr/bin/python3 or pip install -r examples/requirements.txt")

PROTOCOL = 1  # the version this bridge speaks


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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=47811)
    args = ap.parse_args()

    ctx = zmq.Context()
    sock = ctx.socket(zmq.REP)  # a REP socket answers the learner's DEALER (empty delimiter + envelope)
    sock.setsockopt(zmq.MAXMSGSIZE, 1 << 20)
    if args.port == 0:
        port = sock.bind_to_random_port(f"tcp://{args.host}")
    else:
        port = args.port
        sock.bind(f"tcp://{args.host}:{port}")
    print(f"vrl-node: ready device tcp://{args.host}:{port}", flush=True)

    session, last_seq, my_seq, device, stopped = 0, 0, 0, None, False
    while True:
        frame = sock.recv()
        req = pb.Envelope()
        rep = pb.Envelope(protocol=PROTOCOL, session=session)
        try:
            req.ParseFromString(frame)
            ok = req.protocol == PROTOCOL and req.WhichOneof("body") is not None
        except Exception:  # a malformed frame is answered, never trusted
            ok = False
        if not ok:
            rep.refused.reason = "rejected: malformed message"
        else:
            rep.reply_to = req.seq
            body = req.WhichOneof("body")
            if body == "hello":
                h = req.hello
                if not (h.protocol_min <= PROTOCOL <= h.protocol_max):
                    rep.refused.reason = (f"protocol version mismatch: the peer speaks versions "
                                          f"{h.protocol_min}..{h.protocol_max}, this node speaks {PROTOCOL}..{PROTOCOL}")
                elif h.expect not in (pb.ROLE_UNSPECIFIED, pb.DEVICE):
                    rep.refused.reason = f"this node is the device, not the {pb.Role.Name(h.expect).lower()}"
                else:
                    cfg = tomllib.loads(h.config_toml) if h.config_toml else {}
                    device = Device(cfg, h.run_seed)
                    session, last_seq, stopped = int(time.monotonic() * 1e3) << 16, req.seq, False
                    rep.session = session
                    rep.welcome.protocol = PROTOCOL
                    rep.welcome.role = pb.DEVICE
                    rep.welcome.name = "python device bridge"
                    rep.welcome.session = session
                    rep.welcome.server_time_s = time.monotonic()
                    print("vrl-node: state device ready", flush=True)
            elif body == "stop":
                stopped = True
                rep.ack.state = "stopped"
                print(f"vrl-node: state device stopped ({req.stop.reason})", flush=True)
            elif body == "heartbeat":
                rep.ack.state = "stopped" if stopped else "active"
            elif req.session != session or session == 0:
                rep.refused.reason = "no open session: send Hello first"
            elif req.seq <= last_seq:
                rep.refused.reason = f"duplicated or out-of-order message seq {req.seq} rejected"
            elif stopped:
                rep.refused.reason = "device: stopped by request; open a new session"
            elif body == "trial_start":
                last_seq = req.seq
                device.restart()
                rep.ack.state = "active"
            elif body == "device_input":
                last_seq = req.seq
                d = req.device_input
                out = rep.device_reading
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
                out.source_stamp_s = time.monotonic()
                if r is None:
                    out.valid = False
                    out.x_m = out.y_m = out.z_m = float("nan")
                else:
                    out.t_capture_s, out.reading_seq, out.x_m, out.y_m, out.z_m = r
                    out.valid = True
            else:
                rep.refused.reason = f"device: does not handle {body}"
        my_seq += 1
        rep.seq = my_seq
        rep.stamp_s = time.monotonic()
        sock.send(rep.SerializeToString())


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        pass
