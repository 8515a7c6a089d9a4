#!/usr/bin/env python3
"""Generate the softgrasp robot descriptions (python3 standard library only).

    python3 robots/generate.py            rewrite robots/*.urdf (deterministic output)
    python3 robots/generate.py --check    also parse every URDF back, check inertias, and
                                          run forward kinematics of the paper hand-arm and of
                                          the four-fingered hand at their documented grasp
                                          configurations (docs/robots.md)

The robots:

* paper_hand_arm.urdf  Kawamura et al.'s triple-fingered hand-arm, Table I (5-DOF arm,
                       fingers of 5, 4, 4 DOF; 18 DOF). Joint axes and finger mounting are
                       our choice (the paper gives none); see docs/robots.md.
* arm7.urdf            a 7-DOF serial arm with general axes, rotated joint frames and full
                       inertia tensors (test robot, invented numbers).
* mixed_tree.urdf      a branching test robot using every supported joint type, fixed joints
                       inside chains, massless frame links and an oddly named root.
* four_finger_hand.urdf  a four-fingered hand-arm (3-DOF arm, palm, four 4-DOF fingers;
                       19 DOF) for a box grasped on four faces (our design, invented numbers).

Everything here is a pure function of the constants below, so the output is byte-for-byte
reproducible.
"""

import math
import os
import sys
import xml.dom.minidom

HERE = os.path.dirname(os.path.abspath(__file__))

# --------------------------------------------------------------------------------------------
# small helpers


def fmt(x):
    """Deterministic float formatting: exact round-trip, integers without a point."""
    if abs(x) < 5e-16:
        return "0"
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(float(x))  # shortest string that round-trips exactly


def vec(v):
    return " ".join(fmt(x) for x in v)


