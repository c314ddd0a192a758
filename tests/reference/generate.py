#!/usr/bin/env python3
"""Reference data for gendyn's tests: CasADi SX dynamics checked against numeric Pinocchio.

For each shipped robot (robots/urdf/*.urdf), and for the shipped constraint sets
(constraints.py -> constraints.json), the cubic-spline paths (paths.py, scipy ->
paths.json), the time-optimal path parameterisations (topp.py, toppra -> topp.json; the
converged sweep topp_sweep.py -> topp_sweep.json) and the
floating-base robots and random multi-coordinate trees (floating.py, numeric Pinocchio ->
floating/*.json):
  1. Pinocchio (pin, PyPI) loads the URDF; its numeric algorithms are the independent truth.
  2. This script builds the dynamics itself as CasADi SX expressions from Pinocchio's joint
     placements, axes and inertias (the PyPI pin wheel has no CasADi bindings): forward
     kinematics, RNEA; M = d(tau)/d(qdd) and the Jacobians by CasADi's symbolic jacobian.
  3. At >= 50 seeded random states within joint limits, every SX value is asserted to agree
     with Pinocchio to 1e-12 (the norm of docs/theory.md §1) before anything is written.
  4. JSON per robot: tests/reference/<robot>.json, joints in Pinocchio's order *with names*
     (tests map them to gendyn's order by name); continuous joints as one angle.

Run (one command, from the repository root):
  python3 -m venv /tmp/ref-venv && /tmp/ref-venv/bin/pip install -r tests/reference/requirements.txt
  /tmp/ref-venv/bin/python tests/reference/generate.py
Never edit the JSON by hand.
"""
import argparse, json, os, sys
import numpy as np
import casadi as ca
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from common import moving_joints, check_supported, to_pin_q, sample_state, deviation, round_floats  # noqa: E402

ROBOTS = ["planar2", "panda", "ur5", "iiwa14", "testbot", "planar3"]
N_STATES = 50
TOL = 1e-12
REFS = {"LOCAL": pin.ReferenceFrame.LOCAL, "WORLD": pin.ReferenceFrame.WORLD,
        "LOCAL_WORLD_ALIGNED": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}


# ------------------------------------------------------------------ SX spatial algebra
def skew(v):
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def axis_rotation(axis, th):
    a = ca.DM(axis)
    K = skew(a)
    return ca.DM.eye(3) + ca.sin(th) * K + (1 - ca.cos(th)) * (K @ K)


class SXModel:
    """Featherstone RNEA and forward kinematics over casadi.SX, from Pinocchio's numbers."""

    def __init__(self, model):
        self.model = model
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        self.joints = []
        for jid, name, iq, iv, nq in moving_joints(model):
            S = np.array(data.joints[jid].S).ravel()  # [v; w] in the joint frame
            rot = np.linalg.norm(S[3:]) > 0.5
            X = model.jointPlacements[jid]
            I = model.inertias[jid]
            self.joints.append(dict(id=jid, v=iv, parent=model.parents[jid], rot=rot, S=S,
                                    R0=np.array(X.rotation), p0=np.array(X.translation),
                                    m=I.mass, c=np.array(I.lever), Ic=np.array(I.inertia)))
        self.by_id = {j["id"]: j for j in self.joints}
        self.n = model.nv
        self.gravity = np.array(model.gravity.linear)

    def placement(self, j, th):
        """li_M_i(q): rotation and translation of joint frame i in parent joint frame."""
        axis = j["S"][3:] if j["rot"] else j["S"][:3]
        R0, p0 = ca.DM(j["R0"]), ca.DM(j["p0"])
        if j["rot"]:
            return R0 @ axis_rotation(axis, th), p0
        return R0, p0 + R0 @ (ca.DM(axis) * th)

    def fk(self, q):
        oM = {0: (ca.DM.eye(3), ca.DM.zeros(3))}
        for j in self.joints:
            R, p = self.placement(j, q[j["v"]])
            Rp, pp = oM[j["parent"]]
            oM[j["id"]] = (Rp @ R, Rp @ p + pp)
        return oM

    def rnea(self, q, v, a):
        n = self.n
        vel, acc, frc, X = {}, {}, {}, {}
        vel[0] = (ca.SX.zeros(3), ca.SX.zeros(3))
        acc[0] = (-ca.DM(self.gravity), ca.SX.zeros(3))
        for j in self.joints:
            R, p = self.placement(j, q[j["v"]])
            X[j["id"]] = (R, p)
            Sv, Sw = ca.DM(j["S"][:3]), ca.DM(j["S"][3:])
            vp, wp = vel[j["parent"]]
            ap, alp = acc[j["parent"]]
            # parent -> child: w = R^T wp ; v = R^T (vp - p x wp)
            w = R.T @ wp + Sw * v[j["v"]]
            lv = R.T @ (vp - ca.cross(p, wp)) + Sv * v[j["v"]]
            al = R.T @ alp + Sw * a[j["v"]]
            la = R.T @ (ap - ca.cross(p, alp)) + Sv * a[j["v"]]
            # + v x (S qd)
            vjv, vjw = Sv * v[j["v"]], Sw * v[j["v"]]
            la = la + ca.cross(w, vjv) + ca.cross(lv, vjw)
            al = al + ca.cross(w, vjw)
            vel[j["id"]], acc[j["id"]] = (lv, w), (la, al)
            m, c, Ic = j["m"], ca.DM(j["c"]), ca.DM(j["Ic"])
            # I * (v, w) about frame origin with com c
            def inertia_mul(lin, ang):
                f = m * (lin - ca.cross(c, ang))
                nn = Ic @ ang + ca.cross(c, f)
                return f, nn
            f1, n1 = inertia_mul(la, al)
            f2, n2 = inertia_mul(lv, w)
            # v x* (I v)
            frc[j["id"]] = (f1 + ca.cross(w, f2), n1 + ca.cross(w, n2) + ca.cross(lv, f2))
        tau = [None] * n
        for j in reversed(self.joints):
            f, nn = frc[j["id"]]
            tau[j["v"]] = ca.dot(ca.DM(j["S"][:3]), f) + ca.dot(ca.DM(j["S"][3:]), nn)
            if j["parent"] != 0:
                R, p = X[j["id"]]
                fp = R @ f
                npar = R @ nn + ca.cross(p, fp)
                a0, b0 = frc[j["parent"]]
                frc[j["parent"]] = (a0 + fp, b0 + npar)
        return ca.vertcat(*tau)


