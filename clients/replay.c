/* Frame publisher (see replay.h). */
#include "replay.h"

#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>

#include "gait_proto.h"

#include "commands.h"

static volatile sig_atomic_t stop_requested;

void gr_request_stop(void)
{
    stop_requested = 1;
}

/* Time of frame f of loop l, trial time in seconds: loops follow each other
 * with one frame period in between so that time never goes back. */
static double frame_time(const gr_stream *s, unsigned loop, size_t f)
{
    double period = 1.0 / s->src->rate_hz;
    double loop_len = (double)s->src->n_frames * period + period;
    return (double)loop * loop_len + (double)f * period;
}

void gr_fill_joints(gait_v1_Frame *fr, gait_v1_JointPosition *jbuf, double *last, uint32_t mask,
                    const double *xyz)
{
    fr->valid_mask = 0;
    uint32_t n = 0;
    for (int j = 0; j < gait_v1_JOINT_COUNT; j++) {
        if (!(mask & (1u << j)))
            continue;
        const double *p = &xyz[(size_t)j * 3];
        double *l = &last[j * 3];
        gait_v1_JointPosition *jp = &jbuf[n++];
        jp->joint = (gait_v1_Joint)j;
        if (isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2])) {
            fr->valid_mask |= 1u << j;
            memcpy(l, p, 3 * sizeof(double));
        }
        /* an invalid joint carries its last position (or 0), never NaN */
        jp->x = isfinite(l[0]) ? l[0] : 0.0;
        jp->y = isfinite(l[1]) ? l[1] : 0.0;
        jp->z = isfinite(l[2]) ? l[2] : 0.0;
    }
    fr->joints._buffer = jbuf;
    fr->joints._length = n;
    fr->joints._maximum = gait_v1_JOINT_COUNT;
    fr->joints._release = false;
    fr->forces._length = 0;
    fr->forces._maximum = 0;
    fr->forces._buffer = NULL;
    fr->forces._release = false;
}

void gr_stream_info(gait_v1_StreamInfo *si, const char *id, const char *system,
                    const char *detail, double rate_hz, int up_axis, uint32_t joint_mask,
                    const char *claimed)
{
    memset(si, 0, sizeof *si);
    snprintf(si->stream_id, sizeof si->stream_id, "%s", id);
    snprintf(si->source_system, sizeof si->source_system, "%s", system);
    snprintf(si->source_detail, sizeof si->source_detail, "%.*s", gait_v1_NAME_LEN, detail);
    si->frame_rate_hz = rate_hz;
    si->up_axis = (gait_v1_Axis)up_axis;
    si->forward_axis = gait_v1_AXIS_UNKNOWN;
    si->length_unit = gait_v1_UNIT_METRE;
    si->joint_mask = joint_mask;
    si->neck_from_pelvis = false; /* deprecated: the pelvis axis is JOINT_PELVIS_UP */
    si->has_forces = false;
    snprintf(si->claimed_subject_id, sizeof si->claimed_subject_id, "%s", claimed);
    si->model = gait_v1_MODEL_7_LINK;
    si->prosthetic_side = gait_v1_SIDE_NONE;
}

void gr_body_init(gr_body *b)
{
    memset(b, 0, sizeof *b);
    b->model = 7;
    b->prosthetic_side = -1;
}

