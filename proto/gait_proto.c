/* gaitproto: topic table, QoS, id rule and bound checks (see gait_proto.h). */
#include "gait_proto.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "dds/ddsc/dds_opcodes.h"

static const struct {
    const char *name;
    const dds_topic_descriptor_t *desc;
} topics[GAIT_TOPIC_COUNT] = {
    [GAIT_TOPIC_FRAME] = { "gait/v1/Frame", &gait_v1_Frame_desc },
    [GAIT_TOPIC_STREAM_INFO] = { "gait/v1/StreamInfo", &gait_v1_StreamInfo_desc },
    [GAIT_TOPIC_IDENTIFY_RESULT] = { "gait/v1/IdentifyResult", &gait_v1_IdentifyResult_desc },
    [GAIT_TOPIC_ENROLL_REQUEST] = { "gait/v1/EnrollRequest", &gait_v1_EnrollRequest_desc },
    [GAIT_TOPIC_ENROLL_REPLY] = { "gait/v1/EnrollReply", &gait_v1_EnrollReply_desc },
    [GAIT_TOPIC_IDENTIFY_REQUEST] = { "gait/v1/IdentifyRequest", &gait_v1_IdentifyRequest_desc },
    [GAIT_TOPIC_IDENTIFY_REPLY] = { "gait/v1/IdentifyReply", &gait_v1_IdentifyReply_desc },
    [GAIT_TOPIC_GALLERY_QUERY] = { "gait/v1/GalleryQuery", &gait_v1_GalleryQuery_desc },
    [GAIT_TOPIC_GALLERY_REPLY] = { "gait/v1/GalleryReply", &gait_v1_GalleryReply_desc },
    [GAIT_TOPIC_DAEMON_STATUS] = { "gait/v1/DaemonStatus", &gait_v1_DaemonStatus_desc },
    [GAIT_TOPIC_GALLERY_DELETE] = { "gait/v1/GalleryDelete", &gait_v1_GalleryDelete_desc },
};

const char *gait_proto_topic_name(gait_proto_topic t)
{
    return (unsigned) t < GAIT_TOPIC_COUNT ? topics[t].name : NULL;
}

const dds_topic_descriptor_t *gait_proto_topic_desc(gait_proto_topic t)
{
    return (unsigned) t < GAIT_TOPIC_COUNT ? topics[t].desc : NULL;
}

dds_qos_t *gait_proto_qos(gait_proto_topic t, gait_proto_role role)
{
    if ((unsigned) t >= GAIT_TOPIC_COUNT)
        return NULL;
    dds_qos_t *q = dds_create_qos();
    if (!q)
        return NULL;
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(GAIT_PROTO_MAX_BLOCKING_MS));
    dds_qset_destination_order(q, DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
    switch (t) {
    case GAIT_TOPIC_FRAME:
        dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, GAIT_PROTO_FRAME_DEPTH);
        if (role == GAIT_ROLE_READER)
            dds_qset_resource_limits(q, 64 * GAIT_PROTO_FRAME_DEPTH, 64, GAIT_PROTO_FRAME_DEPTH);
        break;
    case GAIT_TOPIC_STREAM_INFO:
    case GAIT_TOPIC_DAEMON_STATUS:
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
        break;
    case GAIT_TOPIC_IDENTIFY_RESULT:
        dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, GAIT_PROTO_RESULT_DEPTH);
        break;
    case GAIT_TOPIC_ENROLL_REQUEST:
    case GAIT_TOPIC_IDENTIFY_REQUEST:
    case GAIT_TOPIC_GALLERY_QUERY:
    case GAIT_TOPIC_GALLERY_DELETE:
        dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
        dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
        if (role == GAIT_ROLE_READER)
            dds_qset_resource_limits(q, GAIT_PROTO_MAX_CLIENTS * GAIT_PROTO_REQUEST_PER_CLIENT,
                                     GAIT_PROTO_MAX_CLIENTS, GAIT_PROTO_REQUEST_PER_CLIENT);
        break;
    case GAIT_TOPIC_ENROLL_REPLY:
    case GAIT_TOPIC_IDENTIFY_REPLY:
    case GAIT_TOPIC_GALLERY_REPLY:
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
        break;
    case GAIT_TOPIC_COUNT:
        break;
    }
    return q;
}

static bool id_char(unsigned char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '.' || c == '_' || c == ':' || c == '@' || c == '/' || c == '-';
}

