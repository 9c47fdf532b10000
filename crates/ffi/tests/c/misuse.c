/*
 * The misuse suite of the C ABI, run under AddressSanitizer + UBSan
 * (scripts/ffi.sh): NULL pointers, wrong struct sizes, bad configs, short
 * error buffers, repeated frees, NaN and infinite inputs, a clock that goes
 * backwards, create/free cycles, handles on concurrent threads and 10^6
 * steps with finite torques throughout. Every misuse must be an error code
 * (or, for numbers, a finite torque), never a crash or a sanitizer report.
 * Closes with "N passed, M failed"; exit status 0 when none failed.
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "dualctl.h"

static int passed, failed;

#define CHECK(cond)                                                              \
    do {                                                                         \
        if (cond) {                                                              \
            ++passed;                                                            \
        } else {                                                                 \
            ++failed;                                                            \
            fprintf(stderr, "%s:%d: FAILED: %s\n", __FILE__, __LINE__, #cond);   \
        }                                                                        \
    } while (0)

static const char *last(void) {
    static char buf[512];
    dualctl_last_error(buf, sizeof buf);
    return buf;
}

static int starts_with(const char *s, const char *prefix) {
    return strncmp(s, prefix, strlen(prefix)) == 0;
}

static dualctl_config defaults(void) {
    dualctl_config cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.size = sizeof cfg;
    dualctl_config_default(&cfg);
    return cfg;
}

/* An output record, zeroed, its size set. */
static dualctl_output output(void) {
    dualctl_output o;
    memset(&o, 0, sizeof o);
    o.size = sizeof o;
    return o;
}

static void fill(dualctl_measurement *m, dualctl_reference *r, double t) {
    memset(m, 0, sizeof *m);
    memset(r, 0, sizeof *r);
    m->size = sizeof *m;
    r->size = sizeof *r;
    r->now.pose[0] = 0.3 * t;
    r->now.v = 0.3;
    r->next = r->now;
    r->next.pose[0] += 0.3 * 0.05;
    m->pose[0] = 0.3 * t - 0.01;
    m->nu[0] = m->nu[1] = 0.3 / 0.0625;
}

static void test_nulls_and_sizes(void) {
    dualctl_config cfg = defaults();
    dualctl_controller *c = NULL;
    CHECK(dualctl_config_default(NULL) == DUALCTL_ERR_NULL);
    CHECK(strcmp(last(), "dualctl_config_default: out is NULL") == 0);
    CHECK(dualctl_controller_new(NULL, &c) == DUALCTL_ERR_NULL && c == NULL);
    CHECK(dualctl_controller_new(&cfg, NULL) == DUALCTL_ERR_NULL);
    size_t sizes[] = {0, sizeof cfg - 1, sizeof cfg + 8, (size_t)-1, 8};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; ++i) {
        dualctl_config bad = cfg;
        bad.size = sizes[i];
        CHECK(dualctl_config_default(&bad) == DUALCTL_ERR_SIZE);
        CHECK(dualctl_controller_new(&bad, &c) == DUALCTL_ERR_SIZE && c == NULL);
        CHECK(starts_with(last(), "dualctl_controller_new: config->size = "));
    }
    /* Only the size field of a short struct is read. */
    size_t only_size = 3;
    CHECK(dualctl_controller_new((const dualctl_config *)(const void *)&only_size, &c) ==
          DUALCTL_ERR_SIZE);

    CHECK(dualctl_controller_new(&cfg, &c) == DUALCTL_OK && c != NULL);
    dualctl_measurement m;
    dualctl_reference r;
    dualctl_output o = output();
    fill(&m, &r, 0.0);
    CHECK(dualctl_controller_step(NULL, 0.0, &m, &r, &o) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_step(c, 0.0, NULL, &r, &o) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_step(c, 0.0, &m, NULL, &o) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_step(c, 0.0, &m, &r, NULL) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_step(NULL, 0.0, NULL, NULL, NULL) == DUALCTL_ERR_NULL);
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; ++i) {
        dualctl_measurement bm = m;
        dualctl_reference br = r;
        dualctl_output bo = o;
        bm.size = sizes[i];
        br.size = sizes[i];
        bo.size = sizes[i];
        CHECK(dualctl_controller_step(c, 0.0, &bm, &r, &o) == DUALCTL_ERR_SIZE);
        CHECK(dualctl_controller_step(c, 0.0, &m, &br, &o) == DUALCTL_ERR_SIZE);
        CHECK(dualctl_controller_step(c, 0.0, &m, &r, &bo) == DUALCTL_ERR_SIZE);
        CHECK(bo.torque[0] == 0.0 && bo.torque[1] == 0.0); /* nothing written */
    }
    CHECK(dualctl_controller_reset(NULL) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_reset_estimate(NULL, NULL, 0, NULL, 0) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_parameters(NULL, NULL) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_parameters(c, NULL) == DUALCTL_ERR_NULL);
    size_t n = 0;
    CHECK(dualctl_controller_parameters(c, &n) == DUALCTL_OK && n == 27);
    double z[27] = {0};
    double p[27 * 27] = {0};
    CHECK(dualctl_controller_reset_estimate(c, z, 27, NULL, 0) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_reset_estimate(c, z, 26, p, 27 * 27) == DUALCTL_ERR_ARGUMENT);
    p[3] = NAN;
    CHECK(dualctl_controller_reset_estimate(c, z, 27, p, 27 * 27) == DUALCTL_ERR_ARGUMENT);
    CHECK(strcmp(last(), "dualctl_controller_reset_estimate: p[3] = NaN: must be finite") == 0);
    CHECK(dualctl_controller_reset_estimate(c, NULL, 0, NULL, 0) == DUALCTL_OK);
    CHECK(dualctl_controller_free(&c) == DUALCTL_OK && c == NULL);
    CHECK(dualctl_controller_free(&c) == DUALCTL_OK); /* the same variable: a no-op */
    CHECK(dualctl_controller_free(NULL) == DUALCTL_OK);
}