def normalize(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_t(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def rpy_matrix(r, p, y):
    """URDF convention: R = Rz(y) Ry(p) Rx(r) (fixed-axis roll, pitch, yaw)."""
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def axis_angle_matrix(axis, angle):
    x, y, z = normalize(axis)
    c, s = math.cos(angle), math.sin(angle)
    C = 1 - c
    return [
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ]


def box_inertia(m, a, b, c):
    """Principal moments of a uniform box with edges a, b, c along x, y, z."""
    return [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12]


def rotated_tensor(principal, rot):
    """R diag(principal) R^T: a full inertia tensor with off-diagonal terms."""
    d = [[principal[0], 0, 0], [0, principal[1], 0], [0, 0, principal[2]]]
    return mat_mul(mat_mul(rot, d), mat_t(rot))


# --------------------------------------------------------------------------------------------
# URDF writer


class Urdf:
    def __init__(self, name, header):
        self.name = name
        self.header = header
        self.items = []

    def comment(self, text):
        self.items.append("  <!-- %s -->" % text)

    def blank(self):
        self.items.append("")

    def link(self, name, mass=None, com=(0, 0, 0), rpy=(0, 0, 0), tensor=None, comment=None):
        """A link; mass None means no <inertial> (a massless frame)."""
        if comment:
            self.comment(comment)
        if mass is None:
            self.items.append('  <link name="%s"/>' % name)
            return
        t = tensor
        if len(t) == 3 and not isinstance(t[0], list):
            t = [[t[0], 0, 0], [0, t[1], 0], [0, 0, t[2]]]
        self.items.append('  <link name="%s">' % name)
        self.items.append("    <inertial>")
        self.items.append('      <origin xyz="%s" rpy="%s"/>' % (vec(com), vec(rpy)))
        self.items.append('      <mass value="%s"/>' % fmt(mass))
        self.items.append(
            '      <inertia ixx="%s" ixy="%s" ixz="%s" iyy="%s" iyz="%s" izz="%s"/>'
            % (fmt(t[0][0]), fmt(t[0][1]), fmt(t[0][2]), fmt(t[1][1]), fmt(t[1][2]), fmt(t[2][2]))
        )
        self.items.append("    </inertial>")
        self.items.append("  </link>")

    def joint(self, name, jtype, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None,
              limit=None, effort=None, velocity=None, comment=None):
        if comment:
            self.comment(comment)
        self.items.append('  <joint name="%s" type="%s">' % (name, jtype))
        self.items.append('    <parent link="%s"/>' % parent)
        self.items.append('    <child link="%s"/>' % child)
        self.items.append('    <origin xyz="%s" rpy="%s"/>' % (vec(xyz), vec(rpy)))
        if axis is not None:
            self.items.append('    <axis xyz="%s"/>' % vec(axis))
        if jtype in ("revolute", "prismatic"):
            lo, hi = limit
            self.items.append(
                '    <limit lower="%s" upper="%s" effort="%s" velocity="%s"/>'
                % (fmt(lo), fmt(hi), fmt(effort), fmt(velocity))
            )
        elif jtype == "continuous" and effort is not None:
            self.items.append('    <limit effort="%s" velocity="%s"/>' % (fmt(effort), fmt(velocity)))
        self.items.append("  </joint>")

    def text(self):
        out = ['<?xml version="1.0"?>']
        out.append("<!--")
        for line in self.header.strip("\n").split("\n"):
            out.append(("  " + line).rstrip())
        out.append("  Generated by robots/generate.py; edit that script, not this file.")
        out.append("-->")
        out.append('<robot name="%s">' % self.name)
        out.extend(self.items)
        out.append("</robot>")
        return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------------
# 1. The paper's triple-fingered hand-arm (Table I)

ARM_LEN = (1.300, 1.000, 0.175)
ARM_COM = (0.650, 0.500, 0.0875)
ARM_MASS = (1.3, 1.0, 0.4)
ARM_INERTIA = ((0.7453, 0.7453, 0.0260), (0.3397, 0.3397, 0.0128), (0.0291, 0.0291, 0.0500))
FINGER_LEN = (0.300, 0.200, 0.140)
FINGER_COM = (0.150, 0.100, 0.070)
FINGER_MASS = (0.25, 0.15, 0.10)
FINGER_INERTIA = ((7.725e-3, 7.725e-3, 0.450e-3), (2.060e-3, 2.060e-3, 0.120e-3),
                  (0.538e-3, 0.538e-3, 0.031e-3))
TIP_RADIUS = 0.070

# Choices (not in the paper): finger mounting on the palm, in the arm_link3 frame.
PALM_Z = ARM_LEN[2]       # fingers are mounted on the distal face of arm link 3 (the palm)
F1_MOUNT = (0.0, -0.30, PALM_Z)   # finger 1 ("thumb"): off the palm centre, toward -y
F2_MOUNT = (0.30, 0.0, PALM_Z)    # fingers 2 and 3 symmetric about the palm's y-z plane
F3_MOUNT = (-0.30, 0.0, PALM_Z)
# Finger base frames F_i: z_F along the straight finger (= palm normal), x_F points toward the
# palm centre, y_F = z_F x x_F is the flexion axis: positive flexion curls the finger inward.
# Each base is also splayed outward by FINGER_SPLAY about its y_F (pitch -FINGER_SPLAY in rpy),
# so the straight fingers fan out and the abduction axes of fingers 2 and 3 (which would
# otherwise be one and the same line through both mounts) are not collinear.
FINGER_SPLAY = 0.2
F1_RPY = (0.0, -FINGER_SPLAY, math.pi / 2)   # x_F1 ~ +y_palm
F2_RPY = (0.0, -FINGER_SPLAY, math.pi)       # finger 2 at +x: x_F2 ~ -x_palm
F3_RPY = (0.0, -FINGER_SPLAY, 0.0)           # finger 3 at -x: x_F3 ~ +x_palm

ARM_LIMIT = {"arm_j1": (-3.0, 3.0), "arm_j2": (-2.5, 2.5), "arm_j3": (-2.8, 2.8),
             "arm_j4": (-2.8, 2.8), "arm_j5": (-3.0, 3.0)}
ARM_EFFORT, ARM_VELOCITY = 300.0, 5.0
FINGER_LIMIT = (-2.6, 2.6)          # flexion, twist
FINGER_ABD_LIMIT = (-1.2, 1.2)      # abduction (also keeps finger 1 away from gimbal lock)
FINGER_EFFORT, FINGER_VELOCITY = 30.0, 10.0

HAND_ARM_HEADER = """
softgrasp: the triple-fingered hand-arm of Kawamura, Tahara, Kurazume, Hasegawa, "Sensory
Feedback Attitude Control for a Grasped Object by a Multi-Fingered Hand-Arm System", Table I.

18 DOF, one tree: 5-DOF arm (arm_j1..arm_j5), finger 1 with 5 DOF (f1_j1..f1_j5), fingers 2
and 3 with 4 DOF (f2_j1..f2_j4, f3_j1..f3_j4); joints appear in the paper's order
q = (q_a, q_01, q_02, q_03).
Lengths, centres of mass, masses and inertias are Table I's (finger masses in kg). Every
massive link has its axis along its local z, from its proximal joint (z = 0) to its distal end
(z = length); its centre of mass lies on that axis. Links without <inertial> are massless
frames needed where several joints share one point (arm shoulder, arm wrist, finger bases).
tip1, tip2, tip3: centres x_0i of the fingertip hemispheres (radius 0.070 m), at the distal end
of each last finger link; the hemisphere's pole points along that link's +z.
NOT from the paper (our choice, see docs/robots.md): joint axes, finger mounting on the palm,
joint limits, efforts, velocities. No damping: the controller supplies it.
"""


def paper_hand_arm():
    u = Urdf("paper_hand_arm", HAND_ARM_HEADER)
    lim = ARM_LIMIT
    u.link("base_link", comment="fixed base, world frame (massless root)")
    u.blank()
    u.comment("===== arm: shoulder yaw (z) + shoulder pitch (y) at the base of link 1 =====")
    u.joint("arm_j1", "revolute", "base_link", "arm_shoulder_yaw_link", axis=(0, 0, 1),
            limit=lim["arm_j1"], effort=ARM_EFFORT, velocity=ARM_VELOCITY,
            comment="shoulder yaw about world z")
    u.link("arm_shoulder_yaw_link", comment="massless: shoulder yaw and pitch share one point")
    u.joint("arm_j2", "revolute", "arm_shoulder_yaw_link", "arm_link1", axis=(0, 1, 0),
            limit=lim["arm_j2"], effort=ARM_EFFORT, velocity=ARM_VELOCITY,
            comment="shoulder pitch")
    u.link("arm_link1", ARM_MASS[0], (0, 0, ARM_COM[0]), tensor=ARM_INERTIA[0],
           comment="arm link 1: l=1.300, lg=0.650, m=1.3")
    u.joint("arm_j3", "revolute", "arm_link1", "arm_link2", xyz=(0, 0, ARM_LEN[0]),
            axis=(0, 1, 0), limit=lim["arm_j3"], effort=ARM_EFFORT, velocity=ARM_VELOCITY,
            comment="elbow pitch at the end of link 1")
    u.link("arm_link2", ARM_MASS[1], (0, 0, ARM_COM[1]), tensor=ARM_INERTIA[1],
           comment="arm link 2: l=1.000, lg=0.500, m=1.0")
    u.joint("arm_j4", "revolute", "arm_link2", "arm_wrist_pitch_link", xyz=(0, 0, ARM_LEN[1]),
            axis=(0, 1, 0), limit=lim["arm_j4"], effort=ARM_EFFORT, velocity=ARM_VELOCITY,
            comment="wrist pitch at the end of link 2")
    u.link("arm_wrist_pitch_link", comment="massless: wrist pitch and roll share one point")
    u.joint("arm_j5", "revolute", "arm_wrist_pitch_link", "arm_link3", axis=(0, 0, 1),
            limit=lim["arm_j5"], effort=ARM_EFFORT, velocity=ARM_VELOCITY,
            comment="wrist roll about the axis of link 3")
    u.link("arm_link3", ARM_MASS[2], (0, 0, ARM_COM[2]), tensor=ARM_INERTIA[2],
           comment="arm link 3 = hand/palm: l=0.175, lg=0.0875, m=0.4; fingers mount at z=0.175")

    def finger(i, mount, rpy, twist):
        p = "f%d" % i
        u.blank()
        n = 5 if twist else 4
        u.comment("===== finger %d (%d DOF), base frame F%d at palm point (%s) =====" % (
            i, n, i, vec(mount)))
        j = 1
        parent = "arm_link3"
        xyz, orpy = mount, rpy
        if twist:
            u.joint("%s_j%d" % (p, j), "revolute", parent, "%s_twist_link" % p, xyz=xyz, rpy=orpy,
                    axis=(0, 0, 1), limit=FINGER_LIMIT, effort=FINGER_EFFORT,
                    velocity=FINGER_VELOCITY, comment="finger %d base twist about z_F" % i)
            u.link("%s_twist_link" % p, comment="massless")
            parent, xyz, orpy, j = "%s_twist_link" % p, (0, 0, 0), (0, 0, 0), j + 1
        u.joint("%s_j%d" % (p, j), "revolute", parent, "%s_abd_link" % p, xyz=xyz, rpy=orpy,
                axis=(1, 0, 0), limit=FINGER_ABD_LIMIT, effort=FINGER_EFFORT,
                velocity=FINGER_VELOCITY, comment="finger %d abduction about x_F" % i)
        u.link("%s_abd_link" % p, comment="massless")
        j += 1
        prev = "%s_abd_link" % p
        offset = (0, 0, 0)
        for k in range(3):
            child = "%s_link%d" % (p, k + 1)
            u.joint("%s_j%d" % (p, j), "revolute", prev, child, xyz=offset, axis=(0, 1, 0),
                    limit=FINGER_LIMIT, effort=FINGER_EFFORT, velocity=FINGER_VELOCITY,
                    comment="finger %d flexion %d about y" % (i, k + 1))
            u.link(child, FINGER_MASS[k], (0, 0, FINGER_COM[k]), tensor=FINGER_INERTIA[k],
                   comment="finger link %d: l=%s, lg=%s, m=%s" % (
                       k + 1, fmt(FINGER_LEN[k]), fmt(FINGER_COM[k]), fmt(FINGER_MASS[k])))
            prev, offset, j = child, (0, 0, FINGER_LEN[k]), j + 1
        u.joint("%s_tip_joint" % p, "fixed", prev, "tip%d" % i, xyz=(0, 0, FINGER_LEN[2]),
                comment="fingertip hemisphere centre x_0%d (r = 0.070)" % i)
        u.link("tip%d" % i, comment="massless frame: hemisphere centre, pole along +z")

    finger(1, F1_MOUNT, F1_RPY, True)
    finger(2, F2_MOUNT, F2_RPY, False)
    finger(3, F3_MOUNT, F3_RPY, False)
    return u


# --------------------------------------------------------------------------------------------
# 2. A 7-DOF serial arm with general axes and full inertia tensors (invented numbers)

ARM7_HEADER = """
softgrasp test robot: a 7-DOF serial arm (Panda/KUKA-like proportions, invented numbers).
Exercises: joint origins with non-zero rpy, general unit joint axes (arm7_j3, arm7_j5,
arm7_j6 are not coordinate axes), full inertia tensors with off-diagonal terms given in
inertial frames that are offset and rotated (rpy), a massless fixed `tool` link.
All inertias are those of rotated uniform boxes, so they are physically valid.
"""


def arm7():
    u = Urdf("arm7", ARM7_HEADER)
    u.link("base_link", 4.0, (-0.03, 0.0, 0.06), (0, 0, 0.3),
           rotated_tensor(box_inertia(4.0, 0.20, 0.18, 0.12), axis_angle_matrix((0, 0, 1), 0.2)),
           comment="root (fixed to the world)")
    # (name, parent offset xyz, rpy, axis, mass, com, inertial rpy, box dims, box rotation)
    spec = [
        ("arm7_j1", (0, 0, 0.333), (0, 0, 0), (0, 0, 1), 3.5,
         (0.0, -0.03, -0.07), (0.1, 0, 0), (0.12, 0.14, 0.25), ((1, 0, 0), 0.3)),
        ("arm7_j2", (0, 0, 0), (-math.pi / 2, 0, 0), (0, 0, 1), 3.2,
         (0.0, -0.07, 0.03), (0, 0.2, -0.1), (0.11, 0.24, 0.13), ((0.3, 0.4, 0.866), 0.5)),
        ("arm7_j3", (0, -0.316, 0), (math.pi / 2, 0, 0), normalize((0.6, 0, 0.8)), 2.9,
         (0.04, 0.02, -0.06), (0.05, -0.1, 0.4), (0.10, 0.12, 0.22), ((0, 1, 1), 0.7)),
        ("arm7_j4", (0.0825, 0, 0), (math.pi / 2, 0, 0), (0, 0, 1), 2.6,
         (-0.04, 0.06, 0.02), (0.3, 0.0, 0.2), (0.10, 0.20, 0.10), ((1, 1, 0), -0.4)),
        ("arm7_j5", (-0.0825, 0.384, 0), (-math.pi / 2, 0.1, 0), normalize((0.0, -0.28, 0.96)),
         2.1, (0.0, 0.04, -0.10), (-0.2, 0.1, 0), (0.09, 0.11, 0.24), ((1, -1, 2), 0.9)),
        ("arm7_j6", (0, 0, 0), (math.pi / 2, 0, -0.05), normalize((0.48, 0.6, 0.64)), 1.4,
         (0.05, 0.0, 0.01), (0, 0, 0.6), (0.14, 0.09, 0.09), ((0, 0, 1), 1.1)),
        ("arm7_j7", (0.088, 0, 0), (math.pi / 2, 0, 0), (0, 0, 1), 0.7,
         (0.01, 0.01, 0.07), (0.4, -0.3, 0.2), (0.08, 0.08, 0.06), ((2, 1, 0), 0.35)),
    ]
    parent = "base_link"
    limits = [(-2.9, 2.9), (-1.76, 1.76), (-2.9, 2.9), (-3.07, -0.07), (-2.9, 2.9),
              (-0.02, 3.75), (-2.9, 2.9)]
    for k, (jn, xyz, rpy, axis, m, com, irpy, dims, (raxis, rang)) in enumerate(spec):
        child = "arm7_link%d" % (k + 1)
        u.joint(jn, "revolute", parent, child, xyz=xyz, rpy=rpy, axis=axis, limit=limits[k],
                effort=87.0 if k < 4 else 12.0, velocity=2.5)
        tensor = rotated_tensor(box_inertia(m, *dims), axis_angle_matrix(raxis, rang))
        u.link(child, m, com, irpy, tensor)
        parent = child
    u.joint("arm7_tool_joint", "fixed", parent, "tool", xyz=(0.0, 0.0, 0.107 + 0.1034),
            rpy=(0, 0, -math.pi / 4), comment="tool centre point")
    u.link("tool", comment="massless tool frame")
    return u


# --------------------------------------------------------------------------------------------
# 3. A branching test robot with every supported joint type

MIXED_HEADER = """
softgrasp test robot: a small branching tree exercising every supported joint kind.
- the root link is `my.root-link` (not base_link, and not the first <link> in the file);
- 7 moving joints: revolute (a_j1, a_j4, a_j5), continuous (a_j3, b_j2), prismatic with
  general axes (a_j2, b_j3);
- fixed joints inside a chain: a_fix1 puts `a_sensor` (own offset, rotated inertia) on a_link1,
  so its inertia must be merged into a_link1's body, and the next moving joint a_j2 hangs from
  the fixed child a_sensor; a_fix2 puts the massless frame `a_frame` between a_link3 and a_j4;
  b_fix1 fixes the massless frame `b_mount` to the root;
- massless links: a_frame, b_mount (frames only, fixed), b_link1 (a moving link without mass
  whose child b_link2 has mass), a_tool (end frame);
- branch a is 5 moving joints deep, branch b 2.
"""


def mixed_tree():
    u = Urdf("mixed_tree", MIXED_HEADER)
    r = lambda ax, ang: axis_angle_matrix(ax, ang)
    # links deliberately out of order; the root is not the first link
    u.link("a_link2", 0.8, (0.0, 0.02, 0.12), (0.0, 0.3, 0.0),
           rotated_tensor(box_inertia(0.8, 0.05, 0.06, 0.25), r((1, 0, 1), 0.4)))
    u.link("b_link2", 0.5, (0.03, 0.0, -0.05), (0.2, 0, 0),
           rotated_tensor(box_inertia(0.5, 0.06, 0.15, 0.04), r((0, 1, 0), 0.3)))
    u.link("my.root-link", 5.0, (0, 0, 0.05), (0, 0, 0), box_inertia(5.0, 0.3, 0.3, 0.1),
           comment="the root (fixed base)")
    u.link("a_link1", 1.2, (0.0, 0.0, 0.15), (0, 0, 0), box_inertia(1.2, 0.06, 0.06, 0.3))
    u.link("a_sensor", 0.3, (0.02, -0.01, 0.03), (0.5, -0.2, 0.9),
           rotated_tensor(box_inertia(0.3, 0.08, 0.04, 0.02), r((1, 2, 3), 0.6)),
           comment="fixed to a_link1: offset and rotated inertia to merge")
    u.link("a_link3", 0.6, (0.1, 0.0, 0.0), (0, 0, 0),
           [[4.0e-4, 1.0e-5, -2.0e-5], [1.0e-5, 2.1e-3, 3.0e-5], [-2.0e-5, 3.0e-5, 2.0e-3]])
    u.link("a_frame", comment="massless frame only")
    u.link("a_link4", 0.4, (0.0, 0.0, 0.08), (0.0, 0.0, 0.7),
           rotated_tensor(box_inertia(0.4, 0.04, 0.05, 0.16), r((0, 0, 1), 0.2)))
    u.link("a_link5", 0.2, (0.0, 0.03, 0.04), (0.3, 0.3, 0.3),
           rotated_tensor(box_inertia(0.2, 0.05, 0.05, 0.08), r((1, 0, 0), 0.5)))
    u.link("a_tool", comment="massless end frame")
    u.link("b_mount", comment="massless frame fixed to the root")
    u.link("b_link1", comment="massless moving link; its child b_link2 carries the mass")
    u.blank()
    u.joint("b_fix1", "fixed", "my.root-link", "b_mount", xyz=(-0.1, 0.12, 0.1),
            rpy=(0.3, 0, 1.2))
    u.joint("a_j1", "revolute", "my.root-link", "a_link1", xyz=(0.05, 0.0, 0.1),
            axis=(0, 0, 1), limit=(-3.0, 3.0), effort=50, velocity=3)
    u.joint("a_fix1", "fixed", "a_link1", "a_sensor", xyz=(0.0, 0.03, 0.3),
            rpy=(0.0, 0.4, -0.3))
    u.joint("a_j2", "prismatic", "a_sensor", "a_link2", xyz=(0.01, 0.0, 0.02),
            rpy=(0.1, 0.0, 0.0), axis=normalize((0.36, 0.48, 0.8)), limit=(-0.2, 0.3),
            effort=100, velocity=1)
    u.joint("a_j3", "continuous", "a_link2", "a_link3", xyz=(0.0, 0.0, 0.25),
            rpy=(0.0, -math.pi / 2, 0.0), axis=(0, 1, 0), effort=20, velocity=4)
    u.joint("a_fix2", "fixed", "a_link3", "a_frame", xyz=(0.2, 0.0, 0.0),
            rpy=(math.pi / 2, 0.0, 0.25))
    u.joint("a_j4", "revolute", "a_frame", "a_link4", xyz=(0.0, 0.01, 0.0),
            axis=normalize((1, 1, 0)), limit=(-2.0, 2.0), effort=15, velocity=4)
    u.joint("a_j5", "revolute", "a_link4", "a_link5", xyz=(0.0, 0.0, 0.16),
            rpy=(0.0, 0.2, 0.0), axis=(1, 0, 0), limit=(-2.5, 2.5), effort=8, velocity=5)
    u.joint("a_tool_joint", "fixed", "a_link5", "a_tool", xyz=(0.0, 0.0, 0.08))
    u.joint("b_j2", "continuous", "b_mount", "b_link1", xyz=(0.0, 0.0, 0.05),
            axis=normalize((0, 0.6, 0.8)), effort=20, velocity=4)
    u.joint("b_j3", "prismatic", "b_link1", "b_link2", xyz=(0.0, 0.0, 0.04),
            rpy=(0.0, 0.0, 0.5), axis=normalize((1, -2, 2)), limit=(-0.1, 0.1), effort=60,
            velocity=0.5)
    return u


# --------------------------------------------------------------------------------------------
# 4. A four-fingered hand-arm for a box (our design; shows the method is not tied to N = 3)

FF_ARM_LEN = (0.80, 0.60)            # upper arm, forearm [m]
FF_ARM_MASS = (2.0, 1.2)             # [kg]
FF_ARM_RADIUS = (0.040, 0.035)       # solid-cylinder radii used for the inertias [m]
FF_PALM_DIMS = (0.14, 0.14, 0.03)    # palm plate (x, y, z) [m]; fingers mount on its face z = 0.03
FF_PALM_MASS = 0.3
FF_FINGER_LEN = (0.060, 0.045, 0.035)   # proximal, middle, distal (joint to tip centre) [m]
FF_FINGER_MASS = (0.040, 0.030, 0.030)  # distal mass includes the soft hemisphere
FF_FINGER_RADIUS = (0.010, 0.010, 0.015)  # cylinder radii for the inertias (distal: with tip)
FF_FINGER_COM = (0.030, 0.0225, 0.030)  # along each link's z
FF_DISTAL_BODY_LEN = 0.05            # distal inertia: cylinder r=0.015 enveloping link and tip
FF_TIP_RADIUS = 0.025
FF_MOUNT_RADIUS = 0.055              # finger mounts on the palm face, at (0, -+r) and (-+r, 0)
FF_SPLAY = 0.2                       # outward splay of each finger base about its y_F [rad]
# Finger i: mount on the palm face (palm frame) and yaw of its base frame F_i (x_F toward the
# palm centre). The face each finger reaches at the documented grasp is in brackets.
FF_FINGERS = [
    ((0.0, -FF_MOUNT_RADIUS), math.pi / 2),    # finger 1 [object +x face]
    ((0.0, FF_MOUNT_RADIUS), -math.pi / 2),    # finger 2 [object -x face]
    ((-FF_MOUNT_RADIUS, 0.0), 0.0),            # finger 3 [object +z face]
    ((FF_MOUNT_RADIUS, 0.0), math.pi),         # finger 4 [object -z face]
]
FF_ARM_LIMIT = {"arm_j1": (-3.0, 3.0), "arm_j2": (-2.5, 2.5), "arm_j3": (-2.6, 2.6)}
FF_ARM_EFFORT, FF_ARM_VELOCITY = 80.0, 4.0
FF_ABD_LIMIT = (-0.6, 0.6)
FF_FLEX_LIMIT = (-1.2, 2.2)
FF_FINGER_EFFORT, FF_FINGER_VELOCITY = 5.0, 10.0

FOUR_FINGER_HEADER = """
softgrasp: a four-fingered hand-arm (our design, not from the paper) for grasping a box with
one fingertip on each of four faces. Numbers are invented but plausible; see docs/robots.md §5.

19 DOF, one tree: 3-DOF arm (arm_j1 shoulder yaw, arm_j2 shoulder pitch, arm_j3 elbow pitch),
a palm plate fixed to the forearm, four fingers of 4 DOF (fN_j1 abduction, fN_j2..fN_j4
flexion), joints in the order q = (q_a, q_01, q_02, q_03, q_04).
Every massive link has its axis along its local z from its proximal joint (z = 0); centres of
mass on that axis; inertias of solid cylinders (arm, fingers) and a plate (palm). Links without
<inertial> are massless frames where two joints share a point (shoulder, finger bases).
tip1..tip4: centres x_0i of the fingertip hemispheres (radius 0.025 m), at the distal end of
each last finger link; the hemisphere's pole points along that link's +z.
No damping: the controller supplies it.
"""


def cylinder_inertia(m, radius, length):
    """Principal moments of a uniform solid cylinder with its axis along z."""
    t = m * (3 * radius * radius + length * length) / 12
    return [t, t, m * radius * radius / 2]


def four_finger_hand():
    u = Urdf("four_finger_hand", FOUR_FINGER_HEADER)
    lim = FF_ARM_LIMIT
    arm = dict(effort=FF_ARM_EFFORT, velocity=FF_ARM_VELOCITY)
    u.link("base_link", comment="fixed base, world frame (massless root)")
    u.blank()
    u.comment("===== arm: shoulder yaw (z) + shoulder pitch (y) at one point, elbow pitch (y) =====")
    u.joint("arm_j1", "revolute", "base_link", "arm_shoulder_yaw_link", axis=(0, 0, 1),
            limit=lim["arm_j1"], comment="shoulder yaw about world z", **arm)
    u.link("arm_shoulder_yaw_link", comment="massless: shoulder yaw and pitch share one point")
    u.joint("arm_j2", "revolute", "arm_shoulder_yaw_link", "arm_link1", axis=(0, 1, 0),
            limit=lim["arm_j2"], comment="shoulder pitch", **arm)
    u.link("arm_link1", FF_ARM_MASS[0], (0, 0, FF_ARM_LEN[0] / 2),
           tensor=cylinder_inertia(FF_ARM_MASS[0], FF_ARM_RADIUS[0], FF_ARM_LEN[0]),
           comment="upper arm: l=%s, m=%s, solid cylinder r=%s" % (
               fmt(FF_ARM_LEN[0]), fmt(FF_ARM_MASS[0]), fmt(FF_ARM_RADIUS[0])))
    u.joint("arm_j3", "revolute", "arm_link1", "arm_link2", xyz=(0, 0, FF_ARM_LEN[0]),
            axis=(0, 1, 0), limit=lim["arm_j3"], comment="elbow pitch at the end of link 1",
            **arm)
    u.link("arm_link2", FF_ARM_MASS[1], (0, 0, FF_ARM_LEN[1] / 2),
           tensor=cylinder_inertia(FF_ARM_MASS[1], FF_ARM_RADIUS[1], FF_ARM_LEN[1]),
           comment="forearm: l=%s, m=%s, solid cylinder r=%s" % (
               fmt(FF_ARM_LEN[1]), fmt(FF_ARM_MASS[1]), fmt(FF_ARM_RADIUS[1])))
    u.joint("palm_joint", "fixed", "arm_link2", "palm", xyz=(0, 0, FF_ARM_LEN[1]),
            comment="palm plate fixed to the end of the forearm")
    px, py, pz = FF_PALM_DIMS
    u.link("palm", FF_PALM_MASS, (0, 0, pz / 2), tensor=box_inertia(FF_PALM_MASS, px, py, pz),
           comment="palm: plate %s x %s x %s, m=%s; fingers mount on its face z=%s" % (
               fmt(px), fmt(py), fmt(pz), fmt(FF_PALM_MASS), fmt(pz)))
    for i, ((mx, my), yaw) in enumerate(FF_FINGERS, start=1):
        p = "f%d" % i
        mount = (mx, my, pz)
        u.blank()
        u.comment("===== finger %d (4 DOF), base frame F%d at palm point (%s) =====" % (
            i, i, vec(mount)))
        fing = dict(effort=FF_FINGER_EFFORT, velocity=FF_FINGER_VELOCITY)
        u.joint("%s_j1" % p, "revolute", "palm", "%s_abd_link" % p, xyz=mount,
                rpy=(0.0, -FF_SPLAY, yaw), axis=(1, 0, 0), limit=FF_ABD_LIMIT,
                comment="finger %d abduction about x_F" % i, **fing)
        u.link("%s_abd_link" % p, comment="massless: abduction and flexion 1 share one point")
        prev, offset = "%s_abd_link" % p, (0, 0, 0)
        for k in range(3):
            child = "%s_link%d" % (p, k + 1)
            u.joint("%s_j%d" % (p, k + 2), "revolute", prev, child, xyz=offset, axis=(0, 1, 0),
                    limit=FF_FLEX_LIMIT, comment="finger %d flexion %d about y" % (i, k + 1),
                    **fing)
            m, L = FF_FINGER_MASS[k], FF_FINGER_LEN[k]
            u.link(child, m, (0, 0, FF_FINGER_COM[k]),
                   tensor=cylinder_inertia(m, FF_FINGER_RADIUS[k], L if k < 2 else FF_DISTAL_BODY_LEN),
                   comment="finger link %d: l=%s, lg=%s, m=%s" % (
                       k + 1, fmt(L), fmt(FF_FINGER_COM[k]), fmt(m)))
            prev, offset = child, (0, 0, L)
        u.joint("%s_tip_joint" % p, "fixed", prev, "tip%d" % i, xyz=(0, 0, FF_FINGER_LEN[2]),
                comment="fingertip hemisphere centre x_0%d (r = %s)" % (i, fmt(FF_TIP_RADIUS)))
        u.link("tip%d" % i, comment="massless frame: hemisphere centre, pole along +z")
    return u


ROBOTS = {
    "paper_hand_arm.urdf": paper_hand_arm,
    "arm7.urdf": arm7,
    "mixed_tree.urdf": mixed_tree,
    "four_finger_hand.urdf": four_finger_hand,
}

# --------------------------------------------------------------------------------------------
# checks (URDF parsed back from disk, independent of the writer above)


def parse_floats(s, n):
    v = [float(x) for x in s.split()]
    assert len(v) == n, s
    return v


def load(path):
    """Minimal URDF reader: links (inertial) and joints, as plain dicts."""
    dom = xml.dom.minidom.parse(path)
    robot = dom.documentElement
    links, joints = {}, []
    for el in robot.getElementsByTagName("link"):
        name = el.getAttribute("name")
        inert = None
        ins = el.getElementsByTagName("inertial")
        if ins:
            i = ins[0]
            o = i.getElementsByTagName("origin")
            xyz = parse_floats(o[0].getAttribute("xyz"), 3) if o else [0, 0, 0]
            rpy = parse_floats(o[0].getAttribute("rpy") or "0 0 0", 3) if o else [0, 0, 0]
            m = float(i.getElementsByTagName("mass")[0].getAttribute("value"))
            t = i.getElementsByTagName("inertia")[0]
            g = lambda k: float(t.getAttribute(k))
            I = [[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")],
                 [g("ixz"), g("iyz"), g("izz")]]
            inert = (m, xyz, rpy, I)
        links[name] = inert
    for el in robot.getElementsByTagName("joint"):
        o = el.getElementsByTagName("origin")
        xyz = parse_floats(o[0].getAttribute("xyz") or "0 0 0", 3) if o else [0, 0, 0]
        rpy = parse_floats(o[0].getAttribute("rpy") or "0 0 0", 3) if o else [0, 0, 0]
        a = el.getElementsByTagName("axis")
        axis = parse_floats(a[0].getAttribute("xyz"), 3) if a else [1, 0, 0]
        joints.append({
            "name": el.getAttribute("name"), "type": el.getAttribute("type"),
            "parent": el.getElementsByTagName("parent")[0].getAttribute("link"),
            "child": el.getElementsByTagName("child")[0].getAttribute("link"),
            "xyz": xyz, "rpy": rpy, "axis": axis,
        })
    return links, joints


def sym_eigenvalues(I):
    """Eigenvalues of a symmetric 3x3 (closed form)."""
    p1 = I[0][1] ** 2 + I[0][2] ** 2 + I[1][2] ** 2
    q = (I[0][0] + I[1][1] + I[2][2]) / 3
    if p1 < 1e-30:
        return sorted([I[0][0], I[1][1], I[2][2]])
    p2 = sum((I[k][k] - q) ** 2 for k in range(3)) + 2 * p1
    p = math.sqrt(p2 / 6)
    B = [[(I[i][j] - (q if i == j else 0)) / p for j in range(3)] for i in range(3)]
    detB = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1])
            - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0])
            + B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]))
    r = max(-1.0, min(1.0, detB / 2))
    phi = math.acos(r) / 3
    e1 = q + 2 * p * math.cos(phi)
    e3 = q + 2 * p * math.cos(phi + 2 * math.pi / 3)
    return sorted([e1, 3 * q - e1 - e3, e3])


