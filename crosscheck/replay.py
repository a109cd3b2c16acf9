#!/usr/bin/env python3
"""Replay pcagrasp trials in PyBullet and write its verdicts beside rapier's.

Input: a folder written by `pcagrasp experiment CONFIG --export-trials DIR` (layout in
src/experiment/export.rs; one `trials/*/trial.json` per trial, schema
`pcagrasp.trial_export/2`). For each trial this script builds the same scene in PyBullet
(table box with top z = 0, the object's convex pieces as one compound body with rapier's
mass, centre of mass and principal inertia, the gripper URDF with its palm held by a moving
fixed constraint whose force is capped at the export's `arm_max_force_n` (rapier's arm
servo, crosscheck/README.md says what differs) and no gravity on its links, the same pair
frictions) and runs the same protocol (README, "Physics trial protocol"):

  settle -> pre-grasp check -> approach (exported mocap poses) -> close (the emulated
  single actuator: both fingers track one target lowered at the closing speed but never
  below mean(q) - F/k) -> lift (exported poses) -> hold -> shake (exported poses) -> judge
  (same success rule). Like the trial, lift, hold and shake end once the object has left the
  slip limits: its centre of mass at least `max_slip_m` from where it was held at the end of
  closing (palm frame), or turned at least `max_slip_angle_rad` in the hand since then;
  `slipped` if both fingers still hold it, `dropped` if not.

Output: `pybullet_outcome.json` in each trial folder, `DIR/verdicts.csv` (one row per trial,
both verdicts), and the agreement on stdout.

Usage: python replay.py DIR [--only SUBSTRING] [--gui]
"""

import argparse
import csv
import json
import math
import os
import sys

import pybullet as pb

SCHEMA = "pcagrasp.trial_export/2"
# A finger "touches" the object when a contact point is at most this far apart, metres.
# rapier counts a contact active from its (small) prediction distance; 1 mm is of that order.
TOUCH_DISTANCE_M = 1e-3


# ---------------------------------------------------------------- small pose algebra
def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def qinv(q):
    return (-q[0], -q[1], -q[2], q[3])


def qrot(q, v):
    x, y, z, w = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), qinv(q))
    return (x, y, z)


def compose(a, b):
    """(pos, quat) a * b."""
    p = qrot(a[1], b[0])
    return ((a[0][0] + p[0], a[0][1] + p[1], a[0][2] + p[2]), qmul(a[1], b[1]))


def inverse(a):
    qi = qinv(a[1])
    p = qrot(qi, a[0])
    return ((-p[0], -p[1], -p[2]), qi)


def pose7(v):
    return ((v[0], v[1], v[2]), (v[3], v[4], v[5], v[6]))


def norm(v):
    return math.sqrt(sum(c * c for c in v))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def quat_angle(q):
    w = max(-1.0, min(1.0, abs(q[3])))
    return 2.0 * math.acos(w)


# ---------------------------------------------------------------- the scene
def object_urdf(root, o):
    """Writes (once) and returns the object's URDF beside its convex pieces."""
    m = o["mass"]
    folder = os.path.join(root, os.path.dirname(o["convex_objs"][0]))
    path = os.path.join(folder, "object_pybullet.urdf")
    rpy = pb.getEulerFromQuaternion(m["principal_frame_in_body_xyzw"])
    i = m["principal_inertia_kg_m2"]
    lines = [
        '<?xml version="1.0"?>',
        f'<robot name="{o["name"]}"><link name="body">',
        '<inertial><origin xyz="%r %r %r" rpy="%r %r %r"/>' % (*m["com_in_body_m"], *rpy),
        f'<mass value="{m["mass_kg"]!r}"/>',
        f'<inertia ixx="{i[0]!r}" iyy="{i[1]!r}" izz="{i[2]!r}" ixy="0" ixz="0" iyz="0"/></inertial>',
    ]
    for f in o["convex_objs"]:
        mesh = os.path.abspath(os.path.join(root, f))
        lines.append(f'<collision><geometry><mesh filename="{mesh}"/></geometry></collision>')
    lines.append("</link></robot>\n")
    text = "\n".join(lines)
    try:
        with open(path) as fh:
            if fh.read() == text:
                return path
    except OSError:
        pass
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)
    return path


