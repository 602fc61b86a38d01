// SymForce's generated C++ of the law (benches/peers/symforce/generated/cpp/step.h,
// quadtrack_sf::Step<Scalar>) behind the harness's C ABI, as casadi_wrapper.c does for CasADi's C:
// the four inputs as flat arrays in the law's layout (quadtrack_layout.h), the 18 outputs written
// through pointers into one flat array in export order, set up once (qt_symforce_init).
//
// Zero copies: SymForce takes `const Eigen::Matrix<Scalar, N, 1>&` and `Eigen::Matrix<...>*`, and
// with EIGEN_MAX_STATIC_ALIGN_BYTES=0 (build.rs; no SIMD on a Cortex-M, so nothing to align for)
// a fixed-size Eigen vector is exactly N scalars, checked below, so the harness's arrays are passed
// as they are, as a caller holding Eigen vectors would.
#include <quadtrack_layout.h>

#include "step.h"

#ifndef QT_SYMFORCE_SCALAR
#error "build.rs defines QT_SYMFORCE_SCALAR (float for the M4F, double for the M7)"
#endif

namespace {

using S = QT_SYMFORCE_SCALAR;
template <int N>
using Vec = Eigen::Matrix<S, N, 1>;

static_assert(sizeof(Vec<4>) == 4 * sizeof(S) && alignof(Vec<4>) == alignof(S) &&
                  sizeof(Vec<QT_X_SIZE>) == QT_X_SIZE * sizeof(S),
              "a fixed-size Eigen vector must be a plain array (EIGEN_MAX_STATIC_ALIGN_BYTES=0)");

// The output pointers of Step in its (and the harness's) export order.
struct Outputs {
  Vec<3>* Omega;
  S* f;
  S* alpha_phi;
  S* alpha_theta;
  Vec<4>* alpha_q;
  Vec<3>* chi;
  S* z0;
  Vec<3>* zbar;
  Vec<3>* alpha_omega;
  Vec<3>* alpha_omega_dot;
  Vec<3>* omega_e;
  Vec<3>* tau;
  Vec<4>* rotors;
  Vec<3>* eta1e;
  Vec<3>* v1e;
  Vec<3>* alpha_v1;
  S* Delta;
  S* det_G1;
};

Outputs out;

// The next output of type T at `at` in the flat array; `at` moves past it.
template <typename T>
T* take(S*& at) {
  T* p = reinterpret_cast<T*>(at);
  at += sizeof(T) / sizeof(S);
  return p;
}

template <int N>
const Vec<N>& in(const S* v) {
  return *reinterpret_cast<const Vec<N>*>(v);
}

}  // namespace

// Points the 18 output pointers into `flat`, once (outside the counted region); returns the number
// of scalars they cover (the harness checks it against the generated step's flat size).
extern "C" int qt_symforce_init(S* flat) {
  S* at = flat;
  out.Omega = take<Vec<3>>(at);
  out.f = take<S>(at);
  out.alpha_phi = take<S>(at);
  out.alpha_theta = take<S>(at);
  out.alpha_q = take<Vec<4>>(at);
  out.chi = take<Vec<3>>(at);
  out.z0 = take<S>(at);
  out.zbar = take<Vec<3>>(at);
  out.alpha_omega = take<Vec<3>>(at);
  out.alpha_omega_dot = take<Vec<3>>(at);
  out.omega_e = take<Vec<3>>(at);
  out.tau = take<Vec<3>>(at);
  out.rotors = take<Vec<4>>(at);
  out.eta1e = take<Vec<3>>(at);
  out.v1e = take<Vec<3>>(at);
  out.alpha_v1 = take<Vec<3>>(at);
  out.Delta = take<S>(at);
  out.det_G1 = take<S>(at);
  return static_cast<int>(at - flat);
}

// One evaluation of the law by SymForce's step, every output requested.
extern "C" void qt_symforce_step(const S* x, const S* r, const S* p, const S* fd) {
  quadtrack_sf::Step<S>(in<QT_X_SIZE>(x), in<QT_R_SIZE>(r), in<QT_P_SIZE>(p),
                        in<QT_F_D_HAT_SIZE>(fd), out.Omega, out.f, out.alpha_phi, out.alpha_theta,
                        out.alpha_q, out.chi, out.z0, out.zbar, out.alpha_omega,
                        out.alpha_omega_dot, out.omega_e, out.tau, out.rotors, out.eta1e, out.v1e,
                        out.alpha_v1, out.Delta, out.det_G1);
}
