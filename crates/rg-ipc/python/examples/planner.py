"""An example planner in Python: streams a circle of pose setpoints, timed, with feed-forward,
to the controller of the main job (the paper's planar 4R arm with unit links: the target is
[x, y]).

    PYTHONPATH=crates/rg-ipc/python python3 crates/rg-ipc/python/examples/planner.py --instance default

It asks the controller where the end effector is (`SetpointStream.current_pose()`, from the
telemetry: no forward kinematics of its own), and streams a circle of --radius through that point
at --rate Hz for --duration seconds, each setpoint stamped with the time it is for and carrying
the circle's velocity (FLAG_FEED_FORWARD). It ends at rest and releases command (FLAG_RELEASE).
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
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--radius", type=float, default=0.1)
    ap.add_argument("--period", type=float, default=2.0, help="seconds per circle")
    ap.add_argument("--duration", type=float, default=4.0)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()

    stream = rg_ipc.SetpointStream(a.instance)
    start = stream.current_pose(timeout=10.0)
    if start is None:
        sys.exit("planner: no telemetry from the controller within 10 s")
    centre = list(start)
    centre[0] -= a.radius  # the circle passes through the start point
    omega = 2.0 * math.pi / a.period
    t0 = rg_ipc.monotonic_ns()
    n = int(a.duration * a.rate)
    phase = 0.0
    target = list(start)
    for k in range(1, n + 1):
        t = k / a.rate
        # The angular rate eases in over the first second and out over the last (cosine), so
        # the arm starts and ends at rest; the angle is its integral.
        ramp = max(0.0, min(1.0, t, a.duration - t))
        rate = omega * 0.5 * (1.0 - math.cos(math.pi * ramp))
        phase += rate / a.rate
        target = [centre[0] + a.radius * math.cos(phase), centre[1] + a.radius * math.sin(phase)]
        velocity = [-rate * a.radius * math.sin(phase), rate * a.radius * math.cos(phase)]
        stamp = t0 + int(t * 1e9)
        pause = (stamp - rg_ipc.monotonic_ns()) * 1e-9
        if pause > 0:
            time.sleep(pause)
        stream.send(target, feed_forward=velocity, stamp_ns=stamp)
    stream.release(target)
    summary = {"setpoints": stream.seq, "telemetry": len(stream.read_telemetry())}
    print(json.dumps(summary))
    if a.out:
        with open(a.out, "w") as f:
            f.write(json.dumps(summary))


if __name__ == "__main__":
    main()
