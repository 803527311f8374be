#!/usr/bin/env python3
"""The vrl command as a terminal user sees it (ctest runs each case):

  progress VRL  vrl learn's progress line fits an 80-column terminal
  study VRL     vrl study's line fits it too and counts k of n stages with an ETA; capped
                results are marked "(cap)" on stdout
  sigint VRL    Ctrl-C on a paced run says how long the trial may take; a second Ctrl-C ends
                it now, the trial void and every file whole (and its record replays the same)
  sigterm VRL   the same for SIGTERM, which does not speak of Ctrl-C
  init VRL      --init from a model whose run never met the stop rule warns
"""
import fcntl
import http.client
import json
import os
import pty
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import termios
import time


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def run_on_terminal(args, columns, timeout):
    """Runs args with stderr on a pseudo-terminal of `columns` columns; returns (rc, stdout, stderr)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
    env = dict(os.environ, COLUMNS=str(columns))
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL, env=env)
    os.close(slave)
    err = b""
    end = time.time() + timeout
    while time.time() < end:
        r, _, _ = select.select([master], [], [], 0.2)
        if r:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the child closed the terminal
                chunk = b""
            if not chunk:
                break
            err += chunk
        elif p.poll() is not None:
            break
    else:
        p.kill()
        fail(f"{args} did not end within {timeout} s")
    out = p.stdout.read().decode()
    rc = p.wait()
    os.close(master)
    return rc, out, err.decode(errors="replace")


def redraws(err):
    # every state of the updating line: the text between carriage returns, without the erase
    return [s.replace("\x1b[K", "") for s in re.split(r"[\r\n]+", err) if s.strip()]


def check_fits(lines, columns, what):
    if not lines:
        fail(f"{what}: no progress line at all")
    for line in lines:
        if len(line) > columns - 1:
            fail(f"{what}: a line of {len(line)} characters in a {columns}-column terminal:\n{line}")


def case_progress(vrl, tmp):
    rc, out, err = run_on_terminal([vrl, "learn", "--env", "sim", "--max-trials", "300", "--out", f"{tmp}/p"], 80, 120)
    if rc != 0:
        fail(f"vrl learn exited {rc}: {err}")
    lines = [l for l in redraws(err) if "trial" in l]
    check_fits(lines, 80, "vrl learn")
    if not any("hold" in l and "best" in l for l in lines):
        fail(f"the progress line lost its hold times: {lines[-1]}")


def case_study(vrl, tmp):
    rc, out, err = run_on_terminal([vrl, "study", "table1", "--seeds", "1", "--max-trials", "3", "--out", f"{tmp}/s"],
                                   80, 170)
    if rc != 0:
        fail(f"vrl study exited {rc}: {err}\n{out}")
    lines = [l for l in redraws(err) if l.startswith("[study]")]
    check_fits(lines, 80, "vrl study")
    if not any(re.search(r"\b[0-5] of 5 stages done, (ETA ~\S|ETA --)", l) for l in lines):
        fail(f"no 'k of 5 stages done' with an ETA: {lines}")
    if not any("5 of 5 stages done" in l for l in lines):
        fail(f"the line never reached 5 of 5: {lines[-1]}")
    # every stage stopped at its cap of 3 trials: stdout says so, as index.md does
    if not re.search(r"real_only\s+\[>= 3 \(cap\)\]\s+median >= 3\s+range >= 3 \(cap\) to >= 3 \(cap\)", out):
        fail(f"stdout does not mark the capped results:\n{out}")


def start_paced(vrl, out_dir):
    """Starts a run held to 1/20 of real time, so that its first trial lasts far longer than the
    test, and returns once its live view shows trial 1 past its first decision period: a signal
    sent before the first trial begins rightly ends the run at once, with no trial to wait for."""
    p = subprocess.Popen([vrl, "learn", "--env", "sim", "--view", "--view-port", "0", "--view-speed", "0.05",
                          "--quiet", "--record-io", "--out", out_dir],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    deadline = time.time() + 60

    def give_up(why):
        p.kill()
        fail(f"the paced run did not start: {why}")

    line = b""
    while not line.endswith(b"\n"):
        if time.time() > deadline or p.poll() is not None:
            give_up("no 'view: URL' line")
        r, _, _ = select.select([p.stdout], [], [], 0.1)
        if r:
            line += os.read(p.stdout.fileno(), 1)
    m = re.match(r"view: http://([^:/]+):(\d+)", line.decode())
    if not m:
        give_up(f"unexpected first line {line!r}")
    conn = http.client.HTTPConnection(m.group(1), int(m.group(2)), timeout=5)
    conn.request("GET", "/api/stream")
    resp = conn.getresponse()
    # a sample of trial 1 past 0.15 s: the first decision's step is done, so the run can say
    # how long the trial may take at its pace
    while True:
        if time.time() > deadline or p.poll() is not None:
            give_up("its view never showed trial 1 under way")
        try:
            ev = resp.fp.readline()
        except (TimeoutError, OSError):
            continue
        if not ev.startswith(b"data: "):
            continue
        frame = json.loads(ev[6:])
        if any(s[0] == 1 and s[1] is not None and s[1] > 0.15 for pnl in frame.get("panels", []) for s in pnl["samples"]):
            break
    conn.close()
    return p


def read_until(p, pattern, timeout):
    buf = b""
    end = time.time() + timeout
    fd = p.stderr.fileno()
    while time.time() < end:
        r, _, _ = select.select([fd], [], [], 0.1)
        if r:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            buf += chunk
            if re.search(pattern, buf.decode(errors="replace")):
                return buf.decode(errors="replace")
    return None


def check_two_stage_stop(vrl, tmp, sig):
    out_dir = f"{tmp}/{sig}"
    p = start_paced(vrl, out_dir)
    p.send_signal(sig)
    said = read_until(p, r"stopping after this trial.*\n", 15)
    if said is None:
        p.kill()
        fail(f"the first {signal.Signals(sig).name} said nothing about the trial it waits for")
    m = re.search(r"vrl: stopping after this trial \(at most (\d+) s left\); (.*)", said)
    if not m:
        p.kill()
        fail(f"unexpected message: {said!r}")
    if not 0 < int(m.group(1)) <= 600 * 20 * 1.5:
        fail(f"implausible time left: {m.group(0)}")
    hint = m.group(2)
    if sig == signal.SIGINT and hint != "Ctrl-C again to stop now":
        fail(f"hint after Ctrl-C: {hint!r}")
    if sig == signal.SIGTERM and ("Ctrl-C" in hint or "SIGTERM again" not in hint):
        fail(f"hint after SIGTERM: {hint!r}")
    if p.poll() is not None:
        fail("the run ended at the first signal instead of finishing its trial")
    p.send_signal(sig)
    try:
        rc = p.wait(timeout=15)
    except subprocess.TimeoutExpired:
        p.kill()
        fail(f"the second {signal.Signals(sig).name} did not end the run within 15 s")
    if rc == 0:
        fail("an interrupted run exited 0")
    # every file whole; the void trial left nothing behind
    summary = json.load(open(os.path.join(out_dir, "summary.json")))
    if not summary["interrupted"] or summary["trials"] != 0:
        fail(f"summary.json: {summary}")
    if open(os.path.join(out_dir, "trials.csv")).read().splitlines()[1:]:
        fail("trials.csv has a row for the void trial")
    if open(os.path.join(out_dir, "trace.csv")).read().splitlines()[1:]:
        fail("trace.csv has the void trial's motion")
    if open(os.path.join(out_dir, "model.vrlm"), "rb").read(8) != b"VRLMODEL":
        fail("model.vrlm is not a model file")
    # the record marks the trial void, and a replay voids it too: the same files
    r = subprocess.run([vrl, "replay", out_dir, "--out", out_dir + "-replay", "--quiet"], capture_output=True,
                       text=True, timeout=60)
    if r.returncode != 0 or r.stdout.count("byte for byte the recorded run's") != 3:
        fail(f"the replay of the interrupted run (exit {r.returncode}): {r.stdout}{r.stderr}")


def case_sigint(vrl, tmp):
    check_two_stage_stop(vrl, tmp, signal.SIGINT)


def case_sigterm(vrl, tmp):
    check_two_stage_stop(vrl, tmp, signal.SIGTERM)


def case_init(vrl, tmp):
    subprocess.run([vrl, "learn", "--env", "sim", "--max-trials", "2", "--quiet", "--out", f"{tmp}/a"], check=True,
                   capture_output=True)
    r = subprocess.run([vrl, "learn", "--env", "sim", "--max-trials", "1", "--quiet", "--init", f"{tmp}/a/model.vrlm",
                        "--out", f"{tmp}/b"], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"vrl learn --init exited {r.returncode}: {r.stderr}")
    if "warning: --init" not in r.stderr or "never met the stop rule (it ended after 2 trials)" not in r.stderr:
        fail(f"no warning about the unconverged model: {r.stderr!r}")


def main():
    case, vrl = sys.argv[1], sys.argv[2]
    tmp = tempfile.mkdtemp(prefix=f"vrl_terminal_{case}_")
    try:
        globals()["case_" + case](vrl, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("ok:", case)


if __name__ == "__main__":
    main()
