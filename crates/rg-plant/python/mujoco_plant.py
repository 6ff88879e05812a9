"""The Panda (or any serial arm whose URDF carries inertials) in MuJoCo: a plant with rigid-body
dynamics on the project's contract (issue 33). The model is loaded from the URDF as it is
(MuJoCo's own URDF import; fixed links kept as bodies so the flange has a frame).

    python mujoco_plant.py run --instance I --urdf config/robots/panda_inertial.urdf \
        --start q1,...,q7 [--rate 1000] [--duration 10] [--damping reference|rest] [--out summary.json]

steps MuJoCo at --rate Hz on the clock (one step of 1/rate s a period; a late tick catches up
the periods it missed, so the physics keeps the wall clock's time) as a servo driver would run
the robot: it publishes the measured joints from its first tick (state first, at --start), and
applies to each joint the torque of a PD law toward the newest reference and its velocity
(differenced from the last two; `--damping rest`: toward rest, as libfranka's joint impedance
example) with gravity and Coriolis compensation, clipped to the URDF's `effort` limits (the
Panda: 87 N·m on joints 1-4, 12 on 5-7). With no fresh reference (--reference-timeout-ms), or after SHUTDOWN, it
holds the last one. Needs `iceoryx2` and `mujoco` from PyPI and the project's `rg_ipc` package
on the path. On exit (--duration, SIGTERM or SIGINT) it prints, and with --out writes, a JSON
summary: references received, ticks, physics steps and those that caught up late ticks (the
physics keeps the wall clock's time), the joint tracking error (the newest reference against the
measured joint, per joint, max and rms), the torque used against its limit (peak |tau| per
joint) and the periods each joint spent saturated.

    python mujoco_plant.py fk --urdf config/robots/panda_inertial.urdf --body panda_link8 \
        --q 0,0,0,-1.5,0,1.5,0 [--q ...]

prints `{"frames": [{"position": [x, y, z], "rotation": [[..], [..], [..]]}, ...], "mass": kg,
"joints": n}`: the body's frame in the base frame at each `q` (rad), and the robot's total mass.
"""
import argparse
import json
import math
import os
import re
import signal
import sys
import time

import mujoco

# The project's Python package (the contract), from the repository when not installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "rg-ipc", "python"))

# The motors' reflected inertia on each joint, kg·m², which a URDF does not carry: MuJoCo
# Menagerie's Panda uses 0.1. Without it the hand's light wrist joint (link 7 about 0.005
# kg·m² about its axis) makes the PD's damping unstable at a 1 ms step (seen: joint 7 chattering
# at its 12 N·m limit).
ARMATURE = 0.1

# The most physics steps one late tick catches up (50 ms at 1 kHz); a longer stall drops the
# time, as a frozen simulator would.
MAX_CATCH_UP = 50

# Joint impedance gains, N·m/rad and N·m·s/rad: libfranka's joint impedance example's.
KP = [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]
KD = [50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 10.0]

# Keep fixed links as bodies (the flange and the hand are frames of their own), and let the
# URDF's meshes, if any, be left out: the dynamics need only the inertials.
_COMPILER = '<mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false"/></mujoco>'


def urdf_xml(urdf_path):
    """The URDF at `urdf_path` with MuJoCo's compiler settings added, as MuJoCo reads it."""
    with open(urdf_path) as f:
        text = f.read()
    return re.sub(r"(<robot\b[^>]*>)", r"\1" + _COMPILER, text, count=1)


def load_model(urdf_path):
    """MuJoCo's model of the URDF at `urdf_path` ([`urdf_xml`])."""
    return mujoco.MjModel.from_xml_string(urdf_xml(urdf_path))


def forward_kinematics(model, body, q):
    """The position and rotation matrix of `body`'s frame at joint positions `q`."""
    data = mujoco.MjData(model)
    data.qpos[: len(q)] = q
    mujoco.mj_kinematics(model, data)
    b = model.body(body).id
    return [float(v) for v in data.xpos[b]], [[float(v) for v in row] for row in data.xmat[b].reshape(3, 3)]