def check_structure(path):
    links, joints = load(path)
    errors = []
    children = [j["child"] for j in joints]
    roots = [l for l in links if l not in children]
    if len(roots) != 1:
        errors.append("roots: %s" % roots)
    if len(set(children)) != len(children):
        errors.append("a link is the child of two joints")
    for j in joints:
        for k in ("parent", "child"):
            if j[k] not in links:
                errors.append("%s: unknown %s %s" % (j["name"], k, j[k]))
        if j["type"] in ("revolute", "continuous", "prismatic"):
            if abs(math.sqrt(sum(a * a for a in j["axis"])) - 1) > 1e-9:
                errors.append("%s: axis not unit" % j["name"])
    for name, inert in links.items():
        if inert is None:
            continue
        m, _, _, I = inert
        ev = sym_eigenvalues(I)
        if m <= 0 or ev[0] <= 0:
            errors.append("%s: mass or inertia not positive (%g, %s)" % (name, m, ev))
        if ev[0] + ev[1] < ev[2] * (1 - 1e-12):
            errors.append("%s: triangle inequality fails %s" % (name, ev))
    # every moving joint must carry mass somewhere in its subtree
    kids = {}
    for j in joints:
        kids.setdefault(j["parent"], []).append(j["child"])

    def subtree_mass(l):
        m = links[l][0] if links[l] else 0.0
        return m + sum(subtree_mass(c) for c in kids.get(l, []))

    for j in joints:
        if j["type"] != "fixed" and subtree_mass(j["child"]) <= 0:
            errors.append("%s: massless subtree" % j["name"])
    nmov = sum(1 for j in joints if j["type"] != "fixed")
    return links, joints, nmov, errors


