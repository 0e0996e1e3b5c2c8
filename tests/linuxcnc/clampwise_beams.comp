component clampwise_beams "clampwise test harness: the reactive gripper's beams and jaw controller, played from the part outline every servo period";

description """
A realtime HAL component for the LinuxCNC test of clampwise's gripper programs
(tests/it/linuxcnc.rs). It runs in the servo thread after the motion controller and, every
servo period, computes from the part outline of the current job and the machine position
(X, Y and C joints) which of the four beams (A2 A1 B1 B2) the part interrupts, with the
geometry of clampwise's simulator (src/gripper/parallel_jaw.rs): the beams are line probes
across the jaw length, the outer one beam_inset in front of a jaw face, the inner one a
further beam_spacing towards the centre; a beam is interrupted when the part's extent along
the closing direction, within the jaws' strip, reaches strictly past its line.

The sensor is read in control ticks, as in the simulator: during a probing move
(motion.motion-type 5) from the pose P0 where it started, at the poses
P0 + (P - P0) * k / s, k = 1, 2, ..., where s = max(|XY - XY0| / linear_step,
|C - C0| / angular_step) is the distance covered so far in ticks (every tick the machine has
passed since the last period is read, however fast it moves). The probe output rises at the
first tick whose status differs from the status at P0, and from then until the move ends the
joint feedback holds that tick's pose, so that the motion controller latches it as the probed
position (#5061...) exactly; the program returns there after each probe. Outside probing
moves the feedback is the command.

It is also the gripper's controller: the digital outputs open (jaws to the width on the
analog output), close (grip: the jaws close onto the part) and close-until-change (close by
one linear step at a time until the beam status changes) are commands; the changed input
acknowledges a completed command and stays high until the command is lowered (a handshake
the program waits on with M66 L3).

Jobs are read once, at load time, from the text file given as jobs=PATH (written by the
test; see load_jobs below); the test UI selects one by setting the job pin and waits until
loaded equals it.
""";

pin in float x-cmd "joint 0 position command (X, mm)";
pin in float y-cmd "joint 1 position command (Y, mm)";
pin in float z-cmd "joint 2 position command (Z, mm)";
pin in float c-cmd "joint 3 position command (C, degrees)";
pin out float x-fb "joint 0 position feedback";
pin out float y-fb "joint 1 position feedback";
pin out float z-fb "joint 2 position feedback";
pin out float c-fb "joint 3 position feedback";
pin in s32 motion-type "motion.motion-type";
pin out bit probe "to motion.probe-input";
pin in bit dout-#[8] "motion.digital-out-NN";
pin out bit din-#[8] "to motion.digital-in-NN";
pin in float aout-#[4] "motion.analog-out-NN";
pin out float ain-#[4] "to motion.analog-in-NN";
pin in s32 job = -1 "the job to play";
pin out s32 loaded = -1 "the job loaded";
pin out s32 trips "probing moves that tripped (for the test's log)";
pin out float width "the jaw opening (mm)";

function _ fp "every servo period, after the motion controller";
option singleton yes;
option extra_setup yes;
option extra_cleanup yes;
license "GPL";
author "clampwise";
;;

#include <rtapi_math.h>
#include <rtapi_string.h>
#include <stdio.h>
#include <stdlib.h>

static char *jobs = "";
RTAPI_MP_STRING(jobs, "path of the jobs file");

#define PROBING 5
#define MAX_JOBS 256
#define MAX_VERTS 20000
#define MAX_TICKS_PER_PERIOD 100000

enum { IO_OPEN, IO_CLOSE, IO_CUC, IO_WIDTH_OUT, IO_A2, IO_A1, IO_B1, IO_B2, IO_CHANGED,
       IO_WIDTH_IN, IO_N };

struct cw_job {
    int n;
    double *px, *py;
    double beam_spacing, beam_inset, jaw_length, max_width, min_width, linear_step,
        angular_step;
    int io[IO_N];
};

static struct cw_job *job_list;
static int job_count;
static double *scratch;

/* The state of the simulated gripper. */
static struct cw_job *cur;
static double w;
static int status;
static int executed[3], acked[3];
static int was_probing, tripped;
static double p0[3], prev[3], q[3];
static long ticks_done;
static int s0;

/* Reads the jobs file: "clampwise-cnc-jobs 1", the number of jobs, then per job
   n beam_spacing beam_inset jaw_length max_width min_width linear_step angular_step,
   the I/O lines open close close_until_change width_out a2 a1 b1 b2 changed width_in,
   and n vertices "x y" (mm, work coordinates). */
