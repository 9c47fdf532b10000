/*
 * The misuse suite of the C ABI, run under AddressSanitizer + UBSan
 * (scripts/ffi.sh): NULL pointers, wrong struct sizes, bad configs, short
 * error buffers, repeated frees, NaN and infinite inputs, a clock that goes
 * backwards, create/free cycles, handles on concurrent threads and 10^6
 * steps with finite torques throughout; the estimate's round trip and
 * arguments, the trajectory sampler's, and a config of ABI 1's size
 * (allocated at exactly that size). Every misuse must be an error code
 * (or, for numbers, a finite torque), never a crash or a sanitizer report.
 * Closes with "N passed, M failed"; exit status 0 when none failed.
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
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
    for (uint32_t kind = 0; kind <= DUALCTL_KIND_CE_RLS; ++kind) {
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
        cfg.kind = (uint32_t)(i % (DUALCTL_KIND_CE_RLS + 1));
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

/* dualctl_controller_estimate: NULLs, lengths, the non-adaptive kinds; and
 * the round trip into a new controller, bit for bit (memcmp), then equal
 * torques step by step. */
static void test_estimate(void) {
    dualctl_config cfg = defaults();
    cfg.neurons = 2;
    dualctl_controller *a = NULL, *b = NULL;
    CHECK(dualctl_controller_new(&cfg, &a) == DUALCTL_OK);
    CHECK(dualctl_controller_new(&cfg, &b) == DUALCTL_OK);
    size_t n = 0;
    CHECK(dualctl_controller_parameters(a, &n) == DUALCTL_OK && n == 12);
    double z[12], p[144], z2[12], p2[144];
    memset(z, 0x5a, sizeof z);
    CHECK(dualctl_controller_estimate(NULL, z, 12, p, 144) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_estimate(a, NULL, 12, p, 144) == DUALCTL_ERR_NULL);
    CHECK(strcmp(last(), "dualctl_controller_estimate: z is NULL") == 0);
    CHECK(dualctl_controller_estimate(a, z, 12, NULL, 144) == DUALCTL_ERR_NULL);
    CHECK(dualctl_controller_estimate(a, z, 11, p, 144) == DUALCTL_ERR_ARGUMENT);
    CHECK(strcmp(last(), "dualctl_controller_estimate: z_len = 11, p_len = 144: must be N = 12 and N * N = 144") == 0);
    CHECK(dualctl_controller_estimate(a, z, 12, p, 143) == DUALCTL_ERR_ARGUMENT);
    CHECK(dualctl_controller_estimate(a, z, (size_t)-1, p, 144) == DUALCTL_ERR_ARGUMENT);
    unsigned char untouched[sizeof z];
    memset(untouched, 0x5a, sizeof untouched);
    CHECK(memcmp(z, untouched, sizeof z) == 0); /* nothing written */
    for (int k = 0; k < 200; ++k) {
        dualctl_measurement m;
        dualctl_reference r;
        dualctl_output o = output();
        fill(&m, &r, k * 0.05);
        m.nu[0] += 0.01 * sin(k);
        dualctl_controller_step(a, k * 0.05, &m, &r, &o);
    }
    CHECK(dualctl_controller_estimate(a, z, 12, p, 144) == DUALCTL_OK);
    CHECK(dualctl_controller_reset_estimate(b, z, 12, p, 144) == DUALCTL_OK);
    CHECK(dualctl_controller_estimate(b, z2, 12, p2, 144) == DUALCTL_OK);
    CHECK(memcmp(z, z2, sizeof z) == 0 && memcmp(p, p2, sizeof p) == 0);
    CHECK(dualctl_controller_reset(a) == DUALCTL_OK);
    CHECK(dualctl_controller_reset_estimate(a, z, 12, p, 144) == DUALCTL_OK);
    int same = 1;
    for (int k = 200; k < 300; ++k) {
        dualctl_measurement m;
        dualctl_reference r;
        dualctl_output oa = output(), ob = output();
        fill(&m, &r, k * 0.05);
        if (dualctl_controller_step(a, k * 0.05, &m, &r, &oa) != DUALCTL_OK) same = 0;
        if (dualctl_controller_step(b, k * 0.05, &m, &r, &ob) != DUALCTL_OK) same = 0;
        if (memcmp(oa.torque, ob.torque, sizeof oa.torque) != 0) same = 0;
    }
    CHECK(same);
    dualctl_controller_free(&a);
    dualctl_controller_free(&b);
    for (uint32_t kind = DUALCTL_KIND_NTNA; kind <= DUALCTL_KIND_PTNA; ++kind) {
        cfg.kind = kind;
        CHECK(dualctl_controller_new(&cfg, &a) == DUALCTL_OK);
        CHECK(dualctl_controller_parameters(a, &n) == DUALCTL_OK && n == 0);
        CHECK(dualctl_controller_estimate(a, NULL, 0, NULL, 0) == DUALCTL_ERR_NOT_ADAPTIVE);
        CHECK(dualctl_controller_estimate(a, z, 12, p, 144) == DUALCTL_ERR_NOT_ADAPTIVE);
        CHECK(starts_with(last(), "dualctl_controller_estimate: NTNA and PTNA have no estimate"));
        dualctl_controller_free(&a);
    }
}

