"""Shared MuJoCo model of the planar head-neck linkage (see /work/shared/MODEL.md).

Mapping (our sagittal world (x, y) == MuJoCo (x, z); gravity MuJoCo (0, 0, -g)):

  torso  body, slide joint "x" along MuJoCo +x (only when torso == "sliding")
  neck   body, hinge "c7" at the torso origin, axis (0, -1, 0), CoM at (0, 0, L/2)
  head   body at (0, 0, L) in the neck frame, hinge "oc", axis (0, -1, 0),
         CoM at (0, 0, h) in the head body frame

A hinge about -y by angle a maps MuJoCo +z to (-sin a, 0, cos a): the top of the
link tips toward -x, i.e. counter-clockwise in our x-y frame, so MuJoCo's qpos
of "c7"/"oc" equals our theta/phi with no sign change.  Our angular velocity
(CCW about out-of-page z) is minus MuJoCo's angular velocity about y.

Zero neck mass / inertia (MuJoCo refuses any moving body whose mass or any
principal inertia is below mjMINVAL = 1e-15; see README):
  * m_N == 0: there is no neck body; the head body carries both hinges ("c7" at
    its origin, "oc" at (0, 0, L)), MuJoCo composes them in order, which is the
    same kinematic chain exactly.  N_zz (if > 0) goes in as armature on "c7"
    (the neck rotates with theta only, so its rotational inertia adds exactly
    N_zz to M[theta, theta] and nothing else).
  * m_N > 0, N_zz == 0: neck body with isotropic inertia J = m_N L^2 / 4 and
    armature -J on "c7" (exact up to one rounding of M[theta, theta]).
  * m_N > 0, N_zz > 0: plain neck body with isotropic inertia N_zz.
Off-plane principal inertias are set equal to the in-plane one (isotropic); they
cannot enter the planar dynamics (rotation only about y).
"""

import math

import mujoco
import numpy as np

MJMINVAL = 1e-15

HUMAN = dict(head_mass=4.0, body_mass=100.0, neck_mass=1.2, lower_link_length=0.12,
             upper_link_length=0.06, head_inertia=0.025, neck_inertia=0.003,
             torso="sliding", gravity=9.81)
WOODPECKER = dict(head_mass=0.009, body_mass=0.06, neck_mass=0.0, lower_link_length=0.025,
                  upper_link_length=0.0108, head_inertia=1.25e-4, neck_inertia=0.0,
                  torso="fixed", gravity=9.81)


def engine_string():
    return "mujoco " + mujoco.mj_versionString()


def _r(v):
    """Exact decimal text of a float for the MJCF (repr round-trips)."""
    return repr(float(v))


def layout(an):
    mN, Nzz = an["neck_mass"], an["neck_inertia"]
    if mN < 0 or Nzz < 0:
        raise ValueError("negative neck mass/inertia")
    if mN == 0.0:
        return "merged"            # no neck body; both hinges on the head body
    if Nzz > MJMINVAL:
        return "plain"
    return "neg_armature"         # point-mass neck


