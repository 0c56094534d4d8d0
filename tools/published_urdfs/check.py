#!/usr/bin/env python3
"""Loads published robots with tact and with Pinocchio and compares the algorithms.

The URDFs come from the `example-robot-data` package on PyPI (installed with Pinocchio,
package `pin`, if they are missing); nothing of them is copied into the repository. For
each robot of ROBOTS, on random states, the script runs

    tact model eval --urdf PATH --root ROOT --input states.json --output out.json

and compares with Pinocchio, in tact's layout: RNEA, CRBA, ABA (judged by the backward
error of tact's a in Pinocchio's M a = τ − c; the forward error, up to cond(M) times
larger, is printed too), the nonlinear effects, the generalised gravity, the centre of mass and its Jacobian, and every link's placement
and Jacobian (world-aligned at the link origin, linear rows first). It prints the
largest error of each quantity per robot and fails if one exceeds TOL relative to
max(1, |value|).

Conventions bridged here:
- Pinocchio's continuous joints take (cos θ, sin θ), tact's take θ.
- Pinocchio orders joints by its own traversal; the mapping goes through joint names.
- Mimic joints: Pinocchio is built without mimic support (each mimic joint free), and its
  results are reduced with the coupling q_full = G q + offset: M = Gᵀ M_full G,
  τ = Gᵀ τ_full, J = J_full G, and ABA solves M a = τ − Gᵀ c_full.
- Centre of mass with a fixed root: tact counts the links welded to the world, Pinocchio
  keeps them on its universe joint (model.inertias[0]) out of centerOfMass; they are
  added back here.

`--survey` also loads every URDF of the package with tact alone and prints which load
and why the others are refused.

Usage: python3 tools/published_urdfs/check.py [--tact PATH] [--states N] [--survey]
(run from the repository; builds target/release/tact when --tact is not given).
"""

import argparse
import json
import pathlib
import site
import subprocess
import sys
import tempfile

TOL = 1e-9

# (name, maker, path under example-robot-data/robots, root)
ROBOTS = [
    ("ur5", "Universal Robots", "ur_description/urdf/ur5_robot.urdf", "fixed"),
    ("panda", "Franka Emika", "panda_description/urdf/panda.urdf", "fixed"),
    ("kinova", "Kinova", "kinova_description/robots/kinova.urdf", "fixed"),
    ("baxter", "Rethink Robotics", "baxter_description/urdf/baxter.urdf", "fixed"),
    ("solo12", "Open Dynamic Robot Initiative", "solo_description/robots/solo12.urdf", "free-flyer"),
    ("go2", "Unitree", "go2_description/urdf/go2.urdf", "free-flyer"),
    ("talos", "PAL Robotics", "talos_data/robots/talos_full_v2.urdf", "free-flyer"),
    ("g1", "Unitree", "g1_description/urdf/g1_29dof_rev_1_0.urdf", "free-flyer"),
    ("icub", "IIT", "icub_description/robots/icub.urdf", "free-flyer"),
]


def ensure_packages():
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", "pin", "example-robot-data"])
        site.main()


def robots_dir():
    roots = [pathlib.Path(p) for p in site.getsitepackages() + sys.path if p]
    for r in roots:
        d = r / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    sys.exit("example-robot-data not found (pip install example-robot-data)")


def find(base, rel):
    p = base / rel
    if p.exists():
        return p
    # Older and newer releases moved some files between urdf/ and robots/.
    hits = sorted(base.rglob(pathlib.Path(rel).name))
    if not hits:
        raise FileNotFoundError(rel)
    return hits[0]


def tact_binary(arg):
    if arg:
        return arg
    repo = pathlib.Path(__file__).resolve().parents[2]
    subprocess.check_call(["cargo", "build", "--release", "--quiet", "--bin", "tact"], cwd=repo)
    return str(repo / "target" / "release" / "tact")


