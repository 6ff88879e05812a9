"""A live run rendered offscreen by MuJoCo: the robot as its joint states put it (issue 33).

    python mujoco_render.py --urdf config/robots/panda_inertial.urdf --run runs/latest \
        [--fps 20] [--width 640] [--height 480] [--body panda_link8]

reads the run's `states.csv` (`t_s,q1..qN`, every joint state the plant or driver published)
and `trajectory.csv` (the references; its `px,py,pz` are the hand's reference positions) and
writes `<run>/render/frame_NNNN.png`, one frame each 1/fps s of the states, and
`<run>/render.gif`, all of them at that rate. The URDF is loaded as the MuJoCo plant loads it
(`crates/rg-plant/python/mujoco_plant.py`'s `urdf_xml`, the same masses and frames); a URDF
without visual geometry (the project's have none) gets a capsule along each link, from its
parent's joint frame to its own, and a sphere at each joint. The hand's reference path is drawn
as small grey spheres, the hand's measured path so far as red ones.

MuJoCo renders through EGL (MUJOCO_GL=egl, unless set): on Debian the packages libegl1,
libegl-mesa0 and libgl1-mesa-dri (Mesa's software rasteriser, no GPU needed). Needs `mujoco`
and `pillow` from PyPI. Prints `{"frames": n, "gif": path, "first": path}`.
"""
import argparse
import csv
import json
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "rg-plant", "python"))
from mujoco_plant import urdf_xml  # noqa: E402

LINK_RADIUS = 0.035
JOINT_RADIUS = 0.05
PATH_POINTS = 120


def read_columns(path, columns=None):
    """The CSV at `path`: its header and, per row, the float values of `columns` (default:
    all)."""
    with open(path) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    ix = [header.index(c) for c in columns] if columns else range(len(header))
    return header, [[float(row[i]) for i in ix] for row in rows[1:]]


def with_geometry(urdf, path_points):
    """MuJoCo's model of `urdf` with a floor, a light, capsule links, and `path_points` drawn
    as fixed spheres in the world."""
    spec = mujoco.MjSpec.from_string(urdf_xml(urdf))
    # The plant discards geometry that does not collide; here it is all there is to see.
    spec.compiler.discardvisual = False
    spec.visual.headlight.ambient = [0.4, 0.4, 0.4]
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    world = spec.worldbody
    world.add_light(pos=[0.5, -0.5, 2.0], dir=[-0.2, 0.2, -1.0], diffuse=[0.8, 0.8, 0.8])
    world.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.0, 1.0, 0.01], rgba=[0.85, 0.87, 0.9, 1])
    for body in spec.bodies:
        if body.name == "world":
            continue
        p = list(body.pos)
        parent = body.parent
        if np.linalg.norm(p) > 1e-6 and parent.name != "world":
            parent.add_geom(
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0, 0, 0] + p,
                size=[LINK_RADIUS, 0, 0],
                rgba=[0.95, 0.95, 0.95, 1],
                contype=0,
                conaffinity=0,
            )
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[JOINT_RADIUS if body.name != spec.bodies[-1].name else 0.03, 0, 0],
            rgba=[0.3, 0.3, 0.35, 1],
            contype=0,
            conaffinity=0,
        )
    for x, y, z in path_points:
        world.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=[x, y, z], size=[0.004, 0, 0], rgba=[0.4, 0.4, 0.4, 1],
            contype=0, conaffinity=0,
        )
    return spec.compile()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", required=True)
    parser.add_argument("--run", required=True, help="the run's output directory")
    parser.add_argument("--fps", type=float, default=20.0)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--body", default=None, help="the hand's body (default: the last)")
    a = parser.parse_args()

    header, states = read_columns(os.path.join(a.run, "states.csv"))
    trajectory = os.path.join(a.run, "trajectory.csv")
    with open(trajectory) as f:
        if "pz" not in f.readline().split(","):
            raise SystemExit(f"{trajectory} has no px,py,pz: render needs a spatial chain's run")
    _, refs = read_columns(trajectory, ["px", "py", "pz"])
    path = refs[:: max(1, len(refs) // PATH_POINTS)]
    model = with_geometry(a.urdf, path)
    data = mujoco.MjData(model)
    n = len(header) - 1
    if n != model.nq:
        raise SystemExit(f"states.csv has {n} joints, the model {model.nq}")
    hand = model.body(a.body).id if a.body else model.nbody - 1
    renderer = mujoco.Renderer(model, a.height, a.width)
    camera = mujoco.MjvCamera()
    # From the front and a little to the side, between the base and the path's centre.
    centre = np.mean(np.array(path), axis=0) if path else np.array([0.4, 0.0, 0.4])
    camera.lookat[:] = 0.5 * (centre + np.array([0.0, 0.0, 0.4]))
    camera.distance, camera.azimuth, camera.elevation = 1.4, 200.0, -15.0

    out = os.path.join(a.run, "render")
    os.makedirs(out, exist_ok=True)
    frames, trail = [], []
    next_t = states[0][0] if states else 0.0
    for row in states:
        if row[0] < next_t:
            continue
        next_t += 1.0 / a.fps
        data.qpos[:] = row[1:]
        mujoco.mj_kinematics(model, data)
        trail.append(data.xpos[hand].copy())
        renderer.update_scene(data, camera)
        for p in trail:
            scene = renderer.scene
            if scene.ngeom >= scene.maxgeom:
                break
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([0.005, 0, 0]), p,
                np.eye(3).flatten(), np.array([0.85, 0.15, 0.15, 1.0], dtype=np.float32),
            )
            scene.ngeom += 1
        image = Image.fromarray(renderer.render())
        image.save(os.path.join(out, f"frame_{len(frames):04d}.png"))
        frames.append(image)
    gif = os.path.join(a.run, "render.gif")
    if frames:
        frames[0].save(gif, save_all=True, append_images=frames[1:], duration=int(1000 / a.fps), loop=0)
    print(json.dumps({"frames": len(frames), "gif": gif, "first": os.path.join(out, "frame_0000.png")}))


if __name__ == "__main__":
    main()