/* The trajectory sampler: NULLs, sizes, bad settings, non-finite times, the
 * waypoints copied (the caller's array freed and overwritten after new),
 * create/free cycles, samples as the formulas say. */
static void test_trajectory(void) {
    dualctl_trajectory_config tc;
    memset(&tc, 0, sizeof tc);
    tc.size = sizeof tc;
    CHECK(dualctl_trajectory_default(NULL) == DUALCTL_ERR_NULL);
    CHECK(dualctl_trajectory_default(&tc) == DUALCTL_OK);
    CHECK(tc.kind == DUALCTL_TRAJECTORY_DEMANDING && tc.waypoints == NULL && tc.waypoints_len == 0);
    dualctl_trajectory *tr = NULL;
    CHECK(dualctl_trajectory_new(NULL, &tr) == DUALCTL_ERR_NULL && tr == NULL);
    CHECK(dualctl_trajectory_new(&tc, NULL) == DUALCTL_ERR_NULL);
    dualctl_trajectory_config bad = tc;
    bad.size = sizeof bad - 8;
    CHECK(dualctl_trajectory_new(&bad, &tr) == DUALCTL_ERR_SIZE && tr == NULL);
    CHECK(dualctl_trajectory_default(&bad) == DUALCTL_ERR_SIZE);
    bad = tc;
    bad.kind = 5;
    CHECK(dualctl_trajectory_new(&bad, &tr) == DUALCTL_ERR_CONFIG && tr == NULL);
    CHECK(starts_with(last(), "trajectory.kind = 5: must be one of 0 (demanding)"));
    bad = tc;
    bad.kind = DUALCTL_TRAJECTORY_CIRCLE;
    bad.radius = -1.0;
    CHECK(dualctl_trajectory_new(&bad, &tr) == DUALCTL_ERR_CONFIG);
    CHECK(starts_with(last(), "trajectory.radius = -1: "));
    bad = tc;
    bad.kind = DUALCTL_TRAJECTORY_WAYPOINTS;
    bad.waypoints_len = 4;
    CHECK(dualctl_trajectory_new(&bad, &tr) == DUALCTL_ERR_NULL && tr == NULL);
    double two[] = {0, 0, 0, 1, 1, 0};
    bad.waypoints = two;
    bad.waypoints_len = 2;
    CHECK(dualctl_trajectory_new(&bad, &tr) == DUALCTL_ERR_CONFIG && tr == NULL);
    CHECK(starts_with(last(), "trajectory.waypoints"));

    /* Waypoints from the heap, freed right after new: the handle has a copy. */
    double *pts = malloc(4 * 3 * sizeof *pts);
    const double init[12] = {0, 0, 0, 2, 1, 0.2, 4, 2, 1, 6, 2.5, 2.5};
    memcpy(pts, init, sizeof init);
    dualctl_trajectory_config wc = tc;
    wc.kind = DUALCTL_TRAJECTORY_WAYPOINTS;
    wc.waypoints = pts;
    wc.waypoints_len = 4;
    CHECK(dualctl_trajectory_new(&wc, &tr) == DUALCTL_OK && tr != NULL);
    memset(pts, 0xff, 4 * 3 * sizeof *pts);
    free(pts);
    dualctl_ref_sample s;
    CHECK(dualctl_trajectory_sample(tr, 4.0, &s) == DUALCTL_OK);
    CHECK(fabs(s.pose[0] - 2.0) < 1e-12 && fabs(s.pose[1] - 1.0) < 1e-12); /* through the point */
    double d = 0.0;
    CHECK(dualctl_trajectory_duration(tr, &d) == DUALCTL_OK && d == 6.0);
    CHECK(dualctl_trajectory_free(&tr) == DUALCTL_OK && tr == NULL);
    CHECK(dualctl_trajectory_free(&tr) == DUALCTL_OK);
    CHECK(dualctl_trajectory_free(NULL) == DUALCTL_OK);

    /* A circle: on the circle, counter-clockwise, reference = (t, t + T). */
    dualctl_trajectory_config cc = tc;
    cc.kind = DUALCTL_TRAJECTORY_CIRCLE;
    cc.radius = 2.0;
    cc.speed = 0.5;
    CHECK(dualctl_trajectory_new(&cc, &tr) == DUALCTL_OK);
    int on = 1;
    for (int k = -5; k < 2000; ++k) {
        double t = k * 0.05;
        dualctl_reference r;
        memset(&r, 0, sizeof r);
        r.size = sizeof r;
        if (dualctl_trajectory_sample(tr, t, &s) != DUALCTL_OK) on = 0;
        if (dualctl_trajectory_reference(tr, t, 0.05, &r) != DUALCTL_OK) on = 0;
        if (memcmp(&r.now, &s, sizeof s) != 0) on = 0;
        dualctl_ref_sample next;
        dualctl_trajectory_sample(tr, t + 0.05, &next);
        if (memcmp(&r.next, &next, sizeof next) != 0) on = 0;
        if (fabs(hypot(s.pose[0], s.pose[1] - 2.0) - 2.0) > 1e-12) on = 0;
        if (s.v != 0.5 || s.omega != 0.25) on = 0;
    }
    CHECK(on);
    s.v = 42.0;
    CHECK(dualctl_trajectory_sample(tr, NAN, &s) == DUALCTL_ERR_ARGUMENT && s.v == 42.0);
    CHECK(dualctl_trajectory_sample(tr, INFINITY, &s) == DUALCTL_ERR_ARGUMENT);
    CHECK(strcmp(last(), "dualctl_trajectory_sample: t = inf: must be finite") == 0);
    CHECK(dualctl_trajectory_sample(NULL, 0.0, &s) == DUALCTL_ERR_NULL);
    CHECK(dualctl_trajectory_sample(tr, 0.0, NULL) == DUALCTL_ERR_NULL);
    dualctl_reference r;
    memset(&r, 0, sizeof r);
    r.size = sizeof r;
    CHECK(dualctl_trajectory_reference(tr, 0.0, 0.0, &r) == DUALCTL_ERR_ARGUMENT);
    CHECK(dualctl_trajectory_reference(tr, 0.0, -NAN, &r) == DUALCTL_ERR_ARGUMENT);
    CHECK(dualctl_trajectory_reference(tr, 0.0, 0.05, NULL) == DUALCTL_ERR_NULL);
    r.size = 1;
    CHECK(dualctl_trajectory_reference(tr, 0.0, 0.05, &r) == DUALCTL_ERR_SIZE);
    CHECK(dualctl_trajectory_duration(tr, NULL) == DUALCTL_ERR_NULL);
    CHECK(dualctl_trajectory_duration(NULL, &d) == DUALCTL_ERR_NULL);
    CHECK(dualctl_trajectory_free(&tr) == DUALCTL_OK);

    /* Every kind, sampled far past its duration: finite, cycles clean. */
    int finite = 1;
    for (int i = 0; i < 40; ++i) {
        dualctl_trajectory_config kc = tc;
        kc.kind = (uint32_t)(i % 4);
        if (dualctl_trajectory_new(&kc, &tr) != DUALCTL_OK) finite = 0;
        const double ts[] = {-1e300, 0.0, 1e-300, 39.99, 1e3, 1e9};
        for (int j = 0; j < 6; ++j) {
            if (dualctl_trajectory_sample(tr, ts[j], &s) != DUALCTL_OK) finite = 0;
            if (!isfinite(s.pose[0]) || !isfinite(s.pose[2]) || !isfinite(s.v)) finite = 0;
        }
        dualctl_trajectory_free(&tr);
    }
    CHECK(finite);
}

