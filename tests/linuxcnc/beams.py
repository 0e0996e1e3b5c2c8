#!/usr/bin/python3
"""User-space HAL component `beams`: the reactive gripper's sensors and jaw controller.

Every cycle (about 0.25 ms) it reads the machine position (X, Y and C joints) and computes,
from the part outline of the current job, which of the four beams (A2 A1 B1 B2) the part
interrupts -- the same geometry as clampwise's simulator (src/gripper/parallel_jaw.rs):
beams are line probes across the jaw length, the outer one `beam_inset` in front of a jaw
face, the inner one a further `beam_spacing` towards the centre; a beam is interrupted when
the part's extent along the closing direction, within the jaws' strip, reaches strictly
past its line. Which motion line carries which signal is the job's I/O map (`io`: the
names of clampwise's IoMap, see formats/program.md).

It is also the gripper's controller: the digital outputs `open` (jaws to the width on the
analog output), `close` (grip: the jaws close onto the part) and `close-until-change` (close
by one linear step at a time until the beam status changes) are commands; the `changed`
input acknowledges a completed command and stays high until the command is lowered (a
handshake the program waits on with `M66 ... L3`). The probe input rises, during a probing
move (motion type 5), when the beam status differs from the status before the move.

Jobs come from the JSON file in $CLAMPWISE_CNC_JOBS; the test UI selects one by setting the
`job` pin and waits until `loaded` equals it.
"""

import json
import math
import os
import sys
import time

import hal

PROBING = 5  # motion.motion-type of a probing move
LINES = 8  # digital lines wired (motion num_dio)
ANALOG = 4  # analog lines wired (motion num_aio)
COMMANDS = ("open", "close", "close_until_change")
PERIOD = 0.00025  # seconds between cycles


def clip(poly, n, k):
    """The polygon cut to the half-plane n.p <= k."""
    out = []
    m = len(poly)
    for i in range(m):
        p = poly[i]
        q = poly[(i + 1) % m]
        dp = n[0] * p[0] + n[1] * p[1] - k
        dq = n[0] * q[0] + n[1] * q[1] - k
        if dp <= 0.0:
            out.append(p)
        if (dp < 0.0 < dq) or (dp > 0.0 > dq):
            t = dp / (dp - dq)
            out.append((p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t))
    return out


def extent(job, x, y, c):
    """(lo, hi) of the part along the closing direction within the jaws' strip, or None."""
    a = math.radians(c)
    u = (math.cos(a), math.sin(a))
    v = (-u[1], u[0])
    half = 0.5 * job["jaw_length"]
    local = [(px - x, py - y) for (px, py) in job["part_mm"]]
    if not all(abs(p[0] * v[0] + p[1] * v[1]) <= half for p in local):
        local = clip(clip(local, v, half), (-v[0], -v[1]), half)
    if not local:
        return None
    s = [p[0] * u[0] + p[1] * u[1] for p in local]
    return (min(s), max(s))


def beams(job, x, y, c, w):
    """(A2, A1, B1, B2), True = interrupted."""
    e = extent(job, x, y, c)
    if e is None:
        return (False, False, False, False)
    lo, hi = e
    o2 = 0.5 * w - job["beam_inset"]
    o1 = o2 - job["beam_spacing"]
    return tuple(min(hi - o, o - lo) > 0.0 for o in (o2, o1, -o1, -o2))


def main():
    jobs = json.load(open(os.environ["CLAMPWISE_CNC_JOBS"]))["jobs"]
    h = hal.component("beams")
    for name in ("x", "y", "c"):
        h.newpin(name, hal.HAL_FLOAT, hal.HAL_IN)
    h.newpin("motion-type", hal.HAL_S32, hal.HAL_IN)
    # The controller's lines, wired to all of motion's; each job's I/O map picks its own.
    for n in range(LINES):
        h.newpin("dout-%d" % n, hal.HAL_BIT, hal.HAL_IN)
        h.newpin("din-%d" % n, hal.HAL_BIT, hal.HAL_OUT)
    for n in range(ANALOG):
        h.newpin("aout-%d" % n, hal.HAL_FLOAT, hal.HAL_IN)
        h.newpin("ain-%d" % n, hal.HAL_FLOAT, hal.HAL_OUT)
    h.newpin("probe", hal.HAL_BIT, hal.HAL_OUT)
    h.newpin("job", hal.HAL_S32, hal.HAL_IN)
    h.newpin("loaded", hal.HAL_S32, hal.HAL_OUT)
    h["job"] = -1
    h["loaded"] = -1
    h.ready()
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(20))
    except (AttributeError, OSError, PermissionError):
        pass
    job = None
    w = 0.0
    ref = None
    executed = set()
    acked = set()
    try:
        while True:
            time.sleep(PERIOD)
            k = h["job"]
            if k != h["loaded"]:
                if 0 <= k < len(jobs):
                    job = jobs[k]
                    w = job["max_width"]
                    ref = None
                    executed.clear()
                    acked.clear()
                    h["loaded"] = k
                continue
            if job is None:
                continue
            io = job["io"]
            x, y, c = h["x"], h["y"], h["c"]
            status = beams(job, x, y, c, w)
            for name in COMMANDS:
                if not h["dout-%d" % io[name]]:
                    executed.discard(name)
                    acked.discard(name)
                    continue
                if name in executed:
                    continue
                executed.add(name)
                ok = True
                if name == "open":
                    target = h["aout-%d" % io["width_out"]]
                    w = min(max(target, job["min_width"]), job["max_width"])
                elif name == "close":
                    e = extent(job, x, y, c)
                    if e is not None and e[1] > e[0]:
                        w = max(e[1] - e[0], job["min_width"])
                    else:
                        w = job["min_width"]
                        ok = False
                else:
                    s0 = status
                    step = job["linear_step"]
                    while True:
                        w1 = w - step
                        if w1 <= job["min_width"]:
                            w = job["min_width"]
                            ok = beams(job, x, y, c, w) != s0
                            break
                        w = w1
                        if beams(job, x, y, c, w) != s0:
                            break
                if ok:
                    acked.add(name)
                status = beams(job, x, y, c, w)
            for name, value in zip(("a2", "a1", "b1", "b2"), status):
                h["din-%d" % io[name]] = value
            h["din-%d" % io["changed"]] = bool(acked)
            h["ain-%d" % io["width_in"]] = w
            if h["motion-type"] == PROBING and ref is not None:
                h["probe"] = status != ref
            else:
                ref = status
                h["probe"] = False
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    sys.exit(main())
