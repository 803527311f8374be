"""vrl_bridge (and vrl.bridge): the protocol side a bridge author no longer writes, one frame at
a time, without sockets."""
import io

import vrl.bridge
import vrl_bridge

pb = vrl_bridge.pb


class Counting:
    """A handler that records what the bridge passed on."""

    def __init__(self):
        self.calls = []

    def start(self, cfg, seed):
        self.calls.append(("start", cfg.get("run", {}).get("seed"), seed))

    def trial_start(self, msg):
        self.calls.append(("trial_start", msg.trial))

    def request(self, body, msg, rep):
        self.calls.append((body, msg.period))
        if body != "device_input":
            return False
        rep.device_reading.period = msg.period
        rep.device_reading.valid = True
        return True


def ask(bridge, **fields):
    env = pb.Envelope(protocol=vrl_bridge.PROTOCOL, **fields)
    rep = pb.Envelope()
    rep.ParseFromString(bridge.handle(env.SerializeToString()))
    return rep


def hello(bridge, seq=1, lo=1, hi=2, expect=None):
    return ask(bridge, seq=seq, hello=pb.Hello(protocol_min=lo, protocol_max=hi, config_toml="[run]\nseed = 7\n",
                                               run_seed=7, expect=pb.DEVICE if expect is None else expect))


def test_a_session_then_requests_in_order():
    h = Counting()
    b = vrl_bridge.Bridge("device", "a test device", h, out=io.StringIO())
    w = hello(b)
    assert w.WhichOneof("body") == "welcome" and w.welcome.role == pb.DEVICE and w.welcome.name == "a test device"
    s = w.session
    assert s != 0 and w.reply_to == 1 and w.seq == 1
    assert ask(b, seq=2, session=s, trial_start=pb.TrialStart(trial=1)).ack.state == "active"
    r = ask(b, seq=3, session=s, device_input=pb.DeviceInput(period=4))
    assert r.device_reading.period == 4 and r.device_reading.valid and r.seq == 3 and r.stamp_s > 0
    assert h.calls == [("start", 7, 7), ("trial_start", 1), ("device_input", 4)]
    assert "vrl-node: state device ready" in b.out.getvalue()


def test_what_it_refuses_naming_why():
    h = Counting()
    b = vrl_bridge.Bridge("device", "d", h, out=io.StringIO())
    # before a session
    assert ask(b, seq=1, device_input=pb.DeviceInput(period=1)).refused.reason == "no open session: send Hello first"
    # versions that do not meet, another role, a malformed frame
    assert "the peer speaks versions 3..4, this node speaks 2..2" in hello(b, lo=3, hi=4).refused.reason
    assert hello(b, expect=pb.TRACKER).refused.reason == "this node is the device, not the tracker"
    bad = pb.Envelope()
    bad.ParseFromString(b.handle(b"\xff\xff not a message"))
    assert bad.refused.reason == "rejected: malformed message"
    s = hello(b, seq=5).session
    # a duplicated sequence number, then a request after Stop
    assert ask(b, seq=5, session=s, trial_start=pb.TrialStart(trial=1)).refused.reason.startswith(
        "duplicated or out-of-order message seq 5")
    assert ask(b, seq=6, session=s, stop=pb.Stop(reason="done")).ack.state == "stopped"
    assert ask(b, seq=7, session=s, device_input=pb.DeviceInput(period=1)).refused.reason == (
        "device: stopped by request; open a new session")
    # a body the handler does not take
    s = hello(b, seq=8).session
    assert ask(b, seq=9, session=s, tracker_input=pb.TrackerInput(period=1)).refused.reason == (
        "device: does not handle tracker_input")
    assert [c[0] for c in h.calls].count("device_input") == 0


def test_vrl_bridge_is_the_same_module():
    assert vrl.bridge.Bridge is vrl_bridge.Bridge and vrl.bridge.PROTOCOL == vrl_bridge.PROTOCOL
