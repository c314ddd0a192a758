"""Reference data for the shipped constraint sets (robots/src/constraint_sets.rs).

Each set's rows are written here again, as CasADi SX expressions over this script's own SX
forward kinematics (generate.SXModel; frame placements asserted equal to Pinocchio's
numeric ones to 1e-12 at every state). A and b are derived with CasADi's `jacobian`,
independently of gendyn's derivation:
  holonomic:    Phi_dot = dPhi/dq qd + dPhi/dt + dPhi/dr rd
                Phi_ddot = dPhi_dot/dq qd + dPhi_dot/dqd qdd + dPhi_dot/dt + dPhi_dot/dr rd + dPhi_dot/drd rdd
                A = dPhi_ddot/dqdd, b = -Phi_ddot(qdd = 0)
  nonholonomic: A = dPsi/dqd, b = -(dPsi/dq qd + dPsi/dt + dPsi/dr rd)
and dA/dq, db/dq, db/dqd by `jacobian` again. Mimic relations are read from the URDF's
<mimic> elements with xml.etree (Pinocchio's PyPI build ignores them).
Written to tests/reference/constraints.json by generate.py; never edit the JSON by hand.
"""
import os
import xml.etree.ElementTree as ET
import numpy as np
import casadi as ca
import pinocchio as pin

from common import moving_joints, check_supported, to_pin_q, sample_state, deviation

N_STATES = 30
TOL = 1e-12


class Kinematics:
    """Frame placements and points of an SX model, by link name."""

    def __init__(self, sx, model, q):
        self.model, self.q, self.oM = model, q, sx.fk(q)
        self.index = {model.names[j]: v for j, _, _, v, _ in moving_joints(model)}

    def frame(self, link):
        fid = self.model.getFrameId(link, pin.FrameType.BODY)
        f = self.model.frames[fid]
        Rj, pj = self.oM[f.parentJoint]
        R = Rj @ ca.DM(np.array(f.placement.rotation))
        p = Rj @ ca.DM(np.array(f.placement.translation)) + pj
        return fid, R, p

    def position(self, link):
        return self.frame(link)[2]

    def rotation(self, link):
        return self.frame(link)[1]

    def joint(self, name):
        return self.q[self.index[name]]


def mimic_rows(path, k):
    rows = []
    for j in ET.parse(path).getroot().iter("joint"):
        m = j.find("mimic")
        if m is not None:
            mult, off = float(m.get("multiplier", 1.0)), float(m.get("offset", 0.0))
            rows.append(k.joint(j.get("name")) - (mult * k.joint(m.get("joint")) + off))
    return rows


# (robot, set, parameters, reference signal widths, holonomic?, frames used, rows(k, t, p, r, qd))
SETS = [
    ("panda", "circle", ["radius", "omega", "cx", "cy", "cz"], [], True, ["panda_hand_tcp"],
     lambda k, t, p, r, qd: (lambda P: [P[0] - (p[2] + p[0] * ca.cos(p[1] * t)),
                                        P[1] - (p[3] + p[0] * ca.sin(p[1] * t)),
                                        P[2] - p[4]])(k.position("panda_hand_tcp"))),
    ("panda", "orientation_hold", [], [("position", 3)], True, ["panda_hand_tcp"],
     lambda k, t, p, r, qd: (lambda R, P: [R[0, 2], R[1, 2], R[1, 0],
                                           P[0] - r[0], P[1] - r[1], P[2] - r[2]])(
         k.rotation("panda_hand_tcp"), k.position("panda_hand_tcp"))),
    ("planar3", "knife_edge", [], [], False, ["tip"],
     lambda k, t, p, r, qd: (lambda th, v: [-ca.sin(th) * v[0] + ca.cos(th) * v[1]])(
         k.joint("joint1") + k.joint("joint2") + k.joint("joint3"),
         ca.jacobian(k.position("tip"), k.q) @ qd)),
    ("planar3", "four_bar", ["ground_x", "ground_y"], [], True, ["tip"],
     lambda k, t, p, r, qd: (lambda P: [P[0] - p[0], P[1] - p[1]])(k.position("tip"))),
    ("ur5", "planar_contact", ["height"], [], True, ["tool0"],
     lambda k, t, p, r, qd: (lambda R, P: [P[2] - p[0], R[0, 2], R[1, 2]])(
         k.rotation("tool0"), k.position("tool0"))),
    ("testbot", "mimic", [], [], True, [], None),
]


