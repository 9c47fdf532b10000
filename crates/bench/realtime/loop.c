/*
 * A real-time control loop through dualctl's C ABI (issue 31): the
 * controller thread wakes at absolute deadlines every 1/RATE s
 * (clock_nanosleep, TIMER_ABSTIME), reads the latest state the plant thread
 * published, steps the controller and publishes the torque; the plant
 * thread integrates a loaded Neurobot (the discrete model (6) and the
 * kinematics (1), as examples/c/ut_dua_plant.c) in real time at 1 kHz
 * under the torque last published, along a 1 m circle at 0.3 m/s.
 *
 * A deadline is missed when a step's torque is published after the next
 * release (release + 1/RATE): the wake-up latency plus the step's compute
 * time exceeded the period. Counted and reported with the distribution of
 * both, the policy and the core each thread had.
 *
 *   loop KIND RATE_HZ SECONDS [CSV]
 *     KIND: ut-dua | ekf-dua (the controller; the C ABI's period is 1/RATE)
 *   exit status 0 when no deadline was missed, 3 when some were, 1 on error.
 *
 * Build and run: bash crates/bench/realtime/run.sh (see there).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "dualctl.h"

enum { R = DUALCTL_WHEEL_RIGHT, L = DUALCTL_WHEEL_LEFT };

typedef struct {
    double r, b, d, m_c, m_w, I_c, I_w, I_m, friction_r, friction_l;
} plant_params;

/* Table I with a 4 kg point load 0.1 m ahead of the axle. */
static plant_params loaded_neurobot(void) {
    plant_params p = {0.0625, 0.2295, 0.0, 21.0, 1.5, 0.55, 0.0006, 0.01, 0.2, 0.3};
    double load = 4.0, offset = 0.1, m = p.m_c + load;
    double d = (p.m_c * p.d + load * offset) / m;
    p.I_c = p.I_c + p.m_c * (p.d - d) * (p.d - d) + load * (offset - d) * (offset - d);
    p.m_c = m;
    p.d = d;
    return p;
}

static void plant_step(const plant_params *p, double pose[3], double nu[2], const double tau[2], double T) {
    double m = p->m_c + 2.0 * p->m_w;
    double I = p->I_c + p->m_c * p->d * p->d + 2.0 * (p->I_m + p->m_w * p->b * p->b);
    double k = p->r * p->r / (4.0 * p->b * p->b);
    double a = k * (m * p->b * p->b + I) + p->I_w, c = k * (m * p->b * p->b - I);
    double det = a * a - c * c;
    double kv = p->m_c * p->d * p->r * p->r * p->r / (4.0 * p->b * p->b);
    double v = 0.5 * p->r * (nu[R] + nu[L]), w = p->r * (nu[R] - nu[L]) / (2.0 * p->b);
    pose[0] += T * v * cos(pose[2]);
    pose[1] += T * v * sin(pose[2]);
    pose[2] = atan2(sin(pose[2] + T * w), cos(pose[2] + T * w));
    double u_r = tau[R] - (kv * (nu[R] * nu[L] - nu[L] * nu[L]) + p->friction_r * nu[R]);
    double u_l = tau[L] - (kv * (nu[R] * nu[L] - nu[R] * nu[R]) + p->friction_l * nu[L]);
    nu[R] += T * (a * u_r - c * u_l) / det;
    nu[L] += T * (-c * u_r + a * u_l) / det;
}

/* The state and torque the two threads share, under one mutex. */
typedef struct {
    pthread_mutex_t lock;
    double pose[3], nu[2], tau[2];
    atomic_int stop;
} shared;

static int64_t ns_of(const struct timespec *t) { return (int64_t)t->tv_sec * 1000000000 + t->tv_nsec; }
static struct timespec ts_of(int64_t ns) {
    struct timespec t = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
    return t;
}
static int64_t now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return ns_of(&t);
}

/* Real-time priority and a core for the calling thread, when permitted;
 * says what it got into `what`. */
static void realtime(int core, int prio, char *what, size_t n) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(core, &set);
    int pinned = pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
    struct sched_param sp = {.sched_priority = prio};
    int fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    snprintf(what, n, "%s, %s", fifo ? "SCHED_FIFO" : "SCHED_OTHER (SCHED_FIFO refused)",
             pinned ? (core == 0 ? "core 0" : "core 1") : "any core");
}

static char plant_what[96];
static shared S;

