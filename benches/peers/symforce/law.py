"""The tracking law of K. D. Do, "Global tracking control of quadrotor VTOL aircraft in
three-dimensional space", derived in SymForce (SymEngine) and generated to C++ and Rust.

A peer of quadtrack's own pipeline (codegen/ on CasADi, then quadtrack-emit), written from the
paper, not from codegen/quadtrack_codegen/model.py: SymForce's symbols, its quaternion and rotation
types and its differentiation. The law is the project's exact variant: the paper's equations with
the corrections of docs/ERRATA.md (cited as "ERRATA n"), sigma = tanh, the linear drag D v1 and
the disturbance estimate F_d_hat of (71) in the drift, and alpha_omega' the total time derivative
along the plant (1) (ERRATA 6). SymForce's epsilon (the small number some of its functions add to
avoid singularities) is zero: no function here takes one, and code generation is told to allow a
zero default epsilon.

The inputs are quadtrack's: the four vectors x, r, p, F_d_hat, slot by slot as the export's layout
(generated/export/law.json) declares them, so that a slot added to the model reaches this peer too.

The long partials (chi of (50), alpha_omega' of (63)) are directional derivatives along the flow,
J_w(e) w', over every time-varying input w alpha_omega may depend on (ERRATA 8), with w' its time
derivative along (1): v1, v1' of (1), q' = 1/2 q (x) [0, omega], and the reference's next
derivatives. SymForce computes them either as d/ds e(w + s w') at s = 0 (`derivative="flow"`) or
as its Jacobian times w' (`"jacobian"`); `Law.d_dt`.
"""

from __future__ import annotations

import json
from pathlib import Path

import symforce

symforce.set_symbolic_api("symengine")
symforce.set_log_level("warning")

import symforce.symbolic as sf  # noqa: E402  (after choosing the symbolic API)

E3 = sf.V3(0, 0, 1)


class Inputs:
    """The four input vectors of quadtrack's layout as SymForce column matrices, with named views of
    their slots (read from the export's layout, never hard-coded offsets)."""

    def __init__(self, layout: list[dict]):
        self.vectors = {d["name"]: sf.Matrix(d["size"], 1).symbolic(d["name"]) for d in layout}
        self._where = {}
        for d in layout:
            for s in d["slots"]:
                self._where[s["name"]] = (d["name"], s["offset"], s["size"])

    def get(self, name: str):
        """The slot `name` as a column (size > 1) or a scalar."""
        vec, off, size = self._where[name]
        v = self.vectors[vec]
        return v[off] if size == 1 else sf.Matrix(v[off : off + size])

    def diag(self, name: str):
        """A diagonal slot (J, K1, K2, K4, D) as its 3x3 matrix."""
        return sf.Matrix.diag(list(self.get(name)))

    def eta1d(self, k: int):
        """k-th time derivative of the reference position, k = 0..4 (5)."""
        return self.get("eta1d" if k == 0 else f"eta1d_d{k}")

    def psid(self, k: int):
        """k-th time derivative of the reference yaw, k = 0..2 (5)."""
        return self.get("psid" if k == 0 else f"psid_d{k}")


def sigma(v):
    """The saturation of Definition 3.1, componentwise: tanh."""
    return sf.Matrix([sf.tanh(c) for c in v])


def sigma_prime(v):
    """sigma'(eta1e) of (26): the diagonal of the Jacobian of sigma, differentiated by SymForce."""
    s = sf.Symbol("s")
    ds = sf.tanh(s).diff(s)
    return sf.Matrix([ds.subs(s, c) for c in v])


def quaternion(q4):
    """A SymForce quaternion of quadtrack's [q0, q1, q2, q3] (scalar first, Hamilton) of (2)."""
    return sf.Quaternion(xyz=sf.V3(q4[1], q4[2], q4[3]), w=q4[0])


def rotation(q4):
    """R1(q) of (2), body to earth, as SymForce's rotation of the quaternion."""
    return sf.Rot3(quaternion(q4)).to_rotation_matrix()


