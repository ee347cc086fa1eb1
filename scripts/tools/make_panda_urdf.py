"""Writes models/panda/panda.urdf, the project's own Franka Panda description.

Run: ``python scripts/tools/make_panda_urdf.py`` (the URDF is committed; rerun after
edits).

Kinematics and limits come from w2s_drake.robot.panda (Franka's published modified DH
parameters and datasheet limits). Geometry is ours: capsules for collision (exact,
fast distance queries; no convex-hull surprises), capsules, cylinders and boxes in
Panda white and grey for visuals. Masses are Franka's nominal link masses; inertias are
those of solid capsules of those masses, which is plausible, not identified.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh
from pydrake.math import RollPitchYaw

from w2s_drake.robot.panda import (
    DH_PARAMETERS,
    FINGER_MAX,
    Q_LOWER,
    Q_UPPER,
    TAU_MAX,
    V_MAX,
)

OUT = Path(__file__).resolve().parents[2] / "models" / "panda" / "panda.urdf"
MESH_DIR = OUT.parent / "meshes"
HALF_PI = math.pi / 2

# Per link: mass (kg) and collision capsules (xyz, rpy, radius, length) in the link
# frame. Capsule axes are z of the capsule frame; length is between sphere centres.
LINKS = {
    "panda_link0": (
        2.81,
        [
            ((0, 0, 0.08), (0, 0, 0), 0.065, 0.06),
            ((-0.075, 0, 0.06), (0, HALF_PI, 0), 0.06, 0.03),
        ],
    ),
    # The base column below joint 2 (the fixed part up to 0.14 m is link0).
    "panda_link1": (4.97, [((0, 0, -0.12), (0, 0, 0), 0.06, 0.14)]),
    "panda_link2": (0.65, [((0, 0, 0), (0, 0, 0), 0.06, 0.12)]),
    "panda_link3": (3.23, [((0, 0, -0.145), (0, 0, 0), 0.06, 0.15)]),
    "panda_link4": (3.59, [((0, 0, 0), (0, 0, 0), 0.06, 0.12)]),
    "panda_link5": (
        1.23,
        [
            ((0, 0, -0.26), (0, 0, 0), 0.06, 0.10),
            ((0, 0.08, -0.13), (0, 0, 0), 0.025, 0.14),
        ],
    ),
    "panda_link6": (1.67, [((0, 0, -0.03), (0, 0, 0), 0.05, 0.08)]),
    "panda_link7": (0.74, [((0, 0, 0.01), (0, 0, 0), 0.04, 0.14)]),
}
# The finger pads are soft (compliant hydroelastic, rubber-like modulus, Pa): a grip
# then presses a contact patch, whose torsional friction stops a held object pivoting
# about the grip axis. Rigid point contact gives one point per pad and no such
# friction; off-centre grasps of small objects (bolts, eggs) then slipped. Objects are
# rigid hydroelastic (scene_models), so only pad contacts are hydroelastic.
FINGER_PAD = (
    "      <drake:proximity_properties>\n"
    "        <drake:compliant_hydroelastic/>\n"
    '        <drake:hydroelastic_modulus value="1e7"/>\n'
    '        <drake:hunt_crossley_dissipation value="5"/>\n'
    '        <drake:mu_dynamic value="1.0"/>\n'
    '        <drake:mu_static value="1.0"/>\n'
    "      </drake:proximity_properties>\n"
)
HAND_MASS = 0.73
FINGER_MASS = 0.015
WHITE = "0.95 0.95 0.95 1"
GREY = "0.25 0.25 0.27 1"

# Pairs that cannot collide on the real arm (neighbours up to two joints apart, whose
# capsules overlap around the shared joint), so never report them.
FILTER_GROUPS = {
    "base": ["panda_link0", "panda_link1", "panda_link2"],
    "shoulder": ["panda_link1", "panda_link2", "panda_link3"],
    "upper_arm": ["panda_link2", "panda_link3", "panda_link4"],
    "elbow": ["panda_link3", "panda_link4", "panda_link5"],
    "forearm": ["panda_link4", "panda_link5", "panda_link6"],
    "wrist": ["panda_link5", "panda_link6", "panda_link7"],
    "flange": ["panda_link6", "panda_link7", "panda_hand"],
    "gripper": ["panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger"],
}


def fmt(v) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def capsule_inertia(m: float, r: float, length: float) -> tuple[float, float, float]:
    """Principal moments (Ixx, Iyy, Izz) of a solid cylinder of radius r, length+2r."""
    h = length + 2 * r
    ixx = m * (3 * r**2 + h**2) / 12
    return ixx, ixx, m * r**2 / 2


def inertial(m: float, com, moments) -> str:
    ixx, iyy, izz = moments
    return (
        f'    <inertial>\n      <origin xyz="{fmt(com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{m:.6g}"/>\n'
        f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0"'
        f' izz="{izz:.6g}"/>\n    </inertial>\n'
    )


def geometry(
    kind: str, xyz, rpy, shape: str, color: str | None = None, extra: str = ""
) -> str:
    material = extra
    if color is not None:
        material = f'      <material name=""><color rgba="{color}"/></material>\n'
    return (
        f'    <{kind}>\n      <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>\n'
        f"      <geometry>{shape}</geometry>\n{material}    </{kind}>\n"
    )


def capsule(r: float, length: float) -> str:
    return f'<capsule radius="{r:.6g}" length="{length:.6g}"/>'


def _pose(xyz, rpy) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = RollPitchYaw(rpy).ToRotationMatrix().matrix()
    X[:3, 3] = xyz
    return X


def _write_mesh(parts: list[trimesh.Trimesh], name: str) -> str:
    """One OBJ of the parts; returns its <mesh> element."""
    MESH_DIR.mkdir(parents=True, exist_ok=True)
    mesh = trimesh.util.concatenate(parts)
    (MESH_DIR / f"{name}.obj").write_text(
        trimesh.exchange.obj.export_obj(
            mesh, include_normals=True, include_texture=False
        )
    )
    return f'<mesh filename="package://w2s_drake_models/panda/meshes/{name}.obj"/>'


def arm_link(name: str) -> str:
    m, capsules = LINKS[name]
    (xyz, rpy, r, length) = capsules[0]
    out = f'  <link name="{name}">\n'
    out += inertial(m, xyz, capsule_inertia(m, r, length))
    # Visuals are low-polygon meshes: VTK tessellates primitive capsules so finely
    # that nine of them cost the wrist camera ~3 ms a frame.
    white, grey = [], []
    for i, (xyz, rpy, r, length) in enumerate(capsules):
        shell = trimesh.creation.capsule(height=length, radius=r, count=[20, 10])
        white.append(shell.apply_transform(_pose(xyz, rpy)))
        if i == 0 and name != "panda_link0":
            # A dark ring around the joint at the link origin, as on the real arm.
            grey.append(trimesh.creation.cylinder(r * 1.01, 0.025, sections=20))
        out += geometry("collision", xyz, rpy, capsule(r, length))
    if name == "panda_link0":
        # The base plate, visual only: the table holds it.
        plate = trimesh.creation.box([0.22, 0.18, 0.03])
        grey.append(plate.apply_translation([-0.04, 0, 0.015]))
    out += geometry(
        "visual", (0, 0, 0), (0, 0, 0), _write_mesh(white, f"{name}_white"), WHITE
    )
    out += geometry(
        "visual", (0, 0, 0), (0, 0, 0), _write_mesh(grey, f"{name}_grey"), GREY
    )
    return out + "  </link>\n"


def hand_links() -> str:
    out = '  <link name="panda_link8"/>\n'
    out += '  <link name="panda_hand">\n'
    out += inertial(HAND_MASS, (0, 0, 0.04), capsule_inertia(HAND_MASS, 0.04, 0.1))
    body = '<box size="0.06 0.2 0.07"/>'
    out += geometry("visual", (0, 0, 0.025), (0, 0, 0), body, WHITE)
    flange = '<cylinder radius="0.045" length="0.012"/>'
    out += geometry("visual", (0, 0, 0.0), (0, 0, 0), flange, GREY)
    out += geometry("collision", (0, 0, 0.03), (0, 0, 0), '<box size="0.06 0.2 0.06"/>')
    # A small box for the wrist camera housing on the hand's +x side.
    cam = '<box size="0.025 0.09 0.025"/>'
    out += geometry("visual", (0.055, 0, 0.035), (0, 0, 0), cam, GREY)
    out += geometry("collision", (0.055, 0, 0.035), (0, 0, 0), cam)
    out += "  </link>\n"
    for name, sign in (("panda_leftfinger", 1.0), ("panda_rightfinger", -1.0)):
        # Finger in its frame (at the hand's z=0.0584): a pad from y=0 to y=+-0.018
        # (meeting the other finger at zero opening), 0.054 m long along z.
        xyz = (0, sign * 0.009, 0.027)
        out += f'  <link name="{name}">\n'
        out += inertial(FINGER_MASS, xyz, (2.5e-6, 2.5e-6, 1e-6))
        finger = '<box size="0.02 0.018 0.054"/>'
        out += geometry("visual", xyz, (0, 0, 0), finger, GREY)
        out += geometry("collision", xyz, (0, 0, 0), finger, extra=FINGER_PAD)
        out += "  </link>\n"
    return out


def joints() -> str:
    out = ""
    names = [f"panda_link{i}" for i in range(9)]
    for i, (a, d, alpha) in enumerate(DH_PARAMETERS):
        # URDF origin = Trans(xyz) Rot(rpy); the DH step RotX(alpha) TransX(a)
        # RotZ(q) TransZ(d) equals Trans(a, -d sin(alpha), d cos(alpha)) RotX(alpha).
        xyz = (a, -d * math.sin(alpha), d * math.cos(alpha))
        xyz = tuple(0.0 if abs(v) < 1e-12 else v for v in xyz)
        parent, child = names[i], names[i + 1]
        if i < 7:
            out += (
                f'  <joint name="panda_joint{i + 1}" type="revolute">\n'
                f'    <origin xyz="{fmt(xyz)}" rpy="{alpha:.12g} 0 0"/>\n'
                f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
                '    <axis xyz="0 0 1"/>\n'
                f'    <limit lower="{Q_LOWER[i]}" upper="{Q_UPPER[i]}" '
                f'effort="{TAU_MAX[i]}" velocity="{V_MAX[i]}"/>\n'
                '    <dynamics damping="0.1"/>\n  </joint>\n'
            )
        else:
            out += (
                '  <joint name="panda_joint8" type="fixed">\n'
                f'    <origin xyz="{fmt(xyz)}" rpy="0 0 0"/>\n'
                f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
                "  </joint>\n"
            )
    out += (
        '  <joint name="panda_hand_joint" type="fixed">\n'
        f'    <origin xyz="0 0 0" rpy="0 0 {-math.pi / 4:.12g}"/>\n'
        '    <parent link="panda_link8"/>\n    <child link="panda_hand"/>\n'
        "  </joint>\n"
    )
    for j, (name, axis) in enumerate(
        (("panda_leftfinger", "0 1 0"), ("panda_rightfinger", "0 -1 0")), start=1
    ):
        mimic = ""
        if j == 2:
            mimic = (
                '    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>\n'
            )
        out += (
            f'  <joint name="panda_finger_joint{j}" type="prismatic">\n'
            '    <origin xyz="0 0 0.0584" rpy="0 0 0"/>\n'
            f'    <parent link="panda_hand"/>\n    <child link="{name}"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="0" upper="{FINGER_MAX}" effort="100" velocity="0.2"/>\n'
            f'{mimic}    <dynamics damping="2.0"/>\n  </joint>\n'
        )
    return out


def transmissions() -> str:
    out = ""
    actuated = [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1"]
    for joint in actuated:
        out += (
            f'  <transmission name="{joint}_tran">\n'
            "    <type>transmission_interface/SimpleTransmission</type>\n"
            f'    <joint name="{joint}">\n'
            "      <hardwareInterface>EffortJointInterface</hardwareInterface>\n"
            f'    </joint>\n    <actuator name="{joint}_motor"/>\n'
            "  </transmission>\n"
        )
    return out


def filters() -> str:
    out = ""
    for group, members in FILTER_GROUPS.items():
        out += f'  <drake:collision_filter_group name="{group}">\n'
        out += "".join(f'    <drake:member link="{m}"/>\n' for m in members)
        out += f'    <drake:ignored_collision_filter_group name="{group}"/>\n'
        out += "  </drake:collision_filter_group>\n"
    return out


def main() -> None:
    links = "".join(arm_link(f"panda_link{i}") for i in range(8))
    text = (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by scripts/tools/make_panda_urdf.py; edit that, not this. -->\n"
        '<robot name="panda" xmlns:drake="http://drake.mit.edu">\n'
        + links
        + hand_links()
        + joints()
        + transmissions()
        + filters()
        + "</robot>\n"
    )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text)
    print(f"wrote {OUT} ({len(text.splitlines())} lines)")


if __name__ == "__main__":
    main()
