#!/usr/bin/env python3
"""Conformance: run `gendyn eval` on every URDF that example-robot-data ships and compare
M, h, g and tau with numeric Pinocchio (joints mapped by name, continuous joints as one
angle), at 3 seeded random states each, to 1e-10 in the norm of docs/theory.md §1.

Two passes. First every URDF as a fixed-base tree (the root link welded to the world);
then every URDF with a free-flyer root (Pinocchio's JointModelFreeFlyer, gendyn's
`--floating-base`): the legged robots and humanoids as they move, q = [base position,
quaternion, joints], M, h, g, tau over nv = 6 + joints, joints mapped by name. Files that
Pinocchio itself cannot load, or that gendyn rejects by design, are SKIP with the reason.

Run (from the repository root):
  cargo build --release -p gendyn-cli
  /tmp/ref-venv/bin/python tests/reference/conformance.py [--bin target/release/gendyn] [--markdown]
Exit status 1 if any file FAILs.
"""
import argparse, glob, json, os, re, subprocess, sys
import xml.etree.ElementTree as ET
import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from common import moving_joints, to_pin_q, sample_state, deviation  # noqa: E402
import floating  # noqa: E402

TOL = 1e-10


def erd_dir():
    return os.path.normpath(os.path.join(os.path.dirname(pin.__file__), "..", "..", "..", "..",
                                         "share", "example-robot-data", "robots"))


def indefinite_link(path, message):
    """If gendyn rejected an indefinite inertia, confirm it independently from the XML:
    return a SKIP reason, or None when the claim does not hold."""
    m = re.search(r'link "([^"]+)" <inertial>: inertia tensor is not positive semi-definite', message)
    if not m:
        return None
    link = next((l for l in ET.parse(path).getroot().findall("link") if l.get("name") == m.group(1)), None)
    t = link.find("inertial/inertia").attrib
    I = np.array([[float(t[a]) for a in r] for r in (("ixx", "ixy", "ixz"), ("ixy", "iyy", "iyz"), ("ixz", "iyz", "izz"))])
    ev = np.linalg.eigvalsh(I)
    if ev[0] >= -1e-9 * abs(ev).max():
        return None
    return (f"indefinite inertia tensor at link {m.group(1)} (eigenvalues {ev[0]:.2e}..{ev[-1]:.2e}, checked "
            "here with numpy), beyond gendyn's tolerance of 1e-7 kg·m²: refused unless loaded with "
            "--repair-inertia (docs/theory.md §1), which changes the tensor; Pinocchio accepts it")


def check(path, exe, rng):
    try:
        model = pin.buildModelFromUrdf(path)
    except Exception as e:  # noqa: BLE001
        return "SKIP", 0, f"Pinocchio cannot load it: {str(e).splitlines()[0][-60:]}", None
    for i in range(1, model.njoints):
        j = model.joints[i]
        if j.nv != 1:
            return "SKIP", model.nv, f"joint {model.names[i]} is {j.shortname()}: checked in the free-flyer pass", None
    if model.nv == 0:
        return "SKIP", 0, "no moving joints", None
    data = model.createData()
    names = [name for _, name, *_ in moving_joints(model)]
    worst = 0.0
    for _ in range(3):
        th, qd, qdd, _ = sample_state(model, rng)
        args = [exe, "eval", path, "--json"]
        # our coordinate order comes back in joint_names; first ask for it with a zero call
        probe = subprocess.run(args + ["--q", ",".join(["0"] * model.nv)], capture_output=True, text=True)
        if probe.returncode != 0:
            why = indefinite_link(path, probe.stderr)
            if why:
                return "SKIP", model.nv, why, None
            return "FAIL", model.nv, "gendyn: " + probe.stderr.strip().splitlines()[-1][:160], None
        ours_names = json.loads(probe.stdout)["joint_names"]
        if sorted(ours_names) != sorted(names):
            return "FAIL", model.nv, f"joint sets differ: {set(ours_names) ^ set(names)}", None
        idx = [names.index(n) for n in ours_names]  # ours k <- pin idx[k]
        fmt = lambda v: ",".join(repr(float(v[i])) for i in idx)  # noqa: E731
        r = subprocess.run(args + ["--q", fmt(th), "--qd", fmt(qd), "--qdd", fmt(qdd)], capture_output=True, text=True)
        if r.returncode != 0:
            return "FAIL", model.nv, "gendyn: " + r.stderr.strip()[:100], None
        out = json.loads(r.stdout)
        q = to_pin_q(model, th)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        refs = {"M": M[np.ix_(idx, idx)],
                "h": pin.nonLinearEffects(model, data, q, qd)[idx],
                "g": pin.computeGeneralizedGravity(model, data, q)[idx],
                "tau": pin.rnea(model, data, q, qd, qdd)[idx]}
        for key, ref in refs.items():
            d = deviation(np.array(out[key]), ref)
            worst = max(worst, d)
            if d > TOL:
                return "FAIL", model.nv, f"{key} deviates by {d:.2e}", worst
    return "PASS", model.nv, "", worst