def derive(rows, holonomic, q, qd, qdd, t, r, rd, rdd):
    phi = ca.vertcat(*rows)
    if holonomic:
        phi_dot = ca.jacobian(phi, q) @ qd + ca.jacobian(phi, t) + ca.jacobian(phi, r) @ rd
        phi_ddot = (ca.jacobian(phi_dot, q) @ qd + ca.jacobian(phi_dot, qd) @ qdd + ca.jacobian(phi_dot, t)
                    + ca.jacobian(phi_dot, r) @ rd + ca.jacobian(phi_dot, rd) @ rdd)
        A = ca.jacobian(phi_ddot, qdd)
        b = -ca.substitute(phi_ddot, qdd, ca.DM.zeros(qdd.shape[0]))
        return A, b, phi, phi_dot, ca.SX.zeros(0, 1)
    A = ca.jacobian(phi, qd)
    b = -(ca.jacobian(phi, q) @ qd + ca.jacobian(phi, t) + ca.jacobian(phi, r) @ rd)
    return A, b, ca.SX.zeros(0, 1), ca.SX.zeros(0, 1), phi


def generate(root, sx_model_class, seed):
    out = []
    for k_set, (robot, name, params, signals, holonomic, frames, rows_fn) in enumerate(SETS):
        path = os.path.join(root, "robots", "urdf", robot + ".urdf")
        model = pin.buildModelFromUrdf(path)
        check_supported(model)
        data = model.createData()
        sx = sx_model_class(model)
        n = model.nv
        width = sum(w for _, w in signals)
        q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
        t, p = ca.SX.sym("t"), ca.SX.sym("p", len(params))
        r, rd, rdd = ca.SX.sym("r", width), ca.SX.sym("rd", width), ca.SX.sym("rdd", width)
        k = Kinematics(sx, model, q)
        rows = mimic_rows(path, k) if rows_fn is None else rows_fn(k, t, p, r, qd)
        A, b, phi, phi_dot, psi = derive(rows, holonomic, q, qd, qdd, t, r, rd, rdd)
        m = A.shape[0]
        dA = ca.jacobian(ca.vec(A), q)  # vec is column-major: entry i + m*j of column k = dA_ij/dq_k
        args = [q, qd, t, p, r, rd, rdd]
        f = ca.Function(name, args, [A, b, phi, phi_dot, psi, dA, ca.jacobian(b, q), ca.jacobian(b, qd)])
        fk = {link: ca.Function("fk", [q], list(k.frame(link)[1:])) for link in frames}
        rng = np.random.default_rng(seed + k_set)
        states = []
        for _ in range(N_STATES):
            th, v, _, _ = sample_state(model, rng)
            tv = float(rng.uniform(0.0, 5.0))
            pv = rng.uniform(0.2, 0.8, len(params))
            rv, rdv, rddv = (rng.uniform(-0.5, 0.5, width) for _ in range(3))
            pin.forwardKinematics(model, data, to_pin_q(model, th))
            pin.updateFramePlacements(model, data)
            for link, fn in fk.items():
                R, pos = (np.array(x) for x in fn(th))
                oMf = data.oMf[model.getFrameId(link, pin.FrameType.BODY)]
                d = deviation(np.hstack([R, pos.reshape(3, 1)]),
                              np.hstack([oMf.rotation, oMf.translation.reshape(3, 1)]))
                if d > TOL:
                    raise SystemExit(f"{robot}/{name}: SX placement of {link} disagrees with Pinocchio: {d:.3e}")
            vals = [np.array(x) for x in f(th, v, tv, pv, rv, rdv, rddv)]
            Av, bv, phv, phdv, psv, dAv, dbq, dbqd = vals
            dA3 = [[[float(dAv[i + m * j, kk]) for kk in range(n)] for j in range(n)] for i in range(m)]
            states.append({"q": th.tolist(), "qd": v.tolist(), "t": tv, "params": pv.tolist(),
                           "reference": rv.tolist(), "reference_d": rdv.tolist(), "reference_dd": rddv.tolist(),
                           "A": Av.tolist(), "b": bv.ravel().tolist(), "phi": phv.ravel().tolist(),
                           "phi_dot": phdv.ravel().tolist(), "psi": psv.ravel().tolist(),
                           "dA_dq": dA3, "db_dq": dbq.tolist(), "db_dqd": dbqd.tolist()})
        out.append({"robot": robot, "name": name, "joint_names": [nm for _, nm, *_ in moving_joints(model)],
                    "parameters": params,
                    "references": [f"{s}[{i}]" for s, w in signals for i in range(w)],
                    "rows": m, "holonomic_rows": m if holonomic else 0, "states": states})
        print(f"constraints: {robot}/{name}: {m} rows, {len(states)} states")
    return {
        "generator": "tests/reference/generate.py (constraints.py)",
        "versions": {"pin": pin.__version__, "casadi": ca.__version__, "numpy": np.__version__},
        "seed": seed,
        "note": "joints in Pinocchio order (map by name); A, db_dq, db_dqd row-major m x nv; dA_dq[i][j][k] = dA_ij/dq_k; "
                "rows as in robots/src/constraint_sets.rs, re-written as CasADi SX over this script's kinematics "
                "(placements checked against Pinocchio to 1e-12); A, b and derivatives by CasADi jacobian",
        "sets": out,
    }