static void test_bad_configs(void) {
    struct {
        const char *prefix;
        dualctl_config cfg;
    } cases[8];
    for (int i = 0; i < 8; ++i) cases[i].cfg = defaults();
    cases[0].prefix = "controller.period = -1: must be in (0, 1] s";
    cases[0].cfg.period = -1.0;
    cases[1].prefix = "controller.neurons = 7: ";
    cases[1].cfg.neurons = 7;
    cases[2].prefix = "controller.p0 = NaN: ";
    cases[2].cfg.p0 = NAN;
    cases[3].prefix = "controller.q1[1] = ";
    cases[3].cfg.q1[1] = -INFINITY;
    cases[4].prefix = "robot.r = ";
    cases[4].cfg.robot_r = 0.0;
    cases[5].prefix = "kind = 4294967295: must be one of 0 (ekf-hce)";
    cases[5].cfg.kind = 0xffffffffu;
    cases[6].prefix = "controller.safety = 9: ";
    cases[6].cfg.safety = 9;
    cases[7].prefix = "controller.torque_limit = -inf: ";
    cases[7].cfg.torque_limit = -INFINITY;
    for (int i = 0; i < 8; ++i) {
        dualctl_controller *c = NULL;
        CHECK(dualctl_controller_new(&cases[i].cfg, &c) == DUALCTL_ERR_CONFIG && c == NULL);
        if (!starts_with(last(), cases[i].prefix))
            fprintf(stderr, "message: %s (want %s...)\n", last(), cases[i].prefix);
        CHECK(starts_with(last(), cases[i].prefix));
    }
    /* Short and absent buffers for the message. */
    size_t full = dualctl_last_error(NULL, 0);
    CHECK(full > 10);
    char tiny[4] = {'x', 'x', 'x', 'x'};
    CHECK(dualctl_last_error(tiny, 1) == full && tiny[0] == '\0' && tiny[1] == 'x');
    CHECK(dualctl_last_error(tiny, sizeof tiny) == full && tiny[3] == '\0');
    CHECK(dualctl_last_error(tiny, 0) == full);
    CHECK(strcmp(dualctl_version(), "") != 0);
}

static void test_weird_numbers(void) {
    dualctl_config cfg = defaults();
    cfg.safety = DUALCTL_SAFETY_ROBUST;
    for (uint32_t kind = 0; kind < 8; ++kind) {
        cfg.kind = kind;
        dualctl_controller *c = NULL;
        CHECK(dualctl_controller_new(&cfg, &c) == DUALCTL_OK);
        const double weird[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 0.0, 5e-324};
        int finite = 1;
        for (int k = 0; k < 700; ++k) {
            dualctl_measurement m;
            dualctl_reference r;
            dualctl_output o = output();
            double t = k * 0.05;
            fill(&m, &r, t);
            double w = weird[k % 7];
            m.pose[k % 3] = w;
            m.nu[k % 2] = w;
            if (k % 11 == 0) r.next.omega = w;
            if (k % 13 == 0) r.now.pose[2] = w;
            m.has_y = k % 17 == 0;
            m.y[0] = w;
            m.has_applied_torque = k % 19 == 0;
            m.applied_torque[1] = w;
            if (k % 23 == 0) t = NAN;
            if (k % 29 == 0) t = -t; /* the clock goes backwards */
            if (dualctl_controller_step(c, t, &m, &r, &o) != DUALCTL_OK) finite = 0;
            if (!isfinite(o.torque[0]) || !isfinite(o.torque[1])) finite = 0;
        }
        CHECK(finite);
        CHECK(dualctl_controller_free(&c) == DUALCTL_OK);
    }
}

