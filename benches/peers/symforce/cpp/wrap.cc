// C entry points for SymForce's generated C++ of the law (generated/*.h), called from Rust
// (src/lib.rs): inputs and outputs are flat arrays in quadtrack's layout (quadtrack_layout.h) and
// in the order of quadtrack's generated step outputs (quadtrack_generated::exact::step).
#include <quadtrack_layout.h>

#include "alpha_omega_dot.h"
#include "chi.h"
#include "step.h"
#include "step_jacobian.h"
#include "tau.h"

namespace {

template <typename S, int N>
Eigen::Matrix<S, N, 1> load(const S* v) {
  Eigen::Matrix<S, N, 1> m;
  for (int i = 0; i < N; ++i) m(i, 0) = v[i];
  return m;
}

template <typename S, int N>
S* store(const Eigen::Matrix<S, N, 1>& m, S* out) {
  for (int i = 0; i < N; ++i) *out++ = m(i, 0);
  return out;
}

template <typename S>
S* store(S v, S* out) {
  *out++ = v;
  return out;
}

template <typename S>
struct In {
  Eigen::Matrix<S, QT_X_SIZE, 1> x;
  Eigen::Matrix<S, QT_R_SIZE, 1> r;
  Eigen::Matrix<S, QT_P_SIZE, 1> p;
  Eigen::Matrix<S, QT_F_D_HAT_SIZE, 1> fd;
  In(const S* x_, const S* r_, const S* p_, const S* fd_)
      : x(load<S, QT_X_SIZE>(x_)), r(load<S, QT_R_SIZE>(r_)), p(load<S, QT_P_SIZE>(p_)),
        fd(load<S, QT_F_D_HAT_SIZE>(fd_)) {}
};

/// One of SymForce's step functions with every output, flattened in quadtrack's order.
template <typename S, typename Step>
void step_with(Step generated, const S* x, const S* r, const S* p, const S* fd, S* out) {
  In<S> in(x, r, p, fd);
  Eigen::Matrix<S, 3, 1> Omega, chi, zbar, alpha_omega, alpha_omega_dot, omega_e, tau, eta1e, v1e,
      alpha_v1;
  Eigen::Matrix<S, 4, 1> alpha_q, rotors;
  S f, alpha_phi, alpha_theta, z0, Delta, det_G1;
  generated(in.x, in.r, in.p, in.fd, &Omega, &f, &alpha_phi, &alpha_theta, &alpha_q,
            &chi, &z0, &zbar, &alpha_omega, &alpha_omega_dot, &omega_e, &tau, &rotors, &eta1e, &v1e,
            &alpha_v1, &Delta, &det_G1);
  out = store(Omega, out);
  out = store(f, out);
  out = store(alpha_phi, out);
  out = store(alpha_theta, out);
  out = store(alpha_q, out);
  out = store(chi, out);
  out = store(z0, out);
  out = store(zbar, out);
  out = store(alpha_omega, out);
  out = store(alpha_omega_dot, out);
  out = store(omega_e, out);
  out = store(tau, out);
  out = store(rotors, out);
  out = store(eta1e, out);
  out = store(v1e, out);
  out = store(alpha_v1, out);
  out = store(Delta, out);
  store(det_G1, out);
}

template <typename S>
void step(const S* x, const S* r, const S* p, const S* fd, S* out) {
  step_with<S>(quadtrack_sf::Step<S>, x, r, p, fd, out);
}

template <typename S>
void step_jacobian(const S* x, const S* r, const S* p, const S* fd, S* out) {
  step_with<S>(quadtrack_sf::StepJacobian<S>, x, r, p, fd, out);
}

#define ONE_OUTPUT(name, Fn)                                                  \
  template <typename S>                                                       \
  void name(const S* x, const S* r, const S* p, const S* fd, S* out) {        \
    In<S> in(x, r, p, fd);                                                    \
    Eigen::Matrix<S, 3, 1> v;                                                 \
    quadtrack_sf::Fn<S>(in.x, in.r, in.p, in.fd, &v);                         \
    store(v, out);                                                            \
  }
ONE_OUTPUT(chi, Chi)
ONE_OUTPUT(alpha_omega_dot, AlphaOmegaDot)
ONE_OUTPUT(tau, Tau)

}  // namespace

#define EXPORT(name, S, suffix)                                                              \
  extern "C" void qt_sf_##name##_##suffix(const S* x, const S* r, const S* p, const S* fd, \
                                            S* out) {                                        \
    name<S>(x, r, p, fd, out);                                                               \
  }
EXPORT(step, double, f64)
EXPORT(step, float, f32)
EXPORT(step_jacobian, double, f64)
EXPORT(step_jacobian, float, f32)
EXPORT(chi, double, f64)
EXPORT(chi, float, f32)
EXPORT(alpha_omega_dot, double, f64)
EXPORT(alpha_omega_dot, float, f32)
EXPORT(tau, double, f64)
EXPORT(tau, float, f32)
