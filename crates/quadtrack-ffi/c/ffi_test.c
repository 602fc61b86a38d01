/* The C ABI of quadtrack's flight controller, driven from C (built with AddressSanitizer and
 * UndefinedBehaviorSanitizer in CI: .ci/ffi-c-test).
 *
 * 1. At every golden point (cases written by `cargo run -p quadtrack-ffi --example dump_cases`),
 *    qt_init + qt_step must command exactly (bit for bit) what the Rust API commands.
 * 2. Bad inputs: null pointers, small or misaligned or never-initialised storage, parameters and
 *    options out of range, a non-finite or non-unit measurement; each gives the documented status
 *    and error, writes nothing where it says so, and leaves the controller usable.
 * 3. Single precision: qt_init_f32 / qt_step_f32 at the same points agree with double precision
 *    to the f32 law's accuracy.
 * 4. An X rotor geometry hovers on m g / 4 per rotor; the rejoin reference plans from a far
 *    vehicle at rest, so that its first command is hover, where the controller alone is not.
 *
 * Usage: ffi_test CASES_FILE. Exit status 0 when every check passes. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quadtrack.h"

static int failures = 0;
#define CHECK(cond, ...)                                                    \
    do {                                                                    \
        if (!(cond)) {                                                      \
            failures++;                                                     \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                   \
            fputc('\n', stderr);                                            \
        }                                                                   \
    } while (0)

static _Alignas(QT_STORAGE_ALIGN) unsigned char storage[QT_STORAGE_SIZE];

static int same(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static void golden_points(FILE *cases, double *p0, double *x0, double *r0) {
    int n = 0, n_f32 = 0;
    double worst_f32 = 0.0;
    for (;;) {
        double p[QT_P_SIZE], x[QT_X_SIZE], r[QT_R_SIZE], want_f, want_tau[3], want_rotors[4];
        int want_status;
        int ok = 1;
        for (int i = 0; i < QT_P_SIZE && ok; i++) ok = fscanf(cases, "%lf", &p[i]) == 1;
        if (!ok) break;
        for (int i = 0; i < QT_X_SIZE && ok; i++) ok = fscanf(cases, "%lf", &x[i]) == 1;
        for (int i = 0; i < QT_R_SIZE && ok; i++) ok = fscanf(cases, "%lf", &r[i]) == 1;
        ok = ok && fscanf(cases, "%d %lf", &want_status, &want_f) == 2;
        for (int i = 0; i < 3 && ok; i++) ok = fscanf(cases, "%lf", &want_tau[i]) == 1;
        for (int i = 0; i < 4 && ok; i++) ok = fscanf(cases, "%lf", &want_rotors[i]) == 1;
        CHECK(ok, "malformed case %d", n);
        if (!ok) return;
        if (n == 0) {
            memcpy(p0, p, sizeof p);
            memcpy(x0, x, sizeof x);
            memcpy(r0, r, sizeof r);
        }
        QtOptions opt = qt_default_options(0.001);
        QtError err = QT_ERROR_INVALID_OPTION;
        CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_OK, "init at point %d", n);
        CHECK(err == QT_ERROR_NONE, "init error %d at point %d", (int)err, n);
        QtCommand c;
        QtStatus s = qt_step(storage, x, r, &c);
        CHECK((int)s == want_status, "point %d: status %d, Rust %d", n, (int)s, want_status);
        CHECK(same(c.f, want_f), "point %d: f %.17g, Rust %.17g", n, c.f, want_f);
        for (int i = 0; i < 3; i++)
            CHECK(same(c.tau[i], want_tau[i]), "point %d: tau[%d] %.17g, Rust %.17g", n, i, c.tau[i],
                  want_tau[i]);
        for (int i = 0; i < 4; i++)
            CHECK(same(c.rotors[i], want_rotors[i]), "point %d: rotor %d %.17g, Rust %.17g", n, i,
                  c.rotors[i], want_rotors[i]);

        /* Single precision, where the double law's thrust is well away from rounding trouble. */
        CHECK(qt_init_f32(storage, sizeof storage, p, &opt, NULL) == QT_STATUS_OK, "init_f32 %d", n);
        float xf[QT_X_SIZE], rf[QT_R_SIZE];
        for (int i = 0; i < QT_X_SIZE; i++) xf[i] = (float)x[i];
        for (int i = 0; i < QT_R_SIZE; i++) rf[i] = (float)r[i];
        QtCommandF32 cf;
        QtStatus sf = qt_step_f32(storage, xf, rf, &cf);
        if (sf == QT_STATUS_OK && s == QT_STATUS_OK) {
            double e = fabs((double)cf.f - c.f) / c.f;
            if (e > worst_f32) worst_f32 = e;
            n_f32++;
        }
        n++;
    }
    CHECK(n >= 200, "only %d golden cases", n);
    /* f32 inputs and law: the thrust is good to a few 1e-6 relative (docs/F32.md); 1e-4 leaves
     * room for the input rounding of far positions (|eta1| up to ~30 m). */
    CHECK(n_f32 > n / 2 && worst_f32 < 1e-4, "f32 thrust off by %.3g over %d points", worst_f32, n_f32);
    printf("golden points: %d bitwise equal to the Rust API; f32 thrust within %.2e (%d points)\n", n,
           worst_f32, n_f32);
}

