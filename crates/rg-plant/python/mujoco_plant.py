"""The Panda (or any serial arm whose URDF carries inertials) in MuJoCo, for a plant with
rigid-body dynamics (issue 33). So far: the model, loaded from the URDF as it is (MuJoCo's own
URDF import; fixed links kept as bodies so the flange has a frame), and its kinematics and mass
for checking it against rg-core (`tests/mujoco_model.rs`).

    python mujoco_plant.py fk --urdf config/robots/panda_inertial.urdf --body panda_link8 \
        --q 0,0,0,-1.5,0,1.5,0 [--q ...]

prints `{"frames": [{"position": [x, y, z], "rotation": [[..], [..], [..]]}, ...], "mass": kg,
"joints": n}`: the body's frame in the base frame at each `q` (rad), and the robot's total mass.
"""
import argparse
import json
import re

import mujoco

# Keep fixed links as bodies (the flange and the hand are frames of their own), and let the
# URDF's meshes, if any, be left out: the dynamics need only the inertials.
_COMPILER = '<mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false"/></mujoco>'


def load_model(urdf_path):
    """MuJoCo's model of the URDF at `urdf_path`, with MuJoCo's compiler settings added."""
    with open(urdf_path) as f:
        text = f.read()
    text = re.sub(r"(<robot\b[^>]*>)", r"\1" + _COMPILER, text, count=1)
    return mujoco.MjModel.from_xml_string(text)


def forward_kinematics(model, body, q):
    """The position and rotation matrix of `body`'s frame at joint positions `q`."""
    data = mujoco.MjData(model)
    data.qpos[: len(q)] = q
    mujoco.mj_kinematics(model, data)
    b = model.body(body).id
    return [float(v) for v in data.xpos[b]], [[float(v) for v in row] for row in data.xmat[b].reshape(3, 3)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    fk = sub.add_parser("fk", help="a body's frame at q, and the total mass, as JSON")
    fk.add_argument("--urdf", required=True)
    fk.add_argument("--body", required=True)
    fk.add_argument("--q", required=True, action="append", help="comma-separated joint positions, rad (repeatable)")
    args = parser.parse_args()
    model = load_model(args.urdf)
    frames = []
    for q in args.q:
        position, rotation = forward_kinematics(model, args.body, [float(v) for v in q.split(",")])
        frames.append({"position": position, "rotation": rotation})
    print(json.dumps({"frames": frames, "mass": float(model.body_subtreemass[0]), "joints": int(model.nq)}))


if __name__ == "__main__":
    main()