# -- forward kinematics of the hand-arm (4x4-free: (R, p) pairs)


def compose(a, b):
    Ra, pa = a
    Rb, pb = b
    return mat_mul(Ra, Rb), [pa[i] + mat_vec(Ra, pb)[i] for i in range(3)]


def fk(links, joints, q):
    """World placement (R, p) of every link; q: dict joint name -> value."""
    by_child = {j["child"]: j for j in joints}
    cache = {}

    def place(l):
        if l in cache:
            return cache[l]
        if l not in by_child:
            cache[l] = ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0.0, 0.0, 0.0])
            return cache[l]
        j = by_child[l]
        X = compose(place(j["parent"]), (rpy_matrix(*j["rpy"]), j["xyz"]))
        v = q.get(j["name"], 0.0)
        if j["type"] in ("revolute", "continuous"):
            X = compose(X, (axis_angle_matrix(j["axis"], v), [0, 0, 0]))
        elif j["type"] == "prismatic":
            X = compose(X, ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [a * v for a in j["axis"]]))
        cache[l] = X
        return X

    return {l: place(l) for l in links}


# The documented grasp (docs/robots.md): joint angles [rad] and the object pose they fit.
# Arm: the palm normal (z of arm_link3) points along world -y, horizontally; fingers wrap the
# prism whose long axis lies along the approach direction. Finger angles found by damped
# least squares (tips 0.060 m outside their faces, i.e. 1 cm deformation), rounded to 1 mrad.
GRASP_Q = {
    "arm_j1": -math.pi / 2, "arm_j2": 0.5, "arm_j3": 1.5, "arm_j4": math.pi / 2 - 2.0,
    "arm_j5": math.pi / 2,
    "f1_j1": 0.0, "f1_j2": 0.0, "f1_j3": -0.205, "f1_j4": 1.097, "f1_j5": 0.733,
    "f2_j1": 0.069, "f2_j2": -0.077, "f2_j3": 1.043, "f2_j4": 0.673,
    "f3_j1": -0.069, "f3_j2": -0.077, "f3_j3": 1.043, "f3_j4": 0.673,
}
# object pose (world) at that grasp: centre of mass and attitude R_WO = I. The object's centre
# is 0.45 m in front of the palm along the palm normal.
GRASP_PALM_TO_OBJECT = 0.45
GRASP_OBJECT_RPY = (0.0, 0.0, 0.0)


