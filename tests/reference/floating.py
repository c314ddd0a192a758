"""Floating-base and multi-coordinate references: numeric Pinocchio (pin, PyPI) with a
`JointModelFreeFlyer` root for Solo-12 and Talos, and two seeded random trees with inner
`floating` and `planar` joints (one with a free-flyer root and spherical joints).

Pinocchio is the truth here; every value comes from its numeric algorithms. The script
first checks Pinocchio against itself where an identity holds (M symmetric, ABA(RNEA) = q̈,
integrate/difference round trip), so a misuse of its API cannot slip into the files.

Layout (gendyn's, so the Rust tests need no conversion beyond joint order):
  * `joints`: Pinocchio's joint order, each with name, kind, gendyn's nq, nv.
  * `q`: per joint in that order, gendyn's layout — free-flyer [x, y, z, qx, qy, qz, qw],
    spherical [qx, qy, qz, qw], planar [x, y, θ] (Pinocchio: [x, y, cos θ, sin θ]),
    continuous θ (Pinocchio: cos θ, sin θ). Velocity-sized vectors in Pinocchio order.
  * matrices row-major; derivatives in the tangent space (Pinocchio's).
Written by generate.py (or `python tests/reference/floating.py`) into
tests/reference/floating/<name>.json; the random trees' URDFs into tests/reference/floating/.
"""
import json, os, sys
import xml.etree.ElementTree as ET
import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
OUT = os.path.join(HERE, "floating")
sys.path.insert(0, HERE)
from common import deviation, round_floats  # noqa: E402

SELF_TOL = 1e-9
REFS = {"LOCAL": pin.ReferenceFrame.LOCAL, "WORLD": pin.ReferenceFrame.WORLD,
        "LOCAL_WORLD_ALIGNED": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}


def erd_dir():
    return os.path.normpath(os.path.join(os.path.dirname(pin.__file__), "..", "..", "..", "..",
                                         "share", "example-robot-data", "robots"))


def kind(jm):
    n = jm.shortname()
    if n == "JointModelFreeFlyer":
        return "free-flyer"
    if n == "JointModelSpherical":
        return "spherical"
    if n == "JointModelPlanar":
        return "planar"
    if jm.nv == 1 and jm.nq == 2:
        return "continuous"
    if n.startswith("JointModelR"):
        return "revolute"
    if n.startswith("JointModelP"):
        return "prismatic"
    raise ValueError(f"unsupported joint {n}")


OURS_NQ = {"free-flyer": 7, "spherical": 4, "planar": 3, "continuous": 1, "revolute": 1, "prismatic": 1}


def to_pin_q(model, q_ours):
    """gendyn's per-joint layout (Pinocchio joint order) -> Pinocchio q."""
    q = np.zeros(model.nq)
    k = 0
    for jid in range(1, model.njoints):
        j, kd = model.joints[jid], kind(model.joints[jid])
        iq = j.idx_q
        if kd == "planar":
            x, y, th = q_ours[k:k + 3]
            q[iq:iq + 4] = [x, y, np.cos(th), np.sin(th)]
        elif kd == "continuous":
            q[iq:iq + 2] = [np.cos(q_ours[k]), np.sin(q_ours[k])]
        else:
            q[iq:iq + j.nq] = q_ours[k:k + j.nq]
        k += OURS_NQ[kd]
    return q


def to_ours_q(model, q):
    out = []
    for jid in range(1, model.njoints):
        j, kd = model.joints[jid], kind(model.joints[jid])
        iq = j.idx_q
        if kd == "planar":
            out += [q[iq], q[iq + 1], float(np.arctan2(q[iq + 3], q[iq + 2]))]
        elif kd == "continuous":
            out.append(float(np.arctan2(q[iq + 1], q[iq])))
        else:
            out += list(q[iq:iq + j.nq])
    return np.array(out)


def random_unit_quaternion(rng):
    x = rng.normal(size=4)
    return x / np.linalg.norm(x)


