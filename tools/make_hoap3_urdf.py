"""Write models/hoap3_urdf/hoap3.urdf from the HOAP-3 data sheet.

The data sheet (models/hoap3_urdf/hoap3_parameters.yaml, a copy of
shared/hoap3/hoap3_parameters.yaml) gives joint positions, axes, masses, centres
of mass and inertias in world axes at the zero posture. Every link frame here is
placed at its joint with world-aligned axes, so the sheet's numbers go into the
URDF unchanged apart from the unit conversion (mm -> m, kg mm^2 -> kg m^2,
deg -> rad). Only the visual and collision shapes are chosen here; the sheet
has no geometry. Run ``python tools/make_hoap3_urdf.py`` after editing the
sheet; tests/test_model.py fails if the committed URDF is out of date.
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SHEET = ROOT / "models" / "hoap3_urdf" / "hoap3_parameters.yaml"
OUT = ROOT / "models" / "hoap3_urdf" / "hoap3.urdf"

# The link each joint moves (the sheet's link comments), for the joints whose
# child is not named as the parent of another joint.
CHILD = {
    "waist_pitch": "body",
    "right_hip_yaw": "right_hip_yaw_link", "right_hip_roll": "right_hip_roll_link",
    "right_hip_pitch": "right_thigh", "right_knee_pitch": "right_shank",
    "right_ankle_pitch": "right_ankle_link", "right_ankle_roll": "right_foot",
    "left_hip_yaw": "left_hip_yaw_link", "left_hip_roll": "left_hip_roll_link",
    "left_hip_pitch": "left_thigh", "left_knee_pitch": "left_shank",
    "left_ankle_pitch": "left_ankle_link", "left_ankle_roll": "left_foot",
    "right_shoulder_pitch": "right_shoulder_link", "right_shoulder_roll": "right_upper_arm_link",
    "right_shoulder_yaw": "right_upper_arm", "right_elbow_pitch": "right_forearm",
    "left_shoulder_pitch": "left_shoulder_link", "left_shoulder_roll": "left_upper_arm_link",
    "left_shoulder_yaw": "left_upper_arm", "left_elbow_pitch": "left_forearm",
    "neck_yaw": "neck_link", "neck_pitch": "head",
}
ROOT_LINK = "pelvis"
PELVIS_ORIGIN_MM = (0.0, 0.0, 250.0)  # the sheet: pelvis values are relative to the hip centre

# Chosen geometry (not in the sheet), in metres, relative to the link frame:
# (kind, size, centre, colour). kind "box": size = (x, y, z); "cyl": (radius, length), axis z.
SOLE_THICKNESS_M = 0.012  # chosen: the sheet gives the sole outline only
GREY, BLUE, DARK = "0.85 0.85 0.88 1", "0.20 0.35 0.75 1", "0.25 0.25 0.28 1"


def _shapes(params: dict) -> dict[str, list[tuple]]:
    dim = {k: v / 1000.0 for k, v in params["dimensions_mm"].items()}
    shapes: dict[str, list[tuple]] = {
        "pelvis": [("box", (0.07, 0.11, 0.05), (0.0, 0.0, 0.03), DARK)],
        "body": [("box", (0.11, 0.17, 0.16), (-0.035, 0.0, 0.085), GREY)],
        "neck_link": [("cyl", (0.012, 0.03), (0.0, 0.0, 0.015), DARK)],
        "head": [("box", (0.09, 0.09, 0.08), (0.0, 0.0, 0.04), GREY)],
    }
    for side in ("right", "left"):
        shapes[f"{side}_hip_yaw_link"] = [("box", (0.03, 0.03, 0.02), (0.0, 0.0, 0.015), DARK)]
        shapes[f"{side}_hip_roll_link"] = [("box", (0.045, 0.035, 0.035), (0.0, 0.0, 0.0), DARK)]
        shapes[f"{side}_thigh"] = [("cyl", (0.022, dim["thigh"]), (0.0, 0.0, -dim["thigh"] / 2), BLUE)]
        shapes[f"{side}_shank"] = [("cyl", (0.02, dim["shank"]), (0.0, 0.0, -dim["shank"] / 2), BLUE)]
        shapes[f"{side}_ankle_link"] = [("box", (0.04, 0.035, 0.03), (0.0, 0.0, 0.0), DARK)]
        shapes[f"{side}_shoulder_link"] = [("box", (0.03, 0.03, 0.03), (0.0, 0.0, 0.0), DARK)]
        shapes[f"{side}_upper_arm_link"] = [("cyl", (0.016, 0.05), (0.0, 0.0, -0.03), GREY)]
        shapes[f"{side}_upper_arm"] = [("cyl", (0.016, dim["upper_arm"] - 0.05), (0.0, 0.0, -0.08), GREY)]
        shapes[f"{side}_forearm"] = [("cyl", (0.015, dim["forearm"]), (0.0, 0.0, -dim["forearm"] / 2), GREY)]
    return shapes


def _fmt(values) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _geometry(kind: str, size: tuple) -> str:
    if kind == "box":
        return f'<box size="{_fmt(size)}"/>'
    return f'<cylinder radius="{size[0]:.9g}" length="{size[1]:.9g}"/>'


def _sole(params: dict, side: str) -> tuple[tuple, tuple]:
    """Sole box size and centre in the foot frame (foot frame at the ankle)."""
    sole = params["foot_sole_mm"]
    x, y = sole["x"], sole[f"{side}_y"]
    down = params["dimensions_mm"]["ankle_to_sole"] / 1000.0
    size = ((x[1] - x[0]) / 1000.0, (y[1] - y[0]) / 1000.0, SOLE_THICKNESS_M)
    centre = ((x[0] + x[1]) / 2000.0, (y[0] + y[1]) / 2000.0, -down + SOLE_THICKNESS_M / 2)
    return size, centre


def _link(name: str, data: dict, shapes: list[tuple], collisions: list[tuple]) -> str:
    com = [c / 1000.0 for c in data["com_mm"]]
    inertia = {k: v * 1e-6 for k, v in data["inertia_kg_mm2"].items()}
    lines = [f'  <link name="{name}">',
             "    <inertial>",
             f'      <origin xyz="{_fmt(com)}" rpy="0 0 0"/>',
             f'      <mass value="{data["mass"]:.9g}"/>',
             '      <inertia ' + " ".join(f'i{k}="{inertia[k]:.9g}"' for k in
                                          ("xx", "xy", "xz", "yy", "yz", "zz")) + "/>",
             "    </inertial>"]
    for kind, size, centre, colour in shapes:
        lines += ["    <visual>", f'      <origin xyz="{_fmt(centre)}" rpy="0 0 0"/>',
                  f"      <geometry>{_geometry(kind, size)}</geometry>",
                  f'      <material name="{name}_colour"><color rgba="{colour}"/></material>',
                  "    </visual>"]
    for kind, size, centre in collisions:
        lines += ["    <collision>", f'      <origin xyz="{_fmt(centre)}" rpy="0 0 0"/>',
                  f"      <geometry>{_geometry(kind, size)}</geometry>", "    </collision>"]
    lines.append("  </link>")
    return "\n".join(lines)


def build_urdf(params: dict) -> str:
    joints = params["joints"]
    links = params["links"]
    origin_mm = {ROOT_LINK: PELVIS_ORIGIN_MM}
    for jname, joint in joints.items():
        origin_mm[CHILD[jname]] = tuple(joint["position"])
    shapes = _shapes(params)
    collisions: dict[str, list[tuple]] = {}
    for side in ("right", "left"):
        size, centre = _sole(params, side)
        collisions[f"{side}_foot"] = [("box", size, centre)]
        for seg in ("thigh", "shank"):
            kind, gsize, gcentre, _ = shapes[f"{side}_{seg}"][0]
            collisions[f"{side}_{seg}"] = [(kind, gsize, gcentre)]
        shapes[f"{side}_foot"] = [("box", size, centre, DARK)]
    out = ['<?xml version="1.0"?>',
           "<!-- HOAP-3 (Fujitsu), generated by tools/make_hoap3_urdf.py from",
           "     hoap3_parameters.yaml. Do not edit by hand. SI units. Every link frame",
           "     sits at its joint with world axes (x forward, y left, z up) at the zero",
           "     posture. Masses, centres of mass, inertias, joint axes, limits and",
           "     efforts (= maximum torque) come from the sheet; the shapes and the",
           f"     sole thickness ({SOLE_THICKNESS_M * 1000:.0f} mm) are chosen here. Velocity limits are not",
           "     in the sheet: 10 rad/s is a placeholder that drakevia does not use. -->",
           '<robot name="hoap3">']
    for lname in [ROOT_LINK] + [CHILD[j] for j in joints]:
        out.append(_link(lname, links[lname], shapes.get(lname, []), collisions.get(lname, [])))
    for jname, joint in joints.items():
        parent = joint["parent"]
        child = CHILD[jname]
        xyz = [(a - b) / 1000.0 for a, b in zip(origin_mm[child], origin_mm[parent])]
        lo, hi = (math.radians(v) for v in joint["limit_deg"])
        effort = joint["torque_nm"][1]
        out += [f'  <joint name="{jname}" type="revolute">',
                f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
                f'    <origin xyz="{_fmt(xyz)}" rpy="0 0 0"/>',
                f'    <axis xyz="{_fmt(joint["axis"])}"/>',
                f'    <limit lower="{lo:.17g}" upper="{hi:.17g}" effort="{effort:.9g}" velocity="10"/>',
                "  </joint>",
                f'  <transmission name="{jname}_transmission" type="SimpleTransmission">',
                f'    <actuator name="{jname}_motor"/>', f'    <joint name="{jname}"/>',
                "    <mechanicalReduction>1</mechanicalReduction>", "  </transmission>"]
    down = params["dimensions_mm"]["ankle_to_sole"] / 1000.0
    toe_x = params["foot_sole_mm"]["x"][1] / 1000.0
    for side in ("right", "left"):
        y = params["foot_sole_mm"][f"{side}_y"]
        toe_y = (y[0] + y[1]) / 2000.0
        out += [f"  <!-- {side} sole: under the ankle at sole height; toe: front edge centre. Plain URDF",
                "       (massless links on fixed joints), so that every URDF consumer sees them. -->"]
        for frame, xyz in ((f"{side}_sole", f"0 0 {-down:.9g}"), (f"{side}_toe", f"{toe_x:.9g} {toe_y:.9g} {-down:.9g}")):
            out += [f'  <link name="{frame}"/>',
                    f'  <joint name="{frame}_fixed" type="fixed">',
                    f'    <parent link="{side}_foot"/>', f'    <child link="{frame}"/>',
                    f'    <origin xyz="{xyz}" rpy="0 0 0"/>', "  </joint>"]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def main() -> None:
    params = yaml.safe_load(SHEET.read_text())
    OUT.write_text(build_urdf(params))
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