def skew(v):
    """S(v) of Section 2.1, S(v) y = v x y."""
    return sf.Matrix.skew_symmetric(sf.V3(v))


class Law:
    """Every output of the law, as SymForce expressions of the four inputs."""

    def __init__(self, layout: list[dict], derivative: str = "flow"):
        if derivative not in ("flow", "jacobian"):
            raise ValueError(f"derivative must be 'flow' or 'jacobian', not {derivative!r}")
        self.derivative = derivative
        u = self.u = Inputs(layout)
        eta1, v1, q, omega = u.get("eta1"), u.get("v1"), u.get("q"), u.get("omega")
        m, g, k3, gamma = u.get("m"), u.get("g"), u.get("k3"), u.get("gamma")
        K1, K2, K4, J, D = (u.diag(n) for n in ("K1", "K2", "K4", "J", "D"))
        fd = u.get("F_d_hat")

        # Stage 1: errors (17), virtual velocity (21), Delta (22).
        self.eta1e = eta1 - u.eta1d(0)
        self.Delta = 1 + v1.dot(v1) / 2
        sig_e = sigma(self.eta1e)
        self.alpha_v1 = -K1 * sig_e / self.Delta + u.eta1d(1)
        self.v1e = v1 - self.alpha_v1

        # G1 and F1 (26); det G1 (27). G1 = I - a v1^T is a rank-one update of I, so its inverse is
        # I + a v1^T / det G1 (Sherman-Morrison), with det G1 = 1 - v1^T a (27).
        a = K1 * sig_e / self.Delta**2
        self.det_G1 = 1 - v1.dot(a)
        dsig_e = sigma_prime(self.eta1e)
        F1 = K1 * sf.Matrix.diag(list(dsig_e)) / self.Delta * (-K1 * sig_e / self.Delta + self.v1e)

        def g1_inv(rhs):
            return rhs + a * (v1.dot(rhs) / self.det_G1)

        # Omega (39), with the drift of (71) and linear drag compensated (certainty equivalence):
        # f R1(alpha_q) e3 = (39) - F_d_hat + D v1 (ERRATA 1: (39) already has eta1d'').
        drag = D * v1
        self.Omega = m * g1_inv(-K2 * sigma(self.v1e) - F1 - gamma * sig_e + u.eta1d(2)) + m * g * E3 - fd + drag
        # f (42).
        self.f = sf.sqrt(self.Omega.dot(self.Omega))
        # alpha_phi (44), alpha_theta (45), alpha_psi = psid (34).
        psid = u.psid(0)
        O1, O2, O3 = self.Omega
        self.alpha_phi = sf.asin((sf.sin(psid) * O1 - sf.cos(psid) * O2) / self.f)
        self.alpha_theta = sf.atan((sf.cos(psid) * O1 + sf.sin(psid) * O2) / O3)
        # alpha_q = q(alpha_eta2) (36), (4): ZYX, R = Rz(psi) Ry(theta) Rx(phi).
        aq = sf.Rot3.from_yaw_pitch_roll(psid, self.alpha_theta, self.alpha_phi).q
        self.alpha_q_sf = aq
        self.alpha_q = sf.V4(aq.w, aq.x, aq.y, aq.z)

        # The flow: the time derivative of every time-varying input alpha_omega depends on (ERRATA
        # 8), along (1) with the drift of (71): v1' = -g e3 + (F_d_hat - D v1)/m + f R1(q) e3 / m,
        # q' = 1/2 q (x) [0, omega] (2).
        accel = -g * E3 + (fd - drag) / m + self.f * rotation(q) * E3 / m
        qd = quaternion(q) * sf.Quaternion(xyz=sf.V3(omega), w=0)
        qdot = sf.V4(qd.w, qd.x, qd.y, qd.z) / 2
        self.w = sf.Matrix.block_matrix([
            [eta1], [v1], [q], [u.eta1d(0)], [u.eta1d(1)], [u.eta1d(2)], [u.eta1d(3)],
            [sf.Matrix([[u.psid(0)]])], [sf.Matrix([[u.psid(1)]])],
        ])
        self.wdot = sf.Matrix.block_matrix([
            [v1], [accel], [qdot], [u.eta1d(1)], [u.eta1d(2)], [u.eta1d(3)], [u.eta1d(4)],
            [sf.Matrix([[u.psid(1)]])], [sf.Matrix([[u.psid(2)]])],
        ])

        # chi (50): the Euler-rate matrix times [alpha_phi', alpha_theta', psid'].
        ae2_dot = self.d_dt(sf.V2(self.alpha_phi, self.alpha_theta))
        sph, cph = sf.sin(self.alpha_phi), sf.cos(self.alpha_phi)
        sth, cth = sf.sin(self.alpha_theta), sf.cos(self.alpha_theta)
        rates = sf.Matrix33(1, 0, -sth, 0, cph, cth * sph, 0, -sph, cth * cph)
        self.chi = rates * sf.V3(ae2_dot[0], ae2_dot[1], u.psid(1))

        # Stage 2: z = conj(alpha_q) (x) q (52), G2 (56), alpha_omega (59), omega_e (48).
        z = aq.conj() * quaternion(q)
        self.z0, self.zbar = z.w, sf.V3(z.x, z.y, z.z)
        G2 = self.z0 * sf.I3() + skew(self.zbar)
        self.alpha_omega = -k3 * G2.T * self.zbar + self.chi
        self.omega_e = omega - self.alpha_omega

        # alpha_omega': its total time derivative along (1) (ERRATA 6, the exact variant); tau (63).
        self.alpha_omega_dot = self.d_dt(self.alpha_omega)
        Jw = J * omega
        self.tau = -J * K4 * self.omega_e + omega.cross(Jw) + J * self.alpha_omega_dot

        # Rotor forces (66): the allocation matrix of (3) inverted by SymForce.
        L, Ca = u.get("L"), u.get("Ca")
        alloc = sf.Matrix44(1, 1, 1, 1, 0, -L, 0, L, -L, 0, L, 0, -Ca, Ca, -Ca, Ca)
        self.rotors = alloc.inv() * sf.V4(self.f, *self.tau)

    def d_dt(self, e):
        """Total time derivative of e(w) along the flow, by SymForce's differentiation, one of two ways
        (`derivative`):

        * "flow": the directional derivative as one derivative in a scalar: d/ds e(w + s w') at
          s = 0 (the default: about a quarter of the operations of the other after CSE);
        * "jacobian": SymForce's Jacobian over w times w', the textbook form of (50) and (63).
        """
        if self.derivative == "jacobian":
            return e.jacobian(self.w) * self.wdot
        s = sf.Symbol("s_flow")
        moved = e.subs({self.w[i]: self.w[i] + s * self.wdot[i] for i in range(self.w.shape[0])})
        return moved.diff(s).subs(s, 0)

    def outputs(self) -> dict:
        """The step's outputs under the golden vectors' names (generated/golden/golden.json)."""
        return {
            "Omega": self.Omega, "f": self.f, "alpha_phi": self.alpha_phi, "alpha_theta": self.alpha_theta,
            "alpha_q": self.alpha_q, "chi": self.chi, "z0": self.z0, "zbar": self.zbar,
            "alpha_omega": self.alpha_omega, "alpha_omega_dot": self.alpha_omega_dot, "omega_e": self.omega_e,
            "tau": self.tau, "rotors": self.rotors, "eta1e": self.eta1e, "v1e": self.v1e,
            "alpha_v1": self.alpha_v1, "Delta": self.Delta, "det_G1": self.det_G1,
        }


def load_layout(root: Path) -> list[dict]:
    """The law's input layout from quadtrack's export."""
    return json.loads((root / "generated" / "export" / "law.json").read_text())["layout"]
