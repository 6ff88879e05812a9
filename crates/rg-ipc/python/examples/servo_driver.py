"""An example servo driver in Python: takes the controller's joint references and publishes
joint states, as a real driver next to a robot would (here the robot is a first-order lag).

    PYTHONPATH=crates/rg-ipc/python python3 crates/rg-ipc/python/examples/servo_driver.py --instance default

A real robot stands somewhere when its driver starts, and the controller starts exactly there
(`[controller] start = "measured"`): so with --start q1,q2,... (rad) the driver publishes that
posture from its first tick, before any reference, as a real driver publishes the measured one.
Without --start it waits for the controller's first reference and starts there (for a
controller configured with `start = "scenario"`). It ticks at --rate Hz on the clock, and on
exit prints (and with --out writes) a JSON summary of every reference it received: count, seq
gaps, non-finite values, the largest joint step, change of step and change of that change per
cycle, the status bits seen. --fault-at S sets DriveStatus.DRIVE_FAULT in the states from S
seconds on.
"""
import argparse
import json
import math
import sys
import time

sys.path.insert(0, __file__.rsplit("/examples/", 1)[0])
import rg_ipc  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--instance", default="default")
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--bandwidth", type=float, default=20.0, help="Hz of the first-order lag")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--fault-at", type=float, default=None)
    ap.add_argument("--out", default=None)
    ap.add_argument("--start", default=None, help="the robot's posture, rad, comma-separated")
    a = ap.parse_args()

    driver = None
    period = 1.0 / a.rate
    alpha = 1.0 - math.exp(-2.0 * math.pi * a.bandwidth * period)
    q = [float(v) for v in a.start.split(",")] if a.start else None
    start = time.monotonic()
    deadline = start
    while time.monotonic() - start < a.duration:
        if driver is None:
            driver = rg_ipc.ServoDriver(a.instance, joints=len(q) if q else rg_ipc.MAX_JOINTS, keep=True)
        ref = driver.newest_reference()
        if ref is not None:
            n = ref.joint_count
            driver.joints = n
            if q is None:
                q = list(ref.q_ref[:n])
            q = [qi + alpha * (r - qi) for qi, r in zip(q, ref.q_ref[:n])]
        if q is not None:
            fault = a.fault_at is not None and time.monotonic() - start >= a.fault_at
            driver.step(q, status=rg_ipc.DriveStatus.DRIVE_FAULT if fault else 0)
        deadline += period
        pause = deadline - time.monotonic()
        if pause > 0:
            time.sleep(pause)
        else:
            deadline = time.monotonic()
    summary = summarise(driver.received if driver else [])
    text = json.dumps(summary)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)


def summarise(refs):
    """What the references show: count, missing seqs, non-finite values, steps."""
    out = {"references": len(refs), "missing": 0, "non_finite": 0, "max_step": 0.0, "max_step_change": 0.0}
    out["max_step_jerk"] = 0.0
    bits = 0
    prev = prev_step = prev_change = None
    for r in refs:
        n = r.joint_count
        q = list(r.q_ref[:n])
        bits |= r.status
        if not all(math.isfinite(v) for v in q):
            out["non_finite"] += 1
        if prev is not None and r.seq == prev.seq + 1:
            step = [a - b for a, b in zip(q, prev.q_ref[:n])]
            out["max_step"] = max(out["max_step"], max(abs(s) for s in step))
            change = None
            if prev_step is not None:
                change = [s - p for s, p in zip(step, prev_step)]
                out["max_step_change"] = max(out["max_step_change"], max(abs(c) for c in change))
                if prev_change is not None:
                    jerk = max(abs(c - p) for c, p in zip(change, prev_change))
                    out["max_step_jerk"] = max(out["max_step_jerk"], jerk)
            prev_step, prev_change = step, change
        else:
            if prev is not None and r.seq > prev.seq:
                out["missing"] += r.seq - prev.seq - 1
            prev_step = prev_change = None
        prev = r
    out["status"] = rg_ipc.Status.names(bits)
    out["last_fault"] = refs[-1].fault if refs else None
    out["last_setpoint_seq"] = refs[-1].setpoint_seq if refs else 0
    return out


if __name__ == "__main__":
    main()
