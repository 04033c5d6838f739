#include "io/ioutil.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

int gait_io_slurp(const char *path, size_t max, unsigned char **buf, size_t *len, gait_error *err)
{
    if (!path || !buf || !len)
        return gait_error_set(err, GAIT_EINVAL, "read: NULL argument");
    /* O_NONBLOCK: a named pipe (or a device) must not block the open
     * before fstat can say it is not a regular file; no effect on one */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return gait_error_set(err, gait_errno_code(errno), "%s: cannot open: %s", path,
                              strerror(errno));
    struct stat st;
    int stated = fstat(fd, &st) == 0;
    if (!stated || !S_ISREG(st.st_mode)) {
        int fifo = stated && S_ISFIFO(st.st_mode), dir = stated && S_ISDIR(st.st_mode);
        close(fd);
        return gait_error_set(err, GAIT_EIO, "%s: not a regular file%s", path,
                              dir ? " (a folder)" : fifo ? " (a named pipe)" : "");
    }
    int fl = fcntl(fd, F_GETFL);
    FILE *f = fl < 0 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) < 0 ? NULL : fdopen(fd, "rb");
    if (!f) {
        int e = errno;
        close(fd);
        return gait_error_set(err, gait_errno_code(e), "%s: cannot open: %s", path, strerror(e));
    }
    if ((unsigned long long)st.st_size > (unsigned long long)max) {
        fclose(f);
        return gait_error_set(err, GAIT_ERANGE, "%s: %lld bytes is larger than the limit of %zu bytes",
                              path, (long long)st.st_size, max);
    }
    size_t n = (size_t)st.st_size;
    unsigned char *b = malloc(n + 1);
    if (!b) {
        fclose(f);
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory for %zu bytes", path, n);
    }
    size_t got = n ? fread(b, 1, n, f) : 0;
    int bad = ferror(f);
    fclose(f);
    if (got != n || bad) {
        free(b);
        return gait_error_set(err, GAIT_EIO, "%s: short read (%zu of %zu bytes)", path, got, n);
    }
    b[n] = '\0';
    *buf = b;
    *len = n;
    return GAIT_OK;
}

char *gait_io_strndup(const void *p, size_t len)
{
    char *s = malloc(len + 1);
    if (!s)
        return NULL;
    if (len)
        memcpy(s, p, len);
    s[len] = '\0';
    return s;
}

double gait_io_plausible_mass(double kg)
{
    return kg >= 20.0 && kg <= 300.0 ? kg : NAN;
}

double gait_io_plausible_height(double m)
{
    return m >= 0.5 && m <= 2.5 ? m : NAN;
}

const char *gait_io_basename(const char *path)
{
    if (!path)
        return "";
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int gait_io_has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    if (m > n)
        return 0;
    for (size_t i = 0; i < m; i++)
        if (tolower((unsigned char)s[n - m + i]) != tolower((unsigned char)suffix[i]))
            return 0;
    return 1;
}

void gait_io_lines_init(gait_io_lines *c, const char *text, size_t len)
{
    c->p = text;
    c->end = text + len;
    c->line = 0;
}

int gait_io_next_line(gait_io_lines *c, const char **s, size_t *n)
{
    if (c->p >= c->end)
        return 0;
    const char *b = c->p;
    const char *e = memchr(b, '\n', (size_t)(c->end - b));
    if (!e)
        e = c->end;
    c->p = e < c->end ? e + 1 : c->end;
    /* "\r\n" (Windows) and a lone "\r" at the end of the line. */
    if (e > b && e[-1] == '\r')
        e--;
    *s = b;
    *n = (size_t)(e - b);
    c->line++;
    return 1;
}

int gait_io_blank(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
            return 0;
    return 1;
}

static int is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

int gait_io_number(const char **s, const char *end, double *v)
{
    const char *p = *s;
    while (p < end && is_blank(*p))
        p++;
    /* strtod would skip newlines too and run into the next line: only start
     * it on a character that can begin a number. */
    if (p >= end || !(isdigit((unsigned char)*p) || *p == '-' || *p == '+' || *p == '.' ||
                      *p == 'n' || *p == 'N' || *p == 'i' || *p == 'I'))
        return 0;
    char *q = NULL;
    double x = strtod(p, &q);
    if (q == p || q > end)
        return 0;
    *v = x;
    *s = q;
    return 1;
}

size_t gait_io_split(const char *s, size_t n, const char *seps, int collapse, const char **f,
                     size_t *fn, size_t max)
{
    size_t k = 0, i = 0;
    if (collapse) {
        while (i < n) {
            while (i < n && strchr(seps, s[i]))
                i++;
            if (i >= n)
                break;
            size_t b = i;
            while (i < n && !strchr(seps, s[i]))
                i++;
            if (k >= max)
                return max + 1;
            f[k] = s + b;
            fn[k] = i - b;
            k++;
        }
        return k;
    }
    for (;;) {
        size_t b = i;
        while (i < n && !strchr(seps, s[i]))
            i++;
        size_t e = i;
        while (b < e && is_blank(s[b]))
            b++;
        while (e > b && is_blank(s[e - 1]))
            e--;
        if (k >= max)
            return max + 1;
        f[k] = s + b;
        fn[k] = e - b;
        k++;
        if (i >= n)
            break;
        i++; /* the separator */
    }
    return k;
}

int gait_io_field_number(const char *f, size_t n, double *v)
{
    const char *end = f + n;
    const char *p = f;
    if (gait_io_blank(f, n))
        return 0;
    double x;
    if (!gait_io_number(&p, end, &x))
        return -1;
    while (p < end && is_blank(*p))
        p++;
    if (p != end)
        return -1;
    *v = x;
    return 1;
}

void gait_io_copy_field(char *dst, size_t cap, const char *f, size_t n)
{
    while (n && is_blank(*f)) {
        f++;
        n--;
    }
    while (n && is_blank(f[n - 1]))
        n--;
    if (n >= cap)
        n = cap - 1;
    memcpy(dst, f, n);
    dst[n] = '\0';
}

int gait_io_text_read_mem(gait_io_text_parser parse, const char *fn, const void *buf, size_t len,
                          const char *name, gait_trial **out, gait_error *err)
{
    if (!out || (!buf && len))
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL argument", fn);
    if (!name)
        name = "(memory)";
    if (len > GAIT_IO_MAX_TEXT_BYTES)
        return gait_error_set(err, GAIT_ERANGE, "%s: %zu bytes is larger than the limit", name, len);
    char *text = gait_io_strndup(buf, len);
    if (!text)
        return gait_error_set(err, GAIT_ENOMEM, "%s: out of memory", name);
    int rc = parse(text, len, name, out, err);
    free(text);
    return rc;
}

int gait_io_text_read_file(gait_io_text_parser parse, const char *fn, const char *path,
                           gait_trial **out, gait_error *err)
{
    if (!path || !out)
        return gait_error_set(err, GAIT_EINVAL, "%s: NULL argument", fn);
    unsigned char *buf = NULL;
    size_t len = 0;
    int rc = gait_io_slurp(path, GAIT_IO_MAX_TEXT_BYTES, &buf, &len, err);
    if (rc)
        return rc;
    gait_trial *t = NULL;
    rc = parse((const char *)buf, len, path, &t, err);
    free(buf);
    if (rc)
        return rc;
    gait_trial_set_name(t, gait_io_basename(path));
    *out = t;
    return GAIT_OK;
}
