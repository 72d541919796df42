"""Write minibot.urdf: a small test biped unlike HOAP-3 (other names, sizes, masses; no arms).

Used by tests/test_second_robot.py to show that the planner holds no HOAP-3
names or numbers. Run ``python tests/models/make_minibot.py`` to regenerate.
"""

from pathlib import Path

HIP_Y, THIGH, SHANK, ANKLE = 0.05, 0.14, 0.14, 0.03
SOLE_X, SOLE_Y = (-0.05, 0.09), (-0.04, 0.04)


def box_inertia(m, sx, sy, sz):
    return m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12, m * (sx**2 + sy**2) / 12


def link(name, mass, com, size, colour="0.6 0.6 0.7 1"):
    ixx, iyy, izz = box_inertia(mass, *size)
    c = " ".join(f"{v:g}" for v in com)
    s = " ".join(f"{v:g}" for v in size)
    return (f'  <link name="{name}"><inertial><origin xyz="{c}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/></inertial>'
            f'<visual><origin xyz="{c}"/><geometry><box size="{s}"/></geometry>'
            f'<material name="{name}_c"><color rgba="{colour}"/></material></visual></link>')


def joint(name, parent, child, xyz, axis, lo, hi, effort=8.0):
    return (f'  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{" ".join(f"{v:g}" for v in xyz)}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="{effort}" velocity="10"/></joint>\n'
            f'  <transmission name="{name}_tr" type="SimpleTransmission"><actuator name="{name}_m"/>'
            f'<joint name="{name}"/><mechanicalReduction>1</mechanicalReduction></transmission>')


def build() -> str:
    out = ['<?xml version="1.0"?>', '<robot name="minibot">',
           link("base", 0.6, (0, 0, 0.02), (0.08, 0.14, 0.05)),
           link("chest", 2.4, (-0.01, 0, 0.12), (0.10, 0.18, 0.22)),
           joint("trunk_pitch", "base", "chest", (0.0, 0, 0.06), "0 1 0", -0.2, 1.2, 10.0)]
    for side, sign in (("l", 1), ("r", -1)):
        y = sign * HIP_Y
        out += [link(f"{side}_yaw_link", 0.05, (0, 0, 0.01), (0.03, 0.03, 0.02)),
                link(f"{side}_roll_link", 0.1, (0, 0, 0), (0.04, 0.04, 0.04)),
                link(f"{side}_upper_leg", 0.5, (0, 0, -THIGH / 2), (0.05, 0.05, THIGH)),
                link(f"{side}_lower_leg", 0.35, (0, 0, -SHANK / 2), (0.045, 0.045, SHANK)),
                link(f"{side}_ankle", 0.1, (0, 0, 0), (0.04, 0.04, 0.03)),
                link(f"{side}_foot", 0.2, ((SOLE_X[0] + SOLE_X[1]) / 2, 0, -ANKLE + 0.005),
                     (SOLE_X[1] - SOLE_X[0], SOLE_Y[1] - SOLE_Y[0], 0.01)),
                joint(f"{side}_hip_z", "base", f"{side}_yaw_link", (0, y, 0), "0 0 1", -1.0, 1.0),
                joint(f"{side}_hip_x", f"{side}_yaw_link", f"{side}_roll_link", (0, 0, 0), "1 0 0", -0.6, 0.6),
                joint(f"{side}_hip_y", f"{side}_roll_link", f"{side}_upper_leg", (0, 0, 0), "0 1 0", -1.6, 1.2),
                joint(f"{side}_knee_y", f"{side}_upper_leg", f"{side}_lower_leg", (0, 0, -THIGH), "0 1 0", 0.0, 2.3),
                joint(f"{side}_ankle_y", f"{side}_lower_leg", f"{side}_ankle", (0, 0, -SHANK), "0 1 0", -1.1, 1.1),
                joint(f"{side}_ankle_x", f"{side}_ankle", f"{side}_foot", (0, 0, 0), "1 0 0", -0.5, 0.5),
                f'  <frame name="{side}_sole" link="{side}_foot" xyz="0 0 {-ANKLE}"/>',
                f'  <frame name="{side}_tip" link="{side}_foot" xyz="{SOLE_X[1]} 0 {-ANKLE}"/>']
    out.append("</robot>")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    Path(__file__).with_name("minibot.urdf").write_text(build())
