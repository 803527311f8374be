#!/usr/bin/env python3
"""The fault matrix (docs/safety.md): every fault of the fault-injection plugin through vrl learn
and vrl study, and what the hardware saw (the plugin's log). ctest runs each case:

  fault_test.py CASE VRL PLUGIN

Each case asserts the exit code, the message, that every file is whole, that the arm was stopped
(deactivated at a normal end, e-stopped on a fault) and that no set point followed the fault.
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


class Run:
    """One vrl command over the fault plugin, with its log of what the hardware saw."""

    def __init__(self, vrl, plugin, tmp, name, faults, args, paced=False):
        self.out = os.path.join(tmp, name)
        self.log = os.path.join(tmp, name + ".log")
        env = dict(os.environ, VRL_FAULTS=faults, VRL_FAULT_LOG=self.log)
        if paced:
            env["VRL_FAULT_PACED"] = "1"
        self.args = [vrl] + args + ["--quiet", "--hardware-plugin", plugin, "--out", self.out]
        self.p = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        # stderr read as it comes, so that a case can wait for what the run says
        self.err_parts = []
        self.reader = threading.Thread(target=lambda: self.err_parts.extend(iter(self.p.stderr.readline, "")))
        self.reader.start()

    def wait(self, timeout=120):
        try:
            # the deadline first (stdout is a line or a table, well within a pipe's buffer)
            self.p.wait(timeout=timeout)
            self.stdout = self.p.stdout.read()
        except subprocess.TimeoutExpired:
            self.p.kill()
            fail(f"{self.args} did not end within {timeout} s")
        self.reader.join()
        self.stderr = "".join(self.err_parts)
        self.rc = self.p.returncode
        return self

    def lines(self):
        return open(self.log).read().splitlines() if os.path.exists(self.log) else []

    def wait_for_line(self, prefix, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(l.startswith(prefix) for l in self.lines()):
                return
            if self.p.poll() is not None:
                fail(f"the run ended (exit {self.p.returncode}) before the log said '{prefix}'")
            time.sleep(0.05)
        self.p.kill()
        fail(f"the log never said '{prefix}' within {timeout} s")

    def expect(self, rc, *texts):
        if self.rc != rc:
            fail(f"exit {self.rc}, expected {rc}: {self.stderr}")
        for t in texts:
            if t not in self.stderr:
                fail(f"stderr lacks {t!r}: {self.stderr}")


def whole_run(d, aborted=None):
    """The files of a run folder are whole; summary.json names the abort (a substring) or none."""
    s = json.load(open(os.path.join(d, "summary.json")))
    if aborted is None and s["aborted"] is not None:
        fail(f"{d}: aborted: {s['aborted']}")
    if aborted is not None and (s["aborted"] is None or aborted not in s["aborted"]):
        fail(f"{d}: summary.json's aborted is {s['aborted']!r}, expected {aborted!r}")
    if open(os.path.join(d, "model.vrlm"), "rb").read(8) != b"VRLMODEL":
        fail(f"{d}: model.vrlm is not a model file")
    rows = open(os.path.join(d, "trials.csv")).read()
    if not rows.endswith("\n"):
        fail(f"{d}: trials.csv ends inside a row")
    lines = rows.splitlines()
    width = len(lines[0].split(","))
    if any(len(l.split(",")) != width for l in lines) or len(lines) - 1 != s["trials"]:
        fail(f"{d}: trials.csv has {len(lines) - 1} rows of the summary's {s['trials']}, or a broken one")
    return s


def stopped(run, piece, how):
    """The log shows `piece` stopped (`how`: 'estop' or 'deactivate') after its last set point."""
    lines = run.lines()
    mine = [i for i, l in enumerate(lines) if l.startswith(f"{piece} {how}")]
    if not mine:
        fail(f"the {piece} was never sent {how}(): {lines[-8:]}")
    last_command = max([i for i, l in enumerate(lines) if l.startswith("arm command")], default=-1)
    if mine[-1] < last_command:
        fail(f"a set point after the {piece}'s last {how}(): {lines[mine[-1]:][:6]}")
    return lines


def no_set_point_after(run, marker):
    lines = run.lines()
    at = next((i for i, l in enumerate(lines) if l.startswith(marker)), None)
    if at is None:
        fail(f"the log never says '{marker}'")
    after = [l for l in lines[at:] if l.startswith("arm command")]
    if after:
        fail(f"{len(after)} set points after '{marker}': {after[:3]}")


def case_normal(vrl, plugin, tmp):
    # the run's normal end deactivates every piece, and nothing e-stops them
    r = Run(vrl, plugin, tmp, "normal", "", ["learn", "--env", "virtual", "--max-trials", "3"]).wait()
    r.expect(0)
    whole_run(r.out)
    lines = stopped(r, "arm", "deactivate")
    if lines[-2:] != ["arm deactivate", "device deactivate"] and lines[-2:] != ["device deactivate", "arm deactivate"]:
        fail(f"the run did not end by deactivating the arm and the device: {lines[-4:]}")
    if any("estop" in l for l in lines):
        fail(f"a normal run e-stopped: {[l for l in lines if 'estop' in l]}")


def case_throw(vrl, plugin, tmp):
    # an exception from Arm::command: exit 3 naming the plugin, files whole, arm e-stopped, and
    # the record of the cut run replays byte for byte
    r = Run(vrl, plugin, tmp, "throw", "arm.command:throw@150",
            ["learn", "--env", "virtual", "--max-trials", "15", "--record-io"]).wait()
    r.expect(3, "the run was aborted after trial", "hardware plugin 'vrl fault injection': injected fault: arm.command threw")
    whole_run(r.out, aborted="injected fault: arm.command threw")
    stopped(r, "arm", "estop")
    stopped(r, "device", "estop")
    no_set_point_after(r, "fired arm.command")
    rep = subprocess.run([vrl, "replay", r.out, "--out", r.out + "-replay", "--quiet"], capture_output=True, text=True,
                         timeout=120)
    if rep.returncode != 0 or rep.stdout.count("byte for byte the recorded run's") != 3:
        fail(f"the replay of the cut record (exit {rep.returncode}): {rep.stdout}{rep.stderr}")


def case_hang(vrl, plugin, tmp):
    # a call that never returns: the watchdog e-stops the hardware and the run ends, files whole
    start = time.monotonic()
    r = Run(vrl, plugin, tmp, "hang", "arm.command:hang@150",
            ["learn", "--env", "virtual", "--max-trials", "15", "--set", "safety.call_timeout_s=0.5"]).wait(60)
    r.expect(3, "the arm's command() call has not returned after", "hardware plugin 'vrl fault injection'")
    whole_run(r.out, aborted="the arm's command() call has not returned")
    stopped(r, "arm", "estop")
    stopped(r, "device", "estop")
    # the hung piece is e-stopped last: the others first, in case its own e-stop hangs too
    lines = r.lines()
    if [l.split()[0] for l in lines if " estop" in l] != ["device", "arm"]:
        fail(f"e-stop order: {[l for l in lines if ' estop' in l]}")
    took = time.monotonic() - start
    print(f"hang: ended {took:.1f} s after the start")


def wait_delivered(pid, sig, timeout):
    """Waits until no `sig` is pending for the process (it reached the handler)."""
    bit = 1 << (int(sig) - 1)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        pending = 0
        for line in open(f"/proc/{pid}/status"):
            if line.startswith(("SigPnd:", "ShdPnd:")):
                pending |= int(line.split()[1], 16)
        if not pending & bit:
            return
        time.sleep(0.01)
    fail(f"{sig.name} still pending after {timeout} s")


def hang_then_signal(vrl, plugin, tmp, sig):
    # a hung call and the user's two signals: the process is gone within 5 s of the second
    r = Run(vrl, plugin, tmp, "hang_" + sig.name, "arm.command:hang@150",
            ["learn", "--env", "virtual", "--max-trials", "15", "--set", "safety.call_timeout_s=300"])
    r.wait_for_line("hang arm.command", 60)
    r.p.send_signal(sig)
    # two signals, not one: the second once the first was delivered (a pending one would merge)
    wait_delivered(r.p.pid, sig, 30)
    r.p.send_signal(sig)
    second = time.monotonic()
    r.wait(30)
    took = time.monotonic() - second
    if took > 5.0:
        fail(f"the process ended {took:.1f} s after the second {sig.name}")
    r.expect(3, "stopped by the user while the arm's command() call had not returned")
    whole_run(r.out, aborted="stopped by the user")
    stopped(r, "arm", "estop")
    print(f"{sig.name}: gone {took:.1f} s after the second signal")


def case_hang_sigint(vrl, plugin, tmp):
    hang_then_signal(vrl, plugin, tmp, signal.SIGINT)


def case_hang_sigterm(vrl, plugin, tmp):
    hang_then_signal(vrl, plugin, tmp, signal.SIGTERM)


def case_third_signal(vrl, plugin, tmp):
    # a hung call whose e-stop hangs too: a third Ctrl-C ends the process at once, saying so
    r = Run(vrl, plugin, tmp, "third", "arm.command:hang@150,arm.estop:hang",
            ["learn", "--env", "virtual", "--max-trials", "15", "--set", "safety.call_timeout_s=300"])
    r.wait_for_line("hang arm.command", 60)
    for _ in range(3):
        r.p.send_signal(signal.SIGINT)
        wait_delivered(r.p.pid, signal.SIGINT, 30)
    r.wait(10)
    if r.rc != -signal.SIGINT:
        fail(f"after a third SIGINT the exit was {r.rc}, not death by SIGINT: {r.stderr}")
    r.expect(-signal.SIGINT, "a third signal: ending at once")


def measurement_fault(vrl, plugin, tmp, name, fault, message):
    r = Run(vrl, plugin, tmp, name, fault, ["learn", "--env", "real", "--max-trials", "15"]).wait()
    r.expect(3, "safety stop: hardware plugin 'vrl fault injection': arm: " + message)
    whole_run(r.out, aborted=message)
    stopped(r, "arm", "estop")
    stopped(r, "tracker", "estop")
    return r


def case_measure_nan(vrl, plugin, tmp):
    # Arm::measure() is read every period: a NaN hand e-stops at once, with no set point after it
    r = measurement_fault(vrl, plugin, tmp, "nan", "arm.measure:nan@200", "its measurement of the hand is not finite")
    no_set_point_after(r, "fired arm.measure")


def case_measure_lie(vrl, plugin, tmp):
    # a hand 0.2 m off its set point: the tracking-error bound e-stops
    r = measurement_fault(vrl, plugin, tmp, "lie", "arm.measure:offset=0.2@200", "tracking error 0.")
    no_set_point_after(r, "fired arm.measure")
    if "exceeds safety.max_tracking_error_m = 0.05 m" not in r.stderr:
        fail(f"the message does not give the bound: {r.stderr}")


def case_measure_drift(vrl, plugin, tmp):
    # a measurement clock that falls behind: stale past safety.max_measure_age_s, and no set point
    # after the stop
    r = measurement_fault(vrl, plugin, tmp, "drift", "arm.measure:drift=0.005@200", "its measurement is stale")
    no_set_point_after(r, "arm estop")


def case_marker_off(vrl, plugin, tmp):
    # the tip marker jumps 0.5 m along x mid-trial: the markers' distance is no rigid pole's, so
    # the trial is void and says why; the next trial starts afresh
    r = Run(vrl, plugin, tmp, "marker", "tracker.poll:offset=0.5@400",
            ["learn", "--env", "real", "--max-trials", "6"]).wait()
    r.expect(0, "the hand and pole-tip markers were", "is a marker off the pole?")
    whole_run(r.out)
    rows = [row.split(",") for row in open(os.path.join(r.out, "trials.csv")).read().splitlines()[1:]]
    ends = [row[6] for row in rows]
    if ends.count("fault") != 1:
        fail(f"not exactly one void trial: {ends}")


def case_stall(vrl, plugin, tmp):
    # a 0.5 s stall on the wall clock: the arm holds, the trial is void, the late periods are
    # counted; no burst of catch-up set points follows
    # (bounds that a loaded machine's own lateness does not reach, so that the stall's trial is the
    # one made void)
    r = Run(vrl, plugin, tmp, "stall", "arm.command:stall=0.6@5",
            ["learn", "--env", "virtual", "--max-trials", "3", "--set", "safety.max_overrun_s=0.3", "--set",
             "safety.max_late_periods=1000"], paced=True).wait()
    r.expect(0)
    s = whole_run(r.out)
    rows = open(os.path.join(r.out, "trials.csv")).read().splitlines()
    if not rows[0].endswith(",end,late_periods"):
        fail(f"trials.csv of a paced run has no late_periods column: {rows[0]}")
    if s["late_periods"] < 1 or s["faults"] < 1:
        fail(f"summary.json: late_periods {s['late_periods']}, faults {s['faults']}")
    if not any(row.split(",")[6] == "fault" and int(row.split(",")[7]) >= 1 for row in rows[1:]):
        fail(f"no void trial with a late period: {rows}")
    lines = r.lines()
    at = lines.index("fired arm.command stall")
    arm_after = [l for l in lines[at + 1:] if l.startswith("arm ")]
    if not arm_after or arm_after[0] != "arm deactivate":
        fail(f"after the stall the arm was not held first: {arm_after[:4]}")


def case_void_trials(vrl, plugin, tmp):
    # an arm that faults every trial: ten void trials in a row abort the run, exit 3, not "cap"
    r = Run(vrl, plugin, tmp, "void", "arm.command:fault@0", ["learn", "--env", "virtual", "--max-trials", "15"]).wait()
    r.expect(3, "the run was aborted after trial 10: 10 trials in a row were void")
    if "trial cap reached" in r.stdout:
        fail(f"an aborted run reported its cap: {r.stdout}")
    whole_run(r.out, aborted="trials in a row were void")
    stopped(r, "arm", "estop")


def case_study(vrl, plugin, tmp):
    # a device that throws in the virtual stage: the cell is aborted everywhere, the chain's real
    # stage never starts from its model, the other chains finish, and the study exits 3
    r = Run(vrl, plugin, tmp, "study", "device.latest:throw@2000",
            ["study", "table1", "--seeds", "1", "--max-trials", "8"]).wait(600)
    r.expect(3)
    t = json.load(open(os.path.join(r.out, "table1.json")))
    text = json.dumps(t)
    if '"aborted"' not in text or "injected fault: device.latest threw" not in text:
        fail(f"table1.json does not mark the aborted stage: {text[:600]}")
    if t.get("hardware_plugin", {}).get("name") != "vrl fault injection":
        fail(f"table1.json does not name the plugin: {t.get('hardware_plugin')}")
    index = open(os.path.join(r.out, "index.md")).read()
    if "ran on the hardware plugin 'vrl fault injection'" not in index:
        fail(f"index.md does not name the plugin: {index}")
    if "aborted in the virtual stage" not in index:
        fail(f"index.md does not say which stage aborted: {index}")
    if "aborted" not in r.stdout + r.stderr:
        fail(f"the study's output does not say a stage aborted: {r.stdout}{r.stderr}")
    chain = os.path.join(r.out, "runs", "virtual_then_real", "seed1")
    whole_run(os.path.join(chain, "virtual"), aborted="injected fault: device.latest threw")
    if os.path.exists(os.path.join(chain, "real", "summary.json")):
        fail("the real stage ran from the aborted virtual stage's model")
    for c in ("real_only", "sim_then_real"):
        whole_run(os.path.join(r.out, "runs", c, "seed1", "real"))


def case_plugin_settings(vrl, plugin, tmp):
    # a plugin's own settings: declared by it, shown by vrl config, checked, recorded, replayed
    r = subprocess.run([vrl, "config", "--hardware-plugin", plugin], capture_output=True, text=True, timeout=60)
    if r.returncode != 0 or "[plugin]\ncommand_delay_ms = 0.0" not in r.stdout \
            or "#   plugin.command_delay_ms: ms, in [0, 1000]; the arm waits" not in r.stdout:
        fail(f"vrl config --hardware-plugin (exit {r.returncode}): {r.stdout[-400:]}{r.stderr}")
    for sets, words in (("plugin.command_delay_ms=5000", "plugin.command_delay_ms must be in [0, 1000] ms (got 5000)"),
                        ("plugin.bogus=1", "unknown key(s): plugin.bogus")):
        bad = Run(vrl, plugin, tmp, "bad-" + sets.split("=")[0], "",
                  ["learn", "--env", "virtual", "--max-trials", "1", "--set", sets]).wait()
        bad.expect(2, words)
        if os.path.exists(bad.out):
            fail(f"a refused setting left {bad.out}")
    # without the plugin, nothing declares it
    r = subprocess.run([vrl, "learn", "--max-trials", "1", "--set", "plugin.command_delay_ms=1", "--out",
                        os.path.join(tmp, "none")], capture_output=True, text=True, timeout=60)
    if r.returncode != 2 or "unknown key(s): plugin.command_delay_ms" not in r.stderr:
        fail(f"a plugin setting without a plugin (exit {r.returncode}): {r.stderr}")
    ok = Run(vrl, plugin, tmp, "delay", "", ["learn", "--env", "virtual", "--max-trials", "2", "--record-io", "--set",
                                             "plugin.command_delay_ms=1"]).wait()
    ok.expect(0)
    if "[plugin]\ncommand_delay_ms = 1.0\n" not in open(os.path.join(ok.out, "config.toml")).read():
        fail("config.toml does not record the plugin's setting")
    rep = subprocess.run([vrl, "replay", ok.out, "--out", ok.out + "-replay", "--quiet"], capture_output=True,
                         text=True, timeout=120)
    if rep.returncode != 0 or rep.stdout.count("byte for byte the recorded run's") != 3:
        fail(f"the replay of a run with plugin settings (exit {rep.returncode}): {rep.stdout}{rep.stderr}")
    replayed = json.load(open(os.path.join(ok.out + "-replay", "summary.json")))
    if (replayed["replay"].get("recorded_hardware_plugin") or {}).get("name") != "vrl fault injection":
        fail(f"the replay's summary.json does not name the recorded plugin: {replayed['replay']}")


def main():
    case, vrl, plugin = sys.argv[1], sys.argv[2], sys.argv[3]
    with tempfile.TemporaryDirectory(prefix=f"vrl_fault_{case}_") as tmp:
        globals()["case_" + case](vrl, plugin, tmp)
    print("ok:", case)


if __name__ == "__main__":
    main()