bool gait_proto_id_valid(const char *s)
{
    if (!s || !s[0])
        return false;
    for (size_t i = 0; i <= gait_v1_ID_LEN; i++) {
        if (s[i] == '\0')
            return true;
        if (!id_char((unsigned char) s[i]))
            return false;
    }
    return false; /* no terminator within the array */
}

dds_return_t gait_proto_set_string(char *field, size_t cap, const char *value)
{
    if (!field || cap == 0 || !value)
        return DDS_RETCODE_BAD_PARAMETER;
    size_t n = strlen(value);
    if (n >= cap)
        return DDS_RETCODE_BAD_PARAMETER;
    memcpy(field, value, n + 1);
    return DDS_RETCODE_OK;
}

/* ------------------------------------------------------------------ checks
 * A walk over the topic descriptor's serialization program (dds_opcodes.h):
 * every bounded string must be terminated within its array, every bounded
 * sequence within its bound, every enumerator within its range. Unions,
 * bitmasks, optionals and mutable types are not used by gait.idl and are
 * reported as unsupported (refused) rather than skipped. */

typedef struct check_ctx {
    char *why;
    size_t cap;
    int depth;
} check_ctx;

#define CHECK_MAX_DEPTH 16

static dds_return_t fail(check_ctx *c, const char *fmt, size_t a, size_t b)
{
    if (c->why && c->cap)
        snprintf(c->why, c->cap, fmt, a, b);
    return DDS_RETCODE_BAD_PARAMETER;
}

static dds_return_t check_struct(check_ctx *c, const uint32_t *ops, const char *base, size_t where);

static uint32_t enum_value(const char *p, uint32_t insn)
{
    switch (DDS_OP_TYPE_SZ(insn)) {
    case 1: return *(const uint8_t *) p;
    case 2: { uint16_t v; memcpy(&v, p, 2); return v; }
    default: { uint32_t v; memcpy(&v, p, 4); return v; }
    }
}

static size_t prim_size(enum dds_stream_typecode t, uint32_t insn)
{
    switch (t) {
    case DDS_OP_VAL_1BY: return 1;
    case DDS_OP_VAL_BLN: return sizeof(bool);
    case DDS_OP_VAL_2BY: return 2;
    case DDS_OP_VAL_4BY: return 4;
    case DDS_OP_VAL_8BY: return 8;
    case DDS_OP_VAL_ENU: return DDS_OP_TYPE_SZ(insn);
    case DDS_OP_VAL_STR: return sizeof(char *);
    default: return 0;
    }
}

/* Check n consecutive elements of subtype st at p (elements of a sequence or
 * an array). ops points at the ADR instruction; extra holds the operand
 * positions for this collection kind. */
static dds_return_t check_elems(check_ctx *c, const uint32_t *ops, enum dds_stream_typecode st,
                                uint32_t insn, const char *p, size_t n, size_t where,
                                uint32_t enum_max, uint32_t bst_size, size_t elem_size,
                                const uint32_t *elem_ops)
{
    switch (st) {
    case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
    case DDS_OP_VAL_BLN:
        return DDS_RETCODE_OK;
    case DDS_OP_VAL_ENU: {
        size_t sz = prim_size(st, insn);
        for (size_t i = 0; i < n; i++)
            if (enum_value(p + i * sz, insn) > enum_max)
                return fail(c, "enumerator out of range in element %zu of the field at byte %zu",
                            i, where);
        return DDS_RETCODE_OK;
    }
    case DDS_OP_VAL_STR:
        for (size_t i = 0; i < n; i++) {
            const char *s;
            memcpy(&s, p + i * sizeof(char *), sizeof s);
            if (!s)
                return fail(c, "NULL string in element %zu of the field at byte %zu", i, where);
        }
        return DDS_RETCODE_OK;
    case DDS_OP_VAL_BST:
        for (size_t i = 0; i < n; i++)
            if (!memchr(p + i * bst_size, 0, bst_size))
                return fail(c, "string in element %zu of the field at byte %zu is longer than its bound",
                            i, where);
        return DDS_RETCODE_OK;
    case DDS_OP_VAL_STU:
        for (size_t i = 0; i < n; i++) {
            dds_return_t rc = check_struct(c, elem_ops, p + i * elem_size, where);
            if (rc != DDS_RETCODE_OK)
                return rc;
        }
        return DDS_RETCODE_OK;
    default:
        (void) ops;
        return fail(c, "unsupported element type %zu in the field at byte %zu", (size_t) st, where);
    }
}