int gr_body_option(gr_body *b, const char *cmd, int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    if (*i + 1 >= argc ||
        (strcmp(a, "--height") && strcmp(a, "--body-mass") && strcmp(a, "--prosthesis") &&
         strcmp(a, "--model")))
        return 0;
    const char *v = argv[++*i];
    if (!strcmp(a, "--model")) {
        if (strcmp(v, "5") && strcmp(v, "7") && strcmp(v, "9")) {
            fprintf(stderr, "gait %s: --model: 5, 7 or 9 links, not '%s'\n", cmd, v);
            return -1;
        }
        b->model = atoi(v);
        return 1;
    }
    /* the bounds of gaitd's StreamInfo checks (daemon/validate.c) */
    if (!strcmp(a, "--height"))
        return gc_parse_double(v, 0.5, 2.5, &b->height_m, "--height", cmd) ? -1 : 1;
    if (!strcmp(a, "--body-mass"))
        return gc_parse_double(v, 10.0, 300.0, &b->body_mass_kg, "--body-mass", cmd) ? -1 : 1;
    char side[8], link[16], tail;
    double mass, com, inertia, length;
    int n = sscanf(v, "%7[^,],%15[^,],%lf,%lf,%lf,%lf%c", side, link, &mass, &com, &inertia,
                   &length, &tail);
    int sd = !strcmp(side, "l") || !strcmp(side, "L") ? 0 : !strcmp(side, "r") || !strcmp(side, "R") ? 1 : -1;
    static const char *const links[] = { "thigh", "shank", "foot", "toes" };
    int lk = -1;
    for (int q = 0; n >= 2 && q < 4; q++)
        if (!strcmp(link, links[q]))
            lk = q;
    if (n != 6 || sd < 0 || lk < 0 || !(mass > 0.0 && mass <= 50.0) ||
        !(com >= 0.0 && com <= 1.0) || !(inertia >= 0.0 && inertia <= 10.0) ||
        !(length > 0.0 && length <= 1.5)) {
        fprintf(stderr, "gait %s: --prosthesis SIDE,LINK,MASS,COM,INERTIA,LENGTH (e.g. "
                        "r,shank,1.2,0.35,0.012,0.42: side l or r, link thigh, shank, foot or "
                        "toes, mass 0-50 kg, centre of mass 0-1 of the length from the proximal "
                        "joint, inertia 0-10 kg m^2, length 0-1.5 m): '%s'\n", cmd, v);
        return -1;
    }
    if (b->prosthetic_side >= 0 && b->prosthetic_side != sd) {
        fprintf(stderr, "gait %s: --prosthesis: segments of one side only (gaitd's "
                        "StreamInfo.prosthetic_side)\n", cmd);
        return -1;
    }
    for (uint32_t q = 0; q < b->n_segments; q++)
        if ((int)b->segments[q].segment == lk) {
            fprintf(stderr, "gait %s: --prosthesis: the %s given twice\n", cmd, links[lk]);
            return -1;
        }
    if (b->n_segments >= gait_v1_SEGMENTS_MAX) {
        fprintf(stderr, "gait %s: --prosthesis: at most %d segments\n", cmd, gait_v1_SEGMENTS_MAX);
        return -1;
    }
    b->prosthetic_side = sd;
    b->segments[b->n_segments++] = (gait_v1_SegmentParams){
        .segment = (gait_v1_Segment)lk,
        .length_m = length,
        .mass_kg = mass,
        .com_fraction = com,
        .inertia_kgm2 = inertia,
    };
    return 1;
}

void gr_body_apply(const gr_body *b, gait_v1_StreamInfo *si)
{
    if (!b)
        return;
    si->height_m = b->height_m;
    si->body_mass_kg = b->body_mass_kg;
    si->model = b->model == 5 ? gait_v1_MODEL_5_LINK
                : b->model == 9 ? gait_v1_MODEL_9_LINK
                                : gait_v1_MODEL_7_LINK;
    if (b->prosthetic_side >= 0 && b->n_segments) {
        si->prosthetic_side = b->prosthetic_side ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
        si->prosthetic_segments._buffer = (gait_v1_SegmentParams *)b->segments;
        si->prosthetic_segments._length = si->prosthetic_segments._maximum = b->n_segments;
        si->prosthetic_segments._release = false;
    }
}

static void fill_frame(gait_v1_Frame *fr, gait_v1_JointPosition *jbuf, gait_v1_FootForce *fbuf,
                       gait_v1_PlateForce *pbuf, double *last, const gr_stream *s, int64_t t0_ns)
{
    const gc_frames *src = s->src;
    size_t f = s->next_frame;
    snprintf(fr->stream_id, sizeof fr->stream_id, "%s", s->id);
    fr->seq = s->seq;
    fr->capture_time_ns = t0_ns + (int64_t)llround(frame_time(s, s->loop, f) * 1e9);
    gr_fill_joints(fr, jbuf, last, src->joint_mask, &src->xyz[f * gait_v1_JOINT_COUNT * 3]);
    /* the plates per foot (metres: the stream's unit) */
    gr_fill_forces(fr, fbuf, src->foot ? &src->foot[f * 2 * GAIT_DYN_FOOT_VALUES] : NULL);
    gr_fill_plates(fr, pbuf, src->plates ? &src->plates[f * src->n_plates * GAIT_DYN_FOOT_VALUES] : NULL,
                   src->n_plates);
}

/* GAIT_DYN_FOOT_VALUES values v as a wire force (a FootForce's or a
 * PlateForce's); 0 when v holds none (NaN force or centre of pressure) */
