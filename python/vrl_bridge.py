"""vrl_bridge: the protocol side of a device or tracker bridge (docs/protocol.md), so that a bridge
is its sampling code. Pure Python (pyzmq, protobuf and protoc), importable without vrl's C++
core, for a bridge machine; `vrl.bridge` is the same module.

    import vrl_bridge

    class MyDevice:
        def start(self, config, seed):      # a session opened: the run's config (a dict), its seed
            ...
        def trial_start(self, msg):         # a TrialStart: restart sampling
            ...
        def request(self, body, msg, rep):  # "device_input" or "tracker_input": fill rep's reply
            ...

    vrl_bridge.Bridge("device", "our PHANToM", MyDevice(), port=0).serve()

The bridge answers Hello (versions, role, a session of its own), Heartbeat and Stop, refuses what
comes outside a session, duplicated or out-of-order sequence numbers, a stopped node's requests
and malformed frames, numbers its replies and stamps them with its own monotonic clock (the
learner maps that clock from the Welcome's server_time_s). It prints "vrl-node: ready ROLE
ENDPOINT" and "vrl-node: state ROLE ..." lines, as vrl's own nodes do.
"""

import os
import subprocess
import sys
import tempfile
import time
import tomllib

#: the protocol version this library speaks (docs/protocol.md; the tracker's messages need 2)
PROTOCOL = 2


def load_messages(proto_dir=None):
    """The Python message module, generated with protoc from vrl_net.proto: `proto_dir`, else the
    source tree's proto/ beside this file, else an installed share/vrl/proto."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [proto_dir] if proto_dir else []
    candidates += [os.path.join(os.path.dirname(here), "proto")]
    # an install: PREFIX/lib/python3.X/dist-packages/vrl_bridge.py -> PREFIX/share/vrl/proto
    up = here
    for _ in range(4):
        up = os.path.dirname(up)
        candidates.append(os.path.join(up, "share", "vrl", "proto"))
    for d in candidates:
        if d and os.path.isfile(os.path.join(d, "vrl_net.proto")):
            out = tempfile.mkdtemp(prefix="vrl-proto-")
            subprocess.check_call(["protoc", f"--python_out={out}", "-I", d, "vrl_net.proto"])
            sys.path.insert(0, out)
            import vrl_net_pb2  # noqa: E402
            return vrl_net_pb2
    raise FileNotFoundError(f"vrl_bridge: no vrl_net.proto in {[c for c in candidates if c]}")


pb = load_messages()


class Handler:
    """A handler whose piece is built anew at each session, `make(config, seed)`, and restarted
    (its restart()) at each trial; a subclass answers request(body, msg, rep) with self.piece."""

    def __init__(self, make):
        self.make, self.piece = make, None

    def start(self, cfg, seed):
        self.piece = self.make(cfg, seed)

    def trial_start(self, msg):
        self.piece.restart()

    def request(self, body, msg, rep):
        return False


class Bridge:
    """One node of `role` ("device" or "tracker") answering vrl's learner; `handler` does the
    sampling (the module's docstring)."""

    def __init__(self, role, name, handler, host="127.0.0.1", port=0, out=sys.stdout):
        self.role, self.name, self.handler, self.out = role, name, handler, out
        self.role_enum = getattr(pb, role.upper())
        self.host, self.port = host, port
        self.session = 0
        self.last_seq = 0
        self.my_seq = 0
        self.stopped = False
        self.sock = None

    def say(self, text):
        print(f"vrl-node: {text}", file=self.out, flush=True)

    def bind(self):
        """Binds the REP socket (a REP answers the learner's DEALER) and says where."""
        import zmq
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(zmq.REP)
        self.sock.setsockopt(zmq.MAXMSGSIZE, 1 << 20)
        self.sock.setsockopt(zmq.LINGER, 0)
        if self.port == 0:
            self.port = self.sock.bind_to_random_port(f"tcp://{self.host}")
        else:
            self.sock.bind(f"tcp://{self.host}:{self.port}")
        self.endpoint = f"tcp://{self.host}:{self.port}"
        self.say(f"ready {self.role} {self.endpoint}")
        return self.endpoint

    def serve(self):
        """Answers requests until interrupted (Ctrl-C or SIGTERM's KeyboardInterrupt)."""
        if self.sock is None:
            self.bind()
        try:
            while True:
                self.sock.send(self.handle(self.sock.recv()))
        except KeyboardInterrupt:
            pass

    def handle(self, frame):
        """One request frame in, its reply frame out."""
        req = pb.Envelope()
        rep = pb.Envelope(protocol=PROTOCOL, session=self.session)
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
            self._answer(body, req, rep)
        self.my_seq += 1
        rep.seq = self.my_seq
        rep.stamp_s = time.monotonic()
        return rep.SerializeToString()

    def _answer(self, body, req, rep):
        if body == "hello":
            h = req.hello
            if not (h.protocol_min <= PROTOCOL <= h.protocol_max):
                rep.refused.reason = (f"protocol version mismatch: the peer speaks versions "
                                      f"{h.protocol_min}..{h.protocol_max}, this node speaks {PROTOCOL}..{PROTOCOL}")
            elif h.expect not in (pb.ROLE_UNSPECIFIED, self.role_enum):
                rep.refused.reason = f"this node is the {self.role}, not the {pb.Role.Name(h.expect).lower()}"
            else:
                self.handler.start(tomllib.loads(h.config_toml) if h.config_toml else {}, h.run_seed)
                self.session, self.last_seq, self.stopped = int(time.monotonic() * 1e3) << 16, req.seq, False
                rep.session = self.session
                rep.welcome.protocol = PROTOCOL
                rep.welcome.role = self.role_enum
                rep.welcome.name = self.name
                rep.welcome.session = self.session
                rep.welcome.server_time_s = time.monotonic()
                self.say(f"state {self.role} ready")
        elif body == "stop":
            self.stopped = True
            rep.ack.state = "stopped"
            self.say(f"state {self.role} stopped ({req.stop.reason})")
        elif body == "heartbeat":
            rep.ack.state = "stopped" if self.stopped else "active"
        elif req.session != self.session or self.session == 0:
            rep.refused.reason = "no open session: send Hello first"
        elif req.seq <= self.last_seq:
            rep.refused.reason = f"duplicated or out-of-order message seq {req.seq} rejected"
        elif self.stopped:
            rep.refused.reason = f"{self.role}: stopped by request; open a new session"
        elif body == "trial_start":
            self.last_seq = req.seq
            self.handler.trial_start(req.trial_start)
            rep.ack.state = "active"
        else:
            self.last_seq = req.seq
            if not self.handler.request(body, getattr(req, body), rep):
                rep.refused.reason = f"{self.role}: does not handle {body}"