static void bad_inputs(const double *p, const double *x, const double *r) {
    QtOptions opt = qt_default_options(0.001);
    QtError err;
    /* Null pointers and storage too small or misaligned: refused, nothing written. */
    CHECK(qt_init(NULL, sizeof storage, p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT, "null storage");
    CHECK(qt_init(storage, 16, p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT, "small storage");
    CHECK(qt_init(storage + 1, sizeof storage - 1, p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT,
          "misaligned storage");
    CHECK(qt_init(storage, sizeof storage, NULL, &opt, &err) == QT_STATUS_INVALID_ARGUMENT, "null p");
    CHECK(qt_init(storage, sizeof storage, p, NULL, &err) == QT_STATUS_INVALID_ARGUMENT, "null opt");

    /* Never-initialised (zeroed) storage is refused by step. */
    static _Alignas(QT_STORAGE_ALIGN) unsigned char blank[QT_STORAGE_SIZE];
    QtCommand c;
    memset(&c, 0xAB, sizeof c);
    QtCommand untouched = c;
    CHECK(qt_step(blank, x, r, &c) == QT_STATUS_INVALID_ARGUMENT, "uninitialised storage");
    CHECK(memcmp(&c, &untouched, sizeof c) == 0, "step wrote into out on a refused call");

    /* Parameters and options out of range. */
    double bad_p[QT_P_SIZE];
    memcpy(bad_p, p, sizeof bad_p);
    bad_p[QT_P_M] = -1.0;
    CHECK(qt_init(storage, sizeof storage, bad_p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT &&
              err == QT_ERROR_INVALID_PARAMETER,
          "m < 0: error %d", (int)err);
    bad_p[QT_P_M] = p[QT_P_M];
    bad_p[QT_P_J + 2] = NAN;
    CHECK(qt_init(storage, sizeof storage, bad_p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT &&
              err == QT_ERROR_INVALID_PARAMETER,
          "J NaN: error %d", (int)err);
    QtOptions bad_opt = opt;
    bad_opt.period = 0.0;
    CHECK(qt_init(storage, sizeof storage, p, &bad_opt, &err) == QT_STATUS_INVALID_ARGUMENT &&
              err == QT_ERROR_INVALID_OPTION,
          "period 0: error %d", (int)err);
    bad_opt = opt;
    bad_opt.velocity_observer = 1; /* gains left at 0 */
    CHECK(qt_init(storage, sizeof storage, p, &bad_opt, &err) == QT_STATUS_INVALID_ARGUMENT &&
              err == QT_ERROR_INVALID_OPTION,
          "observer gains 0: error %d", (int)err);

    /* A good controller with observers; bad measurements fall back and it stays usable. */
    opt.disturbance_observer = 1;
    for (int i = 0; i < 3; i++) {
        opt.kd1[i] = 5.0;
        opt.kd2[i] = 20.0;
    }
    opt.fallback = 1; /* level hover */
    CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_OK, "init with observers");
    QtStatus s0 = qt_step(storage, x, r, &c);
    CHECK(s0 == QT_STATUS_OK || s0 == QT_STATUS_SATURATED, "first step %d", (int)s0);
    double nan_x[QT_X_SIZE];
    memcpy(nan_x, x, sizeof nan_x);
    nan_x[QT_X_OMEGA + 1] = NAN;
    CHECK(qt_step(storage, nan_x, r, &c) == QT_STATUS_FALLBACK && c.error == QT_ERROR_NON_FINITE_INPUT,
          "NaN omega: error %d", (int)c.error);
    double hover = p[QT_P_M] * p[QT_P_G] / 4.0;
    for (int i = 0; i < 4; i++) CHECK(fabs(c.rotors[i] - hover) < 1e-12, "hover rotor %d", i);
    double long_q[QT_X_SIZE];
    memcpy(long_q, x, sizeof long_q);
    for (int i = 0; i < QT_X_Q_LEN; i++) long_q[QT_X_Q + i] *= 1.01;
    CHECK(qt_step(storage, long_q, r, &c) == QT_STATUS_FALLBACK && c.error == QT_ERROR_NON_UNIT_QUATERNION,
          "non-unit q: error %d", (int)c.error);
    double r_bad[QT_R_SIZE];
    memcpy(r_bad, r, sizeof r_bad);
    r_bad[QT_R_PSID] = INFINITY;
    CHECK(qt_step(storage, x, r_bad, &c) == QT_STATUS_FALLBACK && c.error == QT_ERROR_NON_FINITE_INPUT,
          "infinite psid: error %d", (int)c.error);
    CHECK(qt_step(storage, NULL, r, &c) == QT_STATUS_INVALID_ARGUMENT, "null state");
    CHECK(qt_step(storage, x, NULL, &c) == QT_STATUS_INVALID_ARGUMENT, "null reference");
    CHECK(qt_step(storage, x, r, NULL) == QT_STATUS_INVALID_ARGUMENT, "null out");
    /* A double controller is not a single-precision one. */
    float xf[QT_X_SIZE] = {0};
    xf[QT_X_Q] = 1.0f;
    float rf[QT_R_SIZE] = {0};
    QtCommandF32 cf;
    CHECK(qt_step_f32(storage, xf, rf, &cf) == QT_STATUS_INVALID_ARGUMENT, "f32 step on f64 storage");
    QtStatus s1 = qt_step(storage, x, r, &c);
    CHECK(s1 == QT_STATUS_OK || s1 == QT_STATUS_SATURATED, "usable after failures: %d", (int)s1);
    for (int i = 0; i < 4; i++) CHECK(isfinite(c.rotors[i]), "finite rotor %d", i);
    printf("bad inputs: refused or fallen back as documented; the controller stays usable\n");
}

/* An X-configured vehicle (RotorPy's hummingbird: rotors front left, front right, rear right,
 * rear left at 0.17 m, spins 1, -1, 1, -1, k_m / k_eta = 1.36e-7 / 5.57e-6) hovering on its set
 * point: every rotor m g / 4; and a spin that is not +-1 is refused as an invalid geometry. */
static void x_geometry(const double *p) {
    QtOptions opt = qt_default_options(0.001);
    const double a = 0.17 * 0.70710678118654752;
    const double xs[4] = {a, a, -a, -a}, ys[4] = {a, -a, -a, a}, spin[4] = {1, -1, 1, -1};
    opt.geometry = 1;
    for (int i = 0; i < 4; i++) {
        opt.rotor_x[i] = xs[i];
        opt.rotor_y[i] = ys[i];
        opt.rotor_spin[i] = spin[i];
    }
    opt.rotor_ratio = 1.36e-7 / 5.57e-6;
    QtError err = QT_ERROR_INVALID_OPTION;
    CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_OK && err == QT_ERROR_NONE,
          "init with an X geometry: error %d", (int)err);
    double x[QT_X_SIZE] = {0}, r[QT_R_SIZE] = {0};
    x[QT_X_Q] = 1.0;
    QtCommand c;
    CHECK(qt_step(storage, x, r, &c) == QT_STATUS_OK, "X hover step");
    double mg = p[QT_P_M] * p[QT_P_G];
    /* The X inverse's thrust column is 1/4 to a few ulp. */
    for (int i = 0; i < 4; i++)
        CHECK(fabs(c.rotors[i] - mg / 4.0) <= 8 * DBL_EPSILON * mg, "X hover rotor %d: %.17g", i,
              c.rotors[i]);
    opt.rotor_spin[2] = 0.5;
    CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT &&
              err == QT_ERROR_INVALID_GEOMETRY,
          "spin 0.5: error %d", (int)err);
    printf("X geometry: hovers on m g / 4 per rotor; a bad spin is refused\n");
}

/* The rejoin reference from C: a vehicle at rest 20 m from a hover reference. The plan starts at
 * the vehicle (position and velocity error zero, the reference's acceleration zero), so the law's
 * first command is level hover, f = m g (to rounding: the law's terms cancel at zero error);
 * the controller alone commands a climb. Bad settings are refused as options. */
static void rejoin(const double *p) {
    QtOptions opt = qt_default_options(0.002);
    opt.rotor_max = 3.0;
    opt.rejoin = 1;
    opt.rejoin_accel = qt_rejoin_accel_budget(p, opt.rotor_max, 0.0, 0.0, 0.8);
    double mg = p[QT_P_M] * p[QT_P_G];
    CHECK(opt.rejoin_accel > 0.0, "rejoin budget %g", opt.rejoin_accel);
    QtError err = QT_ERROR_INVALID_OPTION;
    CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_OK && err == QT_ERROR_NONE,
          "init with the rejoin reference: error %d", (int)err);
    double x[QT_X_SIZE] = {0}, r[QT_R_SIZE] = {0};
    x[QT_X_ETA1] = 12.0;
    x[QT_X_ETA1 + 1] = -12.0;
    x[QT_X_ETA1 + 2] = 12.0;
    x[QT_X_Q] = 1.0;
    r[QT_R_ETA1D + 2] = 2.0;
    QtCommand c;
    QtStatus s = qt_step(storage, x, r, &c);
    CHECK(s == QT_STATUS_OK && c.planning == 1 && c.plans == 1, "rejoin step: status %d, planning %u, plans %u",
          (int)s, c.planning, c.plans);
    CHECK(fabs(c.f - mg) <= 64 * DBL_EPSILON * mg, "rejoin first thrust %.17g, m g %.17g", c.f, mg);
    opt.rejoin = 0;
    CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_OK, "init without rejoin");
    CHECK(qt_step(storage, x, r, &c) != QT_STATUS_INVALID_ARGUMENT && c.plans == 0 &&
              fabs(c.f - mg) > 0.01 * mg,
          "alone: thrust %.17g, m g %.17g, plans %u", c.f, mg, c.plans);
    opt.rejoin = 1;
    opt.rejoin_accel = 0.0;
    CHECK(qt_init(storage, sizeof storage, p, &opt, &err) == QT_STATUS_INVALID_ARGUMENT &&
              err == QT_ERROR_INVALID_OPTION,
          "rejoin accel 0: error %d", (int)err);
    printf("rejoin: plans from 20 m off and commands hover; alone it does not; accel 0 is refused\n");
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s CASES_FILE\n", argv[0]);
        return 2;
    }
    FILE *cases = fopen(argv[1], "r");
    if (!cases) {
        perror(argv[1]);
        return 2;
    }
    double p[QT_P_SIZE], x[QT_X_SIZE], r[QT_R_SIZE];
    golden_points(cases, p, x, r);
    fclose(cases);
    bad_inputs(p, x, r);
    x_geometry(p);
    rejoin(p);
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("ffi_test: all checks passed\n");
    return 0;
}
