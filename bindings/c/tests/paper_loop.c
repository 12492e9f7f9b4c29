/*
 * The paper's HITL loop through the C ABI, in double and in float: the
 * configuration of hitl_workloads::PaperConfig (three elbow arms, the
 * triangle, law (9) with a filtered e-dot, impedance (13), 1 kHz), ticked
 * TICKS times with a synthetic drive, every output printed as the bits of
 * its float. tests/paper_loop.rs compiles this program against the
 * staticlib, runs it, and compares each line with the Rust loop's.
 *
 * The drive, the same in tests/paper_loop.rs: at tick k, t = k dt; the
 * master's joints move at constant rates, q = q0 + w t, qd = w; the
 * followers start off the shape and integrate the commanded joint rates,
 * q += qd_cmd dt. Only + and * on the float type: C and Rust round alike
 * (compiled with -ffp-contract=off, so no fused multiply-adds).
 *
 * The body below the #else is written once for a float type T with suffix
 * S and included twice by this same file, once per float.
 */
#ifndef PAPER_T

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hitl_formation.h"

#define TICKS 200

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)

/* Elbow-up start of the tips on the triangle, then the followers' offsets
 * (rad): hitl_workloads::measured's Q_START and Q_OFFSET. */
static const double Q_START[3][3] = {
    {0.0, 1.441244, -1.955193},
    {2.427502, 1.448326, -1.963297},
    {-2.427502, 1.448326, -1.963297},
};
static const double Q_OFFSET[2][3] = {{0.08, -0.10, 0.12}, {-0.06, 0.09, -0.10}};
/* The master's joint rates (rad/s). */
static const double MASTER_RATE[3] = {0.30, -0.20, 0.25};

static void print_bits_f64(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    printf(" %016" PRIx64, b);
}

static void print_bits_f32(float x) {
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    printf(" %08" PRIx32, b);
}

#define PAPER_T double
#define PAPER_S f64
#define PAPER_NAME "f64"
#define PAPER_SIZE HITL_LOOP_F64_SIZE
#define PAPER_ALIGN HITL_LOOP_F64_ALIGN
#include "paper_loop.c"
#undef PAPER_T
#undef PAPER_S
#undef PAPER_NAME
#undef PAPER_SIZE
#undef PAPER_ALIGN

#define PAPER_T float
#define PAPER_S f32
#define PAPER_NAME "f32"
#define PAPER_SIZE HITL_LOOP_F32_SIZE
#define PAPER_ALIGN HITL_LOOP_F32_ALIGN
#include "paper_loop.c"

int main(void) {
    int failed = run_f64() || run_f32();
    return failed ? 1 : 0;
}

#else /* the body, for T = PAPER_T, S = PAPER_S */

#define T PAPER_T
#define S(name) CAT(CAT(name, _), PAPER_S)

/* An elbow arm of the paper's dimensions on a base at (x, y, 0) m, no
 * joint position limits, joint rates limited to `rate` (rad/s). */
static void S(elbow)(S(hitl_arm_config) *arm, T x, T y, T rate) {
    memset(arm, 0, sizeof *arm);
    arm->kind = HITL_ARM_ELBOW;
    arm->dims[0] = (T)0.1; /* d1 */
    arm->dims[1] = (T)0.2; /* a2 */
    arm->dims[2] = (T)0.2; /* a3 */
    arm->base_position[0] = x;
    arm->base_position[1] = y;
    arm->base_rotation[0] = arm->base_rotation[4] = arm->base_rotation[8] = 1;
    for (int i = 0; i < 3; i++) {
        arm->q_min[i] = -INFINITY;
        arm->q_max[i] = INFINITY;
        arm->rate_max[i] = rate;
    }
}