static int wire_force(const double *v, double force[3], double cop[3], double *free_moment)
{
    if (!isfinite(v[0]) || !isfinite(v[3]))
        return 0;
    for (int k = 0; k < 3; k++) {
        force[k] = v[k];
        cop[k] = v[3 + k];
    }
    *free_moment = isfinite(v[6]) ? v[6] : 0.0;
    return 1;
}

void gr_fill_plates(gait_v1_Frame *fr, gait_v1_PlateForce *pbuf, const double *pv, size_t n)
{
    uint32_t np = 0;
    for (size_t p = 0; pv && p < n && p < gait_v1_PLATES_MAX; p++) {
        gait_v1_PlateForce *o = &pbuf[np];
        if (wire_force(pv + p * GAIT_DYN_FOOT_VALUES, o->force, o->cop, &o->free_moment)) {
            o->plate = (unsigned short)p;
            np++;
        }
    }
    fr->plates._buffer = pbuf;
    fr->plates._length = np;
    fr->plates._maximum = gait_v1_PLATES_MAX;
    fr->plates._release = false;
}

void gr_fill_forces(gait_v1_Frame *fr, gait_v1_FootForce *fbuf, const double *fv)
{
    uint32_t nf = 0;
    for (int sd = 0; fv && sd < 2; sd++) {
        gait_v1_FootForce *o = &fbuf[nf];
        if (wire_force(fv + sd * GAIT_DYN_FOOT_VALUES, o->force, o->cop, &o->free_moment)) {
            o->side = sd ? gait_v1_SIDE_RIGHT : gait_v1_SIDE_LEFT;
            nf++;
        }
    }
    fr->forces._buffer = fbuf;
    fr->forces._length = nf;
    fr->forces._maximum = gait_v1_FOOT_COUNT;
    fr->forces._release = false;
}

int gr_writers(gc_ctx *ctx, const char *cmd, dds_entity_t *wf, dds_entity_t *wi)
{
    *wf = *wi = 0;
    dds_entity_t tf = gc_topic(ctx, &gait_v1_Frame_desc, gait_proto_topic_name(GAIT_TOPIC_FRAME));
    dds_entity_t ti = gc_topic(ctx, &gait_v1_StreamInfo_desc,
                               gait_proto_topic_name(GAIT_TOPIC_STREAM_INFO));
    if (tf < 0 || ti < 0)
        return GAIT_EXIT_FAIL;
    dds_entity_t f = gc_writer(ctx, tf, GC_QOS_FRAME);
    dds_entity_t i = gc_writer(ctx, ti, GC_QOS_STREAMINFO);
    if (f < 0 || i < 0)
        return GAIT_EXIT_FAIL;
    *wf = f;
    *wi = i;
    if (gc_wait_matched(f, 0, ctx->opts.timeout_s) != 0 ||
        gc_wait_matched(i, 0, ctx->opts.timeout_s) != 0)
        return gc_no_daemon(ctx, cmd);
    return GAIT_EXIT_OK;
}

void gr_dispose(dds_entity_t wi, const char *id)
{
    gait_v1_StreamInfo si;
    memset(&si, 0, sizeof si);
    snprintf(si.stream_id, sizeof si.stream_id, "%s", id);
    dds_dispose(wi, &si);
    dds_unregister_instance(wi, &si);
}

