/*
 * The stirred batch reactor of eqs. (98)-(101) (Rincon, Restrepo & Hoyos 2021, Section 5),
 * integrated in plain C around the dzctl sampled-data controller, through include/dzctl.h.
 *
 * Paper case 2 (scenarios/paper-case2.toml): Table 1 gains, open loop with u = 0 for t < 2 min,
 * then closed loop; command r(t) from the pH model of Appendix A with a smoothly rising acid.
 * The plant is advanced between samples by classical RK4 with the input held (zero-order hold),
 * in the same arithmetic, in the same order, as `dzctl run --sample-time` (crates/dzctl-sim:
 * plant/reactor.rs, plant/mod.rs `rk4_held`, command.rs, ph.rs, signal.rs, run.rs
 * `run_sampled`), so the two agree to rounding.
 *
 * Usage: reactor_loop SAMPLE_TIME OUT.csv      (writes t,x1,u at every sample; times in min)
 *
 * Build (from the repository root, after `cargo build --release -p dzctl-ffi`):
 *   gcc -std=c11 -O2 -ffp-contract=off -Iinclude examples/c/reactor_loop.c \
 *       target/release/libdzctl.a -lm -lpthread -ldl -o reactor_loop
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "dzctl.h"

/* pi as Rust's std::f64::consts::PI. */
static const double PI = 3.14159265358979323846264338327950288;

/* ---- the plant, eqs. (98)-(101): states [C_b, Q_bf, v] -------------------------------------- */
typedef struct {
    double tau_v, c_bi_mean, a_cbi, tau_cbi, c_im, v_m, c_b0, q_bf0, v0;
} Reactor;

/* C_bi(t) = mean (1 + A sin(2 pi t / tau_cbi)) */
static double c_bi(const Reactor *p, double t) {
    return p->c_bi_mean * (1.0 + p->a_cbi * sin(2.0 * PI * t / p->tau_cbi));
}

/* eqs. (98a)-(98c), volume integrated, no modelling errors (delta_1a = delta_2b = 0). */
static void derivative(const Reactor *p, double t, const double x[3], double u, double dx[3]) {
    double v = x[2];
    dx[0] = (c_bi(p, t) - x[0]) * x[1] / v + 0.0;
    dx[1] = (u - x[1]) / p->tau_v + 0.0;
    dx[2] = x[1];
}

/* eq. (100): f_1a = -(C_im - x1)/v_m; f_1b = f_2c = 0. */
static DzctlKnownTerms known(const Reactor *p, double x1) {
    DzctlKnownTerms k = {-(p->c_im - x1) / p->v_m, 0.0, 0.0};
    return k;
}