# the Table I prism in its own frame: outward unit normals n_f and distances Y_f
_S15, _C15 = math.sin(math.radians(15)), math.cos(math.radians(15))
PRISM_FACES = [((0.0, 0.0, -1.0), 0.092), ((_C15, 0.0, _S15), 0.048), ((-_C15, 0.0, _S15), 0.048)]


PRISM_HALF_LENGTH = 0.30
PRISM_VERTICES_XZ = [(0.0745, -0.0927), (0.0, 0.1855), (-0.0745, -0.0927)]  # object x-z
PRISM_FACE_EDGE = {1: (2, 0), 2: (0, 1), 3: (1, 2)}  # face i spans vertices (a, b)


def check_grasp():
    links, joints = load(os.path.join(HERE, "paper_hand_arm.urdf"))
    X = fk(links, joints, GRASP_Q)
    Rp, pp = X["arm_link3"]
    x = [pp[k] + Rp[k][2] * (PALM_Z + GRASP_PALM_TO_OBJECT) for k in range(3)]
    R = rpy_matrix(*GRASP_OBJECT_RPY)
    print("paper_hand_arm grasp check: object centre (%s), R_WO = rpy(%s), palm normal (%s)"
          % (vec([round(v, 4) for v in x]), vec(GRASP_OBJECT_RPY),
             vec([round(Rp[k][2], 4) for k in range(3)])))
    ok = True
    tips = []
    for i, (n, Y) in enumerate(PRISM_FACES, start=1):
        Rt, p = X["tip%d" % i]
        tips.append(p)
        nW = mat_vec(R, n)
        d = sum(nW[k] * (p[k] - x[k]) for k in range(3)) - Y      # = delta r_i
        pole = [Rt[k][2] for k in range(3)]                        # hemisphere pole (link z)
        cosang = -sum(pole[k] * nW[k] for k in range(3))           # pole . C_iY
        c = [p[k] - d * nW[k] - x[k] for k in range(3)]            # contact-area centre
        cO = mat_vec(mat_t(R), c)
        a, b = PRISM_FACE_EDGE[i]
        (ax, az), (bx, bz) = PRISM_VERTICES_XZ[a], PRISM_VERTICES_XZ[b]
        t = ((cO[0] - ax) * (bx - ax) + (cO[2] - az) * (bz - az)) / ((bx - ax) ** 2 + (bz - az) ** 2)
        inside = 0.0 < t < 1.0 and abs(cO[1]) < PRISM_HALF_LENGTH
        print("  tip%d at (%s): delta_r = %.4f m (deformation %.4f m), hemisphere pole %.1f deg "
              "from C_%dY, contact centre in object frame (%s), %.0f%% along face%s" % (
                  i, vec([round(v, 4) for v in p]), d, TIP_RADIUS - d,
                  math.degrees(math.acos(max(-1, min(1, cosang)))), i,
                  vec([round(v, 4) for v in cO]), 100 * t, "" if inside else " OUTSIDE FACE"))
        if not (0.0 < TIP_RADIUS - d < 0.03 and cosang > 0.5 and inside):
            ok = False
    for i, j in ((0, 1), (1, 2), (0, 2)):
        dist = math.sqrt(sum((tips[i][k] - tips[j][k]) ** 2 for k in range(3)))
        print("  |tip%d - tip%d| = %.4f m" % (i + 1, j + 1, dist))
        ok = ok and dist > 2 * TIP_RADIUS
    return ok