def build_xml(an, point_head=(0.0, 0.0)):
    mH, mB, mN = an["head_mass"], an["body_mass"], an["neck_mass"]
    L, h = an["lower_link_length"], an["upper_link_length"]
    Hzz, Nzz, g = an["head_inertia"], an["neck_inertia"], an["gravity"]
    xh, yh = point_head
    lay = layout(an)
    if lay == "merged":
        arm = Nzz
        chain = (
            f'<body name="head" pos="0 0 0">'
            f'<joint name="c7" type="hinge" axis="0 -1 0" pos="0 0 0" armature="{_r(arm)}"/>'
            f'<joint name="oc" type="hinge" axis="0 -1 0" pos="0 0 {_r(L)}"/>'
            f'<inertial pos="0 0 {_r(L + h)}" mass="{_r(mH)}" '
            f'diaginertia="{_r(Hzz)} {_r(Hzz)} {_r(Hzz)}"/>'
            f'<site name="com" pos="0 0 {_r(L + h)}"/>'
            f'<site name="point" pos="{_r(xh)} 0 {_r(L + h + yh)}"/>'
            f'</body>')
        # NB: L + h and L + h + yh are single roundings; the plain layout has the
        # same roundings inside MuJoCo (xpos + R*ipos), see README.
    else:
        if lay == "plain":
            J, arm = Nzz, 0.0
        else:
            J = mN * L * L / 4.0
            arm = -J
        chain = (
            f'<body name="neck" pos="0 0 0">'
            f'<joint name="c7" type="hinge" axis="0 -1 0" pos="0 0 0" armature="{_r(arm)}"/>'
            f'<inertial pos="0 0 {_r(L / 2.0)}" mass="{_r(mN)}" '
            f'diaginertia="{_r(J)} {_r(J)} {_r(J)}"/>'
            f'<body name="head" pos="0 0 {_r(L)}">'
            f'<joint name="oc" type="hinge" axis="0 -1 0" pos="0 0 0"/>'
            f'<inertial pos="0 0 {_r(h)}" mass="{_r(mH)}" '
            f'diaginertia="{_r(Hzz)} {_r(Hzz)} {_r(Hzz)}"/>'
            f'<site name="com" pos="0 0 {_r(h)}"/>'
            f'<site name="point" pos="{_r(xh)} 0 {_r(h + yh)}"/>'
            f'</body></body>')
    if an["torso"] == "sliding":
        chain = (f'<body name="torso" pos="0 0 0">'
                 f'<joint name="x" type="slide" axis="1 0 0"/>'
                 f'<inertial pos="0 0 0" mass="{_r(mB)}" diaginertia="1 1 1"/>'
                 f'{chain}</body>')
    elif an["torso"] != "fixed":
        raise ValueError(an["torso"])
    return ('<mujoco model="headneck">'
            '<compiler angle="radian" inertiafromgeom="false"/>'
            f'<option gravity="0 0 {_r(-g)}" timestep="0.001"/>'
            f'<worldbody>{chain}</worldbody></mujoco>')