class Scene:
    def __init__(self, root, t, gui=False, pad_torsion=True):
        self.t = t
        self.pad_torsion = pad_torsion
        self.cid = pb.connect(pb.GUI if gui else pb.DIRECT)
        c = self.cid
        w = t["world"]
        pb.setGravity(*w["gravity_m_s2"], physicsClientId=c)
        pb.setTimeStep(w["dt_s"], physicsClientId=c)
        # PyBullet caches loaded files by name across connections: every object has its
        # own convex_NNN.obj, so caching would hand one object the previous one's pieces.
        pb.setPhysicsEngineParameter(enableFileCaching=0, physicsClientId=c)
        fr = t["friction"]
        # PyBullet multiplies the two lateral coefficients; rapier takes the minimum. With the
        # object at 1.0 each pair gets exactly rapier's effective coefficient. Its spinning
        # friction stays Bullet's 0: Bullet combines spinning friction as
        # spin_a * mu_b + spin_b * mu_a (btManifoldResult), a length (torque per newton of
        # normal force at each contact point), so a 1.0 there gave every contact of the
        # object 0.5 m of torsional lever (10 N m per pad at 20 N, μ 0.5).
        table_shape = pb.createCollisionShape(
            pb.GEOM_BOX, halfExtents=w["table_half_extents_m"], physicsClientId=c
        )
        self.table = pb.createMultiBody(
            0.0, table_shape, basePosition=w["table_centre_m"], physicsClientId=c
        )
        pb.changeDynamics(self.table, -1, lateralFriction=fr["table_object"], physicsClientId=c)

        o = t["object"]
        body = pose7(o["world_from_body"])
        # One URDF link with a <collision> per convex piece: PyBullet builds the compound
        # from it (createCollisionShapeArray mixed up meshes of different files here) and
        # takes rapier's mass, centre of mass and principal inertia from <inertial>.
        self.object = pb.loadURDF(
            object_urdf(root, o), basePosition=body[0], baseOrientation=body[1],
            flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c,
        )
        pb.changeDynamics(
            self.object, -1, lateralFriction=1.0, spinningFriction=0.0, physicsClientId=c
        )
        self.gripper = None
        self.steps = 0
        self.max_penetration_m = 0.0
        self.max_finger_penetration_m = 0.0
        self.max_finger_force_n = 0.0

    def step(self):
        if self.gripper is not None:
            self._cancel_gripper_gravity()
        pb.stepSimulation(physicsClientId=self.cid)
        self.steps += 1
        pos, orn = pb.getBasePositionAndOrientation(self.object, physicsClientId=self.cid)
        v, wv = pb.getBaseVelocity(self.object, physicsClientId=self.cid)
        if not all(math.isfinite(x) for x in (*pos, *orn, *v, *wv)):
            raise FloatingPointError("non-finite object state")
        for cp in pb.getContactPoints(bodyA=self.object, physicsClientId=self.cid):
            depth = -cp[8]
            self.max_penetration_m = max(self.max_penetration_m, depth)
            if self.gripper is not None and cp[2] == self.gripper and cp[4] in self.finger_links:
                self.max_finger_penetration_m = max(self.max_finger_penetration_m, depth)

    # ------------------------------------------------------------ object
    def com(self):
        return pb.getBasePositionAndOrientation(self.object, physicsClientId=self.cid)[0]

    def object_com_pose(self):
        return pb.getBasePositionAndOrientation(self.object, physicsClientId=self.cid)

    def point_speed(self, radius):
        v, w = pb.getBaseVelocity(self.object, physicsClientId=self.cid)
        return norm(v) + norm(w) * radius

    # ------------------------------------------------------------ gripper
    def insert_gripper(self, root, world_from_palm, q_open):
        t = self.t
        g = t["gripper"]
        c = self.cid
        urdf = os.path.join(root, t["gripper_urdf"])
        # loadURDF places the base link frame; PyBullet then reports the base's inertial frame.
        self.gripper = pb.loadURDF(
            urdf,
            basePosition=world_from_palm[0],
            baseOrientation=world_from_palm[1],
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        info = pb.getDynamicsInfo(self.gripper, -1, physicsClientId=c)
        self.palm_from_com = (tuple(info[3]), tuple(info[4]))
        names = {}
        for j in range(pb.getNumJoints(self.gripper, physicsClientId=c)):
            ji = pb.getJointInfo(self.gripper, j, physicsClientId=c)
            names[ji[1].decode()] = j
        self.joints = [names[n] for n in g["finger_joints"]]
        self.finger_links = set(self.joints)  # PyBullet: link index = joint index
        self.link_masses = {-1: info[0]}
        mu = t["friction"]["finger_object"]
        # Torsional friction mu h/2 at each pad contact (h = pad height; a length: torque
        # limit per newton of normal force, combined with the object's lateral 1.0 into
        # exactly mu h/2): the torque a contact patch carries with its load at the pad's
        # ends, as rapier's manifold carries it (its twist limit is mu * sum(N_k d_k) over
        # manifold points at the pad's corners, d_k up to h/sqrt(2) from their centre).
        # Bullet's own manifolds hold 1-3 points close together on the pads and carry
        # almost no torque about the closing axis. --no-pad-torsion leaves them so
        # (crosscheck/README.md, "Torsion at the pads").
        spin = mu * g["finger_pad_height_m"] / 2.0 if self.pad_torsion else 0.0
        for k, j in enumerate(self.joints):
            pb.changeDynamics(self.gripper, j, mass=g["finger_mass_kg"][k], physicsClientId=c)
        for j in range(-1, pb.getNumJoints(self.gripper, physicsClientId=c)):
            self.link_masses[j] = pb.getDynamicsInfo(self.gripper, j, physicsClientId=c)[0]
            pb.changeDynamics(
                self.gripper, j, lateralFriction=mu, spinningFriction=spin, physicsClientId=c
            )
        for j in self.joints:
            pb.setJointMotorControl2(
                self.gripper, j, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=c
            )
            pb.resetJointState(self.gripper, j, q_open, physicsClientId=c)
        com = compose(world_from_palm, self.palm_from_com)
        self.weld = pb.createConstraint(
            self.gripper, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], com[0],
            childFrameOrientation=com[1], physicsClientId=c,
        )
        # rapier's arm servo is a spring-damper on each axis capped at arm_max_force_n (and
        # arm_max_torque_n_m about each axis); PyBullet's fixed constraint is rigid and takes
        # one cap for all its rows: the force cap, which bounds the palm's push.
        self.arm_max_force_n = g["arm_max_force_n"]
        pb.changeConstraint(self.weld, maxForce=self.arm_max_force_n, physicsClientId=c)

    def _cancel_gripper_gravity(self):
        g = self.t["world"]["gravity_m_s2"]
        for j, m in self.link_masses.items():
            if j == -1:
                pos = pb.getBasePositionAndOrientation(self.gripper, physicsClientId=self.cid)[0]
            else:
                pos = pb.getLinkState(self.gripper, j, physicsClientId=self.cid)[0]
            pb.applyExternalForce(
                self.gripper, j, [-m * g[0], -m * g[1], -m * g[2]], pos, pb.WORLD_FRAME,
                physicsClientId=self.cid,
            )

    def drive_palm(self, world_from_palm):
        com = compose(world_from_palm, self.palm_from_com)
        pb.changeConstraint(
            self.weld, jointChildPivot=com[0], jointChildFrameOrientation=com[1],
            maxForce=self.arm_max_force_n, physicsClientId=self.cid,
        )

    def world_from_palm(self):
        com = pb.getBasePositionAndOrientation(self.gripper, physicsClientId=self.cid)
        return compose(com, inverse(self.palm_from_com))

    def finger_q(self):
        return [pb.getJointState(self.gripper, j, physicsClientId=self.cid)[0] for j in self.joints]

    def gap(self):
        q = self.finger_q()
        return max(q[0] + q[1], 0.0)

    def drive_fingers(self, target_q):
        """rapier's force-based position motor F = k (q* - q) - c v, capped, solved
        implicitly. An explicit PD at k = 5 kN/m on 0.1 kg fingers (omega dt = 0.93 at 240 Hz)
        rings, so PyBullet's implicit velocity motor stands in: target speed k (q* - q) / c
        (where the PD's force vanishes) and force cap |k (q* - q)| (the spring force, so a
        stalled finger pushes with what the PD would), at most the motor cap."""
        g = self.t["gripper"]
        k, c, cap = g["motor_stiffness_n_m"], g["motor_damping_n_s_m"], g["motor_max_force_n"]
        for j, q in zip(self.joints, self.finger_q()):
            spring = k * (target_q - q)
            pb.setJointMotorControl2(
                self.gripper, j, pb.VELOCITY_CONTROL, targetVelocity=spring / c,
                force=min(cap, abs(spring)), physicsClientId=self.cid,
            )

    def finger_contacts(self):
        touching, force = [False, False], [0.0, 0.0]
        for k, j in enumerate(self.joints):
            for cp in pb.getContactPoints(
                bodyA=self.object, bodyB=self.gripper, linkIndexB=j, physicsClientId=self.cid
            ):
                if cp[8] <= TOUCH_DISTANCE_M:
                    touching[k] = True
                force[k] += cp[9]
        return touching, force

    def pregrasp_collision(self):
        for other, what in ((self.table, "table"), (self.object, "object")):
            pts = pb.getClosestPoints(self.gripper, other, 0.0, physicsClientId=self.cid)
            if any(p[8] <= 0.0 for p in pts):
                return what
        return None

    def palm_from_body_com(self):
        return compose(inverse(self.world_from_palm()), self.object_com_pose())

    def com_in_palm(self):
        return self.palm_from_body_com()[0]