def build_functions(sx, model):
    n = sx.n
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    tau = sx.rnea(q, v, a)
    M_sx = ca.substitute(ca.jacobian(tau, a), ca.vertcat(v, a), ca.SX.zeros(2 * n))
    dM_v = ca.reshape(ca.jacobian(ca.vec(M_sx), q) @ v, n, n)
    fns = {
        "dtau": ca.Function("dtau", [q, v, a], [ca.jacobian(tau, q), ca.jacobian(tau, v)]),
        "dM_v": ca.Function("dM_v", [q, v], [dM_v]),
        "tau": ca.Function("tau", [q, v, a], [tau]),
        "M": ca.Function("M", [q], [ca.substitute(ca.jacobian(tau, a), ca.vertcat(v, a), ca.SX.zeros(2 * n))]),
        "h": ca.Function("h", [q, v], [ca.substitute(tau, a, ca.SX.zeros(n))]),
        "g": ca.Function("g", [q], [ca.substitute(tau, ca.vertcat(v, a), ca.SX.zeros(2 * n))]),
    }
    oM = sx.fk(q)
    frames = []
    for fid, f in enumerate(model.frames):
        if f.type != pin.FrameType.BODY:
            continue
        Rj, pj = oM[f.parentJoint]
        R = Rj @ ca.DM(np.array(f.placement.rotation))
        p = Rj @ ca.DM(np.array(f.placement.translation)) + pj
        # LOCAL_WORLD_ALIGNED: linear = dp/dq, angular column k = vee(dR/dq_k R^T).
        Jlin = ca.jacobian(p, q)
        cols = []
        for k in range(n):
            W = ca.jacobian(ca.vec(R), q[k]).reshape((3, 3)) @ R.T
            cols.append(ca.vertcat(W[2, 1], W[0, 2], W[1, 0]))
        Jang = ca.horzcat(*cols) if cols else ca.SX.zeros(3, 0)
        jv = ca.vertcat(Jlin, Jang) @ v
        jdot_v = ca.jacobian(jv, q) @ v  # d/dt (J(q) v) at qdd = 0, LOCAL_WORLD_ALIGNED
        frames.append((fid, f.name, ca.Function("fk_" + f.name, [q, v], [R, p, Jlin, Jang, jdot_v])))
    return fns, frames


def jacobians_from_lwa(R, p, Jlin, Jang):
    world_lin = Jlin + np.cross(p.reshape(1, 3), Jang.T).T  # v_O = v_p - w x p = v_p + p x w
    return {
        "LOCAL_WORLD_ALIGNED": np.vstack([Jlin, Jang]),
        "WORLD": np.vstack([world_lin, Jang]),
        "LOCAL": np.vstack([R.T @ Jlin, R.T @ Jang]),
    }