static void test_cycles(void) {
    dualctl_config cfg = defaults();
    int ok = 1;
    for (int i = 0; i < 200; ++i) {
        cfg.kind = (uint32_t)(i % 8);
        cfg.neurons = (i % 3 == 0) ? 20 : 1;
        dualctl_controller *c = NULL;
        if (dualctl_controller_new(&cfg, &c) != DUALCTL_OK) ok = 0;
        if (dualctl_controller_free(&c) != DUALCTL_OK || c != NULL) ok = 0;
    }
    CHECK(ok);
}

/* Different handles on concurrent threads (documented as allowed). */
static void *worker(void *arg) {
    dualctl_config cfg = defaults();
    cfg.kind = (uint32_t)(uintptr_t)arg;
    dualctl_controller *c = NULL;
    if (dualctl_controller_new(&cfg, &c) != DUALCTL_OK) return (void *)1;
    uintptr_t bad = 0;
    for (int k = 0; k < 2000; ++k) {
        dualctl_measurement m;
        dualctl_reference r;
        dualctl_output o = output();
        fill(&m, &r, k * 0.05);
        if (dualctl_controller_step(c, k * 0.05, &m, &r, &o) != DUALCTL_OK) bad = 1;
        /* errors are per thread */
        if (k == 1000 && dualctl_controller_step(c, 0.0, NULL, &r, &o) != DUALCTL_ERR_NULL) bad = 1;
    }
    dualctl_controller_free(&c);
    return (void *)bad;
}

static void test_threads(void) {
    pthread_t th[4];
    for (uintptr_t i = 0; i < 4; ++i) pthread_create(&th[i], NULL, worker, (void *)(i + 3));
    int ok = 1;
    for (int i = 0; i < 4; ++i) {
        void *r = NULL;
        pthread_join(th[i], &r);
        if (r != NULL) ok = 0;
    }
    CHECK(ok);
}

/* 10^6 steps of UT-DUA (robust) on a noisy open-loop stream (the wheel speeds do not
 * answer the torque, so the estimate learns a tiny gain and the torque mostly sits at
 * the limit): finite torques within the limit throughout. */
static void test_million_steps(void) {
    dualctl_config cfg = defaults();
    cfg.safety = DUALCTL_SAFETY_ROBUST;
    cfg.torque_limit = 6.0;
    dualctl_controller *c = NULL;
    CHECK(dualctl_controller_new(&cfg, &c) == DUALCTL_OK);
    uint64_t state = 88172645463325252ull; /* xorshift64, fixed seed */
    long bad = 0;
    dualctl_measurement m;
    dualctl_reference r;
    dualctl_output o = output();
    for (long k = 0; k < 1000000; ++k) {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        double u = (double)(state >> 11) / 9007199254740992.0 - 0.5;
        double t = k * 0.05;
        fill(&m, &r, fmod(t, 100.0));
        m.nu[0] += 0.5 * u;
        m.nu[1] -= 0.5 * u;
        m.pose[1] += 0.01 * u;
        if (k % 10007 == 0) m.nu[0] = m.nu[1] = NAN;
        if (dualctl_controller_step(c, t, &m, &r, &o) != DUALCTL_OK) ++bad;
        if (!isfinite(o.torque[0]) || !isfinite(o.torque[1]) || fabs(o.torque[0]) > 6.0) ++bad;
    }
    CHECK(bad == 0);
    printf("10^6 steps: %llu dropped, %llu gated, %llu saturated\n",
           (unsigned long long)o.counters.dropped, (unsigned long long)o.counters.gated,
           (unsigned long long)o.counters.saturated);
    CHECK(o.counters.dropped > 0);
    CHECK(dualctl_controller_free(&c) == DUALCTL_OK);
}

int main(void) {
    test_nulls_and_sizes();
    test_bad_configs();
    test_weird_numbers();
    test_cycles();
    test_threads();
    test_million_steps();
    printf("misuse: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