# ---------------------------------------------------------------- the protocol
def replay(root, t, gui=False, pad_torsion=True):
    out = {"status": None, "reason": "", "fall_off_phase": None, "left_limits_phase": None}
    s = t["schedule"]
    if s is None:
        out["status"] = "refused"
        return out
    if t["trial_params"].get("guarded_approach"):
        # The guarded approach stops the palm at the first contact and lifts from there;
        # this replay drives the exported poses only, so it would judge another trial.
        out["status"] = "not_replayed"
        out["reason"] = "trial_params.guarded_approach is true: not replayed"
        return out
    sc = Scene(root, t, gui, pad_torsion)
    try:
        return run(sc, root, t, s, out)
    except FloatingPointError as e:
        out["status"] = "non_finite"
        out["reason"] = str(e)
        return out
    finally:
        pb.disconnect(physicsClientId=sc.cid)


def run(sc, root, t, s, out):
    g = t["gripper"]
    rule = t["success_rule"]
    window = s["settle_window_steps"]
    # 1. Settle.
    calm, settled = 0, False
    for _ in range(s["max_settle_steps"]):
        sc.step()
        calm = calm + 1 if sc.point_speed(s["settle_radius_m"]) < s["settle_speed_m_s"] else 0
        if calm >= window:
            settled = True
            break
    out["settled"] = settled
    rest_com_z = sc.com()[2]

    # 2. Pre-grasp.
    q_open = s["pregrasp_opening_m"] / 2.0
    sc.insert_gripper(root, pose7(s["world_from_palm_pregrasp"]), q_open)
    hit = sc.pregrasp_collision()
    if hit:
        out["status"] = "unreachable"
        out["reason"] = f"at the pre-grasp pose the gripper touches the {hit}"
        return out

    # 3. Approach: fingers held open.
    for p in s["approach"]:
        sc.drive_palm(pose7(p))
        sc.drive_fingers(q_open)
        sc.step()

    # 4. Close.
    force, speed, k = g["squeeze_force_n"], g["closing_speed_m_s"], g["motor_stiffness_n_m"]
    dt = t["world"]["dt_s"]
    target = q_open
    at_limit = False
    gaps, recent = [], []

    def squeeze():
        nonlocal target, at_limit
        q = sc.finger_q()
        floor = 0.5 * (q[0] + q[1]) - force / k
        nxt = target - speed * dt
        at_limit = nxt <= floor
        target = max(nxt, floor)
        sc.drive_fingers(target)

    close_steps = 0
    for i in range(s["max_close_steps"]):
        squeeze()
        sc.step()
        close_steps += 1
        recent.append(sc.finger_contacts()[1])
        recent = recent[-window:]
        gap = sc.gap()
        gaps.append(gap)
        gaps = gaps[-(window + 1):]
        shut = gap < s["shut_gap_m"]
        still = len(gaps) == window + 1 and abs(gaps[0] - gap) < s["stall_gap_change_m"]
        if shut or (i >= window and still and at_limit):
            break
    touching, _ = sc.finger_contacts()
    closed_pose = sc.palm_from_body_com()
    closed_com = closed_pose[0]
    closed_touched = touching[0] or touching[1]
    out["closed_gap_m"] = sc.gap()
    out["close_time_s"] = close_steps * dt
    out["grip_force_n"] = [sum(f[k] for f in recent) / max(len(recent), 1) for k in range(2)]

    # 5. Lift, hold, shake, each ending once the object has left the slip limits
    # (sim::trial, Carry::step): its centre of mass at least max_slip_m from where it was
    # held at the end of closing (palm frame), or turned at least max_slip_angle_rad in the
    # hand since then.
    lost_at = None
    left_limits_at = None
    phase_steps = 0

    def carry(p, phase):
        nonlocal lost_at, left_limits_at, phase_steps
        sc.drive_palm(pose7(p))
        squeeze()
        sc.step()
        phase_steps += 1
        tch, f = sc.finger_contacts()
        sc.max_finger_force_n = max(sc.max_finger_force_n, *f)
        if tch[0] or tch[1]:
            lost_at = None
        elif lost_at is None:
            lost_at = (phase_steps * dt, phase)
        pose = sc.palm_from_body_com()
        away = norm(sub(pose[0], closed_com))
        turned = quat_angle(qmul(pose[1], qinv(closed_pose[1])))
        if away >= rule["max_slip_m"] or turned >= rule["max_slip_angle_rad"]:
            left_limits_at = (phase_steps * dt, phase)
        return left_limits_at is not None

    ended = False
    for p in s["lift"]:
        if ended := carry(p, "lift"):
            break
    if not ended:
        for _ in range(s["hold_steps"]):
            if ended := carry(s["lift"][-1], "hold"):
                break
        out["slip_after_hold_m"] = norm(sub(sc.com_in_palm(), closed_com))
    if not ended:
        for p in s["shake"]:
            if ended := carry(p, "shake"):
                break

    # 6. Judge (TrialOutcome::judge).
    touching, _ = sc.finger_contacts()
    end_pose = sc.palm_from_body_com()
    gap = sc.gap()
    rise = sc.com()[2] - rest_com_z
    slip = norm(sub(end_pose[0], closed_com))
    angle = quat_angle(qmul(end_pose[1], qinv(closed_pose[1])))
    out.update(
        fingers_touching=touching, final_gap_m=gap, rise_m=rise, slip_m=slip,
        slip_angle_rad=angle, max_penetration_m=sc.max_penetration_m,
        max_finger_penetration_m=sc.max_finger_penetration_m,
        max_carry_finger_force_n=sc.max_finger_force_n, steps=sc.steps,
    )
    why = []
    if not (touching[0] and touching[1]):
        why.append(f"fingers touching {touching}")
    if gap <= rule["min_gap_m"]:
        why.append(f"fingers shut (gap {gap:.4f} m)")
    if left_limits_at:
        out["left_limits_time_s"], out["left_limits_phase"] = left_limits_at
    if not why and left_limits_at:
        slips = []
        if slip >= rule["max_slip_m"]:
            slips.append(f"slip {slip:.4f} m")
        if angle >= rule["max_slip_angle_rad"]:
            slips.append(f"turned {math.degrees(angle):.1f} deg")
        out["status"] = "slipped"
        out["reason"] = (f"{', '.join(slips)} in the {left_limits_at[1]} at {left_limits_at[0]:.3f} s "
                         "after the start of the lift, the trial ended there")
        return out
    if rise < rule["min_rise_m"]:
        why.append(f"rose {rise:.4f} m")
    if not why:
        out["status"] = "success"
        return out
    out["status"] = "dropped"
    out["reason"] = ", ".join(why)
    if closed_touched and not (touching[0] or touching[1]) and lost_at:
        out["fall_off_time_s"], out["fall_off_phase"] = lost_at
        if ended:
            out["reason"] = (f"fell out of the grip in the {lost_at[1]} at {lost_at[0]:.3f} s "
                             f"after the start of the lift: {out['reason']}")
    return out


