/* MJCF writer for the oracle tests and benchmarks: see mjchain.h. The
 * geometry is rebuilt here from the spec and the conventions documented
 * in gait/model.h, independently of core/src/model. */
#include "mjchain.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "base/la.h"

#define NS GAIT_MODEL_MAX_SEG
#define NQ GAIT_MODEL_MAX_NQ

typedef struct writer {
    char *buf;
    size_t cap, len;
    int overflow;
} writer;

static void emit(writer *w, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void emit(writer *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    size_t room = w->len < w->cap ? w->cap - w->len : 0;
    int k = vsnprintf(w->buf + w->len, room, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= room)
        w->overflow = 1;
    else
        w->len += (size_t)k;
}

static double zero_angle(int s)
{
    if (s == GAIT_SEG_TRUNK)
        return M_PI / 2.0;
    if (s <= GAIT_SEG_SHANK2)
        return -M_PI / 2.0;
    return 0.0;
}

static void zp(int s, double x, double y, double out[2])
{
    double a = zero_angle(s);
    out[0] = cos(a) * x - sin(a) * y;
    out[1] = sin(a) * x + cos(a) * y;
}

typedef struct chain_geo {
    int n, floating;
    int parent[NS];
    double hinge[NS][2]; /* world, zero pose */
    double com[NS][2];
    int dof_of[NS];
    int ndof;
} chain_geo;

static void write_body(writer *w, const gait_model_spec *sp, chain_geo *g, mjchain *ch, int s,
                       int depth)
{
    double pos[2];
    int p = g->parent[s];
    if (p < 0) {
        if (g->floating) {
            pos[0] = 0.0;
            pos[1] = 0.0;
        } else {
            pos[0] = sp->ground[0];
            pos[1] = sp->ground[1];
        }
    } else {
        pos[0] = g->hinge[s][0] - g->hinge[p][0];
        pos[1] = g->hinge[s][1] - g->hinge[p][1];
    }
    const gait_segment_params *q = &sp->seg[s];
    emit(w, "%*s<body name=\"%s\" pos=\"%.17g %.17g 0\">\n", 2 * depth, "",
         gait_segment_name(s), pos[0], pos[1]);
    if (p < 0 && g->floating) {
        emit(w, "%*s<joint name=\"rootx\" type=\"slide\" axis=\"1 0 0\"/>\n", 2 * depth + 2, "");
        emit(w, "%*s<joint name=\"rooty\" type=\"slide\" axis=\"0 1 0\"/>\n", 2 * depth + 2, "");
        g->ndof += 2;
    }
    emit(w, "%*s<joint name=\"q_%s\" type=\"hinge\" axis=\"0 0 1\" pos=\"0 0 0\"/>\n",
         2 * depth + 2, "", gait_segment_name(s));
    g->dof_of[s] = g->ndof++;
    ch->body_seg[ch->nseg++] = s;
    /* diaginertia I I I: only Izz matters for rotation about z, and equal
     * values satisfy MuJoCo's triangle inequality. */
    emit(w,
         "%*s<inertial pos=\"%.17g %.17g 0\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n",
         2 * depth + 2, "", g->com[s][0] - g->hinge[s][0], g->com[s][1] - g->hinge[s][1],
         q->mass, q->inertia, q->inertia, q->inertia);
    for (int c = 0; c < g->n; c++)
        if (g->parent[c] == s)
            write_body(w, sp, g, ch, c, depth + 1);
    emit(w, "%*s</body>\n", 2 * depth, "");
}

int mjchain_xml(const gait_model_spec *sp, char *buf, size_t cap, mjchain *ch)
{
    chain_geo g;
    memset(&g, 0, sizeof g);
    memset(ch, 0, sizeof *ch);
    g.n = (int)sp->variant;
    g.floating = sp->contact == GAIT_CONTACT_FLOATING;
    int n = g.n;

    /* Zero pose, hip at the origin. */
    double origin[NS][2], knee[2][2], ankle[2][2], mtp[2][2], contact[2] = {0, 0};
    memset(origin, 0, sizeof origin);
    for (int i = 0; i < 2; i++) {
        int th = 1 + i, sh = 3 + i, ft = 5 + i, to = 7 + i;
        double v[2];
        zp(th, sp->seg[th].length, 0.0, v);
        knee[i][0] = v[0];
        knee[i][1] = v[1];
        zp(sh, sp->seg[sh].length, 0.0, v);
        ankle[i][0] = knee[i][0] + v[0];
        ankle[i][1] = knee[i][1] + v[1];
        origin[sh][0] = knee[i][0];
        origin[sh][1] = knee[i][1];
        if (n >= 7) {
            origin[ft][0] = ankle[i][0];
            origin[ft][1] = ankle[i][1];
            mtp[i][0] = ankle[i][0] + sp->seg[ft].heel[0] + sp->seg[ft].length;
            mtp[i][1] = ankle[i][1] + sp->seg[ft].heel[1];
            if (n == 9) {
                origin[to][0] = mtp[i][0];
                origin[to][1] = mtp[i][1];
            }
        }
    }
    for (int s = 0; s < n; s++) {
        double v[2];
        zp(s, sp->seg[s].com[0], sp->seg[s].com[1], v);
        g.com[s][0] = origin[s][0] + v[0];
        g.com[s][1] = origin[s][1] + v[1];
        g.hinge[s][0] = origin[s][0];
        g.hinge[s][1] = origin[s][1];
    }
    if (g.floating) {
        g.parent[0] = -1;
        for (int s = 1; s < n; s++)
            g.parent[s] = s <= 2 ? 0 : s - 2;
    } else {
        /* Stance leg reversed: hinges at the contact, ankle1, knee1, hip. */
        int root;
        if (n == 5) {
            root = GAIT_SEG_SHANK1;
            contact[0] = ankle[0][0];
            contact[1] = ankle[0][1];
        } else {
            root = GAIT_SEG_FOOT1;
            contact[0] = ankle[0][0] + sp->seg[5].heel[0] + sp->contact_fraction * sp->seg[5].length;
            contact[1] = ankle[0][1] + sp->seg[5].heel[1];
            g.parent[GAIT_SEG_SHANK1] = GAIT_SEG_FOOT1;
            g.hinge[GAIT_SEG_SHANK1][0] = ankle[0][0];
            g.hinge[GAIT_SEG_SHANK1][1] = ankle[0][1];
        }
        g.parent[root] = -1;
        g.hinge[root][0] = contact[0];
        g.hinge[root][1] = contact[1];
        g.parent[GAIT_SEG_THIGH1] = GAIT_SEG_SHANK1;
        g.hinge[GAIT_SEG_THIGH1][0] = knee[0][0];
        g.hinge[GAIT_SEG_THIGH1][1] = knee[0][1];
        g.parent[GAIT_SEG_TRUNK] = GAIT_SEG_THIGH1;
        g.parent[GAIT_SEG_THIGH2] = GAIT_SEG_TRUNK;
        g.parent[GAIT_SEG_SHANK2] = GAIT_SEG_THIGH2;
        if (n >= 7)
            g.parent[GAIT_SEG_FOOT2] = GAIT_SEG_SHANK2;
        if (n == 9) {
            g.parent[GAIT_SEG_TOE1] = GAIT_SEG_FOOT1;
            g.parent[GAIT_SEG_TOE2] = GAIT_SEG_FOOT2;
        }
    }
    int root = -1;
    for (int s = 0; s < n; s++)
        if (g.parent[s] < 0)
            root = s;

    writer w = {buf, cap, 0, 0};
    emit(&w, "<mujoco model=\"gait%d%s\">\n", n, g.floating ? "floating" : "pinned");
    emit(&w, "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n");
    emit(&w, "  <option gravity=\"0 %.17g 0\" timestep=\"0.001\" integrator=\"RK4\">\n",
         -sp->gravity);
    emit(&w, "    <flag contact=\"disable\"/>\n  </option>\n");
    emit(&w, "  <default><joint armature=\"0\" damping=\"0\" stiffness=\"0\" "
             "frictionloss=\"0\" limited=\"false\"/></default>\n");
    emit(&w, "  <worldbody>\n");
    write_body(&w, sp, &g, ch, root, 2);
    emit(&w, "  </worldbody>\n</mujoco>\n");
    if (w.overflow)
        return -1;

    int nq = n + (g.floating ? 2 : 0);
    ch->nq = nq;
    memset(ch->J, 0, sizeof ch->J);
    for (int s = 0; s < n; s++)
        for (int k = s; k >= 0; k = g.parent[k])
            ch->J[s * nq + g.dof_of[k]] = 1.0;
    if (g.floating) {
        ch->J[n * nq + 0] = 1.0;
        ch->J[(n + 1) * nq + 1] = 1.0;
    }
    return 0;
}

int mjchain_write_temp(const char *xml, char *path, size_t cap)
{
    const char *dir = getenv("TMPDIR");
    if (!dir || !*dir)
        dir = "/tmp";
    snprintf(path, cap, "%s/gait_mjchain_XXXXXX", dir);
    int fd = mkstemp(path);
    if (fd < 0)
        return -1;
    size_t len = strlen(xml);
    ssize_t k = write(fd, xml, len);
    close(fd);
    return (k == (ssize_t)len) ? 0 : -1;
}

void mjchain_to_rel_matrix(const mjchain *ch, const double *Babs, double *Brel)
{
    int n = ch->nq;
    double T[NQ * NQ];
    gait_la_gemm((size_t)n, (size_t)n, (size_t)n, Babs, ch->J, T);
    gait_la_gemm_tn((size_t)n, (size_t)n, (size_t)n, ch->J, T, Brel);
}

void mjchain_to_rel_vector(const mjchain *ch, const double *habs, double *hrel)
{
    gait_la_gemv_t((size_t)ch->nq, (size_t)ch->nq, ch->J, habs, hrel);
}

void mjchain_abs_to_rel_coords(const mjchain *ch, const double *zabs, double *qrel)
{
    int n = ch->nq, piv[NQ];
    double LU[NQ * NQ];
    memcpy(LU, ch->J, sizeof(double) * (size_t)(n * n));
    gait_la_lu((size_t)n, LU, piv);
    memcpy(qrel, zabs, sizeof(double) * (size_t)n);
    gait_la_lu_solve((size_t)n, LU, piv, qrel);
}