/* The config of ABI 1 (the struct ended at seed): accepted, the appended
 * fields at their defaults; config_default writes only its bytes. An exact
 * allocation of the old size, so that AddressSanitizer sees any read or
 * write past it. */
typedef struct {
    size_t size;
    uint32_t kind, neurons;
    double period, p0, q_rho, r_eps, q1[2], q2[2], alpha, beta, kappa, k1, k2, k3, k_d;
    double z0_variance, z0_mean, q3_ratio, torque_limit, hold_timeout;
    uint32_t safety, resync_after;
    double robot_r, robot_b;
    uint64_t seed;
} config_v1;

static void test_old_config(void) {
    CHECK(dualctl_abi_version() == DUALCTL_ABI_VERSION);
    CHECK(sizeof(config_v1) == DUALCTL_CONFIG_SIZE_V1);
    CHECK(DUALCTL_CONFIG_SIZE_V1 < sizeof(dualctl_config));
    config_v1 *old = malloc(sizeof *old);
    memset(old, 0, sizeof *old);
    old->size = sizeof *old;
    CHECK(dualctl_config_default((dualctl_config *)(void *)old) == DUALCTL_OK);
    CHECK(old->size == DUALCTL_CONFIG_SIZE_V1 && old->kind == DUALCTL_KIND_UT_DUA);
    dualctl_config cfg = defaults();
    CHECK(old->period == cfg.period && old->seed == cfg.seed && old->robot_b == cfg.robot_b);
    old->torque_limit = 5.0;
    cfg.torque_limit = 5.0;
    dualctl_controller *a = NULL, *b = NULL;
    CHECK(dualctl_controller_new((const dualctl_config *)(const void *)old, &a) == DUALCTL_OK);
    CHECK(dualctl_controller_new(&cfg, &b) == DUALCTL_OK);
    int same = 1;
    for (int k = 0; k < 300; ++k) {
        dualctl_measurement m;
        dualctl_reference r;
        dualctl_output oa = output(), ob = output();
        fill(&m, &r, k * 0.05);
        m.nu[1] += 0.02 * cos(k);
        if (dualctl_controller_step(a, k * 0.05, &m, &r, &oa) != DUALCTL_OK) same = 0;
        if (dualctl_controller_step(b, k * 0.05, &m, &r, &ob) != DUALCTL_OK) same = 0;
        if (memcmp(oa.torque, ob.torque, sizeof oa.torque) != 0) same = 0;
    }
    CHECK(same);
    dualctl_controller_free(&a);
    dualctl_controller_free(&b);
    /* A bad value in the old struct is still the scenario's message. */
    old->period = 2.0;
    CHECK(dualctl_controller_new((const dualctl_config *)(const void *)old, &a) == DUALCTL_ERR_CONFIG);
    CHECK(starts_with(last(), "controller.period = 2: "));
    /* Sizes between the versions, or past the current one, are refused. */
    old->period = cfg.period;
    old->size = DUALCTL_CONFIG_SIZE_V1 - 8;
    CHECK(dualctl_controller_new((const dualctl_config *)(const void *)old, &a) == DUALCTL_ERR_SIZE && a == NULL);
    CHECK(dualctl_config_default((dualctl_config *)(void *)old) == DUALCTL_ERR_SIZE);
    CHECK(strstr(last(), "or an older header's size [208]") != NULL);
    free(old);
}

int main(void) {
    test_nulls_and_sizes();
    test_estimate();
    test_trajectory();
    test_old_config();
    test_bad_configs();
    test_weird_numbers();
    test_cycles();
    test_threads();
    test_million_steps();
    printf("misuse: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