int gr_run(gc_ctx *ctx, gr_stream *streams, size_t n, const gr_opts *o, gr_ready_fn ready,
           void *ready_arg, gr_stats *stats)
{
    const char *cmd = "replay";
    memset(stats, 0, sizeof *stats);
    dds_entity_t wf, wi;
    int rc = gr_writers(ctx, cmd, &wf, &wi);
    if (rc != GAIT_EXIT_OK)
        goto out;
    gc_sleep(0.1); /* let gaitd's side of the discovery complete too */

    for (size_t k = 0; k < n; k++) {
        gait_v1_StreamInfo si;
        const char *base = strrchr(streams[k].src->name, '/');
        base = base ? base + 1 : streams[k].src->name;
        gr_stream_info(&si, streams[k].id, "replay", base, streams[k].src->rate_hz,
                       streams[k].src->up_axis, streams[k].src->joint_mask,
                       streams[k].claimed_subject);
        gr_body_apply(o->body, &si);
        si.has_forces = streams[k].src->foot != NULL || streams[k].src->plates != NULL;
        dds_return_t wr = gait_proto_write(wi, &gait_v1_StreamInfo_desc, &si);
        if (wr < 0) {
            fprintf(stderr, "gait %s: StreamInfo of %s refused: %s\n", cmd, streams[k].id,
                    dds_strretcode(wr));
            rc = GAIT_EXIT_FAIL;
            goto out;
        }
        streams[k].next_frame = 0;
        streams[k].loop = 0;
        streams[k].seq = 1;
        streams[k].done = 0;
        streams[k].t_next = (double)k * o->stagger_s;
    }
    dds_write_flush(wi); /* with write batching nothing leaves before a flush */
    dds_wait_for_acks(wi, DDS_SECS(2));
    gc_sleep(0.05);
    if (ready && (rc = ready(ready_arg)) != GAIT_EXIT_OK)
        goto out;

    gait_v1_Frame fr;
    memset(&fr, 0, sizeof fr);
    gait_v1_JointPosition jbuf[gait_v1_JOINT_COUNT];
    gait_v1_FootForce fbuf[gait_v1_FOOT_COUNT];
    gait_v1_PlateForce pbuf[gait_v1_PLATES_MAX];
    double *last = malloc(n * gait_v1_JOINT_COUNT * 3 * sizeof(double));
    if (!last) {
        rc = GAIT_EXIT_FAIL;
        goto out;
    }
    for (size_t i = 0; i < n * gait_v1_JOINT_COUNT * 3; i++)
        last[i] = NAN;
    unsigned loops = o->loops ? o->loops : 1;
    uint64_t total = 0;
    for (size_t k = 0; k < n; k++)
        total += (uint64_t)streams[k].src->n_frames * loops;
    int64_t t0_ns = gc_realtime_ns();
    double wall0 = gc_now();
    double last_progress = 0;
    size_t remaining = n;
    while (remaining > 0 && !stop_requested) {
        double now = o->speed > 0 ? (gc_now() - wall0) * o->speed : INFINITY;
        double next_due = INFINITY;
        for (size_t k = 0; k < n; k++) {
            gr_stream *s = &streams[k];
            /* as fast as possible: one frame per stream per round */
            int budget = o->speed > 0 ? 1 << 20 : 1;
            while (!s->done && budget-- > 0) {
                double t_rel = frame_time(s, s->loop, s->next_frame) + (double)k * o->stagger_s;
                if (o->speed > 0 && t_rel > now) {
                    if (t_rel < next_due)
                        next_due = t_rel;
                    break;
                }
                fill_frame(&fr, jbuf, fbuf, pbuf, &last[k * gait_v1_JOINT_COUNT * 3], s, t0_ns);
                dds_return_t wr = dds_write(wf, &fr);
                if (wr < 0)
                    stats->write_errors++;
                else
                    stats->frames_sent++;
                s->seq++;
                if (++s->next_frame >= s->src->n_frames) {
                    s->next_frame = 0;
                    if (++s->loop >= loops) {
                        s->done = 1;
                        remaining--;
                    }
                }
            }
        }
        /* one round: with write batching (gait replay turns it on) the
         * frames of all streams go out packed in a few datagrams */
        dds_write_flush(wf);
        if (o->progress && gc_now() - last_progress > 0.25) {
            last_progress = gc_now();
            fprintf(stderr, "\rgait replay: %zu streams, %llu/%llu frames, %.0f s\033[K", n,
                    (unsigned long long)stats->frames_sent, (unsigned long long)total,
                    gc_now() - wall0);
        }
        if (o->speed > 0 && isfinite(next_due) && remaining > 0) {
            double wait = next_due / o->speed - (gc_now() - wall0);
            if (wait > 0)
                gc_sleep(wait > 0.05 ? 0.05 : wait);
        }
    }
    free(last);
    dds_write_flush(wf);
    dds_wait_for_acks(wf, DDS_SECS(5));
    stats->elapsed_s = gc_now() - wall0;
    stats->frames_per_s = stats->elapsed_s > 0 ? (double)stats->frames_sent / stats->elapsed_s : 0;
    if (o->progress)
        fprintf(stderr, "\r\033[K");
    if (o->linger_s > 0)
        gc_sleep(o->linger_s);
    if (o->dispose) {
        for (size_t k = 0; k < n; k++)
            gr_dispose(wi, streams[k].id);
        dds_write_flush(wi);
        dds_wait_for_acks(wi, DDS_SECS(2));
    }
    if (stop_requested)
        rc = GAIT_EXIT_FAIL;
out:
    dds_delete(wf);
    dds_delete(wi);
    return rc;
}
