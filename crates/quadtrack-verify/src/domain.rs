//! The valid domain the pointwise checks sample, mirroring the golden domain of the build step
//! (`codegen/quadtrack_codegen/golden.py`): two parameter sets, two references, position errors up
//! to 20 m per axis (scaled by `10^U(-3, 0)`), `|v1| <= 5 m/s`, attitudes uniform on `S^3` with every
//! 7th point `|q0| <= 1e-2` and every 11th upside down, rates in `[-3, 3]^3 rad/s`, a non-zero
//! `F_d_hat` at odd points, and only points with `Omega_3 > 1e-3 N` and `det G1 > 0` kept.

use crate::law::Law;

/// `p` of the paper's Section 6: `m = 0.5 kg`, `g = 9.81`, `L = 0.25 m`, `Ca = 0.05 m`,
/// `J = 1e-3 diag(5, 5, 9) kg m^2`, `K1 = K2 = 0.5 I`, `k3 = 5`, `K4 = 10 I`, `gamma = 0.5`.
pub const PAPER_P: [f64; 18] = [
    0.5, 9.81, 0.25, 0.05, 5e-3, 5e-3, 9e-3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 5.0, 10.0, 10.0, 10.0,
    0.5,
];

/// The golden domain's second parameter set: a 1.2 kg vehicle with other, unequal gains.
pub const HEAVY_P: [f64; 18] = [
    1.2, 9.80665, 0.3, 0.03, 0.011, 0.013, 0.021, 0.4, 0.6, 0.5, 0.7, 0.5, 0.6, 3.0, 8.0, 12.0,
    6.0, 0.7,
];

/// A reference with analytic derivatives of every order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    /// Section 6: `eta1d = [10 sin(0.01 t), 10 cos(0.01 t), 0.1 t]`, `psid = 0.01 t`.
    PaperHelix,
    /// `eta1d = [3 sin(0.4 t), 3 cos(0.4 t), 1 + 0.5 sin(0.3 t)]`, `psid = 0.1 t + 0.5 sin(0.2 t)`.
    Fast,
}

impl Reference {
    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Reference::PaperHelix => "paper helix",
            Reference::Fast => "fast",
        }
    }

    /// The `k`-th time derivative of axis `i` (0..3 position, 3 yaw) at `t`.
    pub fn derivative(self, i: usize, k: u32, t: f64) -> f64 {
        use core::f64::consts::FRAC_PI_2;
        // (amplitude, frequency, phase) sinusoids plus offset + rate * t.
        let (terms, off, rate): (&[(f64, f64, f64)], f64, f64) = match (self, i) {
            (Reference::PaperHelix, 0) => (&[(10.0, 0.01, 0.0)], 0.0, 0.0),
            (Reference::PaperHelix, 1) => (&[(10.0, 0.01, FRAC_PI_2)], 0.0, 0.0),
            (Reference::PaperHelix, 2) => (&[], 0.0, 0.1),
            (Reference::PaperHelix, _) => (&[], 0.0, 0.01),
            (Reference::Fast, 0) => (&[(3.0, 0.4, 0.0)], 0.0, 0.0),
            (Reference::Fast, 1) => (&[(3.0, 0.4, FRAC_PI_2)], 0.0, 0.0),
            (Reference::Fast, 2) => (&[(0.5, 0.3, 0.0)], 1.0, 0.0),
            (Reference::Fast, _) => (&[(0.5, 0.2, 0.0)], 0.0, 0.1),
        };
        let base = match k {
            0 => off + rate * t,
            1 => rate,
            _ => 0.0,
        };
        base + terms
            .iter()
            .map(|&(a, w, ph)| a * w.powi(k as i32) * (w * t + ph + f64::from(k) * FRAC_PI_2).sin())
            .sum::<f64>()
    }

    /// `r` shifted by `s` orders: `s = 0` is `r(t)` (18), `s = 1` its time derivative
    /// `[eta1d', ..., eta1d^(5), psid', psid'', psid''']`, `s = 2` the second.
    pub fn r_shifted(self, t: f64, s: u32) -> [f64; 18] {
        let mut r = [0.0; 18];
        for k in 0..5u32 {
            for i in 0..3 {
                r[3 * k as usize + i] = self.derivative(i, k + s, t);
            }
        }
        for k in 0..3u32 {
            r[15 + k as usize] = self.derivative(3, k + s, t);
        }
        r
    }

    /// `r(t)`: `[eta1d, eta1d', eta1d'', eta1d''', eta1d'''' (3 each), psid, psid', psid'']`.
    pub fn r(self, t: f64) -> [f64; 18] {
        self.r_shifted(t, 0)
    }
}

/// The initial state of Section 6: `eta1 = [5, 1, 1]`, `v1 = 0`, `omega = 0`, and the printed
/// `q(0) = [0.883, 0.3, -0.2, -0.3]` normalised (its norm is 0.999844, ERRATA 13).
pub fn paper_initial_state() -> [f64; 13] {
    let q = [0.883_f64, 0.3, -0.2, -0.3];
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut x = [0.0; 13];
    x[..3].copy_from_slice(&[5.0, 1.0, 1.0]);
    for i in 0..4 {
        x[6 + i] = q[i] / n;
    }
    x
}

