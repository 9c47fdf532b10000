/*
 * UT-DUA on a plant written in C: a loaded Neurobot (Table I of the paper
 * plus a 4 kg point load 0.1 m ahead of the axle and viscous friction),
 * simulated with the discrete model (6)-(7),
 *
 *     nu_k = nu_{k-1} + f_{k-1} + G tau_{k-1},
 *     f = -T Mbar^-1 (Vbar(nu) + Fbar(nu)),   G = T Mbar^-1,
 *
 * and the kinematics (1) integrated with forward Euler. The controller knows
 * nothing of the load or the friction: it learns them. The robot starts
 * 0.1 m off a 1 m circle driven at 0.3 m/s (the reference from dualctl's
 * trajectory sampler) and must be on it after 40 s; then the learned
 * estimate is saved, as at shutdown, and restored into a new controller.
 * Wheel pairs are [right, left] here as in dualctl.h (DUALCTL_WHEEL_RIGHT,
 * DUALCTL_WHEEL_LEFT).
 *
 * Build (after `cargo build --release -p dualctl-ffi`):
 *   gcc -std=c99 -Wall -Wextra -Werror -Iinclude examples/c/ut_dua_plant.c \
 *       target/release/libdualctl_ffi.a -lm -lpthread -ldl -o ut_dua_plant
 * or with pkg-config / CMake (crates/ffi/README.md).
 * Exit status 0 when the final tracking error is below 5 cm.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "dualctl.h"

/* The plant's parameters (SI): Table I with the load applied (d, m_c, I_c). */
typedef struct {
    double r, b, d, m_c, m_w, I_c, I_w, I_m, friction_r, friction_l;
} plant_params;

static plant_params loaded_neurobot(double load, double offset) {
    plant_params p = {0.0625, 0.2295, 0.0, 21.0, 1.5, 0.55, 0.0006, 0.01, 0.2, 0.3};
    /* A point load `load` kg at `offset` m from P_o on the symmetry axis. */
    double m = p.m_c + load;
    double d = (p.m_c * p.d + load * offset) / m;
    p.I_c = p.I_c + p.m_c * (p.d - d) * (p.d - d) + load * (offset - d) * (offset - d);
    p.m_c = m;
    p.d = d;
    return p;
}

enum { R = DUALCTL_WHEEL_RIGHT, L = DUALCTL_WHEEL_LEFT };

/* One step of (6): nu <- nu + f(nu) + G tau, with period T; nu, tau [right, left]. */
static void discrete_step(const plant_params *p, double nu[2], const double tau[2], double T) {
    double m = p->m_c + 2.0 * p->m_w;
    double I = p->I_c + p->m_c * p->d * p->d + 2.0 * (p->I_m + p->m_w * p->b * p->b);
    double k = p->r * p->r / (4.0 * p->b * p->b);
    double a = k * (m * p->b * p->b + I) + p->I_w; /* Mbar diagonal */
    double c = k * (m * p->b * p->b - I);          /* Mbar off-diagonal */
    double det = a * a - c * c;
    double kv = p->m_c * p->d * p->r * p->r * p->r / (4.0 * p->b * p->b);
    double v_r = kv * (nu[R] * nu[L] - nu[L] * nu[L]) + p->friction_r * nu[R];
    double v_l = kv * (nu[R] * nu[L] - nu[R] * nu[R]) + p->friction_l * nu[L];
    double u_r = tau[R] - v_r, u_l = tau[L] - v_l; /* tau - Vbar - Fbar */
    nu[R] += T * (a * u_r - c * u_l) / det;
    nu[L] += T * (-c * u_r + a * u_l) / det;
}

/* The kinematics (1): pose <- pose + T pdot(pose, nu). */
static void kinematic_step(const plant_params *p, double pose[3], const double nu[2], double T) {
    double v = 0.5 * p->r * (nu[R] + nu[L]);
    double w = p->r * (nu[R] - nu[L]) / (2.0 * p->b);
    pose[0] += T * v * cos(pose[2]);
    pose[1] += T * v * sin(pose[2]);
    pose[2] = atan2(sin(pose[2] + T * w), cos(pose[2] + T * w));
}

static int check(dualctl_status s, const char *what) {
    if (s != DUALCTL_OK) {
        char msg[256];
        dualctl_last_error(msg, sizeof msg);
        fprintf(stderr, "%s failed (status %d): %s\n", what, (int)s, msg);
        return 1;
    }
    return 0;
}