# The documented four-finger grasp (docs/robots.md §5.4). The arm puts the forearm and the palm
# normal horizontal along world +y (yaw pi/2, shoulder pitch atan2(0.6, 0.8), elbow the rest of
# pi/2); all four fingers have the same angles (abduction 0), found by damped least squares with
# each tip centre at distance r - delta from its face on the face's normal through the face
# centre and the hemisphere pole along C_iY, rounded to 1e-6 rad.
FF_SHOULDER_PITCH = math.atan2(0.6, 0.8)
FF_FINGER_GRASP = (0.0, -0.746753, 0.895428, 1.622122)   # fN_j1 (abduction), fN_j2..fN_j4
FF_GRASP_Q = {"arm_j1": math.pi / 2, "arm_j2": FF_SHOULDER_PITCH,
              "arm_j3": math.pi / 2 - FF_SHOULDER_PITCH}
for _i in range(1, 5):
    for _k, _v in enumerate(FF_FINGER_GRASP):
        FF_GRASP_Q["f%d_j%d" % (_i, _k + 1)] = _v
# the box: uniform density, edges along the object axes, centre of mass at its centre
FF_BOX_DIMS = (0.10, 0.06, 0.10)      # x, y, z [m]
FF_BOX_MASS = 0.1                     # [kg]
FF_BOX_POS = (0.0, 1.19, 0.64)        # object centre of mass at the grasp (world) [m]
FF_BOX_RPY = (0.0, 0.0, 0.0)          # attitude R = I
# fingertip material law f = k (r - delta_r)^2 (eq. 9): with f_d = 3.2 N the deformation is
# sqrt(f_d / k) = 4 mm (16 % of r), so each tip centre sits r - 0.004 = 0.021 m from its face.
FF_TIP_K = 2.0e5                      # [N/m^2]
FF_FD = 3.2                           # [N]
# finger i -> outward face normal n_f (object frame) and the contact-area centre in the face's
# tangential coordinates (X, Z) = (t_X . p_O, t_Z . p_O), t_X and t_Z as in softgrasp-contact
# (t_X: the object axis least aligned with n_f, first on ties; t_Z = n_f x t_X)
FF_GRASP_FACES = {1: ((1, 0, 0), (0.0, 0.0)), 2: ((-1, 0, 0), (0.0, 0.0)),
                  3: ((0, 0, 1), (0.0, 0.0)), 4: ((0, 0, -1), (0.0, 0.0))}