/* One classical RK4 step of length h with u held. */
static void rk4_held(const Reactor *p, double t, double x[3], double u, double h) {
    double k1[3], k2[3], k3[3], k4[3], tmp[3];
    int i;
    derivative(p, t, x, u, k1);
    for (i = 0; i < 3; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
    derivative(p, t + 0.5 * h, tmp, u, k2);
    for (i = 0; i < 3; i++) tmp[i] = x[i] + 0.5 * h * k2[i];
    derivative(p, t + 0.5 * h, tmp, u, k3);
    for (i = 0; i < 3; i++) tmp[i] = x[i] + h * k3[i];
    derivative(p, t + h, tmp, u, k4);
    for (i = 0; i < 3; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* ---- the command: Appendix A, r = slope * A_tot(t) + offset -------------------------------- */
typedef struct {
    double ph_target, k_w, k_a, k_b1, k_b2, b_u, m_u;
    double t_start, t_end, a_from, a_to; /* A_tot(t): half-cosine ramp */
    double slope, offset;
} Command;

static void command_prepare(Command *c) {
    double h = pow(10.0, -c->ph_target);
    double carbonate = c->b_u * (c->k_b1 * h + 2.0 * c->k_b1 * c->k_b2) /
                       (h * h + c->k_b1 * h + c->k_b1 * c->k_b2);
    double anions = c->k_w / h + 0.0 * c->k_a / (c->k_a + h) + carbonate;
    c->slope = c->k_a / (c->k_a + h);
    c->offset = anions - h - c->m_u;
}

static double a_tot(const Command *c, double t) {
    if (t <= c->t_start) return c->a_from;
    if (t >= c->t_end) return c->a_to;
    double s = (t - c->t_start) / (c->t_end - c->t_start);
    return c->a_from + (c->a_to - c->a_from) * 0.5 * (1.0 - cos(PI * s));
}

static double command_eval(const Command *c, double t) { return c->slope * a_tot(c, t) + c->offset; }

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s SAMPLE_TIME OUT.csv\n", argv[0]);
        return 2;
    }
    char *end = NULL;
    double ts = strtod(argv[1], &end);
    if (end == argv[1] || *end != '\0' || !(ts > 0.0) || !isfinite(ts)) {
        fprintf(stderr, "reactor_loop: invalid SAMPLE_TIME '%s': must be a finite number > 0\n",
                argv[1]);
        return 2;
    }

    /* scenarios/paper-case2.toml */
    const Reactor plant = {.tau_v = 0.1, .c_bi_mean = 3.0, .a_cbi = 0.08, .tau_cbi = 1.0,
                           .c_im = 3.0, .v_m = 2.0, .c_b0 = 0.0, .q_bf0 = 0.0, .v0 = 2.0};
    Command cmd = {.ph_target = 6.1, .k_w = 1.0e-14, .k_a = 1.75e-5, .k_b1 = 4.47e-7,
                   .k_b2 = 5.62e-11, .b_u = 0.001, .m_u = 0.001,
                   .t_start = 2.0, .t_end = 10.0, .a_from = 0.002, .a_to = 0.012};
    command_prepare(&cmd);
    const double horizon = 12.0, plant_max_step = 1e-3, t_close = 2.0, u_open = 0.0;

    const DzctlPaperParams params = {
        .eps = 0.003, .k_o = 0.2, .a_2 = 10.0, .gamma_a = 1.0, .gamma_b = 1.0,
        .k_c1 = 0.00005, .k_c2 = 0.4, .tau_t1 = 0.001, .k_f = 0.0031, .a_m = 2.0,
        .b_m = 10.0, .u_min = 0.0, .u_max = 0.2, .f1a_floor = 1e-6};
    const DzctlPaperInit init = {.x1_hat = plant.c_b0, .x2_hat = 0.0, .theta_hat = {0.0, 0.0},
                                 .t1f = 0.0, .z1 = plant.c_b0, .y_d = plant.c_b0};
    DzctlOptions opts;
    dzctl_options_default(&opts);
    opts.manual_filters = DZCTL_FILTERS_HOLD; /* start = "bumpless" */

    DzctlController *ctrl = NULL;
    DzctlError err;
    DzctlStatus st = dzctl_paper_new(&params, &init, &opts, DZCTL_MODE_MANUAL, u_open, &ctrl, &err);
    if (st != DZCTL_OK) {
        fprintf(stderr, "reactor_loop: %s: field %s = %g: %s\n", dzctl_status_str(st), err.field,
                err.value, err.message);
        return 1;
    }

    FILE *out = fopen(argv[2], "w");
    if (!out) {
        perror(argv[2]);
        dzctl_free(ctrl);
        return 1;
    }
    fprintf(out, "t,x1,u,u_nc,r\n");

    double x[3] = {plant.c_b0, plant.q_bf0, plant.v0};
    long samples = (long)floor(horizon / ts + 1e-9);
    long substeps = (long)ceil(ts / plant_max_step);
    if (substeps < 1) substeps = 1;
    double h = ts / (double)substeps;
    long faults = 0;
    DzctlSignals sig;
    dzctl_signals_init(&sig);

    for (long k = 0; k <= samples; k++) {
        double t = (double)k * ts;
        if (t >= t_close - 1e-12 && dzctl_mode(ctrl) == DZCTL_MODE_MANUAL) {
            st = dzctl_set_mode(ctrl, DZCTL_MODE_AUTO, 0.0, &err);
            if (st != DZCTL_OK) {
                fprintf(stderr, "reactor_loop: set_mode: %s\n", err.message);
                break;
            }
        }
        double meas = x[0];
        double r = command_eval(&cmd, t);
        double u = dzctl_step(ctrl, meas, r, known(&plant, meas), k == 0 ? 0.0 : ts, &sig);
        if (sig.fault != DZCTL_FAULT_NONE) faults++;
        fprintf(out, "%.17g,%.17g,%.17g,%.17g,%.17g\n", t, x[0], u, sig.u_nc, r);
        if (k < samples)
            for (long j = 0; j < substeps; j++) rk4_held(&plant, t + (double)j * h, x, u, h);
    }
    fclose(out);
    dzctl_free(ctrl);
    printf("reactor_loop: %ld samples of %g min, %ld faulty; final C_b = %.6g mol/L, wrote %s\n",
           samples + 1, ts, faults, x[0], argv[2]);
    return st == DZCTL_OK ? 0 : 1;
}