static int load_jobs(const char *path) {
    FILE *f = fopen(path, "r");
    char magic[64];
    int version, k, i;
    if (!f) {
        rtapi_print_msg(RTAPI_MSG_ERR, "clampwise_beams: cannot open jobs file '%s'\n", path);
        return -1;
    }
    if (fscanf(f, "%63s %d %d", magic, &version, &job_count) != 3
        || strcmp(magic, "clampwise-cnc-jobs") != 0 || version != 1 || job_count < 0
        || job_count > MAX_JOBS) {
        rtapi_print_msg(RTAPI_MSG_ERR, "clampwise_beams: '%s' is not a jobs file of version 1\n", path);
        fclose(f);
        return -1;
    }
    job_list = calloc(job_count > 0 ? job_count : 1, sizeof(struct cw_job));
    scratch = calloc(2 * (MAX_VERTS + 8) * 2, sizeof(double));
    if (!job_list || !scratch) {
        fclose(f);
        return -1;
    }
    for (k = 0; k < job_count; k++) {
        struct cw_job *j = &job_list[k];
        if (fscanf(f, "%d %lf %lf %lf %lf %lf %lf %lf", &j->n, &j->beam_spacing,
                   &j->beam_inset, &j->jaw_length, &j->max_width, &j->min_width,
                   &j->linear_step, &j->angular_step) != 8
            || j->n < 3 || j->n > MAX_VERTS || !(j->linear_step > 0.0)
            || !(j->angular_step > 0.0)) {
            rtapi_print_msg(RTAPI_MSG_ERR, "clampwise_beams: job %d: bad settings\n", k);
            fclose(f);
            return -1;
        }
        for (i = 0; i < IO_N; i++) {
            if (fscanf(f, "%d", &j->io[i]) != 1 || j->io[i] < 0
                || j->io[i] >= (i == IO_WIDTH_OUT || i == IO_WIDTH_IN ? 4 : 8)) {
                rtapi_print_msg(RTAPI_MSG_ERR, "clampwise_beams: job %d: bad I/O line\n", k);
                fclose(f);
                return -1;
            }
        }
        j->px = calloc(j->n, sizeof(double));
        j->py = calloc(j->n, sizeof(double));
        if (!j->px || !j->py) {
            fclose(f);
            return -1;
        }
        for (i = 0; i < j->n; i++) {
            if (fscanf(f, "%lf %lf", &j->px[i], &j->py[i]) != 2) {
                rtapi_print_msg(RTAPI_MSG_ERR, "clampwise_beams: job %d: bad vertex %d\n", k, i);
                fclose(f);
                return -1;
            }
        }
    }
    fclose(f);
    return 0;
}

EXTRA_SETUP() {
    if (!jobs || !jobs[0]) {
        rtapi_print_msg(RTAPI_MSG_ERR, "clampwise_beams: give jobs=PATH\n");
        return -EINVAL;
    }
    return load_jobs(jobs) == 0 ? 0 : -EINVAL;
}

EXTRA_CLEANUP() {
    int k;
    for (k = 0; k < job_count; k++) {
        free(job_list[k].px);
        free(job_list[k].py);
    }
    free(job_list);
    free(scratch);
}

/* Cuts the polygon (xs, ys, m points) to the half-plane n.p <= k, into (ox, oy); returns
   the number of points (as clip_half_plane in parallel_jaw.rs). */
static int clip(const double *xs, const double *ys, int m, double nx, double ny, double k,
                double *ox, double *oy) {
    int i, o = 0;
    for (i = 0; i < m; i++) {
        int j = (i + 1) % m;
        double dp = nx * xs[i] + ny * ys[i] - k;
        double dq = nx * xs[j] + ny * ys[j] - k;
        if (dp <= 0.0) {
            ox[o] = xs[i];
            oy[o] = ys[i];
            o++;
        }
        if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) {
            double t = dp / (dp - dq);
            ox[o] = xs[i] + (xs[j] - xs[i]) * t;
            oy[o] = ys[i] + (ys[j] - ys[i]) * t;
            o++;
        }
    }
    return o;
}

/* The part's extent (lo, hi) along the closing direction within the jaws' strip, at the
   gripper pose (x, y, c); 0 when no part of it is between the jaws' ends. */
static int extent(const struct cw_job *j, double x, double y, double c, double *lo, double *hi) {
    double a = c * M_PI / 180.0;
    double ux = cos(a), uy = sin(a);
    double vx = -uy, vy = ux;
    double half = 0.5 * j->jaw_length;
    int i, m = j->n, inside = 1;
    int cap = 2 * (MAX_VERTS + 8);
    double *lx = scratch, *ly = scratch + cap;
    double *ax = scratch + 2 * cap, *ay = scratch + 3 * cap;
    for (i = 0; i < m; i++) {
        lx[i] = j->px[i] - x;
        ly[i] = j->py[i] - y;
        if (fabs(lx[i] * vx + ly[i] * vy) > half) inside = 0;
    }
    if (!inside) {
        m = clip(lx, ly, m, vx, vy, half, ax, ay);
        m = clip(ax, ay, m, -vx, -vy, half, lx, ly);
    }
    if (m == 0) return 0;
    *lo = INFINITY;
    *hi = -INFINITY;
    for (i = 0; i < m; i++) {
        double s = lx[i] * ux + ly[i] * uy;
        if (s < *lo) *lo = s;
        if (s > *hi) *hi = s;
    }
    return 1;
}