def face_tangents(n):
    axis = 0
    for k in (1, 2):
        if abs(n[k]) < abs(n[axis]) - 1e-12:
            axis = k
    e = [1.0 if k == axis else 0.0 for k in range(3)]
    d = sum(n[k] * e[k] for k in range(3))
    tx = normalize([e[k] - d * n[k] for k in range(3)])
    tz = [n[1] * tx[2] - n[2] * tx[1], n[2] * tx[0] - n[0] * tx[2], n[0] * tx[1] - n[1] * tx[0]]
    return tx, tz


def point_box_distance(p, centre, half):
    """Distance from a world point to an axis-aligned box (negative inside)."""
    d = [abs(p[k] - centre[k]) - half[k] for k in range(3)]
    out = math.sqrt(sum(max(x, 0.0) ** 2 for x in d))
    return out if out > 0 else max(d)


def check_four_finger_grasp():
    links, joints = load(os.path.join(HERE, "four_finger_hand.urdf"))
    moving = [j["name"] for j in joints if j["type"] != "fixed"]
    X = fk(links, joints, FF_GRASP_Q)
    x = list(FF_BOX_POS)
    R = rpy_matrix(*FF_BOX_RPY)
    half = [a / 2 for a in FF_BOX_DIMS]
    delta = math.sqrt(FF_FD / FF_TIP_K)
    dr_goal = FF_TIP_RADIUS - delta
    print("four_finger_hand grasp check: box %s m, centre (%s), R_WO = rpy(%s); "
          "k = %g N/m^2, f_d = %g N: deformation %.4f m, tip-to-face goal %.4f m" % (
              "x".join(fmt(a) for a in FF_BOX_DIMS), vec(x), vec(FF_BOX_RPY), FF_TIP_K, FF_FD,
              delta, dr_goal))
    ok = True
    tips = []
    for i, (n, XZ) in sorted(FF_GRASP_FACES.items()):
        Rt, p = X["tip%d" % i]
        tips.append(p)
        Y = sum(abs(n[k]) * half[k] for k in range(3))
        nW = mat_vec(R, n)
        d = sum(nW[k] * (p[k] - x[k]) for k in range(3)) - Y       # delta r_i
        cosang = -sum(Rt[k][2] * nW[k] for k in range(3))          # pole . C_iY
        cO = mat_vec(mat_t(R), [p[k] - d * nW[k] - x[k] for k in range(3)])
        tx, tz = face_tangents(n)
        cX = sum(tx[k] * cO[k] for k in range(3))
        cZ = sum(tz[k] * cO[k] for k in range(3))
        hX = sum(abs(tx[k]) * half[k] for k in range(3))
        hZ = sum(abs(tz[k]) * half[k] for k in range(3))
        margin = min(hX - abs(cX), hZ - abs(cZ))
        # tip Jacobian w.r.t. the finger's own joints (central differences), singular values
        cols = []
        for k in range(1, 5):
            qp, qm = dict(FF_GRASP_Q), dict(FF_GRASP_Q)
            qp["f%d_j%d" % (i, k)] += 1e-6
            qm["f%d_j%d" % (i, k)] -= 1e-6
            pp, pm = fk(links, joints, qp)["tip%d" % i][1], fk(links, joints, qm)["tip%d" % i][1]
            cols.append([(pp[a] - pm[a]) / 2e-6 for a in range(3)])
        JJt = [[sum(c[a] * c[b] for c in cols) for b in range(3)] for a in range(3)]
        sv = [math.sqrt(max(e, 0.0)) for e in sorted(sym_eigenvalues(JJt), reverse=True)]
        # finger links (capsules) against the box: links 1, 2 and link 3 up to the tip centre
        pts = [X["f%d_link%d" % (i, k)][1] for k in (1, 2, 3)] + [p]
        clear = []
        for k in range(3):
            a, b = pts[k], pts[k + 1]
            dist = min(point_box_distance([a[c] + s / 100.0 * (b[c] - a[c]) for c in range(3)],
                                          x, half) for s in range(101))
            clear.append(dist - FF_FINGER_RADIUS[k])
        print("  tip%d at (%s): face n_f = (%s), delta_r = %.6f m (deformation %.6f m), pole "
              "%.3f deg from C_%dY, contact centre (X, Z) = (%.6f, %.6f), %.3f m from the "
              "nearest edge; finger Jacobian singular values (%s); link clearances (%s) m" % (
                  i, vec([round(v, 6) for v in p]), vec(n), d, FF_TIP_RADIUS - d,
                  math.degrees(math.acos(max(-1, min(1, cosang)))), i, cX, cZ, margin,
                  ", ".join("%.4f" % v for v in sv), ", ".join("%.4f" % v for v in clear)))
        if not (abs(d - dr_goal) < 1e-5 and abs(cX - XZ[0]) < 1e-5 and abs(cZ - XZ[1]) < 1e-5
                and cosang > math.cos(math.radians(1.0)) and margin > 0.02 and sv[2] > 0.02
                and min(clear) > 0.0):
            ok = False
    for a in range(4):
        for b in range(a + 1, 4):
            dist = math.sqrt(sum((tips[a][k] - tips[b][k]) ** 2 for k in range(3)))
            ok = ok and dist > 2 * FF_TIP_RADIUS
    print("  tips at least %.4f m apart (2r = %g)" % (min(
        math.sqrt(sum((tips[a][k] - tips[b][k]) ** 2 for k in range(3)))
        for a in range(4) for b in range(a + 1, 4)), 2 * FF_TIP_RADIUS))
    # no two joint axes on one line
    by_name = {j["name"]: j for j in joints}
    lines = []
    for name in moving:
        j = by_name[name]
        Rj, pj = compose(X[j["parent"]], (rpy_matrix(*j["rpy"]), j["xyz"]))
        lines.append((name, pj, normalize(mat_vec(Rj, j["axis"]))))
    closest = (float("inf"), None, None)
    for a in range(len(lines)):
        for b in range(a + 1, len(lines)):
            (na, pa, da), (nb, pb, db) = lines[a], lines[b]
            cr = [da[1] * db[2] - da[2] * db[1], da[2] * db[0] - da[0] * db[2],
                  da[0] * db[1] - da[1] * db[0]]
            if math.sqrt(sum(c * c for c in cr)) > 1e-9:
                continue                                           # not parallel
            w = [pb[k] - pa[k] for k in range(3)]
            t = sum(w[k] * da[k] for k in range(3))
            dist = math.sqrt(sum((w[k] - t * da[k]) ** 2 for k in range(3)))
            if dist < closest[0]:
                closest = (dist, na, nb)
    print("  closest parallel joint axes: %s and %s, %.4f m apart" % (
        closest[1], closest[2], closest[0]))
    ok = ok and closest[0] > 1e-6
    return ok


def main(argv):
    for name, build in ROBOTS.items():
        with open(os.path.join(HERE, name), "w") as f:
            f.write(build().text())
    if "--check" not in argv:
        return 0
    status = 0
    for name in ROBOTS:
        links, joints, nmov, errors = check_structure(os.path.join(HERE, name))
        print("%-20s links %2d, joints %2d, moving %2d: %s" % (
            name, len(links), len(joints), nmov, "ok" if not errors else "; ".join(errors)))
        status |= bool(errors)
    if not check_grasp():
        print("grasp check FAILED")
        status = 1
    if not check_four_finger_grasp():
        print("four-finger grasp check FAILED")
        status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