class Chain:
    """One compiled MuJoCo model + data, with conversions to our conventions."""

    def __init__(self, an, point_head=(0.0, 0.0)):
        self.an = dict(an)
        self.point_head = tuple(float(v) for v in point_head)
        self.xml = build_xml(an, point_head)
        self.m = mujoco.MjModel.from_xml_string(self.xml)
        self.d = mujoco.MjData(self.m)
        m = self.m
        self.sliding = an["torso"] == "sliding"
        self.n = 3 if self.sliding else 2
        assert m.nv == self.n and m.nq == self.n
        names = ["c7", "oc"] + (["x"] if self.sliding else [])
        # perm[i] = MuJoCo dof index of our coordinate i
        self.perm = np.array([m.joint(nm).dofadr[0] for nm in names])
        assert all(m.joint(nm).qposadr[0] == m.joint(nm).dofadr[0] for nm in names)
        self.head = m.body("head").id
        self.site_point = m.site("point").id
        self.site_com = m.site("com").id
        self.jnt_oc = m.joint("oc").id
        self.g = np.array(m.opt.gravity)
        self._check_params()

    def _check_params(self):
        """The compiled model holds exactly the anatomy we asked for."""
        m, an = self.m, self.an
        assert m.body_mass[self.head] == an["head_mass"]
        assert np.all(m.body_inertia[self.head] == an["head_inertia"])
        if self.sliding:
            assert m.body_mass[m.body("torso").id] == an["body_mass"]
        assert m.opt.gravity[2] == -an["gravity"] and m.opt.gravity[0] == 0 and m.opt.gravity[1] == 0
        lay = layout(an)
        if lay != "merged":
            nb = m.body("neck").id
            assert m.body_mass[nb] == an["neck_mass"]
            assert m.body_pos[self.head][2] == an["lower_link_length"]
            assert m.body_ipos[self.head][2] == an["upper_link_length"]
        assert np.all(m.dof_damping == 0) and np.all(m.jnt_stiffness == 0)
        assert not np.any(m.jnt_limited)

    # ---- conversions -------------------------------------------------------
    def to_mj(self, v):
        out = np.zeros(self.n)
        out[self.perm] = v
        return out

    def from_mj(self, v):
        return np.asarray(v)[self.perm].copy()

    def set_state(self, q, qd):
        self.d.qpos[:] = self.to_mj(q)
        self.d.qvel[:] = self.to_mj(qd)

    def set_gravity(self, on):
        self.m.opt.gravity[:] = self.g if on else 0.0

    # ---- MuJoCo quantities in our convention -------------------------------
    def mass_matrix(self):
        M = np.zeros((self.n, self.n))
        mujoco.mj_fullM(self.m, self.d, M)
        return M[np.ix_(self.perm, self.perm)]

    def _xz(self, jacp):
        """rows (x, z) of a 3xnv MuJoCo Jacobian, columns in our order."""
        return jacp[[0, 2]][:, self.perm]

    def jac_site(self, site):
        jp = np.zeros((3, self.n)); jr = np.zeros((3, self.n))
        mujoco.mj_jacSite(self.m, self.d, jp, jr, site)
        return self._xz(jp), -jr[1][self.perm]

    def jac_com(self):
        jp = np.zeros((3, self.n)); jr = np.zeros((3, self.n))
        mujoco.mj_jacBodyCom(self.m, self.d, jp, jr, self.head)
        return self._xz(jp), -jr[1][self.perm]

    def jacdot_com(self):
        jp = np.zeros((3, self.n)); jr = np.zeros((3, self.n))
        mujoco.mj_jacDot(self.m, self.d, jp, jr, self.d.xipos[self.head], self.head)
        return self._xz(jp), -jr[1][self.perm]

    def point_world(self):
        p = self.d.site_xpos[self.site_point]
        return np.array([p[0], p[2]])

    def com_world(self):
        p = self.d.xipos[self.head]
        return np.array([p[0], p[2]])

    def oc_world(self):
        p = self.d.xanchor[self.jnt_oc]
        return np.array([p[0], p[2]])

    def head_point_world_jac(self, point_world_xy):
        """Jacobian of a world point attached to the head (for forces)."""
        jp = np.zeros((3, self.n))
        pt = np.array([point_world_xy[0], 0.0, point_world_xy[1]])
        mujoco.mj_jac(self.m, self.d, jp, None, pt, self.head)
        return self._xz(jp)

    def bias(self, q, qd, gravity):
        self.set_gravity(gravity)
        self.set_state(q, qd)
        mujoco.mj_forward(self.m, self.d)
        b = self.from_mj(self.d.qfrc_bias)
        self.set_gravity(True)
        return b

    def com_acc_rne(self):
        """Head-CoM linear acceleration via mj_rnePostConstraint/mj_objectAcceleration
        (MuJoCo's cacc includes -gravity; removed here).  Needs mj_forward first."""
        mujoco.mj_rnePostConstraint(self.m, self.d)
        res = np.zeros(6)
        mujoco.mj_objectAcceleration(self.m, self.d, mujoco.mjtObj.mjOBJ_SITE, self.site_com, res, 0)
        a = res[3:] + self.m.opt.gravity
        return np.array([a[0], a[2]])


# ---- closed forms (MODEL.md section 3/4), used only as cross-checks ----------
def cf_M(an, q):
    mH, mB, mN = an["head_mass"], an["body_mass"], an["neck_mass"]
    L, h, Hzz, Nzz = an["lower_link_length"], an["upper_link_length"], an["head_inertia"], an["neck_inertia"]
    th, ph = q[0], q[1]
    s = th + ph
    M11 = Hzz + Nzz + mH * (h * h + L * L + 2 * h * L * math.cos(ph)) + mN * L * L / 4
    M12 = Hzz + mH * h * h + mH * h * L * math.cos(ph)
    M13 = -mH * (L * math.cos(th) + h * math.cos(s)) - (mN * L / 2) * math.cos(th)
    M22 = Hzz + mH * h * h
    M23 = -mH * h * math.cos(s)
    M33 = mH + mB + mN
    M = np.array([[M11, M12, M13], [M12, M22, M23], [M13, M23, M33]])
    return M if an["torso"] == "sliding" else M[:2, :2]


def cf_C(an, q, qd):
    mH, mN = an["head_mass"], an["neck_mass"]
    L, h = an["lower_link_length"], an["upper_link_length"]
    th, ph = q[0], q[1]
    dth, dph = qd[0], qd[1]
    s = th + ph
    C1 = mH * h * L * math.sin(ph) * (dth ** 2 - (dth + dph) ** 2)
    C2 = mH * h * L * math.sin(ph) * dth ** 2
    C3 = (mH + mN / 2) * L * math.sin(th) * dth ** 2 + mH * h * math.sin(s) * (dth + dph) ** 2
    C = np.array([C1, C2, C3])
    return C if an["torso"] == "sliding" else C[:2]