class Layout:
    """Maps between tact's coordinates and Pinocchio's for one robot."""

    def __init__(self, np, pin, pmodel, tact_joints, nv):
        self.np = np
        self.pin = pin
        self.pm = pmodel
        self.nv = nv
        # G: pinocchio velocity = G · tact velocity; q_map: how to fill pinocchio's q.
        G = np.zeros((pmodel.nv, nv))
        self.q_map = []  # (pin idx_q, pin nq, tact q index, multiplier, offset)
        for j in tact_joints:
            if j["type"] in ("fixed", "free-flyer", "planar"):
                if j["type"] == "free-flyer":
                    jid = pmodel.getJointId("root_joint")
                    iv, iq = pmodel.joints[jid].idx_v, pmodel.joints[jid].idx_q
                    G[iv:iv + 6, 0:6] = np.eye(6)
                    self.q_map.append(("free", iq, 0))
                elif j["type"] == "planar":
                    raise ValueError("planar roots are not compared")
                continue
            jid = pmodel.getJointId(j["name"])
            if jid >= pmodel.njoints:
                raise ValueError(f"Pinocchio has no joint {j['name']}")
            pj = pmodel.joints[jid]
            mult = j.get("mimic", {}).get("multiplier", 1.0)
            off = j.get("mimic", {}).get("offset", 0.0)
            G[pj.idx_v, j["v_index"]] += mult
            self.q_map.append(("joint", pj.idx_q, pj.nq, j["q_index"], mult, off))
        self.G = G

    def q(self, q):
        np = self.np
        out = np.zeros(self.pm.nq)
        for m in self.q_map:
            if m[0] == "free":
                out[m[1]:m[1] + 7] = q[0:7]
            else:
                _, iq, nq, qi, mult, off = m
                theta = mult * q[qi] + off
                if nq == 2:
                    out[iq:iq + 2] = [np.cos(theta), np.sin(theta)]
                else:
                    out[iq] = theta
        return out


def random_states(np, rng, info, n):
    """Random states inside the limits (unbounded joints in [-π, π])."""
    nq, nv = info["nq"], info["nv"]
    lo = np.full(nq, -np.pi)
    hi = np.full(nq, np.pi)
    for j in info["joints"]:
        if j["nq"] == 1 and j.get("lower") is not None:
            lo[j["q_index"]], hi[j["q_index"]] = j["lower"], j["upper"]
    states = []
    for _ in range(n):
        q = rng.uniform(lo, hi)
        if info["root"] == "free-flyer":
            q[0:3] = rng.uniform(-1, 1, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
        states.append({
            "q": q.tolist(),
            "v": rng.normal(size=nv).tolist(),
            "a": rng.normal(size=nv).tolist(),
            "tau": rng.normal(size=nv).tolist(),
        })
    return states


def compare(np, pin, path, root, tact, n_states, seed):
    root_joint = pin.JointModelFreeFlyer() if root == "free-flyer" else None
    pm = pin.buildModelFromUrdf(str(path), root_joint) if root_joint else pin.buildModelFromUrdf(str(path))
    pd = pm.createData()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        info_json = subprocess.run([tact, "model", "info", str(path), "--root", root, "--json"],
                                   check=True, capture_output=True, text=True).stdout
        info = json.loads(info_json)
        rng = np.random.default_rng(seed)
        states = random_states(np, rng, info, n_states)
        (tmp / "in.json").write_text(json.dumps({"states": states}))
        subprocess.run([tact, "model", "eval", "--urdf", str(path), "--root", root,
                        "--input", str(tmp / "in.json"), "--output", str(tmp / "out.json"), "--compact"],
                       check=True)
        out = json.loads((tmp / "out.json").read_text())
    layout = Layout(np, pin, pm, out["joints"], out["nv"])
    G = layout.G
    errors = {}

    def err(name, got, want):
        got = np.asarray(got, dtype=float)
        want = np.asarray(want, dtype=float)
        if got.shape != want.shape:
            raise ValueError(f"{name}: shape {got.shape} vs {want.shape}")
        rel = np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want))) if got.size else 0.0
        errors[name] = max(errors.get(name, 0.0), float(rel))

    m0 = pm.inertias[0].mass
    c0 = pm.inertias[0].lever
    has_mimic = any("mimic" in j for j in out["joints"])
    for s_in, s in zip(states, out["states"]):
        q, v, a, tau = (np.array(s_in[k]) for k in ("q", "v", "a", "tau"))
        pq, pv, pa = layout.q(q), G @ v, G @ a
        err("rnea", s["rnea"], G.T @ pin.rnea(pm, pd, pq, pv, pa))
        M_full = pin.crba(pm, pd, pq)
        M_full = np.triu(M_full) + np.triu(M_full, 1).T
        M = G.T @ M_full @ G
        err("crba", s["crba"], M)
        nle = G.T @ pin.nonLinearEffects(pm, pd, pq, pv)
        err("nonlinear_effects", s["nonlinear_effects"], nle)
        err("gravity", s["gravity"], G.T @ pin.computeGeneralizedGravity(pm, pd, pq))
        if has_mimic:
            err("aba", s["aba"], np.linalg.solve(M, tau - nle))
        else:
            err("aba", s["aba"], pin.aba(pm, pd, pq, pv, tau))
        # The forward error of a = M⁻¹(τ − c) grows with cond(M) (icub's near-massless
        # links make it 7e10); the backward error of tact's a in Pinocchio's equation,
        # |M a − b| / (|M| |a| + |b|) (max norms), does not.
        a_t, b = np.asarray(s["aba"]), tau - nle
        backward = np.max(np.abs(M @ a_t - b)) / (np.max(np.abs(M).sum(axis=1)) * np.max(np.abs(a_t)) + np.max(np.abs(b)))
        errors["aba_residual"] = max(errors.get("aba_residual", 0.0), float(backward))
        errors["cond_M"] = max(errors.get("cond_M", 0.0), float(np.linalg.cond(M)))
        com = pin.centerOfMass(pm, pd, pq)
        mass = pd.mass[0]
        total = mass + m0
        err("com", s["com"], (com * mass + c0 * m0) / total)
        Jc = pin.jacobianCenterOfMass(pm, pd, pq)
        err("com_jacobian", s["com_jacobian"], Jc @ G * (mass / total))
        pin.computeJointJacobians(pm, pd, pq)
        pin.updateFramePlacements(pm, pd)
        for link in out["links"]:
            fid = pm.getFrameId(link, pin.FrameType.BODY)
            if fid >= len(pm.frames):
                fid = pm.getFrameId(link)
            X = pd.oMf[fid]
            err("placements", s["placements"][link]["translation"], X.translation)
            err("placements", s["placements"][link]["rotation"], X.rotation)
            J = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            err("jacobians", s["jacobians"][link], J @ G)
    return out["nv"], len(out["links"]), errors, info["total_mass"], float(sum(i.mass for i in pm.inertias))