# ---------------------------------------------------------------- driver
def torsion_figures(t):
    """The gravity torque on the object at rest about the grasp's closing axis through the
    grasp position, and the most two square pads of side h (the pad height) can carry about
    that axis at the squeeze F and the pair friction mu: 2 mu F h/sqrt(2), all their load at
    the corners (a uniform pressure carries 0.38 h instead of 0.71 h per newton), N m."""
    o, g = t["object"], t["gripper"]
    com = compose(pose7(o["world_from_body"]), (tuple(o["mass"]["com_in_body_m"]), (0.0, 0.0, 0.0, 1.0)))[0]
    weight = [o["mass"]["mass_kg"] * x for x in t["world"]["gravity_m_s2"]]
    r = sub(com, t["grasp"]["position"])
    torque = (r[1] * weight[2] - r[2] * weight[1], r[2] * weight[0] - r[0] * weight[2],
              r[0] * weight[1] - r[1] * weight[0])
    tau = abs(sum(a * b for a, b in zip(torque, t["grasp"]["closing"])))
    cap = 2.0 * t["friction"]["finger_object"] * g["squeeze_force_n"] * g["finger_pad_height_m"] / math.sqrt(2.0)
    return tau, cap


def likely_reason(t, res):
    """A one-line reason for a disagreement, from what each simulator measured. Heuristic:
    a reason it names is a fact measured in this trial; "not explained" says so."""
    r = t["rapier_outcome"]
    g = t["gripper"]
    pen = (r.get("max_finger_penetration_m") or 0.0) * 1000.0
    force = max(r.get("grip_force_n") or [0.0])
    if pen >= 10.0:
        return f"rapier unreliable: a finger sank {pen:.0f} mm into the object (tunnelling)"
    if force > 1.1 * g["squeeze_force_n"]:
        return f"rapier unreliable: grip force {force:.0f} N over the {g['squeeze_force_n']:.0f} N squeeze"
    if r.get("grip_force_n") and max(r["grip_force_n"]) < 1.0:
        return "rapier: no finger force at the end of closing (the pads closed beside the object)"
    if r["status"] == "unreachable" or res["status"] == "unreachable":
        return f"{'rapier' if r['status'] == 'unreachable' else 'PyBullet'} finds the gripper touching at the pre-grasp pose: {r.get('reason') or res.get('reason')}"
    lost = (r.get("fall_off_phase") or r.get("left_limits_phase") or res.get("fall_off_phase")
            or res.get("left_limits_phase") or "-")
    slip_r, slip_p = r.get("slip_m"), res.get("slip_m")
    def mm(x):
        return "-" if x is None else f"{1000 * x:.0f} mm"
    tau, cap = torsion_figures(t)
    turn = abs(math.degrees(r.get("rotation_about_closing_rad") or 0.0))
    if r["status"] != "success" and turn >= 20.0:
        verdict = "over what the pads can carry: it must turn, rapier right" if tau > cap else "within what the pads carry"
        return (f"rapier turned {turn:.0f} deg about the closing axis; gravity torque {tau:.2f} N m, "
                f"pads carry at most {cap:.2f} ({verdict}); slip {mm(slip_r)} vs {mm(slip_p)} (PyBullet)")
    return (f"not explained: lost in {lost}; slip {mm(slip_r)} (rapier) vs {mm(slip_p)} (PyBullet); "
            f"gravity torque {tau:.2f} N m (pads carry at most {cap:.2f})")


