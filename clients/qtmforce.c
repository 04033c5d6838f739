/* gait bridge --qtm's force plates (qtmforce.h). */
#include "qtmforce.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gait/invdyn.h"
#include "gait/trial.h"

int qpl_setup(qpl_state *s, const qrt_params *p, qpl_mode mode, const double up[3],
              double cam_rate, double period, char *msg, size_t cap)
{
    unsigned long long loaded = s->loaded, undecided = s->undecided, cut = s->cut;
    memset(s, 0, sizeof *s);
    s->loaded = loaded;
    s->undecided = undecided;
    s->cut = cut;
    s->mode = mode;
    s->n = p->n_plates;
    memcpy(s->up, up, sizeof s->up);
    s->cam_rate = cam_rate;
    s->period = period;
    for (int k = 0; k < s->n; k++) {
        qpl_plate *pl = &s->p[k];
        pl->frame = mode == QPL_LAB ? QPL_LAB : -1;
        pl->sign = 0.0; /* not known yet */
        pl->rate_hz = p->plate[k].rate_hz;
        pl->geom = gait_plate_frame(p->plate[k].corners, pl->R, pl->c) == GAIT_OK;
        if (pl->geom) {
            const double *cn = p->plate[k].corners;
            double nn = 0.0, hx = 0.0, hy = 0.0;
            for (int i = 0; i < 3; i++) {
                nn += pl->R[3 * i + 2] * pl->R[3 * i + 2];
                hx += (cn[i] - cn[3 + i]) * (cn[i] - cn[3 + i]);
                hy += (cn[i] - cn[9 + i]) * (cn[i] - cn[9 + i]);
            }
            for (int i = 0; i < 3; i++)
                pl->n[i] = pl->R[3 * i + 2] / sqrt(nn);
            pl->half[0] = 0.5 * sqrt(hx);
            pl->half[1] = 0.5 * sqrt(hy);
        } else if (mode == QPL_PLATE) {
            snprintf(msg, cap, "force plate '%s' has no Location in QTM's parameters: its "
                     "values cannot be taken in its own frame",
                     p->plate[k].name);
            return -1;
        } else {
            pl->frame = QPL_LAB; /* nothing else it could be put in the lab by */
        }
    }
    return 0;
}

/* |F| of a sample's force (N) */
static double force_norm(const float *v)
{
    return sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]);
}

/* A packet's samples of plate pl (n of them from QTM's number first) into
 * its ring, the oldest overwritten. */
static void ring_push(qpl_plate *pl, int n, uint32_t first, const float (*v)[6])
{
    for (int i = 0; i < n; i++) {
        unsigned at = (pl->head + pl->count) % QPL_RING;
        if (pl->count == QPL_RING)
            pl->head = (pl->head + 1) % QPL_RING;
        else
            pl->count++;
        /* QTM's 32-bit number, counted on from s0 past a wrap */
        int64_t nk = pl->s0 + (int64_t)(uint32_t)(first + (uint32_t)i - (uint32_t)pl->s0);
        pl->num[at] = nk;
        memcpy(pl->v[at], v[i], sizeof pl->v[at]);
        if (nk > pl->latest)
            pl->latest = nk;
    }
}