static dds_return_t check_struct(check_ctx *c, const uint32_t *ops, const char *base, size_t where)
{
    if (++c->depth > CHECK_MAX_DEPTH) {
        c->depth--;
        return fail(c, "type nested deeper than %zu levels (at byte %zu)", CHECK_MAX_DEPTH, where);
    }
    dds_return_t rc = DDS_RETCODE_OK;
    const uint32_t *op = ops;
    for (;;) {
        uint32_t insn = *op;
        enum dds_stream_opcode code = DDS_OP(insn);
        if (code == DDS_OP_RTS || code == DDS_OP_KOF)
            break;
        if (code == DDS_OP_DLC) {
            op++;
            continue;
        }
        if (code != DDS_OP_ADR) {
            rc = fail(c, "unsupported instruction %zu at byte %zu", (size_t) (insn >> 24), where);
            break;
        }
        if (DDS_OP_FLAGS(insn) & DDS_OP_FLAG_OPT) {
            rc = fail(c, "optional members unsupported (byte %zu%zu)", where, 0);
            break;
        }
        enum dds_stream_typecode t = DDS_OP_TYPE(insn);
        const char *p = base + op[1];
        size_t at = where + op[1];
        switch (t) {
        case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
        case DDS_OP_VAL_BLN:
            op += 2;
            break;
        case DDS_OP_VAL_STR:
            rc = check_elems(c, op, t, insn, p, 1, at, 0, 0, 0, NULL);
            op += 2;
            break;
        case DDS_OP_VAL_ENU:
            rc = check_elems(c, op, t, insn, p, 1, at, op[2], 0, 0, NULL);
            op += 3;
            break;
        case DDS_OP_VAL_BST:
            if (!memchr(p, 0, op[2]))
                rc = fail(c, "string at byte %zu is longer than its bound of %zu characters", at,
                          (size_t) op[2] - 1);
            op += 3;
            break;
        case DDS_OP_VAL_SEQ:
        case DDS_OP_VAL_BSQ: {
            const dds_sequence_t *seq = (const dds_sequence_t *) (const void *) p;
            enum dds_stream_typecode st = DDS_OP_SUBTYPE(insn);
            const uint32_t *q = op + 2;
            if (t == DDS_OP_VAL_BSQ) {
                uint32_t bound = *q++;
                if (seq->_length > bound) {
                    rc = fail(c, "sequence at byte %zu holds %zu elements, beyond its bound", at,
                              (size_t) seq->_length);
                    op = q;
                    break;
                }
            }
            if (seq->_length > 0 && !seq->_buffer) {
                rc = fail(c, "sequence at byte %zu has %zu elements and no buffer", at,
                          (size_t) seq->_length);
            }
            const char *buf = (const char *) seq->_buffer;
            switch (st) {
            case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
            case DDS_OP_VAL_BLN: case DDS_OP_VAL_STR:
                if (rc == DDS_RETCODE_OK)
                    rc = check_elems(c, op, st, insn, buf, seq->_length, at, 0, 0, 0, NULL);
                op = q;
                break;
            case DDS_OP_VAL_ENU:
            case DDS_OP_VAL_BST:
                if (rc == DDS_RETCODE_OK)
                    rc = check_elems(c, op, st, insn, buf, seq->_length, at, q[0], q[0], 0, NULL);
                op = q + 1;
                break;
            case DDS_OP_VAL_STU: {
                size_t elem_size = q[0];
                uint32_t jumps = q[1];
                if (rc == DDS_RETCODE_OK)
                    rc = check_elems(c, op, st, insn, buf, seq->_length, at, 0, 0, elem_size,
                                     op + (jumps & 0xffffu));
                op += jumps >> 16;
                break;
            }
            default:
                rc = fail(c, "unsupported sequence element type %zu at byte %zu", (size_t) st, at);
                break;
            }
            break;
        }
        case DDS_OP_VAL_ARR: {
            enum dds_stream_typecode st = DDS_OP_SUBTYPE(insn);
            size_t n = op[2];
            switch (st) {
            case DDS_OP_VAL_1BY: case DDS_OP_VAL_2BY: case DDS_OP_VAL_4BY: case DDS_OP_VAL_8BY:
            case DDS_OP_VAL_BLN: case DDS_OP_VAL_STR:
                rc = check_elems(c, op, st, insn, p, n, at, 0, 0, 0, NULL);
                op += 3;
                break;
            case DDS_OP_VAL_ENU:
                rc = check_elems(c, op, st, insn, p, n, at, op[3], 0, 0, NULL);
                op += 4;
                break;
            case DDS_OP_VAL_BST:
                rc = check_elems(c, op, st, insn, p, n, at, 0, op[4], 0, NULL);
                op += 5;
                break;
            case DDS_OP_VAL_STU: {
                uint32_t jumps = op[3];
                rc = check_elems(c, op, st, insn, p, n, at, 0, 0, op[4], op + (jumps & 0xffffu));
                op += jumps >> 16;
                break;
            }
            default:
                rc = fail(c, "unsupported array element type %zu at byte %zu", (size_t) st, at);
                break;
            }
            break;
        }
        case DDS_OP_VAL_EXT: {
            if (DDS_OP_FLAGS(insn) & DDS_OP_FLAG_EXT) {
                rc = fail(c, "external members unsupported (byte %zu%zu)", at, 0);
                break;
            }
            uint32_t jumps = op[2];
            rc = check_struct(c, op + (jumps & 0xffffu), p, at);
            op += jumps >> 16;
            break;
        }
        default:
            rc = fail(c, "unsupported member type %zu at byte %zu", (size_t) t, at);
            break;
        }
        if (rc != DDS_RETCODE_OK)
            break;
    }
    c->depth--;
    return rc;
}