static void *plant_thread(void *arg) {
    (void)arg;
    realtime(0, 40, plant_what, sizeof plant_what);
    plant_params p = loaded_neurobot();
    const int64_t dt = 1000000; /* 1 kHz */
    int64_t next = now_ns();
    double pose[3], nu[2], tau[2];
    pthread_mutex_lock(&S.lock);
    memcpy(pose, S.pose, sizeof pose);
    memcpy(nu, S.nu, sizeof nu);
    pthread_mutex_unlock(&S.lock);
    while (!atomic_load(&S.stop)) {
        next += dt;
        struct timespec t = ts_of(next);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL) == EINTR) {
        }
        pthread_mutex_lock(&S.lock);
        memcpy(tau, S.tau, sizeof tau);
        pthread_mutex_unlock(&S.lock);
        plant_step(&p, pose, nu, tau, 1e-3);
        pthread_mutex_lock(&S.lock);
        memcpy(S.pose, pose, sizeof pose);
        memcpy(S.nu, nu, sizeof nu);
        pthread_mutex_unlock(&S.lock);
    }
    return NULL;
}

static int cmp_i64(const void *a, const void *b) {
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}
static int64_t pick(const int64_t *v, size_t n, double q) {
    size_t i = (size_t)ceil(q * (double)n);
    if (i < 1) i = 1;
    if (i > n) i = n;
    return v[i - 1];
}