def run(a):
    import rg_ipc

    model = load_model(a.urdf)
    model.opt.timestep = 1.0 / a.rate
    model.dof_armature[:] = ARMATURE
    data = mujoco.MjData(model)
    n = model.nq
    q0 = [float(v) for v in a.start.split(",")]
    if len(q0) != n:
        raise SystemExit(f"--start has {len(q0)} joints, the model {n}")
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)
    # The URDF's `<limit effort>`, as MuJoCo's import reads it (its joints' actuator force range).
    tau_max = [float(hi) if limited else math.inf for (_, hi), limited in zip(model.jnt_actfrcrange, model.jnt_actfrclimited)]
    kp, kd = (KP + [KP[-1]] * n)[:n], (KD + [KD[-1]] * n)[:n]
    driver = rg_ipc.ServoDriver(a.instance, joints=n)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    target = list(q0)
    applied = target  # the reference the last physics step followed
    # The reference's velocity, differenced from the last two references (their cycles' wake
    # times): the PD damps the velocity error, not the velocity, so a joint following a moving
    # reference does not lag it by kd·v/kp. With --damping rest it stays 0, as in libfranka's
    # example: on the Panda circle's lap joint 7 (kd/kp = 0.2 s) lagged 0.21 rad and latched the
    # controller's following_error (0.2 rad).
    target_velocity = [0.0] * n
    previous = None
    peak = [0.0] * n
    saturated = [0] * n
    err_max, err_sq, judged = [0.0] * n, [0.0] * n, 0
    references, ticks, steps, caught_up = 0, 0, 0, 0
    last_seq = 0
    start = time.monotonic()
    ticker = rg_ipc.Ticker(a.rate)
    while not stop and time.monotonic() - start < a.duration:
        ref = driver.newest_reference()
        fresh = ref is not None and rg_ipc.monotonic_ns() - driver.last_received_ns <= a.reference_timeout_ms * 1e6
        if ref is not None and ref.seq != last_seq:
            references += 1
            last_seq = ref.seq
        if fresh and not ref.status & rg_ipc.Status.SHUTDOWN:
            target = list(ref.q_ref[:n])
            if a.damping == "reference" and previous is not None and ref.cycle_start_ns > previous[0]:
                dt = (ref.cycle_start_ns - previous[0]) * 1e-9
                target_velocity = [(target[i] - previous[1][i]) / dt for i in range(n)]
            if previous is None or ref.cycle_start_ns > previous[0]:
                previous = (ref.cycle_start_ns, target)
            for i in range(n):
                e = abs(target[i] - data.qpos[i])
                err_max[i] = max(err_max[i], e)
                err_sq[i] += e * e
            judged += 1
        else:
            target_velocity = [0.0] * n
        # The physics keeps the wall clock's time: a tick that came late steps MuJoCo once for
        # every period since the last (at most MAX_CATCH_UP), each with the joints' PD, as a
        # robot's own joint controllers go on while its driver's loop is descheduled. Without it
        # a loaded host slowed the simulated robot against its references (seen: 1.2° off the
        # path where a quiet run was 0.22°).
        # The steps caught up follow the reference from the one applied last to the newest in
        # equal parts (else the newest, ahead of their time, is a step input: seen saturating).
        due = int((time.monotonic() - start) * a.rate) + 1
        k = min(max(due - steps, 1), MAX_CATCH_UP)
        if k > 1 and a.damping == "reference":
            target_velocity = [(target[i] - applied[i]) * a.rate / k for i in range(n)]
        for j in range(k):
            goal = [applied[i] + (target[i] - applied[i]) * (j + 1) / k for i in range(n)]
            # PD toward the reference, gravity and Coriolis compensated, within the motors' torque.
            for i in range(n):
                wanted = float(
                    kp[i] * (goal[i] - data.qpos[i]) + kd[i] * (target_velocity[i] - data.qvel[i]) + data.qfrc_bias[i]
                )
                tau = max(-tau_max[i], min(tau_max[i], wanted))
                saturated[i] += tau != wanted
                peak[i] = max(peak[i], abs(tau))
                data.qfrc_applied[i] = tau
            mujoco.mj_step(model, data)
        applied = target
        caught_up += k - 1
        steps = max(steps + k, due)
        driver.step([float(v) for v in data.qpos[:n]])
        ticks += 1
        ticker.wait()
    summary = {
        "ticks": ticks,
        "steps": steps,
        "catch_up_steps": caught_up,
        "references": references,
        "joint_error_max": err_max,
        "joint_error_rms": [math.sqrt(v / judged) if judged else 0.0 for v in err_sq],
        "torque_peak": peak,
        "torque_limit": tau_max,
        "saturated_periods": saturated,
        "mass": float(model.body_subtreemass[0]),
        "damping": a.damping,
    }
    text = json.dumps(summary)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="the plant: MuJoCo stepped on the clock, on the contract")
    r.add_argument("--instance", default="default")
    r.add_argument("--urdf", required=True)
    r.add_argument("--start", required=True, help="the robot's posture at start, rad, comma-separated")
    r.add_argument("--rate", type=float, default=1000.0)
    r.add_argument("--duration", type=float, default=10.0)
    r.add_argument("--reference-timeout-ms", type=float, default=20.0)
    r.add_argument(
        "--damping", choices=["reference", "rest"], default="reference",
        help="what the PD damps: the velocity error against the reference's (default), or the velocity",
    )
    r.add_argument("--out", default=None)
    fk = sub.add_parser("fk", help="a body's frame at q, and the total mass, as JSON")
    fk.add_argument("--urdf", required=True)
    fk.add_argument("--body", required=True)
    fk.add_argument("--q", required=True, action="append", help="comma-separated joint positions, rad (repeatable)")
    args = parser.parse_args()
    if args.command == "run":
        run(args)
        return
    model = load_model(args.urdf)
    frames = []
    for q in args.q:
        position, rotation = forward_kinematics(model, args.body, [float(v) for v in q.split(",")])
        frames.append({"position": position, "rotation": rotation})
    print(json.dumps({"frames": frames, "mass": float(model.body_subtreemass[0]), "joints": int(model.nq)}))


if __name__ == "__main__":
    main()
