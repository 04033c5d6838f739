#include "gait/error.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* the analyzer's wrapper (gait/error.h) is for the callers */
#undef gait_error_set

int gait_error_set(gait_error *err, int code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        err->code = code;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

int gait_error_prefix(gait_error *err, const char *fmt, ...)
{
    if (!err)
        return GAIT_OK;
    char head[GAIT_ERROR_MSG_MAX];
    char old[GAIT_ERROR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(head, sizeof head, fmt, ap);
    va_end(ap);
    memcpy(old, err->msg, sizeof old);
    old[sizeof old - 1] = '\0';
    size_t h = strlen(head);
    size_t o = strlen(old);
    if (h > sizeof err->msg - 1)
        h = sizeof err->msg - 1;
    if (o > sizeof err->msg - 1 - h)
        o = sizeof err->msg - 1 - h;
    memcpy(err->msg, head, h);
    memcpy(err->msg + h, old, o);
    err->msg[h + o] = '\0';
    return err->code;
}

void gait_error_clear(gait_error *err)
{
    if (err) {
        err->code = GAIT_OK;
        err->msg[0] = '\0';
    }
}

int gait_errno_code(int errnum)
{
    switch (errnum) {
    case ENOMEM: return GAIT_ENOMEM;
    case ENOSPC:
#ifdef EDQUOT
    case EDQUOT:
#endif
        return GAIT_ENOSPC;
    default: return GAIT_EIO;
    }
}

const char *gait_strerror(int code)
{
    switch (code) {
    case GAIT_OK: return "ok";
    case GAIT_EINVAL: return "invalid argument";
    case GAIT_ENOMEM: return "out of memory";
    case GAIT_EIO: return "input/output error";
    case GAIT_EFORMAT: return "malformed input";
    case GAIT_ERANGE: return "size beyond limits";
    case GAIT_ENOTFOUND: return "not found";
    case GAIT_ENONFINITE: return "non-finite value";
    case GAIT_EUNSUPPORTED: return "not supported";
    case GAIT_ESTATE: return "call out of sequence";
    case GAIT_ENODATA: return "not enough data";
    case GAIT_ESINGULAR: return "singular problem";
    case GAIT_ENOSPC: return "no space left";
    default: return "unknown error";
    }
}

const char *gait_version(void)
{
    return GAIT_VERSION_STRING;
}