/* x = R v (R row-major) */
static void rot(const double R[9], const double v[3], double x[3])
{
    for (int i = 0; i < 3; i++)
        x[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

/* A point of the plate's frame in the lab, on its surface. */
static void plate_point(const qpl_plate *pl, const double q[3], double x[3])
{
    rot(pl->R, q, x);
    double d = x[0] * pl->n[0] + x[1] * pl->n[1] + x[2] * pl->n[2];
    for (int i = 0; i < 3; i++)
        x[i] = pl->c[i] + x[i] - d * pl->n[i];
}

/* A lab point on the plate: within QPL_MARGIN_M of its outline and of its
 * surface. */
static int on_plate(const qpl_plate *pl, const double x[3])
{
    double d[3] = { x[0] - pl->c[0], x[1] - pl->c[1], x[2] - pl->c[2] }, a[3] = { 0, 0, 0 };
    for (int j = 0; j < 3; j++) {
        double nj = sqrt(pl->R[j] * pl->R[j] + pl->R[3 + j] * pl->R[3 + j] +
                         pl->R[6 + j] * pl->R[6 + j]);
        for (int i = 0; i < 3; i++)
            a[j] += d[i] * pl->R[3 * i + j] / nj;
    }
    return fabs(a[0]) <= pl->half[0] + QPL_MARGIN_M && fabs(a[1]) <= pl->half[1] + QPL_MARGIN_M &&
           fabs(a[2]) <= QPL_MARGIN_M;
}

/* One sample as QTM sent it into the lab: the reaction on the walker
 * (its centre of pressure NaN below QPL_LOADED_N upward, as a C3D plate's
 * reader leaves it). */
static void to_lab(const qpl_plate *pl, const double up[3], const float *v, gait_force_sample *o)
{
    double F[3] = { v[0], v[1], v[2] }, P[3] = { v[3], v[4], v[5] };
    if (pl->frame == QPL_PLATE) {
        rot(pl->R, F, o->force);
        plate_point(pl, P, o->cop);
    } else {
        memcpy(o->force, F, sizeof F);
        memcpy(o->cop, P, sizeof P);
    }
    for (int i = 0; i < 3; i++)
        o->force[i] *= pl->sign;
    if (!(fabs(o->force[0] * up[0] + o->force[1] * up[1] + o->force[2] * up[2]) >= QPL_LOADED_N))
        o->cop[0] = o->cop[1] = o->cop[2] = NAN;
    o->free_moment = 0.0;
}

/* The plate's frame and sign from a loaded sample v (|F| >= QPL_DECIDE_N),
 * said in note; left undecided when its centre of pressure is on the
 * plate in neither frame. */
static void decide(qpl_state *s, int k, const float *v, const qrt_params *p, char *note,
                  size_t cap)
{
    qpl_plate *pl = &s->p[k];
    double P[3] = { v[3], v[4], v[5] }, F[3] = { v[0], v[1], v[2] }, x[3], Fl[3];
    const char *why = "";
    if (pl->frame < 0) {
        plate_point(pl, P, x);
        int in_plate = on_plate(pl, x), in_lab = on_plate(pl, P);
        if (s->mode == QPL_PLATE || (in_plate && !in_lab)) {
            pl->frame = QPL_PLATE;
        } else if (in_lab && !in_plate) {
            pl->frame = QPL_LAB;
        } else if (in_lab && in_plate) {
            pl->frame = QPL_PLATE;
            why = " (its centre of pressure on it in either frame: QTM's default taken; "
                  "--qtm-forces lab if QTM sends its force data in the lab's)";
        } else {
            return;
        }
    }
    if (pl->frame == QPL_PLATE)
        rot(pl->R, F, Fl);
    else
        memcpy(Fl, F, sizeof F);
    double fup = Fl[0] * s->up[0] + Fl[1] * s->up[1] + Fl[2] * s->up[2];
    pl->sign = fup < 0 ? -1.0 : 1.0;
    size_t at = strlen(note);
    snprintf(note + at, cap - at, "%sforce plate '%s': values in %s frame, %s%s", at ? "; " : "",
             p->plate[k].name,
             pl->frame == QPL_PLATE ? "the plate's" : "the lab's",
             pl->sign < 0 ? "the force on the plate (turned into the reaction on the walker)"
                          : "the reaction on the walker",
             why);
}

void qpl_frame(qpl_state *s, uint32_t frame, const qrt_force *f, double out[QRT_PLATES_MAX][6],
               unsigned *mask, const qrt_params *p, char *note, size_t cap)
{
    *mask = 0;
    note[0] = '\0';
    if (f && !s->have_frame0) {
        s->have_frame0 = 1;
        s->frame0 = frame;
    }
    if (!s->have_frame0)
        return;
    double tN = (double)(int64_t)(frame - s->frame0) * (1.0 / s->cam_rate);
    for (int k = 0; k < s->n; k++) {
        qpl_plate *pl = &s->p[k];
        if (f && f->plate[k].n > 0) {
            if (!pl->have_origin) {
                pl->have_origin = 1;
                pl->s0 = f->plate[k].first;
                pl->f0 = frame;
                pl->latest = pl->s0 - 1;
            }
            ring_push(pl, f->plate[k].n, f->plate[k].first, (const float (*)[6])f->plate[k].v);
        }
        if (!pl->have_origin)
            continue;
        /* the frame's interval [tN - T/2, tN + T/2) in the plate's samples,
         * k = s0 + (t - t0) rate (t0 the time of sample s0, its frame's),
         * as gait_dyn_plate_at takes a recording's */
        double t0 = (double)(int64_t)(pl->f0 - s->frame0) * (1.0 / s->cam_rate);
        double a0 = ceil((tN - 0.5 * s->period - t0) * pl->rate_hz);
        double a1 = ceil((tN + 0.5 * s->period - t0) * pl->rate_hz);
        if (!(fabs(a0) < 1e15 && fabs(a1) < 1e15))
            continue; /* numbers no clock gives */
        int64_t k0 = pl->s0 + (int64_t)a0, k1 = pl->s0 + (int64_t)a1;
        if (k1 <= k0)
            k1 = k0 + 1;
        if (k1 > pl->latest + 1) {
            if (pl->latest + 1 <= k0)
                continue; /* none of it yet */
            k1 = pl->latest + 1;
            s->cut++;
        }
        /* the interval's samples: the ring's newest back to the first
         * before k0 (QTM numbers them in order: the ring is sorted) */
        unsigned first = pl->count;
        while (first > 0) {
            unsigned at = (pl->head + first - 1) % QPL_RING;
            if (pl->num[at] < k0)
                break;
            first--;
        }
        /* undecided: the interval's first sample loaded enough decides */
        for (unsigned i = first; i < pl->count && pl->sign == 0.0; i++) {
            unsigned at = (pl->head + i) % QPL_RING;
            int64_t nk = pl->num[at];
            const float *v = pl->v[at];
            if (nk >= k0 && nk < k1 && isfinite(v[0] + v[1] + v[2] + v[3] + v[4] + v[5]) &&
                force_norm(v) >= QPL_DECIDE_N)
                decide(s, k, v, p, note, cap);
        }
        size_t m = 0;
        int loaded = 0;
        for (unsigned i = first; i < pl->count; i++) {
            unsigned at = (pl->head + i) % QPL_RING;
            int64_t nk = pl->num[at];
            const float *v = pl->v[at];
            if (nk < k0 || nk >= k1 || !isfinite(v[0] + v[1] + v[2]))
                continue;
            loaded |= isfinite(v[3] + v[4] + v[5]) && force_norm(v) >= QPL_LOADED_N;
            if (pl->sign != 0.0)
                to_lab(pl, s->up, v, &s->w[m++]);
        }
        if (pl->sign == 0.0) {
            s->undecided += loaded; /* a load whose frame is not known: dropped, counted */
            continue;
        }
        double o[GAIT_DYN_FOOT_VALUES], load;
        size_t nw = (size_t)(k1 - k0) < m ? m : (size_t)(k1 - k0); /* a sample sent twice */
        if (gait_dyn_plate_mean(s->w, m, nw, s->up, o, &load, NULL) != GAIT_OK ||
            !(load > 0.0))
            continue;
        memcpy(out[k], o, 6 * sizeof o[0]);
        *mask |= 1u << k;
        s->loaded++;
    }
}