/* The beam status at (x, y, c) with the jaws open to wj: bits A2 A1 B1 B2 = 8 4 2 1. */
static int beams_at(const struct cw_job *j, double x, double y, double c, double wj) {
    double lo, hi, o2, o1, o[4];
    int i, b = 0;
    if (!extent(j, x, y, c, &lo, &hi)) return 0;
    o2 = 0.5 * wj - j->beam_inset;
    o1 = o2 - j->beam_spacing;
    o[0] = o2;
    o[1] = o1;
    o[2] = -o1;
    o[3] = -o2;
    for (i = 0; i < 4; i++) {
        double m = fmin(hi - o[i], o[i] - lo);
        if (m > 0.0) b |= 8 >> i;
    }
    return b;
}

FUNCTION(_) {
    double p[3];
    int k, i;
    p[0] = x_cmd;
    p[1] = y_cmd;
    p[2] = c_cmd;
    z_fb = z_cmd;
    if (job != loaded) {
        if (job >= 0 && job < job_count) {
            cur = &job_list[job];
            w = cur->max_width;
            for (i = 0; i < 3; i++) executed[i] = acked[i] = 0;
            was_probing = tripped = 0;
            status = beams_at(cur, p[0], p[1], p[2], w);
            loaded = job;
        }
        x_fb = p[0];
        y_fb = p[1];
        c_fb = p[2];
        for (i = 0; i < 3; i++) prev[i] = p[i];
        return;
    }
    if (!cur) {
        x_fb = p[0];
        y_fb = p[1];
        c_fb = p[2];
        return;
    }
    if (motion_type == PROBING) {
        if (!was_probing) {
            /* The move started from where the machine stood in the last period. */
            for (i = 0; i < 3; i++) p0[i] = prev[i];
            s0 = status;
            ticks_done = 0;
            tripped = 0;
            was_probing = 1;
        }
        if (!tripped) {
            double dx = p[0] - p0[0], dy = p[1] - p0[1], dc = p[2] - p0[2];
            double s = fmax(sqrt(dx * dx + dy * dy) / cur->linear_step,
                            fabs(dc) / cur->angular_step);
            long last = (long)floor(s);
            long n;
            if (last > ticks_done + MAX_TICKS_PER_PERIOD) last = ticks_done + MAX_TICKS_PER_PERIOD;
            for (n = ticks_done + 1; n <= last; n++) {
                double t = (double)n / s;
                double qx = p0[0] + dx * t, qy = p0[1] + dy * t, qc = p0[2] + dc * t;
                int b = beams_at(cur, qx, qy, qc, w);
                ticks_done = n;
                if (b != s0) {
                    tripped = 1;
                    q[0] = qx;
                    q[1] = qy;
                    q[2] = qc;
                    status = b;
                    trips++;
                    break;
                }
            }
        }
        if (tripped) {
            x_fb = q[0];
            y_fb = q[1];
            c_fb = q[2];
        } else {
            x_fb = p[0];
            y_fb = p[1];
            c_fb = p[2];
        }
        probe = tripped;
    } else {
        was_probing = 0;
        tripped = 0;
        probe = 0;
        x_fb = p[0];
        y_fb = p[1];
        c_fb = p[2];
        status = beams_at(cur, p[0], p[1], p[2], w);
        /* The jaw commands (the machine stands still while the program waits on them). */
        for (k = 0; k < 3; k++) {
            int line = cur->io[k == 0 ? IO_OPEN : k == 1 ? IO_CLOSE : IO_CUC];
            int ok = 1;
            if (!dout(line)) {
                executed[k] = acked[k] = 0;
                continue;
            }
            if (executed[k]) continue;
            executed[k] = 1;
            if (k == 0) {
                double target = aout(cur->io[IO_WIDTH_OUT]);
                w = fmin(fmax(target, cur->min_width), cur->max_width);
            } else if (k == 1) {
                double lo, hi;
                if (extent(cur, p[0], p[1], p[2], &lo, &hi) && hi > lo) {
                    w = fmax(hi - lo, cur->min_width);
                } else {
                    w = cur->min_width;
                    ok = 0;
                }
            } else {
                int b0 = status;
                for (;;) {
                    double w1 = w - cur->linear_step;
                    if (w1 <= cur->min_width) {
                        w = cur->min_width;
                        ok = beams_at(cur, p[0], p[1], p[2], w) != b0;
                        break;
                    }
                    w = w1;
                    if (beams_at(cur, p[0], p[1], p[2], w) != b0) break;
                }
            }
            if (ok) acked[k] = 1;
            status = beams_at(cur, p[0], p[1], p[2], w);
        }
    }
    for (i = 0; i < 4; i++) din(cur->io[IO_A2 + i]) = (status & (8 >> i)) != 0;
    din(cur->io[IO_CHANGED]) = acked[0] || acked[1] || acked[2];
    ain(cur->io[IO_WIDTH_IN]) = w;
    width = w;
    for (i = 0; i < 3; i++) prev[i] = p[i];
}
