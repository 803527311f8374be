#!/usr/bin/env python3
"""Networked runs across real processes over loopback (ctest runs each case):

  equal VRL   vrl up reproduces vrl learn with the same seed and trials
  real VRL    the same for the real stage (robot carrying the pole, tracker node)
  tracker VRL kill -9 of the tracker mid-run of the real stage: safe stop, clear message
  kill VRL    kill -9 of a node mid-run: safe stop, clear message, files kept
  stall VRL   SIGSTOP of a node mid-run: safe stop, then the run resumes after SIGCONT
  stallrt VRL the same in realtime: a 2 s SIGSTOP of the device, and the trials after it run
  curve VRL   a client without an allowed CURVE key gets nothing
  bridge VRL  the Python device bridge of examples/ plays the device of a run
  sigint VRL  Ctrl-C (SIGINT) or SIGTERM ends a node cleanly: its safe state first, exit 0
  trackerbridge VRL  the Python tracker bridge of examples/ plays the tracker of a real-stage run
  orphans VRL kill -9 of vrl up: its nodes and learner end on their own (safe state, files
              written) and free their ports
  view VRL    vrl up --view: the learner's live view streams frames and a growing hold-time curve
              over HTTP, paced, and the run is the one vrl learn makes
  upwidth VRL vrl up's status line on an 80-column terminal fits it, the learner's progress first
  upstop VRL  (upstopterm: the same with SIGTERM) Ctrl-C twice on vrl up: the first waits for the learner's trial, the second ends the
              run now, the trial void, exit 130, every file whole (and its record replays the same)
  stale VRL   issue 21 (7): a device whose stamps are 5 s old, in realtime: the learner refuses
              first (no set point reaches the robot from the stale data), and vrl up's error
              names the device
  streamstop VRL  issue 21 (9): a device that stops sending stream_* from trial 3: the run is
              aborted (exit 3) with model.vrlm, summary.json and net.json written
  refused VRL issue 21 (9): a device whose every reading is stamped 5 s in the future: the
              warm-up error gives the refusal's reason, not "sent no readings"
"""
import http.client
import json
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SRC = os.environ.get("VRL_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", ".."))


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def children(pid):
    out = subprocess.run(["ps", "-o", "pid=,args=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [(int(l.split(None, 1)[0]), l.split(None, 1)[1]) for l in out.strip().splitlines() if l.strip()]


def node_pid(up_pid, role, timeout=10.0):
    end = time.time() + timeout
    while time.time() < end:
        for pid, args in children(up_pid):
            if f" node {role} " in args + " ":
                return pid
        time.sleep(0.05)
    fail(f"no {role} node under vrl up")


def wait_trials(out, n, timeout=30.0):
    end = time.time() + timeout
    path = os.path.join(out, "trials.csv")
    while time.time() < end:
        if os.path.exists(path) and len(read(path).splitlines()) > n:
            return
        time.sleep(0.05)
    fail(f"fewer than {n} trials in {path} after {timeout} s")


def up(vrl, out, *extra, env="virtual"):
    return subprocess.Popen([vrl, "up", "--env", env, "--seed", "5", "--out", out, "--quiet", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def case_equal(vrl, tmp, env="virtual", seed="5", trials="30"):
    a, b = os.path.join(tmp, "learn"), os.path.join(tmp, "up")
    subprocess.run([vrl, "learn", "--env", env, "--seed", seed, "--max-trials", trials, "--out", a, "--quiet"],
                   check=True, capture_output=True)
    p = subprocess.run([vrl, "up", "--env", env, "--seed", seed, "--max-trials", trials, "--out", b, "--quiet"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"vrl up exited {p.returncode}: {p.stderr}")
    for f in ("trials.csv", "model.vrlm", "trace.csv", "config.toml"):
        if read(os.path.join(a, f)) != read(os.path.join(b, f)):
            fail(f"{f} differs between vrl learn and vrl up")
    sa, sb = (json.loads(read(os.path.join(d, "summary.json"))) for d in (a, b))
    for k in ("trials", "steps", "best_hold_s", "units_critic", "faults", "reached"):
        if sa[k] != sb[k]:
            fail(f"summary.json {k}: {sa[k]} vs {sb[k]}")
    print(f"{env}: trials.csv, model.vrlm, trace.csv, config.toml byte-identical over {sa['trials']} trials")
    return b


def case_real(vrl, tmp):
    b = case_equal(vrl, tmp, env="real", seed="3", trials="60")
    logs = os.listdir(os.path.join(b, "logs"))
    if "tracker.log" not in logs or "device.log" in logs:
        fail(f"the real stage should run the robot and the tracker, not the device: {logs}")
    links = {l["role"]: l for l in json.loads(read(os.path.join(b, "net.json")))["links"]}
    if set(links) != {"robot", "tracker"} or links["tracker"]["rejected_frames"] != 0:
        fail(f"unexpected links in net.json: {links}")


def case_tracker(vrl, tmp):
    out = os.path.join(tmp, "tracker")
    p = up(vrl, out, "--max-trials", "100000", "--restarts", "0", "--set", "net.reply_timeout_s=0.3",
           "--set", "net.resume_timeout_s=1", env="real")
    wait_trials(out, 20)
    victim = node_pid(p.pid, "tracker")
    os.kill(victim, signal.SIGKILL)
    t0 = time.time()
    _, err = p.communicate(timeout=30)
    if p.returncode == 0:
        fail("vrl up exited 0 after the tracker was killed")
    for want in ("the tracker node at tcp://127.0.0.1:", "did not answer within 1 s", "killed by signal 9",
                 "the files in"):
        if want not in err:
            fail(f"stderr lacks '{want}':\n{err}")
    if "the tracker node" not in read(os.path.join(out, "events.log")).decode():
        fail("events.log does not record the lost tracker")
    robot_log = read(os.path.join(out, "logs", "robot.log")).decode()
    if "stop requested: the tracker node" not in robot_log or "arm estopped" not in robot_log:
        fail(f"the robot did not make the safe stop:\n{robot_log}")
    summary = json.loads(read(os.path.join(out, "summary.json")))
    # the cause comes from Env::fault(), as for an embedded env
    if not summary["aborted"] or "the tracker node at tcp://127.0.0.1:" not in summary["aborted"] \
            or summary["trials"] < 20:
        fail(f"summary.json does not record the end and its cause: {summary}")
    print(f"killed the tracker; vrl up ended {time.time() - t0:.1f} s later:\n{err.strip()}")


def case_kill(vrl, tmp):
    out = os.path.join(tmp, "kill")
    p = up(vrl, out, "--max-trials", "100000", "--restarts", "0", "--set", "net.reply_timeout_s=0.3",
           "--set", "net.resume_timeout_s=1")
    wait_trials(out, 20)
    victim = node_pid(p.pid, "device")
    os.kill(victim, signal.SIGKILL)
    t0 = time.time()
    _, err = p.communicate(timeout=30)
    if p.returncode == 0:
        fail("vrl up exited 0 after a node was killed")
    for want in ("the device node at tcp://127.0.0.1:", "did not answer within 1 s", "killed by signal 9",
                 "the files in"):
        if want not in err:
            fail(f"stderr lacks '{want}':\n{err}")
    if "went silent" not in read(os.path.join(out, "events.log")).decode():
        fail("events.log does not record the silence")
    robot_log = read(os.path.join(out, "logs", "robot.log")).decode()
    if "stop requested: the device node" not in robot_log or "arm estopped" not in robot_log:
        fail(f"the robot did not make the safe stop:\n{robot_log}")
    summary = json.loads(read(os.path.join(out, "summary.json")))
    if not summary["aborted"] or summary["trials"] < 20:
        fail(f"summary.json does not record the end: {summary}")
    print(f"killed the device; vrl up ended {time.time() - t0:.1f} s later:\n{err.strip()}")


def case_stall(vrl, tmp):
    out = os.path.join(tmp, "stall")
    p = up(vrl, out, "--max-trials", "60", "--set", "net.reply_timeout_s=0.3", "--set", "net.resume_timeout_s=20")
    wait_trials(out, 10)
    victim = node_pid(p.pid, "virtual")
    os.kill(victim, signal.SIGSTOP)
    time.sleep(1.5)
    os.kill(victim, signal.SIGCONT)
    _, err = p.communicate(timeout=60)
    if p.returncode != 0:
        fail(f"vrl up exited {p.returncode} after a stall:\n{err}")
    events = read(os.path.join(out, "events.log")).decode()
    for want in ("the virtual node", "went silent", "every node is back; resuming"):
        if want not in events:
            fail(f"events.log lacks '{want}':\n{events}")
    robot_log = read(os.path.join(out, "logs", "robot.log")).decode()
    if "arm estopped" not in robot_log:
        fail(f"the robot did not stop during the stall:\n{robot_log}")
    trials = read(os.path.join(out, "trials.csv")).decode()
    if ",fault" not in trials or len(trials.splitlines()) != 61:
        fail(f"expected 60 trials with a void one:\n{trials[-400:]}")
    print("stalled the virtual node 1.5 s: the robot stopped, the run resumed and finished 60 trials")


def case_stallrt(vrl, tmp):
    out = os.path.join(tmp, "stallrt")
    # overruns of a loaded machine must not stop the robot: the test is about the stall
    p = up(vrl, out, "--max-trials", "25", "--set", 'net.clock="realtime"', "--set", "net.max_overruns=1000")
    wait_trials(out, 3, timeout=120)
    victim = node_pid(p.pid, "device")
    os.kill(victim, signal.SIGSTOP)
    time.sleep(2.0)  # the stall itself
    os.kill(victim, signal.SIGCONT)
    _, err = p.communicate(timeout=300)
    rows = read(os.path.join(out, "trials.csv")).decode().splitlines()[1:]
    if p.returncode != 0:
        fail(f"vrl up exited {p.returncode} after a 2 s stall of the device:\n{err}\n" + "\n".join(rows[-12:]))
    events = read(os.path.join(out, "events.log")).decode()
    if "every node is back; resuming" not in events:
        fail(f"events.log lacks the resumption:\n{events[-2000:]}")
    back = events.split("every node is back; resuming at trial ")[1].split()[0]
    after = [r for r in rows if int(r.split(",")[0]) >= int(back)]
    good = [r for r in after if ",fault" not in r]
    if len(rows) != 25 or not good:
        fail(f"the trials after the stall (from {back}) were all void:\n" + "\n".join(after))
    print(f"stalled the device 2 s in realtime: resumed at trial {back}, {len(good)} of {len(after)} trials after it ran")


def case_curve(vrl, tmp):
    import zmq  # python3-zmq
    keys = os.path.join(tmp, "keys")
    for name in ("robot", "learner", "stranger"):
        subprocess.run([vrl, "keygen", name, "--dir", keys], check=True, capture_output=True)
    log = os.path.join(tmp, "robot.log")
    node = subprocess.Popen([vrl, "node", "robot", "--port", "0", "--key", f"{keys}/robot.key", "--allow",
                             f"{keys}/learner.pub"], stdout=subprocess.PIPE, stderr=open(log, "w"), text=True)
    try:
        ep = node.stdout.readline().split()[-1]

        def key(path, tag):
            return next(l.split()[1] for l in open(path) if l.startswith(tag)).encode()

        def ask(client):
            ctx = zmq.Context.instance()
            s = ctx.socket(zmq.DEALER)
            s.setsockopt(zmq.LINGER, 0)
            if client:
                s.curve_serverkey = key(f"{keys}/robot.pub", "public")
                s.curve_publickey = key(f"{keys}/{client}.key", "public")
                s.curve_secretkey = key(f"{keys}/{client}.key", "secret")
            s.connect(ep)
            # a Stop, the one request that needs no session: it would move the arm's state
            s.send_multipart([b"", bytes.fromhex("0801") + b"\x72\x06\x0a\x04test"])
            got = s.poll(1000)
            s.close()
            return got != 0

        if not ask("learner"):
            fail("the allowed client got no answer")
        if ask("stranger") or ask(None):
            fail("a client without an allowed key got an answer")
        node.send_signal(signal.SIGINT)
        node.wait(timeout=10)
    finally:
        if node.poll() is None:
            node.kill()
    text = open(log).read()
    if "refused client key" not in text:
        fail(f"the robot did not log the refused key:\n{text}")
    print("an allowed key gets answers; a stranger's key and a plain client get nothing")


def case_bridge(vrl, tmp):
    bridge = subprocess.Popen(["/usr/bin/python3", os.path.join(SRC, "examples", "device_bridge.py"), "--port", "0"],
                              stdout=subprocess.PIPE, text=True)
    try:
        ep = bridge.stdout.readline().split()[-1]
        out = os.path.join(tmp, "bridge")
        p = subprocess.run([vrl, "up", "--env", "virtual", "--seed", "2", "--max-trials", "10", "--out", out,
                            "--external", f"device={ep}", "--quiet"], capture_output=True, text=True, timeout=120)
        if p.returncode != 0:
            fail(f"vrl up with the Python device exited {p.returncode}:\n{p.stderr}")
        s = json.loads(read(os.path.join(out, "summary.json")))
        if s["trials"] != 10 or s["faults"] != 0:
            fail(f"unexpected summary: {s}")
    finally:
        bridge.terminate()
        bridge.wait(timeout=10)
    print("the Python device bridge played the device for 10 trials")


def case_sigint(vrl, tmp):
    for role, sig in (("robot", signal.SIGINT), ("tracker", signal.SIGINT), ("device", signal.SIGTERM)):
        log = os.path.join(tmp, f"{role}.log")
        node = subprocess.Popen([vrl, "node", role, "--port", "0"], stdout=subprocess.PIPE, stderr=open(log, "w"),
                                text=True)
        try:
            if not node.stdout.readline().startswith(f"vrl-node: ready {role} "):
                fail(f"the {role} node did not announce itself")
            time.sleep(0.2)  # inside its serve loop's poll
            node.send_signal(sig)
            rc = node.wait(timeout=10)
        finally:
            if node.poll() is None:
                node.kill()
        text = open(log).read()
        if rc != 0 or "stop requested: the node is shutting down" not in text or "exit:" not in text:
            fail(f"the {role} node did not end cleanly on signal {sig} (exit {rc}):\n{text}")
    print("robot and tracker on SIGINT, device on SIGTERM: safe state, exit 0")


def case_trackerbridge(vrl, tmp):
    bridge = subprocess.Popen(["/usr/bin/python3", os.path.join(SRC, "examples", "tracker_bridge.py"), "--port", "0"],
                              stdout=subprocess.PIPE, text=True)
    try:
        ep = bridge.stdout.readline().split()[-1]
        out = os.path.join(tmp, "trackerbridge")
        p = subprocess.run([vrl, "up", "--env", "real", "--seed", "2", "--max-trials", "10", "--out", out,
                            "--external", f"tracker={ep}", "--quiet"], capture_output=True, text=True, timeout=120)
        if p.returncode != 0:
            fail(f"vrl up with the Python tracker exited {p.returncode}:\n{p.stderr}")
        s = json.loads(read(os.path.join(out, "summary.json")))
        links = {l["role"]: l for l in json.loads(read(os.path.join(out, "net.json")))["links"]}
        if s["trials"] != 10 or s["faults"] != 0 or links["tracker"]["rejected_frames"] != 0:
            fail(f"unexpected summary: {s}, links {links}")
    finally:
        bridge.terminate()
        bridge.wait(timeout=10)
    print(f"the Python tracker bridge played the tracker for 10 trials ({s['steps']} control steps)")


def alive(pid):
    """True while `pid` runs (a zombie, ended but not yet reaped by its new parent, has ended)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def port_open(port):
    import socket
    with socket.socket() as s:
        s.settimeout(1.0)
        return s.connect_ex(("127.0.0.1", port)) == 0


def case_orphans(vrl, tmp):
    out = os.path.join(tmp, "orphans")
    p = up(vrl, out, "--max-trials", "100000")
    try:
        wait_trials(out, 3)
        kids = {role: node_pid(p.pid, role) for role in ("robot", "device", "virtual", "learner")}
        ports = {}
        for role in ("robot", "device", "virtual"):
            m = re.search(r"listening on tcp://127\.0\.0\.1:(\d+)", read(os.path.join(out, "logs", f"{role}.log")).decode())
            if not m:
                fail(f"no port in the {role} node's log")
            ports[role] = int(m.group(1))
        # the supervisor dies without a chance to clean up
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
        end = time.time() + 30
        while time.time() < end and any(alive(pid) for pid in kids.values()):
            time.sleep(0.05)
        left = {role: pid for role, pid in kids.items() if alive(pid)}
        if left:
            fail(f"still running 30 s after vrl up was killed: {left}")
    finally:
        if p.poll() is None:
            p.kill()
        for pid in locals().get("kids", {}).values():
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
    busy = [role for role, port in ports.items() if port_open(port)]
    if busy:
        fail(f"ports still open after the nodes ended: {busy}")
    robot_log = read(os.path.join(out, "logs", "robot.log")).decode()
    if "exit:" not in robot_log:
        fail(f"the robot node did not end through its safe state:\n{robot_log[-800:]}")
    summary = json.loads(read(os.path.join(out, "summary.json")))
    if not summary.get("interrupted"):
        fail(f"the learner did not end its run cleanly: {summary}")
    print(f"killed vrl up: robot, device, virtual and learner ended on their own, ports {sorted(ports.values())} "
          f"closed, summary.json written after {summary['trials']} trials")


def case_view(vrl, tmp):
    out, ref = os.path.join(tmp, "view"), os.path.join(tmp, "learn")
    trials, speed = 12, 4.0
    p = up(vrl, out, "--max-trials", str(trials), "--view", "--view-speed", str(speed))
    try:
        # the learner's URL, passed on by vrl up on a line of its own
        url, buf, end = None, "", time.time() + 30
        while url is None and time.time() < end and p.poll() is None:
            if select.select([p.stdout], [], [], 0.5)[0]:
                line = p.stdout.readline()
                m = re.fullmatch(r"view: (http://127\.0\.0\.1:(\d+)/)\n", line)
                if m:
                    url, port = m.group(1), int(m.group(2))
                buf += line
        if url is None:
            fail(f"no 'view: URL' line from vrl up within 30 s (stdout: {buf!r}, exit {p.poll()})")
        # the event stream until the run ends and the learner closes it (bounded by the timeout)
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=20)
        conn.request("GET", "/api/stream")
        r = conn.getresponse()
        if r.status != 200:
            fail(f"/api/stream answered {r.status}")
        frames, thetas, rows, rows_seen, event = 0, set(), [], [], None
        t0, end = time.time(), time.time() + 90
        while time.time() < end:
            line = r.readline()
            if not line:
                break
            line = line.decode().rstrip("\n")
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: ") and event == "frame":
                frames += 1
                for panel in json.loads(line[6:])["panels"]:
                    thetas.update(round(smp[4], 4) for smp in panel["samples"])
            elif line.startswith("data: ") and event == "trials":
                d = json.loads(line[6:])
                if d["from"] != len(rows):
                    fail(f"trial rows from {d['from']} after {len(rows)}")
                rows += d["rows"]
                rows_seen.append((round(time.time() - t0, 2), len(rows)))
        conn.close()
        rc = p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    if rc != 0:
        fail(f"vrl up --view exited {rc}: {p.stderr.read()}")
    if frames < 20 or len(thetas) < 10:
        fail(f"{frames} frames with {len(thetas)} different angles: the pendulum does not move in the stream")
    # the curve grows as trials end, not all at once when the run is over
    if len(rows) != trials or len(rows_seen) < 4 or rows_seen[-1][0] - rows_seen[0][0] < 1.0:
        fail(f"the hold-time curve did not grow trial by trial: (s, rows) {rows_seen}")
    summary = json.loads(read(os.path.join(out, "summary.json")))
    csv_holds = [float(l.split(b",")[2]) for l in read(os.path.join(out, "trials.csv")).splitlines()[1:]]
    if [round(r[2], 4) for r in rows] != [round(h, 4) for h in csv_holds]:
        fail(f"the streamed hold times {[r[2] for r in rows]} are not trials.csv's {csv_holds}")
    # paced: lockstep with --view is held to `speed` times real time, as vrl learn --view is
    sim_s = summary["steps"] * 0.02
    if summary["wall_s"] < 0.8 * sim_s / speed:
        fail(f"{sim_s:.1f} s of trials took {summary['wall_s']:.2f} s: not paced at {speed}x")
    # watching changes nothing in the run
    subprocess.run([vrl, "learn", "--env", "virtual", "--seed", "5", "--max-trials", str(trials), "--out", ref,
                    "--quiet"], check=True, capture_output=True)
    for f in ("trials.csv", "model.vrlm"):
        if read(os.path.join(ref, f)) != read(os.path.join(out, f)):
            fail(f"{f} of vrl up --view differs from vrl learn's")
    print(f"{frames} frames, {len(thetas)} angles; curve (s, trials) {rows_seen}; {sim_s:.1f} s of trials in "
          f"{summary['wall_s']:.2f} s at {speed}x; trials.csv and model.vrlm as vrl learn's")


def case_upstop(vrl, tmp):
    two_signals_on_up(vrl, tmp, signal.SIGINT, "Ctrl-C again to stop now")


def case_upstopterm(vrl, tmp):
    # SIGTERM is not Ctrl-C: the hint names the signal (issue 22 item 17)
    two_signals_on_up(vrl, tmp, signal.SIGTERM, "send SIGTERM again to stop now")


def two_signals_on_up(vrl, tmp, sig, hint):
    out = os.path.join(tmp, "upstop")
    # paced, so that a trial outlasts both signals; --record-io, so that the void trial is audited
    p = up(vrl, out, "--max-trials", "100000", "--view", "--view-speed", "0.1", "--record-io")
    try:
        port, end = None, time.time() + 60
        while port is None and time.time() < end and p.poll() is None:
            if select.select([p.stdout], [], [], 0.5)[0]:
                m = re.fullmatch(r"view: http://127\.0\.0\.1:(\d+)/\n", p.stdout.readline())
                if m:
                    port = int(m.group(1))
        if port is None:
            fail(f"no 'view: URL' line from vrl up (exit {p.poll()})")
        # a trial under way, past its first decision: a signal between trials would end the run
        # at once, with no trial to wait for
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
        conn.request("GET", "/api/stream")
        r = conn.getresponse()
        under_way = False
        while not under_way:
            if time.time() > end or p.poll() is not None:
                fail("the learner's view never showed a trial under way")
            line = r.readline()
            if line.startswith(b"data: "):
                frame = json.loads(line[6:])
                under_way = any(smp[1] is not None and smp[1] > 0.15 for pnl in frame.get("panels", [])
                                for smp in pnl["samples"])
        conn.close()
        p.send_signal(sig)
        said, end = "", time.time() + 20
        while hint not in said and time.time() < end:
            if select.select([p.stderr], [], [], 0.5)[0]:
                said += p.stderr.readline()
        if "vrl up: stopping after the learner's current trial; " + hint not in said:
            fail(f"the first {sig.name} said: {said!r}")
        # and how long the learner's trial may still take (issue 22 item 17)
        while not re.search(r"vrl up: the learner finishes trial \d+ first \(at most \d+ s left\); " + re.escape(hint),
                            said) and time.time() < end:
            if select.select([p.stderr], [], [], 0.5)[0]:
                said += p.stderr.readline()
        if not re.search(r"vrl up: the learner finishes trial \d+ first \(at most \d+ s left\)", said):
            fail(f"after the first {sig.name} vrl up never said how long the trial may take: {said!r}")
        if sig != signal.SIGINT and "Ctrl-C" in said:
            fail(f"{sig.name} was called Ctrl-C: {said!r}")
        if p.poll() is not None:
            fail(f"vrl up ended at the first {sig.name} instead of waiting for the learner's trial")
        p.send_signal(sig)
        rc = p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    if rc != 130:
        fail(f"vrl up after two {sig.name} exited {rc}: {p.stderr.read()}")
    summary = json.loads(read(os.path.join(out, "summary.json")))
    rows = read(os.path.join(out, "trials.csv")).splitlines()[1:]
    if not summary["interrupted"] or summary["trials"] != len(rows):
        fail(f"summary.json {summary} against {len(rows)} rows in trials.csv")
    if read(os.path.join(out, "model.vrlm"))[:8] != b"VRLMODEL":
        fail("model.vrlm is not a model file")
    # the void trial is in the record, marked: the replay voids it too and gives the same files
    r = subprocess.run([vrl, "replay", out, "--out", out + "-replay", "--quiet"], capture_output=True, text=True,
                       timeout=120)
    if r.returncode != 0 or r.stdout.count("byte for byte the recorded run's") != 3:
        fail(f"the replay of the interrupted run (exit {r.returncode}): {r.stdout}{r.stderr}")
    print(f"two {sig.name}: exit 130 after {len(rows)} whole trials, the void one left out, replayed the same")


class SpoiledDevice:
    """vrl's own device node behind a proxy that edits each DeviceReading it sends back:
    spoil(trial, reading) with the trial of the last TrialStart that went through."""

    def __init__(self, vrl, tmp, spoil):
        import importlib.util
        import threading
        import zmq  # python3-zmq
        # the message module, generated from proto/vrl_net.proto as the example bridge does
        spec = importlib.util.spec_from_file_location("device_bridge", os.path.join(SRC, "examples",
                                                                                    "device_bridge.py"))
        bridge = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(bridge)
        self.pb, self.spoil = bridge.pb, spoil
        log = os.path.join(tmp, "spoiled-device.out")
        self.node = subprocess.Popen([vrl, "node", "device", "--port", "0"], stdout=open(log, "w"),
                                     stderr=subprocess.STDOUT)
        end, node_ep = time.time() + 30, None
        while node_ep is None:
            if time.time() > end or self.node.poll() is not None:
                fail(f"the device node did not get ready:\n{open(log).read()}")
            m = re.search(r"vrl-node: ready device (\S+)", open(log).read())
            if m:
                node_ep = m.group(1)
            else:
                time.sleep(0.02)
        self.ctx = zmq.Context()
        self.front = self.ctx.socket(zmq.ROUTER)
        self.front.setsockopt(zmq.LINGER, 0)
        self.endpoint = f"tcp://127.0.0.1:{self.front.bind_to_random_port('tcp://127.0.0.1')}"
        self.back = self.ctx.socket(zmq.DEALER)
        self.back.setsockopt(zmq.LINGER, 0)
        self.back.connect(node_ep)
        self.quit = False
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        trial = 0
        while not self.quit:
            if not self.front.poll(50):
                continue
            frames = self.front.recv_multipart()
            req = self.pb.Envelope()
            req.ParseFromString(frames[-1])
            if req.WhichOneof("body") == "trial_start":
                trial = req.trial_start.trial
            self.back.send_multipart([b"", frames[-1]])
            if not self.back.poll(5000):
                continue  # the learner times out on its own
            rep = self.pb.Envelope()
            rep.ParseFromString(self.back.recv_multipart()[-1])
            if rep.WhichOneof("body") == "device_reading":
                self.spoil(trial, rep.device_reading)
            self.front.send_multipart([frames[0], b"", rep.SerializeToString()])

    def close(self):
        self.quit = True
        self.thread.join(timeout=10)
        self.node.send_signal(signal.SIGINT)
        try:
            self.node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.node.kill()
        self.front.close()
        self.back.close()
        self.ctx.term()


def up_spoiled(vrl, tmp, name, spoil, *extra):
    """vrl up over a SpoiledDevice: (exit code, stderr, out folder)."""
    dev = SpoiledDevice(vrl, tmp, spoil)
    out = os.path.join(tmp, name)
    try:
        p = subprocess.run([vrl, "up", "--env", "virtual", "--seed", "5", "--out", out, "--quiet",
                            "--external", f"device={dev.endpoint}", *extra],
                           capture_output=True, text=True, timeout=150)
    finally:
        dev.close()
    return p.returncode, p.stderr, out


def whole_files(out):
    for f in ("model.vrlm", "summary.json", "net.json", "trials.csv"):
        if not os.path.exists(os.path.join(out, f)):
            fail(f"{f} is missing from {out}: {sorted(os.listdir(out))}")
    if read(os.path.join(out, "model.vrlm"))[:8] != b"VRLMODEL":
        fail("model.vrlm is not a model file")
    return json.loads(read(os.path.join(out, "summary.json")))


def case_stale(vrl, tmp):
    def old(trial, r):
        r.source_stamp_s -= 5.0
    rc, err, out = up_spoiled(vrl, tmp, "stale", old, "--max-trials", "20", "--set", 'net.clock="realtime"',
                              "--set", "net.max_overruns=1000")
    if rc != 3:
        fail(f"vrl up over a device with 5 s old stamps exited {rc}:\n{err}")
    # 5 s less the request's own delay, give or take the clock offset's error
    want = (r"the run was aborted after trial 10: 10 trials in a row were void: device: reading is "
            r"(4\.9\d|5\.0\d) s old when asked for \(source_stamp_s; limit 0\.1 s, net\.max_data_age_s\)")
    if not re.search(want, err):
        fail(f"stderr does not match '{want}':\n{err}")
    robot_log = read(os.path.join(out, "logs", "robot.log")).decode()
    if "computed from stale data" in robot_log:
        fail(f"the robot had to refuse a set point made from the stale data:\n{robot_log}")
    summary = whole_files(out)
    if summary["faults"] != 10:
        fail(f"unexpected summary: {summary}")
    print(f"stale device data: the learner refused first, the robot refused nothing:\n{err.strip()}")


def case_streamstop(vrl, tmp):
    def silent(trial, r):
        if trial >= 3:
            for f in ("stream_t_capture_s", "stream_seq", "stream_x_m", "stream_valid"):
                r.ClearField(f)
    rc, err, out = up_spoiled(vrl, tmp, "streamstop", silent, "--max-trials", "30")
    if rc != 3:
        fail(f"vrl up over a device that stops its stream at trial 3 exited {rc}:\n{err}")
    for want in ("the run was aborted after trial 12: 10 trials in a row were void: virtual environment: "
                 "the device at tcp://127.0.0.1:",
                 "sent no readings in DeviceReading.stream_* during the 0.1 s warm-up of trial 12"):
        if want not in err:
            fail(f"stderr lacks '{want}':\n{err}")
    summary = whole_files(out)
    if summary["trials"] != 12 or summary["faults"] != 10 or "warm-up of trial 12" not in summary["aborted"]:
        fail(f"unexpected summary: {summary}")
    print(f"the device stopped its stream at trial 3: aborted, files whole:\n{err.strip()}")


def case_refused(vrl, tmp):
    def future(trial, r):
        r.source_stamp_s += 5.0
    rc, err, out = up_spoiled(vrl, tmp, "refused", future, "--max-trials", "5")
    if rc == 0:
        fail(f"vrl up over a device stamping 5 s ahead exited 0:\n{err}")
    for want in ("sent 100 readings in DeviceReading.stream_* during the 0.1 s warm-up of trial 1, and none "
                 "could be taken; the last was refused: the device's reading of period 0 is stamped",
                 " s in the future (source_stamp_s)"):
        if want not in err:
            fail(f"stderr lacks '{want}':\n{err}")
    if "sent no readings" in err:
        fail(f"the error says no readings were sent:\n{err}")
    print(f"readings refused at the warm-up (exit {rc}):\n{err.strip()}")


def case_upwidth(vrl, tmp):
    # on a terminal, vrl up's status line fits it (issue 22 item 17): run under a pseudo-terminal
    # of 80 columns and read every redraw
    import fcntl
    import pty
    import struct
    import termios
    out = os.path.join(tmp, "width")
    primary, secondary = pty.openpty()
    fcntl.ioctl(secondary, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    p = subprocess.Popen([vrl, "up", "--env", "virtual", "--seed", "5", "--max-trials", "4", "--out", out],
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=secondary)
    os.close(secondary)
    said, end = b"", time.time() + 120
    while time.time() < end:
        if select.select([primary], [], [], 0.5)[0]:
            try:
                chunk = os.read(primary, 65536)
            except OSError:  # the terminal's other end closed
                break
            if not chunk:
                break
            said += chunk
        elif p.poll() is not None:
            break
    rc = p.wait(timeout=30)
    os.close(primary)
    if rc != 0:
        fail(f"vrl up on a terminal exited {rc}: {said.decode(errors='replace')}")
    redraws = [part.replace(b"\x1b[K", b"") for line in said.split(b"\n") for part in line.split(b"\r")]
    status = [r.decode() for r in redraws if r.startswith(b"[vrl up]")]
    if not status:
        fail(f"no status line on the terminal: {said.decode(errors='replace')}")
    wide = [r for r in status if len(r) > 79]
    if wide:
        fail(f"{len(wide)} of {len(status)} status lines are wider than 79 columns: {wide[:3]}")
    if not any(r.startswith("[vrl up] learner: trial") for r in status):
        fail(f"the learner's progress never led the line: {status[-5:]}")
    print(f"{len(status)} status lines, the widest {max(len(r) for r in status)} columns")


if __name__ == "__main__":
    case, vrl = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp(prefix=f"vrl-net-{case}-")
    try:
        globals()[f"case_{case}"](vrl, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
