#!/usr/bin/env python3
"""Writes the seed corpus of the decoding fuzzer: one valid message of each type, and a few
frames a broken peer might send. Run from the repository root: python3 fuzz/make_corpus.py"""
import os
import subprocess
import sys
import tempfile

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
gen = tempfile.mkdtemp()
subprocess.check_call(["protoc", f"--python_out={gen}", "-I", os.path.join(root, "proto"), "vrl_net.proto"])
sys.path.insert(0, gen)
import vrl_net_pb2 as pb  # noqa: E402

out = os.path.join(root, "fuzz", "corpus")
os.makedirs(out, exist_ok=True)


def env(seq, **body):
    e = pb.Envelope(protocol=1, seq=seq, stamp_s=1.5, session=7, **body)
    return e.SerializeToString()


cases = {
    "hello": env(1, hello=pb.Hello(protocol_min=1, protocol_max=1, role=pb.LEARNER, expect=pb.ROBOT,
                                   name="learner", clock=pb.LOCKSTEP, run_seed=3, config_toml="[run]\nseed = 3\n")),
    "welcome": env(2, welcome=pb.Welcome(protocol=1, role=pb.ROBOT, session=7, server_time_s=2.0,
                                         limits=pb.SafetyLimits(x_min_m=-0.3, x_max_m=0.3, v_max_m_s=2,
                                                                a_max_m_s2=100, watchdog_s=0.5))),
    "refused": env(3, refused=pb.Refused(reason="protocol version mismatch", protocol_min=1, protocol_max=1)),
    "stop": env(4, stop=pb.Stop(reason="operator", **{"from": pb.MONITOR})),
    "trial_start": env(5, trial_start=pb.TrialStart(trial=1, theta0_rad=0.01, home_x_m=0.0)),
    "set_point": env(6, set_point=pb.SetPoint(period=1, t_s=0.0, x_m=0.001, xdot_m_s=0.05)),
    "robot_state": env(7, robot_state=pb.RobotState(period=1, t_s=0.02, hand_x_m=0.001, state=pb.ARM_ACTIVE,
                                                    truth_t_s=[0.001, 0.002], truth_x_m=[0.0, 0.0],
                                                    truth_z_m=[0.7, 0.7])),
    "device_input": env(8, device_input=pb.DeviceInput(period=1, t_s=0.02, truth_t_s=[0.001], truth_x_m=[0.0],
                                                       truth_z_m=[0.7])),
    "device_reading": env(9, device_reading=pb.DeviceReading(period=1, t_capture_s=0.019, reading_seq=19,
                                                             x_m=0.0, y_m=0.0, z_m=0.7, valid=True)),
    "virtual_input": env(10, virtual_input=pb.VirtualInput(period=1, t_s=0.02, reading=pb.DeviceReading(valid=False))),
    "virtual_state": env(11, virtual_state=pb.VirtualState(period=1, t_s=0.02, theta_rad=0.01, valid=True)),
    "heartbeat": env(12, heartbeat=pb.Heartbeat()),
    "tracker_input": env(13, tracker_input=pb.TrackerInput(period=1, t_s=0.02, truth_t_s=[0.001],
                                                           truth_hand_m=[0.0, 0.0, 0.7], truth_tip_m=[0.0, 0.0, 1.2])),
    "tracker_frames": env(14, tracker_frames=pb.TrackerFrames(
        period=1, t_s=0.02, source_stamp_s=3.0,
        frames=[pb.TrackerFrame(t_capture_s=0.005, frame_seq=1, hand=pb.Marker(x_m=0.0, z_m=0.7, visible=True),
                                tip=pb.Marker(x_m=float("nan"), visible=False))])),
    "empty": b"",
    "truncated": env(6, set_point=pb.SetPoint(period=1, x_m=0.001))[:-3],
    "version3": pb.Envelope(protocol=3, seq=1, heartbeat=pb.Heartbeat()).SerializeToString(),
    "junk": b"\xff\xff\xff\xff\x0f not protobuf",
}
for name, data in cases.items():
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)
print(f"{len(cases)} files in {out}")