int main(void) {
    dualctl_config cfg = {.size = sizeof cfg};
    if (check(dualctl_config_default(&cfg), "dualctl_config_default")) return 1;
    cfg.kind = DUALCTL_KIND_UT_DUA;
    cfg.safety = DUALCTL_SAFETY_ROBUST;
    cfg.torque_limit = 6.0;

    /* The reference: a 1 m circle at 0.3 m/s, counter-clockwise. */
    dualctl_trajectory_config path = {.size = sizeof path};
    if (check(dualctl_trajectory_default(&path), "dualctl_trajectory_default")) return 1;
    path.kind = DUALCTL_TRAJECTORY_CIRCLE;
    path.radius = 1.0;
    path.speed = 0.3;
    dualctl_trajectory *circle = NULL;
    if (check(dualctl_trajectory_new(&path, &circle), "dualctl_trajectory_new")) return 1;

    dualctl_controller *ctl = NULL;
    if (check(dualctl_controller_new(&cfg, &ctl), "dualctl_controller_new")) return 1;
    printf("dualctl %s, UT-DUA, T = %g s, L = %u neurons\n", dualctl_version(), cfg.period,
           (unsigned)cfg.neurons);

    plant_params plant = loaded_neurobot(4.0, 0.1);
    double T = cfg.period;
    int substeps = 10; /* the plant runs at T / 10 under a zero-order hold */
    double pose[3] = {0.0, -0.1, 0.0}, nu[2] = {0.0, 0.0};
    dualctl_measurement m = {.size = sizeof m};
    dualctl_reference ref = {.size = sizeof ref};
    dualctl_output out = {.size = sizeof out};
    int steps = (int)(40.0 / T);
    double error = 0.0;
    for (int k = 0; k <= steps; ++k) {
        double t = k * T;
        m.pose[0] = pose[0];
        m.pose[1] = pose[1];
        m.pose[2] = pose[2];
        m.nu[R] = nu[R];
        m.nu[L] = nu[L];
        /* ref.now at t, ref.next at t + T */
        if (check(dualctl_trajectory_reference(circle, t, T, &ref), "dualctl_trajectory_reference") ||
            check(dualctl_controller_step(ctl, t, &m, &ref, &out), "dualctl_controller_step")) {
            dualctl_controller_free(&ctl);
            return 1;
        }
        error = hypot(ref.now.pose[0] - pose[0], ref.now.pose[1] - pose[1]);
        if (k % (int)(5.0 / T) == 0)
            printf("t = %5.1f s  error = %.4f m  tau (right, left) = (%+.3f, %+.3f) N m  trace P = %.3g\n",
                   t, error, out.torque[R], out.torque[L], out.trace_p);
        for (int i = 0; i < substeps; ++i) {
            kinematic_step(&plant, pose, nu, T / substeps);
            discrete_step(&plant, nu, out.torque, T / substeps);
        }
    }
    printf("updates skipped: %llu gated, %llu bad; saturated steps: %llu\n",
           (unsigned long long)out.counters.gated, (unsigned long long)out.counters.bad_measurement,
           (unsigned long long)out.counters.saturated);
    printf("final tracking error %.4f m\n", error);

    /* Shutdown: save the learned estimate (z: N weights, P: N x N); a new
     * controller restored from it starts where this one stopped. */
    size_t n = 0;
    int failed = check(dualctl_controller_parameters(ctl, &n), "dualctl_controller_parameters");
    double *z = malloc(n * sizeof *z), *P = malloc(n * n * sizeof *P);
    dualctl_controller *restored = NULL;
    failed = failed || z == NULL || P == NULL ||
                 check(dualctl_controller_estimate(ctl, z, n, P, n * n), "dualctl_controller_estimate") ||
                 check(dualctl_controller_new(&cfg, &restored), "dualctl_controller_new") ||
                 check(dualctl_controller_reset_estimate(restored, z, n, P, n * n),
                       "dualctl_controller_reset_estimate");
    if (!failed) printf("estimate saved and restored: %zu weights, trace P = %.3g\n", n, out.trace_p);
    free(z);
    free(P);
    dualctl_controller_free(&restored);
    dualctl_controller_free(&ctl);
    dualctl_controller_free(&ctl); /* a no-op: free set ctl to NULL */
    dualctl_trajectory_free(&circle);
    return error < 0.05 && !failed ? 0 : 1;
}
