"""An example servo driver in Python: takes the controller's joint references and publishes
joint states, as a real driver next to a robot would (here the robot is a first-order lag).

    PYTHONPATH=crates/rg-ipc/python python3 crates/rg-ipc/python/examples/servo_driver.py \
        --instance default --start q1,q2,...

It follows the driver's lifecycle (crates/rg-ipc/README.md "The driver's lifecycle"):
* **State first.** The robot stands at --start (rad) when the driver starts, and the driver
  publishes that measured posture from its first tick, before any reference exists; the
  controller (`[controller] start = "measured"`) starts exactly there. Either may start first.
* **The first reference of a run** must be the measured posture (within --max-first-offset
  rad), as libfranka requires: one farther away is refused (`REFERENCE_REFUSED` in every state
  from then on, and the robot does not move), which latches the controller's `drive` fault.
* **Silence.** With no new reference for --reference-timeout-ms the robot holds where it
  stands (here: it stops following) until references come again.
* **Endings and restarts.** After a reference with `SHUTDOWN` the robot holds. A reference
  `seq` lower than the last one is a restarted controller: a new run, whose first reference is
  judged again. The driver keeps publishing its state throughout.

It ticks at --rate Hz on the clock, and on exit prints (and with --out writes) a JSON summary
of every reference it received: count, seq gaps, non-finite values, the largest joint step,
change of step and change of that change per cycle, the status bits seen, whether a first
reference was refused, how far the robot moved, and the ticks it held on silence and after
`SHUTDOWN` with the most it moved in any of them (0: it held). --fault-at S sets
DriveStatus.DRIVE_FAULT in the states from S seconds on; --enable-at S reports NOT_ENABLED until
S seconds (drives that take time to enable).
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
    ap.add_argument("--start", required=True, help="the robot's measured posture, rad, comma-separated")
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--bandwidth", type=float, default=20.0, help="Hz of the first-order lag")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--fault-at", type=float, default=None)
    ap.add_argument("--enable-at", type=float, default=0.0, help="s: NOT_ENABLED until then")
    ap.add_argument("--max-first-offset", type=float, default=1e-6, help="rad")
    ap.add_argument("--reference-timeout-ms", type=float, default=20.0)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()

    period = 1.0 / a.rate
    alpha = 1.0 - math.exp(-2.0 * math.pi * a.bandwidth * period)
    start_q = [float(v) for v in a.start.split(",")]
    q = list(start_q)
    driver = rg_ipc.ServoDriver(a.instance, joints=len(q), keep=True)
    run = {"accepted": False, "refused": False, "last_seq": 0}
    refused_ever = False
    held = {"silent": 0, "after_shutdown": 0, "moved_while_held": 0.0}
    start = time.monotonic()
    ticker = rg_ipc.Ticker(a.rate)
    while time.monotonic() - start < a.duration:
        ref = driver.newest_reference()
        fresh = ref is not None and rg_ipc.monotonic_ns() - driver.last_received_ns <= a.reference_timeout_ms * 1e6
        if ref is not None and ref.seq < run["last_seq"]:
            run = {"accepted": False, "refused": False, "last_seq": 0}  # a restarted controller
        if ref is not None:
            run["last_seq"] = ref.seq
        if fresh and not run["accepted"] and not run["refused"]:
            target = list(ref.q_ref[: ref.joint_count])
            far = len(target) != len(q) or max(abs(r - qi) for r, qi in zip(target, q)) > a.max_first_offset
            run["refused" if far else "accepted"] = True
            refused_ever |= far
        ended = ref is not None and ref.status & rg_ipc.Status.SHUTDOWN
        before = list(q)
        if fresh and run["accepted"] and not ended:
            q = [qi + alpha * (r - qi) for qi, r in zip(q, ref.q_ref[: len(q)])]
        elif run["accepted"]:
            held["after_shutdown" if ended else "silent"] += 1
            held["moved_while_held"] = max(held["moved_while_held"], max(abs(a - b) for a, b in zip(q, before)))
        status = rg_ipc.DriveStatus.REFERENCE_REFUSED if run["refused"] else 0
        if time.monotonic() - start < a.enable_at:
            status |= rg_ipc.DriveStatus.NOT_ENABLED
        if a.fault_at is not None and time.monotonic() - start >= a.fault_at:
            status |= rg_ipc.DriveStatus.DRIVE_FAULT
        driver.step(q, status=status)
        ticker.wait()
    summary = summarise(driver.received)
    summary["refused"] = refused_ever
    summary["moved"] = max(abs(qi - si) for qi, si in zip(q, start_q))
    summary["held"] = held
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