def cf_G(an, q):
    mH, mN, g = an["head_mass"], an["neck_mass"], an["gravity"]
    L, h = an["lower_link_length"], an["upper_link_length"]
    th, ph = q[0], q[1]
    s = th + ph
    G = np.array([g * ((mH + mN / 2) * L * math.sin(th) + mH * h * math.sin(s)),
                  g * mH * h * math.sin(s), 0.0])
    return G if an["torso"] == "sliding" else G[:2]


def cf_positions(an, q, point_head):
    L, h = an["lower_link_length"], an["upper_link_length"]
    th, ph = q[0], q[1]
    x = q[2] if an["torso"] == "sliding" else 0.0
    s = th + ph
    oc = np.array([x - L * math.sin(th), L * math.cos(th)])
    com = oc + h * np.array([-math.sin(s), math.cos(s)])
    xh, yh = point_head
    R = np.array([[math.cos(s), -math.sin(s)], [math.sin(s), math.cos(s)]])
    return oc, com, com + R @ np.array([xh, yh])


def cf_Jv(an, q, point_head):
    """MODEL.md section 4 (rho, gamma form)."""
    L, h = an["lower_link_length"], an["upper_link_length"]
    th, ph = q[0], q[1]
    s = th + ph
    xh, yh = point_head
    rho = math.hypot(xh, yh)
    gam = math.atan2(-xh, yh)
    a = h * math.cos(s) + rho * math.cos(s + gam)
    b = h * math.sin(s) + rho * math.sin(s + gam)
    J = np.array([[-L * math.cos(th) - a, -a, 1.0], [-L * math.sin(th) - b, -b, 0.0]])
    return J if an["torso"] == "sliding" else J[:, :2]


def cf_com_acc(an, q, qd, qdd):
    L, h = an["lower_link_length"], an["upper_link_length"]
    th, ph = q[0], q[1]
    s = th + ph
    dth, ds = qd[0], qd[0] + qd[1]
    ddth, dds = qdd[0], qdd[0] + qdd[1]
    ddx = qdd[2] if an["torso"] == "sliding" else 0.0
    ax = ddx - L * (math.cos(th) * ddth - math.sin(th) * dth ** 2) - h * (math.cos(s) * dds - math.sin(s) * ds ** 2)
    ay = -L * (math.sin(th) * ddth + math.cos(th) * dth ** 2) - h * (math.sin(s) * dds + math.cos(s) * ds ** 2)
    return np.array([ax, ay])


def relerr(a, b):
    a = np.asarray(a, float); b = np.asarray(b, float)
    scale = max(np.max(np.abs(b)), np.max(np.abs(a)), 1e-300)
    return float(np.max(np.abs(a - b)) / scale)


# ---- compact, diff-friendly JSON ---------------------------------------------
def _scalar(v):
    if isinstance(v, bool) or v is None or isinstance(v, str):
        import json
        return json.dumps(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    f = float(v)
    if not math.isfinite(f):
        raise ValueError("non-finite number in fixture")
    return repr(f + 0.0)  # + 0.0 turns -0.0 into 0.0, leaves every other value as is


def _is_flat(v):
    return isinstance(v, (list, tuple)) and all(not isinstance(e, (list, tuple, dict)) for e in v)


def dumps(obj, indent=0):
    """JSON with full-precision floats (repr); flat lists on one line, lists of
    flat lists one row per line when long, dicts one key per line."""
    import json
    pad = " " * indent
    if isinstance(obj, dict):
        items = [f'{pad} {json.dumps(k)}: {dumps(v, indent + 1).lstrip()}' for k, v in obj.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, (list, tuple)):
        if _is_flat(obj):
            return pad + "[" + ",".join(_scalar(e) for e in obj) + "]"
        if all(_is_flat(e) for e in obj) and len(obj) <= 3:
            return pad + "[" + ",".join(dumps(e) for e in obj) + "]"
        return pad + "[\n" + ",\n".join(dumps(e, indent + 1) for e in obj) + "\n" + pad + "]"
    return pad + _scalar(obj)