def survey(base, tact):
    loaded, refused = [], []
    for path in sorted(base.rglob("*.urdf")):
        r = subprocess.run([tact, "model", "info", str(path), "--json"], capture_output=True, text=True)
        # The error without the file's absolute path.
        message = r.stderr.strip().replace(str(path), path.name)
        (loaded if r.returncode == 0 else refused).append((path.relative_to(base), message))
    print(f"\nsurvey: {len(loaded)} of {len(loaded) + len(refused)} URDFs load; refused:")
    for p, e in refused:
        print(f"  {p}: {e.removeprefix('error: ') or '?'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tact", help="the tact binary (default: build target/release/tact)")
    ap.add_argument("--states", type=int, default=20, help="random states per robot")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--survey", action="store_true", help="also try every URDF of the package")
    args = ap.parse_args()
    ensure_packages()
    import numpy as np
    import pinocchio as pin

    base = robots_dir()
    tact = tact_binary(args.tact)
    print(f"Pinocchio {pin.__version__}, {args.states} random states per robot, tolerance {TOL:g} "
          "(relative to max(1, |value|))")
    keys = ["rnea", "crba", "aba_residual", "nonlinear_effects", "gravity", "com", "com_jacobian",
            "placements", "jacobians", "aba", "cond_M"]
    print(f"{'robot':8} {'maker':30} {'root':10} {'nv':>3} {'links':>5} {'mass kg':>9} " + " ".join(f"{k[:8]:>8}" for k in keys))
    failed = []
    for name, maker, rel, root in ROBOTS:
        try:
            path = find(base, rel)
            nv, nlinks, errors, mass, pin_mass = compare(np, pin, path, root, tact, args.states, args.seed)
        except (subprocess.CalledProcessError, ValueError, FileNotFoundError) as e:
            detail = getattr(e, "stderr", None) or str(e)
            print(f"{name:8} {maker:30} {root:10} FAILED: {detail}")
            failed.append(name)
            continue
        # The forward error of ABA is printed, not judged: it is cond(M) times the residual.
        worst = max(v for k, v in errors.items() if k not in ("aba", "cond_M"))
        print(f"{name:8} {maker:30} {root:10} {nv:3} {nlinks:5} {mass:9.3f} "
              + " ".join(f"{errors[k]:8.1e}" for k in keys))
        if worst > TOL or abs(mass - pin_mass) > TOL * max(1.0, pin_mass):
            failed.append(name)
    if args.survey:
        survey(base, tact)
    if failed:
        sys.exit(f"beyond {TOL:g}: {', '.join(failed)}")
    print(f"all {len(ROBOTS)} robots agree with Pinocchio within {TOL:g}")


if __name__ == "__main__":
    main()
