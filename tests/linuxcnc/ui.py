#!/usr/bin/python3
"""Test UI for LinuxCNC ([DISPLAY] DISPLAY): runs the jobs of $CLAMPWISE_CNC_JOBS.

With linuxcnc.command() and linuxcnc.stat(): takes the machine out of E-stop, turns it on,
homes every joint, then for each job selects its part in the `clampwise-beams` component
(halcmd setp clampwise-beams.job N, waits for clampwise-beams.loaded), opens and runs its program, waits until the
interpreter is idle, and records the final position (X Y Z C, work = machine coordinates:
no offsets), the last probe result, the program's transition log and any operator errors.
The results go to $CLAMPWISE_CNC_RESULTS as JSON and a line per job to stdout. When it
returns, `linuxcnc` shuts the machine down.
"""

import json
import os
import subprocess
import sys
import time

import linuxcnc

JOB_TIMEOUT = float(os.environ.get("CLAMPWISE_CNC_JOB_TIMEOUT", "60"))


def wait(what, cond, timeout, s):
    t0 = time.time()
    while time.time() - t0 < timeout:
        s.poll()
        if cond():
            return True
        time.sleep(0.01)
    raise RuntimeError("timed out waiting for " + what)


def halcmd(*args):
    """halcmd's output, or None when it failed (on a loaded machine it can give up waiting
    for the realtime master)."""
    r = subprocess.run(["halcmd"] + list(args), capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else None


HAL_TIMEOUT = 60.0  # s: halcmd may take seconds to reach the realtime master under load


def select_job(k, s):
    """Sets clampwise-beams.job to k and waits until the component says it loaded job k. A
    halcmd that gave up under load may have set nothing, so the setp is repeated while the
    job pin is not k; a timeout says what the pins held last."""
    seen = {}

    def loaded():
        seen["loaded"] = halcmd("getp", "clampwise-beams.loaded")
        if seen["loaded"] == str(k):
            return True
        seen["job"] = halcmd("getp", "clampwise-beams.job")
        if seen["job"] != str(k):
            halcmd("setp", "clampwise-beams.job", str(k))
        time.sleep(0.1)
        return False

    try:
        wait("clampwise-beams.loaded", loaded, HAL_TIMEOUT, s)
    except RuntimeError as why:
        raise RuntimeError("%s for job %d (last read: job %r, loaded %r)" % (why, k, seen.get("job"), seen.get("loaded")))


def errors(e):
    out = []
    while True:
        m = e.poll()
        if not m:
            return out
        out.append(m[1])


RACE = "Queue is not empty after probing"


def run_program(c, s, e, job):
    """Opens and runs one program until the interpreter is idle: (finished, errors)."""
    start = time.time()
    c.program_open(os.path.abspath(job["program"]))
    c.wait_complete()
    c.auto(linuxcnc.AUTO_RUN, 0)
    ok = True
    errs = []
    try:
        wait("the program to start", lambda: s.interp_state != linuxcnc.INTERP_IDLE or time.time() - start > 1.0, 5, s)
        wait("the program to end", lambda: s.interp_state == linuxcnc.INTERP_IDLE, JOB_TIMEOUT, s)
    except RuntimeError as why:
        ok = False
        c.abort()
        c.wait_complete()
        errs.append(str(why))
    s.poll()
    errs += errors(e)
    return ok, errs


def main():
    jobs = json.load(open(os.environ["CLAMPWISE_CNC_JOBS"]))["jobs"]
    results_path = os.environ["CLAMPWISE_CNC_RESULTS"]
    s = linuxcnc.stat()
    c = linuxcnc.command()
    e = linuxcnc.error_channel()
    t0 = time.time()
    while True:
        try:
            s.poll()
            break
        except linuxcnc.error:
            if time.time() - t0 > 30:
                raise
            time.sleep(0.1)
    c.state(linuxcnc.STATE_ESTOP_RESET)
    c.state(linuxcnc.STATE_ON)
    wait("machine on", lambda: s.task_state == linuxcnc.STATE_ON, 10, s)
    c.mode(linuxcnc.MODE_MANUAL)
    c.wait_complete()
    c.home(-1)
    wait("homing", lambda: all(s.homed[j] for j in range(s.joints)), 20, s)
    c.mode(linuxcnc.MODE_AUTO)
    c.wait_complete()
    errors(e)
    results = []
    for k, job in enumerate(jobs):
        select_job(k, s)
        log = job.get("log_file")
        if log and os.path.exists(log):
            os.remove(log)
        attempts = 0
        earlier = []
        while True:
            attempts += 1
            start = time.time()
            ok, errs = run_program(c, s, e, job)
            # LinuxCNC 2.9's task can report this race between a probe's end and its view
            # of the motion queue on a heavily loaded machine; the program is not at fault.
            # The retry starts from an idle interpreter with the queue flushed.
            if attempts < 3 and any(RACE in m for m in errs):
                earlier += ["attempt %d: %s" % (attempts, m) for m in errs]
                c.abort()
                c.wait_complete()
                wait("idle after the race", lambda: s.interp_state == linuxcnc.INTERP_IDLE, 10, s)
                errors(e)
                if log and os.path.exists(log):
                    os.remove(log)
                continue
            break
        s.poll()
        p = s.actual_position
        lines = open(log).read().splitlines() if log and os.path.exists(log) else []
        r = {
            "job": k,
            "ok": ok,
            "final": [p[0], p[1], p[2], p[5]],
            "probe_tripped": bool(s.probe_tripped),
            "probed": [s.probed_position[i] for i in (0, 1, 2, 5)],
            "log": lines,
            "errors": errs,
            "seconds": time.time() - start,
            "attempts": attempts,
            "retried_after": earlier,
        }
        results.append(r)
        print("job %d: %s final X%.6f Y%.6f Z%.6f C%.6f, %d log lines, %.2f s, %d attempt(s)%s" % (
            k, "done" if ok else "FAILED", p[0], p[1], p[2], p[5], len(lines), r["seconds"],
            attempts, "; errors: " + " | ".join(earlier + errs) if earlier or errs else ""),
            flush=True)
    json.dump({"jobs": results}, open(results_path + ".tmp", "w"), indent=1)
    os.replace(results_path + ".tmp", results_path)
    c.state(linuxcnc.STATE_OFF)
    return 0


if __name__ == "__main__":
    sys.exit(main())
