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
 * 0.1 m off a 1 m circle driven at 0.3 m/s and must be on it after 40 s.
 *
 * Build (after `cargo build --release -p dualctl-ffi`):
 *   gcc -std=c99 -Wall -Wextra -Werror -Iinclude examples/c/ut_dua_plant.c \
 *       target/release/libdualctl_ffi.a -lm -lpthread -ldl -o ut_dua_plant
 * or with pkg-config / CMake (crates/ffi/README.md).
 * Exit status 0 when the final tracking error is below 5 cm.
 */
#include <math.h>
#include <stdio.h>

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

/* One step of (6): nu <- nu + f(nu) + G tau, with period T. */
static void discrete_step(const plant_params *p, double nu[2], const double tau[2], double T) {
    double m = p->m_c + 2.0 * p->m_w;
    double I = p->I_c + p->m_c * p->d * p->d + 2.0 * (p->I_m + p->m_w * p->b * p->b);
    double k = p->r * p->r / (4.0 * p->b * p->b);
    double a = k * (m * p->b * p->b + I) + p->I_w; /* Mbar diagonal */
    double c = k * (m * p->b * p->b - I);          /* Mbar off-diagonal */
    double det = a * a - c * c;
    double kv = p->m_c * p->d * p->r * p->r * p->r / (4.0 * p->b * p->b);
    double v_r = kv * (nu[0] * nu[1] - nu[1] * nu[1]) + p->friction_r * nu[0];
    double v_l = kv * (nu[0] * nu[1] - nu[0] * nu[0]) + p->friction_l * nu[1];
    double u_r = tau[0] - v_r, u_l = tau[1] - v_l; /* tau - Vbar - Fbar */
    nu[0] += T * (a * u_r - c * u_l) / det;
    nu[1] += T * (-c * u_r + a * u_l) / det;
}

/* The kinematics (1): pose <- pose + T pdot(pose, nu). */
static void kinematic_step(const plant_params *p, double pose[3], const double nu[2], double T) {
    double v = 0.5 * p->r * (nu[0] + nu[1]);
    double w = p->r * (nu[0] - nu[1]) / (2.0 * p->b);
    pose[0] += T * v * cos(pose[2]);
    pose[1] += T * v * sin(pose[2]);
    pose[2] = atan2(sin(pose[2] + T * w), cos(pose[2] + T * w));
}

/* The reference: a 1 m circle at 0.3 m/s. */
static dualctl_ref_sample circle(double t) {
    dualctl_ref_sample s;
    double w = 0.3;
    s.pose[0] = sin(w * t);
    s.pose[1] = 1.0 - cos(w * t);
    s.pose[2] = atan2(sin(w * t), cos(w * t));
    s.v = 0.3;
    s.omega = w;
    return s;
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
        m.nu[0] = nu[0];
        m.nu[1] = nu[1];
        ref.now = circle(t);
        ref.next = circle(t + T);
        if (check(dualctl_controller_step(ctl, t, &m, &ref, &out), "dualctl_controller_step")) {
            dualctl_controller_free(&ctl);
            return 1;
        }
        error = hypot(ref.now.pose[0] - pose[0], ref.now.pose[1] - pose[1]);
        if (k % (int)(5.0 / T) == 0)
            printf("t = %5.1f s  error = %.4f m  tau = (%+.3f, %+.3f) N m  trace P = %.3g\n", t,
                   error, out.torque[0], out.torque[1], out.trace_p);
        for (int i = 0; i < substeps; ++i) {
            kinematic_step(&plant, pose, nu, T / substeps);
            discrete_step(&plant, nu, out.torque, T / substeps);
        }
    }
    printf("updates skipped: %llu gated, %llu bad; saturated steps: %llu\n",
           (unsigned long long)out.counters.gated, (unsigned long long)out.counters.bad_measurement,
           (unsigned long long)out.counters.saturated);
    dualctl_controller_free(&ctl);
    dualctl_controller_free(&ctl); /* a no-op: free set ctl to NULL */
    printf("final tracking error %.4f m\n", error);
    return error < 0.05 ? 0 : 1;
}