dds_return_t gait_proto_check(const dds_topic_descriptor_t *desc, const void *sample,
                              char *why, size_t why_cap)
{
    if (why && why_cap)
        why[0] = '\0';
    if (!desc || !sample) {
        if (why && why_cap)
            snprintf(why, why_cap, "no sample or no type");
        return DDS_RETCODE_BAD_PARAMETER;
    }
    check_ctx c = { why, why_cap, 0 };
    dds_return_t rc = check_struct(&c, desc->m_ops, sample, 0);
    if (rc != DDS_RETCODE_OK && why && why_cap) {
        char tmp[256];
        snprintf(tmp, sizeof tmp, "%s: %s", desc->m_typename, why);
        snprintf(why, why_cap, "%s", tmp);
    }
    return rc;
}

dds_return_t gait_proto_write(dds_entity_t writer, const dds_topic_descriptor_t *desc,
                              const void *sample)
{
    dds_return_t rc = gait_proto_check(desc, sample, NULL, 0);
    if (rc != DDS_RETCODE_OK)
        return rc;
    return dds_write(writer, sample);
}

/* ------------------------------------------------------------------ names */

const char *gait_proto_reason_name(gait_v1_Reason r)
{
    static const char *const names[] = {
        "none", "nonfinite", "joint_count", "joint_id", "out_of_range", "time_backwards",
        "seq_repeated", "seq_gap", "unknown_stream", "too_many_streams", "rate", "queue_full",
        "bad_id", "bad_streaminfo", "bad_request", "request_limit", "stride_quality",
        "stride_shape", "internal", "shutdown",
    };
    return (unsigned) r < sizeof names / sizeof names[0] ? names[r] : "?";
}

const char *gait_proto_status_name(gait_v1_Status s)
{
    static const char *const names[] = {
        "ok", "in_progress", "invalid", "not_found", "exists", "refused_quality", "limit",
        "timeout", "shutting_down", "internal",
    };
    return (unsigned) s < sizeof names / sizeof names[0] ? names[s] : "?";
}

const char *gait_proto_decision_name(gait_v1_Decision d)
{
    static const char *const names[] = { "unknown", "match", "no_gallery", "rejected" };
    return (unsigned) d < sizeof names / sizeof names[0] ? names[d] : "?";
}

const char *gait_proto_joint_name(gait_v1_Joint j)
{
    static const char *const names[] = {
        "pelvis", "spine_mid", "neck", "head", "shoulder_l", "shoulder_r", "hip_l", "hip_r",
        "knee_l", "knee_r", "ankle_l", "ankle_r", "heel_l", "heel_r", "toe_l", "toe_r",
        "pelvis_up",
    };
    return (unsigned) j < sizeof names / sizeof names[0] ? names[j] : "?";
}

const char *gait_proto_health_name(gait_v1_Health h)
{
    static const char *const names[] = { "starting", "ok", "degraded", "stopping" };
    return (unsigned) h < sizeof names / sizeof names[0] ? names[h] : "?";
}