def generate(robot, seed):
    path = os.path.join(ROOT, "robots", "urdf", robot + ".urdf")
    model = pin.buildModelFromUrdf(path)
    check_supported(model)
    data = model.createData()
    sx = SXModel(model)
    fns, frames = build_functions(sx, model)
    rng = np.random.default_rng(seed)
    worst = {}

    def agree(key, ours, truth):
        d = deviation(ours, truth)
        worst[key] = max(worst.get(key, 0.0), d)
        if d > TOL:
            raise SystemExit(f"{robot}: CasADi SX {key} disagrees with Pinocchio: {d:.3e} > {TOL}")

    states = []
    for _ in range(N_STATES):
        th, qd, qdd, tau_in = sample_state(model, rng)
        q = to_pin_q(model, th)
        M = np.array(pin.crba(model, data, q), copy=True)
        M = np.triu(M) + np.triu(M, 1).T
        h = np.array(pin.nonLinearEffects(model, data, q, qd), copy=True)
        g = np.array(pin.computeGeneralizedGravity(model, data, q), copy=True)
        tau = np.array(pin.rnea(model, data, q, qd, qdd), copy=True)
        aba = np.array(pin.aba(model, data, q, qd, tau_in), copy=True)
        agree("M", np.array(fns["M"](th)), M)
        agree("h", np.array(fns["h"](th, qd)).ravel(), h)
        agree("g", np.array(fns["g"](th)).ravel(), g)
        agree("tau", np.array(fns["tau"](th, qd, qdd)).ravel(), tau)
        Msx = np.array(fns["M"](th))
        aba_sx = np.linalg.solve(Msx, tau_in - np.array(fns["h"](th, qd)).ravel())
        agree("aba", aba_sx, aba)
        # Derivatives: CasADi jacobians of the SX model against Pinocchio's numeric ones.
        # pin returns views into `data`: copy before the next algorithm overwrites them.
        dq_pin, dv_pin = (np.array(x, copy=True) for x in pin.computeRNEADerivatives(model, data, q, qd, qdd)[:2])
        dq_sx, dv_sx = (np.array(x) for x in fns["dtau"](th, qd, qdd))
        agree("dtau_dq", dq_sx, dq_pin)
        agree("dtau_dqd", dv_sx, dv_pin)
        daq_pin, dav_pin, dat_pin = (np.array(x, copy=True) for x in pin.computeABADerivatives(model, data, q, qd, tau_in))
        dq_a, dv_a = (np.array(x) for x in fns["dtau"](th, qd, aba_sx))
        Minv = np.linalg.inv(Msx)
        agree("daba_dq", -Minv @ dq_a, daq_pin)
        agree("daba_dqd", -Minv @ dv_a, dav_pin)
        agree("daba_dtau", Minv, dat_pin)
        # dM/dq . v = Mdot(v) = C + C^T for Pinocchio's Coriolis matrix.
        C_pin = np.array(pin.computeCoriolisMatrix(model, data, q, qd), copy=True)
        dM_v = np.array(fns["dM_v"](th, qd))
        agree("dM_v", dM_v, C_pin + C_pin.T)
        derivs = {"dtau_dq": dq_pin.tolist(), "dtau_dqd": dv_pin.tolist(), "daba_dq": daq_pin.tolist(),
                  "daba_dqd": dav_pin.tolist(), "daba_dtau": dat_pin.tolist(), "dM_v": (C_pin + C_pin.T).tolist()}
        pin.forwardKinematics(model, data, q, qd, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        placements, jacs, jdots = {}, {}, {}
        for fid, name, fn in frames:
            R, p, Jlin, Jang, jdot_v = (np.array(x) for x in fn(th, qd))
            acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            agree("jdot_qd", jdot_v.ravel(), np.hstack([acc.linear, acc.angular]))
            jdots[name] = np.hstack([acc.linear, acc.angular]).tolist()
            oMf = data.oMf[fid]
            agree("placement", np.hstack([R, p.reshape(3, 1)]), np.hstack([oMf.rotation, oMf.translation.reshape(3, 1)]))
            ours = jacobians_from_lwa(R, p.ravel(), Jlin, Jang)
            jacs[name] = {}
            for ref, rf in REFS.items():
                J = np.array(pin.computeFrameJacobian(model, data, q, fid, rf), copy=True)
                agree("jacobian " + ref, ours[ref], J)
                jacs[name][ref] = J.tolist()
            placements[name] = {"rotation": oMf.rotation.tolist(), "translation": oMf.translation.tolist()}
        states.append({"q": th.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau_in": tau_in.tolist(),
                       "M": M.tolist(), "h": h.tolist(), "g": g.tolist(), "tau": tau.tolist(),
                       "aba": aba.tolist(), "placements": placements, "jacobians": jacs,
                       "jdot_qd": jdots, **derivs})
    names = [name for _, name, *_ in moving_joints(model)]
    return {
        "robot": robot,
        "urdf": f"robots/urdf/{robot}.urdf",
        "generator": "tests/reference/generate.py",
        "versions": {"pin": pin.__version__, "casadi": ca.__version__, "numpy": np.__version__},
        "seed": seed,
        "tolerance_vs_pinocchio": TOL,
        "worst_casadi_vs_pinocchio": worst,
        "joint_names": names,
        "continuous": [model.names[i] for i in range(1, model.njoints) if model.joints[i].nq == 2],
        "gravity": sx.gravity.tolist(),
        "links": [name for _, name, _ in frames],
        "note": "joints in Pinocchio order (map by name); matrices row-major; Jacobians 6 x nv rows [v; w]; "
                "values from numeric Pinocchio, each asserted equal to CasADi SX (derivatives: CasADi jacobian) to 1e-12. "
                "dtau_dq/dtau_dqd: computeRNEADerivatives at (q, qd, qdd); daba_*: computeABADerivatives at (q, qd, tau_in); "
                "dM_v = sum_k dM/dq_k qd_k = C + C^T (computeCoriolisMatrix); jdot_qd[link] = J_dot qd in LOCAL_WORLD_ALIGNED "
                "(getFrameClassicalAcceleration with qdd = 0)",
        "states": states,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("robots", nargs="*", default=ROBOTS)
    ap.add_argument("--seed", type=int, default=20261213)
    ap.add_argument("--no-constraints", action="store_true", help="skip tests/reference/constraints.json")
    ap.add_argument("--only-topp", action="store_true", help="write only tests/reference/topp.json")
    ap.add_argument("--only-floating", action="store_true", help="write only tests/reference/floating/")
    ap.add_argument("--only-topp-sweep", action="store_true", help="write only tests/reference/topp_sweep.json")
    args = ap.parse_args()
    if args.only_topp:
        return write_topp(args.seed)
    if args.only_topp_sweep:
        return write_topp_sweep(args.seed)
    if args.only_floating:
        import floating
        for w in floating.generate(args.seed + 400):
            print("floating: %s: nq %d (Pinocchio) nv %d, %d states -> %s" % w)
        return
    for k, robot in enumerate(args.robots):
        ref = generate(robot, args.seed + k)
        out = os.path.join(HERE, robot + ".json")
        write_json(out, ref)
        w = ", ".join(f"{k} {v:.1e}" for k, v in ref["worst_casadi_vs_pinocchio"].items())
        print(f"{robot}: {len(ref['states'])} states, {len(ref['links'])} links -> {os.path.relpath(out, ROOT)} (SX vs pin: {w})")
    if not args.no_constraints:
        import constraints
        ref = constraints.generate(ROOT, SXModel, args.seed + 100)
        out = os.path.join(HERE, "constraints.json")
        write_json(out, ref)
        print(f"constraints: {len(ref['sets'])} sets -> {os.path.relpath(out, ROOT)}")
    import paths
    ref = paths.generate(args.seed + 200)
    out = os.path.join(HERE, "paths.json")
    write_json(out, ref)
    print(f"paths: {len(ref['cases'])} spline cases -> {os.path.relpath(out, ROOT)}")
    write_topp(args.seed)
    write_topp_sweep(args.seed)
    import floating
    for w in floating.generate(args.seed + 400):
        print("floating: %s: nq %d (Pinocchio) nv %d, %d states -> %s" % w)


def write_json(out, ref):
    """The committed form of every reference file: floats to 15 digits, compact, one line."""
    with open(out, "w") as fh:
        json.dump(round_floats(ref), fh, separators=(",", ":"))
        fh.write("\n")


def write_topp(seed):
    import topp
    ref = topp.generate(ROOT, seed + 300)
    out = os.path.join(HERE, "topp.json")
    write_json(out, ref)
    print(f"topp: {len(ref['problems'])} toppra problems -> {os.path.relpath(out, ROOT)}")


def write_topp_sweep(seed):
    import topp_sweep
    ref = topp_sweep.generate(ROOT, seed + 500)
    out = os.path.join(HERE, "topp_sweep.json")
    write_json(out, ref)
    feasible = sum(p["feasible"] for p in ref["problems"])
    print(f"topp sweep: {len(ref['problems'])} problems, {feasible} feasible -> {os.path.relpath(out, ROOT)}")


if __name__ == "__main__":
    main()