def sample(model, rng):
    """q in gendyn's layout: positions in ±1, angles within limits (±π when unbounded),
    uniform quaternions; v, a in ±2 (±5 for a); tau in ±10."""
    q = []
    for jid in range(1, model.njoints):
        j, kd = model.joints[jid], kind(model.joints[jid])
        iq = j.idx_q
        if kd == "free-flyer":
            q += list(rng.uniform(-1, 1, 3)) + list(random_unit_quaternion(rng))
        elif kd == "spherical":
            q += list(random_unit_quaternion(rng))
        elif kd == "planar":
            q += list(rng.uniform(-1, 1, 2)) + [rng.uniform(-np.pi, np.pi)]
        else:
            lim = np.pi if kd != "prismatic" else 1.0
            lo, hi = -lim, lim
            if kd != "continuous":
                lo, hi = max(model.lowerPositionLimit[iq], -lim), min(model.upperPositionLimit[iq], lim)
                if not hi > lo:
                    lo, hi = -lim, lim
            q.append(rng.uniform(lo, hi))
    n = model.nv
    return np.array(q), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n), rng.uniform(-10, 10, n)


def with_spherical(model, names):
    """The same model with the named joints replaced by spherical joints (as gendyn's
    Model::set_spherical does): same placements, inertias and body frames."""
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    for jid in range(1, model.njoints):
        jm = pin.JointModelSpherical() if model.names[jid] in names else model.joints[jid]
        nid = new.addJoint(model.parents[jid], jm, model.jointPlacements[jid], model.names[jid])
        new.appendBodyToJoint(nid, model.inertias[jid], pin.SE3.Identity())
    for f in model.frames[1:]:
        if f.type == pin.FrameType.BODY:
            new.addFrame(pin.Frame(f.name, f.parentJoint, 0, f.placement, f.type), False)
    return new


# ---------------------------------------------------------------- random trees
def random_tree(name, rng, types, root_link="base"):
    """A URDF tree: link k+1 hangs from a random earlier link by a joint of types[k], with
    random origins (rpy in ±π), axes, masses and inertias (random SPD about a random COM)."""
    robot = ET.Element("robot", name=name)
    robot.append(ET.Comment(f" Random tree for gendyn's floating-base references, written by "
                            f"tests/reference/floating.py (seeded). Licence: MIT OR Apache-2.0. "))
    links = [root_link]

    def link(lname):
        el = ET.SubElement(robot, "link", name=lname)
        inl = ET.SubElement(el, "inertial")
        ET.SubElement(inl, "origin", xyz=" ".join(f"{x:.6f}" for x in rng.uniform(-0.2, 0.2, 3)),
                      rpy=" ".join(f"{x:.6f}" for x in rng.uniform(-np.pi, np.pi, 3)))
        ET.SubElement(inl, "mass", value=f"{rng.uniform(0.5, 3.0):.6f}")
        a = rng.normal(size=(3, 3))
        i = a @ a.T * 0.02 + np.eye(3) * 0.01
        ET.SubElement(inl, "inertia", ixx=f"{i[0,0]:.6f}", ixy=f"{i[0,1]:.6f}", ixz=f"{i[0,2]:.6f}",
                      iyy=f"{i[1,1]:.6f}", iyz=f"{i[1,2]:.6f}", izz=f"{i[2,2]:.6f}")

    link(root_link)
    for k, t in enumerate(types):
        child = f"link{k + 1}"
        link(child)
        parent = links[rng.integers(0, len(links))]
        j = ET.SubElement(robot, "joint", name=f"j{k + 1}_{t}", type=t)
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=child)
        ET.SubElement(j, "origin", xyz=" ".join(f"{x:.6f}" for x in rng.uniform(-0.5, 0.5, 3)),
                      rpy=" ".join(f"{x:.6f}" for x in rng.uniform(-np.pi, np.pi, 3)))
        if t == "planar":
            ET.SubElement(j, "axis", xyz="0 0 1")
        elif t in ("revolute", "continuous", "prismatic"):
            ax = rng.normal(size=3)
            if rng.uniform() < 0.5:
                ax = np.eye(3)[rng.integers(0, 3)]
            ET.SubElement(j, "axis", xyz=" ".join(f"{x:.6f}" for x in ax / np.linalg.norm(ax)))
        if t in ("revolute", "prismatic"):
            ET.SubElement(j, "limit", lower="-2.5", upper="2.5", effort="50", velocity="5")
        links.append(child)
    tree = ET.ElementTree(robot)
    ET.indent(tree, "  ")
    return tree