/// One point of the domain: the law's inputs, with the reference and the time they came from
/// (so that the reference's own derivatives are known exactly).
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The state `[eta1, v1, q, omega]`.
    pub x: [f64; 13],
    /// The parameters.
    pub p: [f64; 18],
    /// `F_d_hat`.
    pub fd: [f64; 3],
    /// The reference.
    pub reference: Reference,
    /// Its time.
    pub t: f64,
    /// Where the point came from, for the report.
    pub label: String,
}

impl Point {
    /// `r(t)`.
    pub fn r(&self) -> [f64; 18] {
        self.reference.r(self.t)
    }
}

/// splitmix64: small, seedable, good enough to spread points.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in `[a, b)`.
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// Standard normal (Box-Muller).
    pub fn gauss(&mut self) -> f64 {
        let u = 1.0 - self.unit();
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (2.0 * core::f64::consts::PI * v).cos()
    }
    fn unit_vec<const N: usize>(&mut self) -> [f64; N] {
        loop {
            let v: [f64; N] = core::array::from_fn(|_| self.gauss());
            let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if n > 1e-6 {
                return v.map(|a| a / n);
            }
        }
    }
}

fn qmul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// One raw draw (before rejection) of the `k`-th candidate.
fn draw(rng: &mut Rng, k: usize, kept: usize) -> Point {
    let p = if kept % 2 == 0 { PAPER_P } else { HEAVY_P };
    let reference = if (kept / 2) % 2 == 0 {
        Reference::PaperHelix
    } else {
        Reference::Fast
    };
    let t = rng.uniform(0.0, 300.0);
    let r = reference.r(t);
    let scale = 10f64.powf(rng.uniform(-3.0, 0.0));
    let mut x = [0.0; 13];
    for i in 0..3 {
        x[i] = r[i] + scale * rng.uniform(-20.0, 20.0);
    }
    let speed = rng.uniform(0.0, 5.0);
    let dir: [f64; 3] = rng.unit_vec();
    for i in 0..3 {
        x[3 + i] = speed * dir[i];
    }
    let (q, kind) = if k % 11 == 0 {
        // Upside down: a rotation by pi - (0..0.1) about a random horizontal axis, then a yaw.
        let a = rng.uniform(0.0, 2.0 * core::f64::consts::PI);
        let ang = core::f64::consts::PI - rng.uniform(0.0, 0.1);
        let (s, c) = (ang / 2.0).sin_cos();
        let tilt = [c, s * a.cos(), s * a.sin(), 0.0];
        let yaw = rng.uniform(-core::f64::consts::PI, core::f64::consts::PI);
        let qz = [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()];
        (qmul(&qz, &tilt), "upside down")
    } else if k % 7 == 0 {
        let u: [f64; 4] = rng.unit_vec();
        let q0 = rng.uniform(-1e-2, 1e-2);
        let nb = (u[1] * u[1] + u[2] * u[2] + u[3] * u[3]).sqrt();
        let s = (1.0 - q0 * q0).sqrt() / nb;
        ([q0, u[1] * s, u[2] * s, u[3] * s], "q0 ~ 0")
    } else {
        (rng.unit_vec::<4>(), "uniform attitude")
    };
    x[6..10].copy_from_slice(&q);
    for i in 0..3 {
        x[10 + i] = rng.uniform(-3.0, 3.0);
    }
    let fd = if k % 2 == 0 {
        [0.0; 3]
    } else {
        core::array::from_fn(|_| rng.uniform(-0.5, 0.5))
    };
    let pname = if kept % 2 == 0 { "paper" } else { "heavy" };
    Point {
        x,
        p,
        fd,
        reference,
        t,
        label: format!(
            "domain point {kept} ({pname} params, {}, t = {t:.2} s, {kind}, |eta1e| scale {scale:.1e})",
            reference.name()
        ),
    }
}

/// `n` seeded points of the valid domain, where `law` has `Omega_3 > 1e-3 N` and `det G1 > 0`
/// (fewer only if the law is undefined at almost every candidate).
pub fn sample<L: Law>(law: &L, n: usize, seed: u64) -> Vec<Point> {
    let mut rng = Rng::new(seed);
    let mut pts = Vec::with_capacity(n);
    let mut k = 0;
    while pts.len() < n {
        let pt = draw(&mut rng, k, pts.len());
        k += 1;
        let r = pt.r();
        let th = law.thrust(&pt.x, &r, &pt.p, &pt.fd);
        let det = law.errors(&pt.x, &r, &pt.p, &pt.fd).det_g1;
        if th.omega_big[2] > 1e-3 && det > 0.0 {
            pts.push(pt);
        }
        if k >= 100 * n + 1000 {
            // The law is undefined (Omega_3 <= 0 or det G1 <= 0) almost everywhere: return the
            // few points found; the report states how many were checked.
            break;
        }
    }
    pts
}