VERDICTS = ("success", "dropped", "slipped", "unreachable", "refused")
# Every field of trial.json the replay reads (a missing one stops it, naming the field).
REQUIRED = {
    "world": ("gravity_m_s2", "dt_s", "table_half_extents_m", "table_centre_m"),
    "friction": ("table_object", "finger_object"),
    "gripper": ("finger_joints", "finger_mass_kg", "finger_pad_height_m", "max_opening_m",
                "squeeze_force_n", "closing_speed_m_s", "motor_stiffness_n_m",
                "motor_damping_n_s_m", "motor_max_force_n", "arm_max_force_n"),
    "schedule": ("world_from_palm_pregrasp", "pregrasp_opening_m", "settle_speed_m_s",
                 "settle_radius_m", "settle_window_steps", "max_settle_steps", "approach",
                 "max_close_steps", "stall_gap_change_m", "shut_gap_m", "lift", "hold_steps",
                 "shake"),
    "success_rule": ("min_gap_m", "min_rise_m", "max_slip_m", "max_slip_angle_rad"),
    "trial_params": ("guarded_approach",),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="folder written by --export-trials")
    ap.add_argument("--only", default="", help="replay only trial folders containing this")
    ap.add_argument("--gui", action="store_true", help="watch in the PyBullet GUI")
    ap.add_argument("--no-pad-torsion", action="store_true",
                    help="no torsional friction mu*h/2 at the pads (PyBullet's own contacts only)")
    ap.add_argument("--verdicts", default="verdicts.csv",
                    help="file name of the verdict table in DIR (default verdicts.csv)")
    a = ap.parse_args()
    root = a.dir
    manifest = os.path.join(root, "manifest.csv")
    try:
        with open(manifest, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"replay.py: {manifest}: {e}")
    out_rows = []
    for row in rows:
        if a.only not in row["trial_dir"]:
            continue
        path = os.path.join(root, row["trial_dir"], "trial.json")
        try:
            with open(path) as f:
                t = json.load(f)
        except (OSError, ValueError) as e:
            sys.exit(f"replay.py: {path}: {e}")
        if t.get("schema") != SCHEMA:
            sys.exit(f"replay.py: {path}: field `schema`: expected {SCHEMA!r}, got {t.get('schema')!r}")
        missing = [f"{k}.{f}" for k, fields in REQUIRED.items() for f in fields
                   if not isinstance(t.get(k), dict) or f not in t[k]]
        if missing and t.get("schedule") is not None:
            sys.exit(f"replay.py: {path}: missing field(s) {', '.join(missing)}: "
                     "the export's schema changed; update the replay")
        res = replay(root, t, a.gui, not a.no_pad_torsion)
        name = "pybullet_notorsion_outcome.json" if a.no_pad_torsion else "pybullet_outcome.json"
        tmp = os.path.join(root, row["trial_dir"], "." + name + ".tmp")
        with open(tmp, "w") as f:
            json.dump(res, f, indent=1)
        os.replace(tmp, os.path.join(root, row["trial_dir"], name))
        r = t["rapier_outcome"]
        ours, theirs = r["status"], res["status"]
        # A verdict is success or a failure; a status outside VERDICTS (rapier `invalid`,
        # PyBullet `non_finite`) is a failed measurement, not a verdict.
        comparable = ours in VERDICTS and theirs in VERDICTS
        out_rows.append({
            "trial_dir": row["trial_dir"], "object": row["object"], "viewpoint": row["viewpoint"],
            "rig": row["rig"], "selection": row["selection"],
            "rapier_status": ours, "pybullet_status": theirs,
            "comparable": int(comparable),
            "agree_success": int(comparable and (ours == "success") == (theirs == "success")),
            "agree_status": int(comparable and ours == theirs),
            "rapier_fall_off_phase": r.get("fall_off_phase") or "",
            "pybullet_fall_off_phase": res.get("fall_off_phase") or "",
            "rapier_left_limits_phase": r.get("left_limits_phase") or "",
            "pybullet_left_limits_phase": res.get("left_limits_phase") or "",
            "rapier_reason": r.get("reason", ""), "pybullet_reason": res.get("reason", ""),
            "rapier_slip_m": r.get("slip_m"), "pybullet_slip_m": res.get("slip_m"),
            "pybullet_max_penetration_m": res.get("max_penetration_m"),
            "likely_reason": likely_reason(t, res) if comparable and (ours == "success") != (theirs == "success") else "",
        })
        print(f"{row['trial_dir']}: rapier {ours}, pybullet {theirs}", file=sys.stderr)
    if not out_rows:
        sys.exit("replay.py: no trial matched")
    path = os.path.join(root, a.verdicts)
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out_rows[0].keys()))
        w.writeheader()
        w.writerows(out_rows)
    os.replace(path + ".tmp", path)
    comp = [r for r in out_rows if r["comparable"]]
    sim = [r for r in comp if not (r["rapier_status"] == "refused" and r["pybullet_status"] == "refused")]
    agree = sum(r["agree_success"] for r in comp)
    agree_sim = sum(r["agree_success"] for r in sim)
    print(f"trials: {len(out_rows)}, comparable verdicts: {len(comp)}")
    print(f"success verdict agrees: {agree}/{len(comp)} = {100.0 * agree / max(len(comp), 1):.1f} %"
          " (refused trials agree by construction)")
    print(f"  of the simulated trials: {agree_sim}/{len(sim)} = {100.0 * agree_sim / max(len(sim), 1):.1f} %")
    print(f"same status: {sum(r['agree_status'] for r in comp)}/{len(comp)}")
    for arm in sorted({(r["rig"], r["selection"]) for r in out_rows}):
        rows_arm = [r for r in out_rows if (r["rig"], r["selection"]) == arm]
        comp_arm = [r for r in rows_arm if r["comparable"]]
        agree_arm = sum(r["agree_success"] for r in comp_arm)
        wins = {who: sum(r[who + "_status"] == "success" for r in rows_arm) for who in ("rapier", "pybullet")}
        print(f"  {arm[0]}/{arm[1]}: agree {agree_arm}/{len(comp_arm)} = "
              f"{100.0 * agree_arm / max(len(comp_arm), 1):.1f} %; successes rapier {wins['rapier']}, "
              f"PyBullet {wins['pybullet']}; rapier invalid {sum(r['rapier_status'] == 'invalid' for r in rows_arm)}")
    print()
    print("| trial | rapier | PyBullet | phase lost | likely reason |")
    print("|---|---|---|---|---|")
    for r in sim:
        if not r["agree_success"]:
            phase = (r["rapier_fall_off_phase"] or r["rapier_left_limits_phase"]
                     or r["pybullet_fall_off_phase"] or r["pybullet_left_limits_phase"] or "end (judge)")
            print(f"| {r['trial_dir'].split('/')[-1]} | {r['rapier_status']} | {r['pybullet_status']} "
                  f"| {phase} | {r['likely_reason']} |")
    print()
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