static int check(dualctl_status s, const char *what) {
    if (s == DUALCTL_OK) return 0;
    char msg[256];
    dualctl_last_error(msg, sizeof msg);
    fprintf(stderr, "loop: %s failed: %s\n", what, msg);
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: loop ut-dua|ekf-dua RATE_HZ SECONDS [CSV]\n");
        return 1;
    }
    uint32_t kind;
    if (strcmp(argv[1], "ut-dua") == 0) kind = DUALCTL_KIND_UT_DUA;
    else if (strcmp(argv[1], "ekf-dua") == 0) kind = DUALCTL_KIND_EKF_DUA;
    else {
        fprintf(stderr, "loop: kind %s: must be ut-dua or ekf-dua\n", argv[1]);
        return 1;
    }
    char *end;
    double rate = strtod(argv[2], &end), seconds;
    if (*end || !(rate >= 1.0 && rate <= 100000.0)) {
        fprintf(stderr, "loop: RATE_HZ %s: must be a number in [1, 100000]\n", argv[2]);
        return 1;
    }
    seconds = strtod(argv[3], &end);
    if (*end || !(seconds > 0.0 && seconds <= 86400.0)) {
        fprintf(stderr, "loop: SECONDS %s: must be a number in (0, 86400]\n", argv[3]);
        return 1;
    }
    int locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;

    dualctl_config cfg = {.size = sizeof cfg};
    if (check(dualctl_config_default(&cfg), "dualctl_config_default")) return 1;
    cfg.kind = kind;
    cfg.safety = DUALCTL_SAFETY_ROBUST;
    cfg.torque_limit = 6.0;
    cfg.period = 1.0 / rate;
    dualctl_trajectory_config path = {.size = sizeof path};
    if (check(dualctl_trajectory_default(&path), "dualctl_trajectory_default")) return 1;
    path.kind = DUALCTL_TRAJECTORY_CIRCLE;
    path.radius = 1.0;
    path.speed = 0.3;
    path.duration = seconds + 1.0;
    dualctl_trajectory *circle = NULL;
    dualctl_controller *ctl = NULL;
    if (check(dualctl_trajectory_new(&path, &circle), "dualctl_trajectory_new") ||
        check(dualctl_controller_new(&cfg, &ctl), "dualctl_controller_new"))
        return 1;

    pthread_mutex_init(&S.lock, NULL);
    S.pose[1] = -0.1;
    pthread_t plant;
    if (pthread_create(&plant, NULL, plant_thread, NULL) != 0) {
        fprintf(stderr, "loop: cannot start the plant thread\n");
        return 1;
    }
    char ctl_what[96];
    realtime(1, 50, ctl_what, sizeof ctl_what);

    const int64_t period = (int64_t)llround(1e9 / rate);
    size_t steps = (size_t)(seconds * rate);
    int64_t *wake = malloc(steps * sizeof *wake), *compute = malloc(steps * sizeof *compute);
    if (!wake || !compute) {
        fprintf(stderr, "loop: out of memory\n");
        return 1;
    }
    /* Touch the buffers before the loop (no page fault in it). */
    memset(wake, 0, steps * sizeof *wake);
    memset(compute, 0, steps * sizeof *compute);
    dualctl_measurement m = {.size = sizeof m};
    dualctl_reference ref = {.size = sizeof ref};
    dualctl_output out = {.size = sizeof out};
    size_t missed = 0, worst_k = 0;
    int64_t start = now_ns() + 10 * period, worst = 0;
    double error = 0.0;
    for (size_t k = 0; k < steps; ++k) {
        int64_t release = start + (int64_t)k * period;
        struct timespec t = ts_of(release);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL) == EINTR) {
        }
        int64_t woke = now_ns();
        pthread_mutex_lock(&S.lock);
        memcpy(m.pose, S.pose, sizeof m.pose);
        memcpy(m.nu, S.nu, sizeof m.nu);
        pthread_mutex_unlock(&S.lock);
        double tk = (double)k / rate;
        if (check(dualctl_trajectory_reference(circle, tk, 1.0 / rate, &ref), "dualctl_trajectory_reference") ||
            check(dualctl_controller_step(ctl, tk, &m, &ref, &out), "dualctl_controller_step"))
            return 1;
        pthread_mutex_lock(&S.lock);
        memcpy(S.tau, out.torque, sizeof S.tau);
        pthread_mutex_unlock(&S.lock);
        int64_t done = now_ns();
        wake[k] = woke - release;
        compute[k] = done - woke;
        if (done > release + period) {
            ++missed;
        }
        if (done - release > worst) {
            worst = done - release;
            worst_k = k;
        }
        error = hypot(ref.now.pose[0] - m.pose[0], ref.now.pose[1] - m.pose[1]);
    }
    atomic_store(&S.stop, 1);
    pthread_join(plant, NULL);

    FILE *csv = argc > 4 ? fopen(argv[4], "w") : NULL;
    if (csv) {
        fprintf(csv, "k,wake_ns,compute_ns\n");
        for (size_t k = 0; k < steps; ++k) fprintf(csv, "%zu,%lld,%lld\n", k, (long long)wake[k], (long long)compute[k]);
        fclose(csv);
    }
    qsort(wake, steps, sizeof *wake, cmp_i64);
    qsort(compute, steps, sizeof *compute, cmp_i64);
    printf("loop: %s at %g Hz for %g s: %zu steps, %zu deadlines missed; controller %s, plant %s, memory %s\n",
           argv[1], rate, seconds, steps, missed, ctl_what, plant_what, locked ? "locked" : "not locked");
    printf("loop: wake-up latency p50 %lld, p99 %lld, p99.99 %lld, max %lld ns; step p50 %lld, p99 %lld, p99.99 %lld, max %lld ns\n",
           (long long)pick(wake, steps, 0.5), (long long)pick(wake, steps, 0.99),
           (long long)pick(wake, steps, 0.9999), (long long)wake[steps - 1],
           (long long)pick(compute, steps, 0.5), (long long)pick(compute, steps, 0.99),
           (long long)pick(compute, steps, 0.9999), (long long)compute[steps - 1]);
    printf("loop: worst release-to-torque %lld ns at step %zu (period %lld ns); final tracking error %.4f m\n",
           (long long)worst, worst_k, (long long)period, error);
    printf("RESULT {\"kind\": \"%s\", \"rate_hz\": %g, \"seconds\": %g, \"steps\": %zu, \"missed\": %zu, "
           "\"wake_p50_ns\": %lld, \"wake_p9999_ns\": %lld, \"wake_max_ns\": %lld, \"step_p50_ns\": %lld, "
           "\"step_p9999_ns\": %lld, \"step_max_ns\": %lld, \"worst_ns\": %lld, \"error_m\": %.6f, "
           "\"controller\": \"%s\", \"plant\": \"%s\", \"memory_locked\": %s}\n",
           argv[1], rate, seconds, steps, missed, (long long)pick(wake, steps, 0.5),
           (long long)pick(wake, steps, 0.9999), (long long)wake[steps - 1], (long long)pick(compute, steps, 0.5),
           (long long)pick(compute, steps, 0.9999), (long long)compute[steps - 1], (long long)worst, error,
           ctl_what, plant_what, locked ? "true" : "false");
    dualctl_controller_free(&ctl);
    dualctl_trajectory_free(&circle);
    free(wake);
    free(compute);
    return missed ? 3 : 0;
}