def entry_names(model):
    """(configuration names in gendyn's per-joint layout, velocity names), Pinocchio joint
    order, named as `gendyn inspect --json` names them."""
    qn, vn = [], []
    suffix = {"free-flyer": (["x", "y", "z", "qx", "qy", "qz", "qw"], ["vx", "vy", "vz", "wx", "wy", "wz"]),
              "planar": (["x", "y", "theta"], ["vx", "vy", "w"])}
    for jid in range(1, model.njoints):
        name, kd = model.names[jid], floating.kind(model.joints[jid])
        if kd in suffix:
            qn += [f"{name}.{x}" for x in suffix[kd][0]]
            vn += [f"{name}.{x}" for x in suffix[kd][1]]
        else:
            qn.append(name)
            vn.append(name)
    return qn, vn


def check_floating(path, exe, rng):
    """One URDF with a free-flyer root, at 3 seeded states."""
    try:
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    except Exception as e:  # noqa: BLE001
        return "SKIP", 0, f"Pinocchio cannot load it: {str(e).splitlines()[0][-60:]}", None
    try:
        qn, vn = entry_names(model)
    except ValueError as e:
        return "SKIP", model.nv, str(e), None
    inspect = subprocess.run([exe, "inspect", path, "--floating-base", "--json"], capture_output=True, text=True)
    if inspect.returncode != 0:
        why = indefinite_link(path, inspect.stderr)
        if why:
            return "SKIP", model.nv, why, None
        return "FAIL", model.nv, "gendyn: " + inspect.stderr.strip().splitlines()[-1][:160], None
    ours = json.loads(inspect.stdout)
    if sorted(ours["configuration_names"]) != sorted(qn) or sorted(ours["velocity_names"]) != sorted(vn):
        return "FAIL", model.nv, "entry sets differ", None
    iq = [qn.index(n) for n in ours["configuration_names"]]
    iv = [vn.index(n) for n in ours["velocity_names"]]
    data = model.createData()
    worst = 0.0
    for _ in range(3):
        q_ours, qd, qdd, _ = floating.sample(model, rng)
        fmt = lambda v, idx: ",".join(repr(float(v[i])) for i in idx)  # noqa: E731
        r = subprocess.run([exe, "eval", path, "--floating-base", "--json", "--q", fmt(q_ours, iq),
                            "--qd", fmt(qd, iv), "--qdd", fmt(qdd, iv)], capture_output=True, text=True)
        if r.returncode != 0:
            return "FAIL", model.nv, "gendyn: " + r.stderr.strip()[:100], None
        out = json.loads(r.stdout)
        q = floating.to_pin_q(model, q_ours)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        refs = {"M": M[np.ix_(iv, iv)],
                "h": pin.nonLinearEffects(model, data, q, qd)[iv],
                "g": pin.computeGeneralizedGravity(model, data, q)[iv],
                "tau": pin.rnea(model, data, q, qd, qdd)[iv]}
        for key, ref in refs.items():
            d = deviation(np.array(out[key]), ref)
            worst = max(worst, d)
            if d > TOL:
                return "FAIL", model.nv, f"{key} deviates by {d:.2e}", worst
    return "PASS", model.nv, "", worst


def table(title, rows, markdown):
    if markdown:
        print(f"\n**{title}**\n")
        print("| URDF (example-robot-data 6.0.0) | nv | result | worst deviation | note |")
        print("|---|---|---|---|---|")
        for name, nv, status, worst, why in rows:
            print(f"| {name} | {nv} | {status} | {'' if worst is None else f'{worst:.1e}'} | {why} |")
    else:
        print(f"\n{title}")
        for name, nv, status, worst, why in rows:
            w = "" if worst is None else f"{worst:.1e}"
            print(f"{status:4s}  {name:70s} nv={nv:3d}  {w:8s} {why}")
    counts = {s: sum(1 for r in rows if r[2] == s) for s in ("PASS", "FAIL", "SKIP")}
    print(f"\n{counts['PASS']} passed, {counts['FAIL']} failed, {counts['SKIP']} skipped")
    return counts["FAIL"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "gendyn"))
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = ap.parse_args()
    base = erd_dir()
    files = sorted(glob.glob(os.path.join(base, "**", "*.urdf"), recursive=True))
    rng = np.random.default_rng(7)
    fixed, free = [], []
    for f in files:
        status, nv, why, worst = check(f, args.bin, rng)
        fixed.append((os.path.relpath(f, base), nv, status, worst, why))
    for f in files:
        status, nv, why, worst = check_floating(f, args.bin, rng)
        free.append((os.path.relpath(f, base), nv, status, worst, why))
    failed = table("Fixed base (root link welded to the world)", fixed, args.markdown)
    failed += table("Free-flyer root (--floating-base)", free, args.markdown)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