/* PaperConfig::paper(), law (9). */
static void S(paper_config)(S(hitl_config) *c) {
    static const uint32_t edges[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    const T offset[3] = {(T)0.2, (T)0.0, (T)0.2};
    const T shape[3][3] = {{0, 0, 0}, {(T)0.1, (T)-0.12, 0}, {(T)0.1, (T)0.12, 0}};
    memset(c, 0, sizeof *c);
    c->formation.agent_count = 3;
    c->formation.edge_count = 3;
    memcpy(c->formation.edges, edges, sizeof edges);
    c->formation.shape = HITL_SHAPE_REFERENCE;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            c->formation.reference[i][k] = offset[k] + shape[i][k];

    c->law.kind = HITL_LAW_MODIFIED;
    for (int k = 0; k < 3; k++) {
        c->law.delta[k] = (T)200.0;
        c->law.eta[k] = (T)60.0;
    }
    c->law.rate_source = HITL_RATE_FILTERED;
    c->law.rate_period = (T)1e-3;
    c->law.rate_cutoff = (T)50.0;
    c->law.leader_count = 1; /* leaders[0] = 0: the master */

    S(elbow)(&c->master, 0, 0, (T)1e3);
    c->follower_count = 2;
    S(elbow)(&c->followers[0], (T)0.45, (T)-0.25, (T)0.5);
    S(elbow)(&c->followers[1], (T)0.45, (T)0.25, (T)0.5);

    c->impedance.period = (T)1e-3;
    c->impedance.cutoff = (T)200.0;
    for (int i = 0; i < 3; i++) {
        c->impedance.stiffness[i] = (T)300.0;
        c->impedance.damping[i] = (T)3.0;
    }
    c->impedance.force_limit = (T)10.0;

    c->period = (T)1e-3;
    c->leak = (T)0.5;
    c->max_master_step = (T)0.05;
    c->max_age = 10;      /* the library's defaults, */
    c->freeze_ticks = 50; /* which PaperConfig keeps */
}

static void S(print_vec)(const T v[3]) {
    for (int i = 0; i < 3; i++)
        S(print_bits)(v[i]);
}

/* One line per tick: the outputs of agents 0..2 and edges 0..2. */
static void S(print_output)(int k, const S(hitl_output) *o) {
    printf("%s %d", PAPER_NAME, k);
    for (int i = 0; i < 3; i++)
        S(print_vec)(o->follower_rates[i]);
    S(print_vec)(o->torque);
    S(print_vec)(o->force);
    for (int i = 0; i < 3; i++)
        S(print_vec)(o->positions[i]);
    S(print_vec)(o->reference);
    for (int i = 0; i < 3; i++)
        S(print_vec)(o->task_velocities[i]);
    for (int e = 0; e < 3; e++)
        S(print_bits)(o->distance_errors[e]);
    S(print_bits)(o->potential);
    const hitl_flags *f = &o->flags;
    printf(" %d %" PRIx64 " %" PRIx64 " %" PRIx64 " %" PRIx64 " %" PRIu32 "\n", f->fault != 0,
           f->stale, f->rate_limited, f->damped, f->speed_limited, f->collapsed_edges);
}

/* Builds the loop in static storage and ticks it under the drive. */
static int S(run)(void) {
    static _Alignas(PAPER_ALIGN) unsigned char storage[PAPER_SIZE];
    static S(hitl_config) cfg;
    S(paper_config)(&cfg);
    S(hitl_loop) *loop = NULL;
    hitl_error_detail why;
    hitl_status s = S(hitl_loop_init)(storage, sizeof storage, &cfg, &loop, &why);
    if (s != HITL_OK) {
        fprintf(stderr, "%s init: %s (%s): %s\n", PAPER_NAME, hitl_error_message(s),
                why.field ? why.field : "-", why.message);
        return 1;
    }
    const T dt = (T)1e-3;
    T q_f[2][3];
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 3; i++)
            q_f[j][i] = (T)Q_START[j + 1][i] + (T)Q_OFFSET[j][i];
    S(hitl_input) in;
    memset(&in, 0, sizeof in);
    in.follower_count = 2;
    S(hitl_output) out;
    for (int k = 0; k < TICKS; k++) {
        const T t = (T)k * dt;
        for (int i = 0; i < 3; i++) {
            in.q_master[i] = (T)Q_START[0][i] + (T)MASTER_RATE[i] * t;
            in.qd_master[i] = (T)MASTER_RATE[i];
        }
        for (int j = 0; j < 2; j++)
            memcpy(in.followers[j].q, q_f[j], sizeof q_f[j]);
        s = S(hitl_loop_tick)(loop, &in, &out);
        if (s != HITL_OK) {
            fprintf(stderr, "%s tick %d: %s\n", PAPER_NAME, k, hitl_error_message(s));
            return 1;
        }
        S(print_output)(k, &out);
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 3; i++)
                q_f[j][i] += out.follower_rates[j + 1][i] * dt;
    }
    return 0;
}

#undef S
#undef T
#endif