TREES = {
    # name: (joint types, root, joints made spherical)
    "floating_tree_a": (["revolute", "floating", "revolute", "planar", "prismatic", "fixed",
                         "continuous", "planar", "revolute", "floating"], "fixed", []),
    "floating_tree_b": (["revolute", "revolute", "floating", "planar", "continuous", "revolute",
                         "fixed", "prismatic", "revolute"], "free-flyer", ["j1_revolute", "j6_revolute"]),
}

ROBOTS = {
    # name: (URDF, root, SRDF pose file and pose name, frames to record)
    "solo12": ("robots/urdf/solo12.urdf", "free-flyer", ("solo_description/srdf/solo.srdf", "standing"),
               ["base_link", "FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
    "talos": ("robots/urdf/talos.urdf", "free-flyer", ("talos_data/srdf/talos.srdf", "half_sitting"),
              ["base_link", "torso_2_link", "left_sole_link", "right_sole_link", "gripper_left_base_link",
               "gripper_right_base_link"]),
}


def srdf_pose(path, name):
    root = ET.parse(path).getroot()
    for gs in root.findall("group_state"):
        if gs.get("name") == name:
            return {j.get("name"): [float(x) for x in j.get("value").split()] for j in gs.findall("joint")}
    raise KeyError(name)


def pose_to_ours(model, pose):
    """An SRDF pose (joint name -> Pinocchio values; absent joints at neutral) in gendyn's
    layout."""
    q = pin.neutral(model)
    for jid in range(1, model.njoints):
        if model.names[jid] in pose:
            j = model.joints[jid]
            vals = pose[model.names[jid]]
            if kind(j) == "continuous" and len(vals) == 1:
                vals = [np.cos(vals[0]), np.sin(vals[0])]
            q[j.idx_q:j.idx_q + j.nq] = vals
    return to_ours_q(model, q)


def state(model, data, frames, q_ours, v, a, tau_in, rng):
    q = to_pin_q(model, q_ours)
    M = np.array(pin.crba(model, data, q), copy=True)
    M = np.triu(M) + np.triu(M, 1).T
    h = np.array(pin.nonLinearEffects(model, data, q, v), copy=True)
    g = np.array(pin.computeGeneralizedGravity(model, data, q), copy=True)
    tau = np.array(pin.rnea(model, data, q, v, a), copy=True)
    aba = np.array(pin.aba(model, data, q, v, tau_in), copy=True)
    C = np.array(pin.computeCoriolisMatrix(model, data, q, v), copy=True)
    # Self-checks: identities Pinocchio must satisfy if we call it right.
    assert deviation(M @ a + h, tau) < SELF_TOL, "M a + h != rnea"
    assert deviation(np.linalg.solve(M, tau_in - h), aba) < SELF_TOL, "aba != M^-1 (tau - h)"
    assert deviation(C @ v + g, h) < SELF_TOL, "C v + g != h"
    dq, dv = (np.array(x, copy=True) for x in pin.computeRNEADerivatives(model, data, q, v, a)[:3][:2])
    daq, dav, dat = (np.array(x, copy=True) for x in pin.computeABADerivatives(model, data, q, v, tau_in))
    ke = pin.computeKineticEnergy(model, data, q, v)
    pe = pin.computePotentialEnergy(model, data, q)
    com = np.array(pin.centerOfMass(model, data, q), copy=True)
    jcom = np.array(pin.jacobianCenterOfMass(model, data, q), copy=True)
    pin.ccrba(model, data, q, v)
    ag, hg = np.array(data.Ag, copy=True), np.array(data.hg.vector, copy=True)
    assert deviation(ag @ v, hg) < SELF_TOL, "A_G v != h_G"
    # The Lie group: integrate a random tangent vector and come back.
    dv_step = rng.uniform(-1, 1, model.nv)
    q_plus = pin.integrate(model, q, dv_step)
    back = pin.difference(model, q, q_plus)
    assert deviation(back, dv_step) < SELF_TOL, "difference(q, integrate(q, v)) != v"
    jint_q = np.array(pin.dIntegrate(model, q, dv_step, pin.ArgumentPosition.ARG0), copy=True)
    jint_v = np.array(pin.dIntegrate(model, q, dv_step, pin.ArgumentPosition.ARG1), copy=True)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    placements, jacs = {}, {}
    for name in frames:
        fid = model.getFrameId(name)
        oMf = data.oMf[fid]
        placements[name] = {"rotation": oMf.rotation.tolist(), "translation": oMf.translation.tolist()}
        jacs[name] = {ref: np.array(pin.computeFrameJacobian(model, data, q, fid, rf), copy=True).tolist()
                      for ref, rf in REFS.items()}
    return {"q": list(q_ours), "qd": v.tolist(), "qdd": a.tolist(), "tau_in": tau_in.tolist(),
            "M": M.tolist(), "h": h.tolist(), "g": g.tolist(), "tau": tau.tolist(), "aba": aba.tolist(),
            "C": C.tolist(), "dtau_dq": dq.tolist(), "dtau_dqd": dv.tolist(), "daba_dq": daq.tolist(),
            "daba_dqd": dav.tolist(), "daba_dtau": dat.tolist(), "kinetic": ke, "potential": pe,
            "com": com.tolist(), "com_jacobian": jcom.tolist(), "centroidal_matrix": ag.tolist(),
            "centroidal_momentum": hg.tolist(), "step": dv_step.tolist(),
            "integrated": [float(x) for x in to_ours_q(model, q_plus)], "integrate_dq": jint_q.tolist(),
            "integrate_dv": jint_v.tolist(), "placements": placements, "jacobians": jacs}


def describe(model):
    return [{"name": model.names[jid], "kind": kind(model.joints[jid]), "nq": OURS_NQ[kind(model.joints[jid])],
             "nv": model.joints[jid].nv} for jid in range(1, model.njoints)]


def build(urdf, root, spherical=()):
    model = (pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()) if root == "free-flyer"
             else pin.buildModelFromUrdf(urdf))
    return with_spherical(model, set(spherical)) if spherical else model


def generate(seed, n_states=None):
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(seed)
    written = []
    cases = []
    for name, (types, root, spherical) in TREES.items():
        path = os.path.join(OUT, name + ".urdf")
        random_tree(name, rng, types).write(path, xml_declaration=True, encoding="utf-8")
        cases.append((name, os.path.relpath(path, ROOT), root, spherical, None, None, 8))
    for name, (urdf, root, (srdf, pose_name), frames) in ROBOTS.items():
        cases.append((name, urdf, root, [], (srdf, pose_name), frames, 6 if name == "solo12" else 3))
    for name, urdf, root, spherical, pose, frames, count in cases:
        model = build(os.path.join(ROOT, urdf), root, spherical)
        data = model.createData()
        if frames is None:
            frames = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        states, poses = [], {}
        if pose is not None:
            q_pose = pose_to_ours(model, srdf_pose(os.path.join(erd_dir(), pose[0]), pose[1]))
            poses[pose[1]] = [float(x) for x in q_pose]
        for k in range(n_states or count):
            q, v, a, tau_in = sample(model, rng)
            if k == 0 and pose is not None:
                q = q_pose
            states.append(state(model, data, frames, [float(x) for x in q], v, a, tau_in, rng))
        ref = {"robot": name, "urdf": urdf, "root": root, "spherical": list(spherical),
               "generator": "tests/reference/floating.py (via generate.py)",
               "versions": {"pin": pin.__version__, "numpy": np.__version__}, "seed": seed,
               "nq": sum(j["nq"] for j in describe(model)), "nv": model.nv,
               "joints": describe(model), "gravity": np.array(model.gravity.linear).tolist(),
               "links": frames, "poses": poses,
               "note": "joints in Pinocchio order with gendyn's per-joint q layout (see the generator's "
                       "docstring); matrices row-major; derivatives, C, dIntegrate in the tangent space; "
                       "centroidal_matrix/momentum at the centre of mass, world-aligned, [linear; angular]; "
                       "integrated = integrate(q, step)",
               "states": states}
        out = os.path.join(OUT, name + ".json")
        with open(out, "w") as fh:
            json.dump(round_floats(ref), fh, separators=(",", ":"))
            fh.write("\n")
        written.append((name, model.nq, model.nv, len(states), os.path.relpath(out, ROOT)))
    return written


if __name__ == "__main__":
    for w in generate(20261215):
        print("%s: nq %d (Pinocchio) nv %d, %d states -> %s" % w)
