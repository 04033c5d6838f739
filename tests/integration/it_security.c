/* Integration: DDS Security with the site kit (deploy/security/
 * gait-security-kit) on loopback. gaitd runs with its kit identity; an
 * operator enrolls and identifies, a capture identity streams while a
 * monitor watches the results; each role is refused what its permissions
 * do not grant (a monitor's gallery query, a capture system's enrollment,
 * an operator's deletion, an admin's list), with the topic named; the
 * older deletion through GalleryQuery is refused by gaitd as the kit's
 * drop-in runs it, and the admin deletes. A participant of another kit, a plain participant
 * and one whose permissions document was edited to grant itself more are
 * never answered. The systemd credentials form of an identity works. An
 * operator's identity revoked (gait-security-kit revoke): a copy of its
 * files and fragment without the revocation list, answered before, is
 * refused by gaitd restarted with the list; with the list its own
 * participant refuses to start; check names it revoked. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ithelp.h"

#define N_WALKERS 3

static it_env env;
/* composed paths: a temporary folder and a few names below it */
#define P_MAX (2 * IT_PATH_MAX + 64)
static char kit[P_MAX], other[P_MAX];

/* CYCLONEDDS_URI for the processes started next: the loopback
 * configuration, then the identity's fragment (none: plain). */
static void as(const char *kit_dir, const char *name, const char *fragment)
{
    static char uri[4 * P_MAX];
    if (!name)
        snprintf(uri, sizeof uri, "%s", env.uri);
    else
        it_kit_uri(uri, sizeof uri, &env, kit_dir, name, fragment);
    if (setenv("CYCLONEDDS_URI", uri, 1) != 0)
        it_fail("setenv CYCLONEDDS_URI");
}

/* `gait ARGS... --domain D` with stdout and stderr captured. */
static int gait(char *out, size_t out_cap, char *err, size_t err_cap, const char *const *args)
{
    const char *argv[32];
    char dom[16];
    snprintf(dom, sizeof dom, "%d", env.domain);
    size_t n = 0;
    argv[n++] = env.gait;
    for (size_t i = 0; args[i] && n < 28; i++)
        argv[n++] = args[i];
    argv[n++] = "--domain";
    argv[n++] = dom;
    argv[n] = NULL;
    int rc = it_run(argv, 60, out, out_cap, err, err_cap);
    fprintf(stderr, "  $ gait");
    for (size_t i = 1; i < n; i++)
        fprintf(stderr, " %s", argv[i]);
    fprintf(stderr, "  -> exit %d (%s)\n", rc, getenv("CYCLONEDDS_URI"));
    if (err[0])
        fprintf(stderr, "%s", err);
    return rc;
}

static char *slurp(const char *path, size_t *len)
{
    static char buf[1 << 16];
    long n = it_read_text(path, buf, sizeof buf);
    if (n < 0)
        it_fail("open %s", path);
    *len = (size_t)n;
    return buf;
}

static void spit(const char *path, const char *s, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(s, 1, len, f) != len || fclose(f) != 0)
        it_fail("write %s", path);
}

/* dst = src with the first `from` replaced by `to` (it must be there) */
/* dst = src with every `from` replaced by `to` (at least one must be
 * there); from NULL: a plain copy */
static void copy_replace(const char *src, const char *dst, const char *from, const char *to)
{
    size_t len;
    const char *s = slurp(src, &len);
    static char o[1 << 16];
    size_t k = 0, fl = from ? strlen(from) : 0, tl = from ? strlen(to) : 0;
    int n = 0;
    for (const char *p = s; *p;) {
        const char *q = from ? strstr(p, from) : NULL;
        size_t a = q ? (size_t)(q - p) : strlen(p);
        if (k + a + tl >= sizeof o)
            it_fail("%s: too long", src);
        memcpy(o + k, p, a);
        k += a;
        if (!q)
            break;
        memcpy(o + k, to, tl);
        k += tl;
        p = q + fl;
        n++;
    }
    if (from && !n)
        it_fail("%s: no '%s' to replace", src, from);
    spit(dst, o, k);
}

int main(int argc, char **argv)
{
    it_env_init(&env, argc, argv, "security", 170);

    char dir[IT_PATH_MAX], state[IT_STATE_MAX];
    it_state_tmpdir(dir, state, "security");
    static char paths[N_WALKERS][2][IT_PATH_MAX];
    it_synth_population(dir, N_WALKERS, 10.0, paths);

    /* the site's kit and another site's, for this test's domain alone */
    char dom[16], out[16384], err[8192];
    snprintf(dom, sizeof dom, "%d", env.domain);
    snprintf(kit, sizeof kit, "%s/kit", dir);
    snprintf(other, sizeof other, "%s/other", dir);
    /* the site's CA keys encrypted under a passphrase */
    setenv("GAIT_IT_KIT_PASS", "it-security passphrase", 1);
    const char *pass = "env:GAIT_IT_KIT_PASS";
    it_kit_must((const char *const[]){ "init", kit, "--domains", dom, "--days", "2", "--ca-pass",
                                       pass, NULL });
    it_kit_must((const char *const[]){ "add", kit, "gaitd", "gaitd", "--ca-pass", pass, NULL });
    it_kit_must((const char *const[]){ "add", kit, "capture", "cam1", "--ca-pass", pass, NULL });
    it_kit_must((const char *const[]){ "add", kit, "operator", "desk", "--ca-pass", pass, NULL });
    it_kit_must((const char *const[]){ "add", kit, "monitor", "wall", "--days", "1", "--ca-pass",
                                       pass, NULL });
    it_kit_must((const char *const[]){ "add", kit, "admin", "dpo", "--ca-pass", pass, NULL });
    if (it_kit(out, sizeof out, (const char *const[]){ "add", kit, "operator", "nopass", NULL }) != 1)
        it_fail("the kit signed without its CA passphrase");
    it_kit_must((const char *const[]){ "init", other, "--domains", dom, NULL });
    it_kit_must((const char *const[]){ "add", other, "operator", "desk", NULL });
    if (it_kit(out, sizeof out,
               (const char *const[]){ "add", kit, "root", "x", "--ca-pass", pass, NULL }) != 1)
        it_fail("the kit took an unknown role");
    if (it_kit(out, sizeof out, (const char *const[]){ "check", kit, NULL }) != 0)
        it_fail("gait-security-kit check: the new kit does not verify");
    fputs(out, stderr);

    /* A forged identity: desk's, its permissions edited to publish Frames. */
    char forged[P_MAX + 16], a[2 * P_MAX], b[2 * P_MAX];
    snprintf(forged, sizeof forged, "%s/forged", kit);
    if (mkdir(forged, 0700) != 0)
        it_fail("mkdir %s", forged);
    static const char *files[] = { "cert.pem", "key.pem", "permissions.xml" };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(a, sizeof a, "%s/desk/%s", kit, files[i]);
        snprintf(b, sizeof b, "%s/%s", forged, files[i]);
        copy_replace(a, b, NULL, NULL);
    }
    snprintf(a, sizeof a, "%s/desk/permissions.p7s", kit);
    snprintf(b, sizeof b, "%s/permissions.p7s", forged);
    copy_replace(a, b, "gait/v1/EnrollRequest", "gait/v1/Frame");
    /* its configuration: the same with the forged folder's files */
    snprintf(a, sizeof a, "%s/desk/cyclonedds.xml", kit);
    snprintf(b, sizeof b, "%s/cyclonedds.xml", forged);
    copy_replace(a, b, "/desk/", "/forged/");
    if (it_kit(out, sizeof out, (const char *const[]){ "check", kit, "forged", NULL }) != 1)
        it_fail("gait-security-kit check passed the forged permissions");

    /* gaitd with its identity */
    as(kit, "gaitd", NULL);
    it_daemon d;
    /* as the kit's systemd drop-in runs it: erasing through GalleryDelete
     * alone */
    static const char *const gd_extra[] = { "--gallery-query-delete", "false", NULL };
    it_daemon_start(&d, env.gaitd, env.domain, state, gd_extra);
    if (it_daemon_wait_notify(&d, 30) != 0) {
        it_daemon_dump_log(&d, 4000);
        it_fail("secure gaitd not ready within 30 s");
    }

    /* the operator enrolls and identifies */
    as(kit, "desk", NULL);
    char ids[N_WALKERS][32];
    for (int k = 0; k < N_WALKERS; k++) {
        snprintf(ids[k], sizeof ids[k], "sec-%d", k + 1);
        if (gait(out, sizeof out, err, sizeof err,
                 (const char *const[]){ "enroll", "--subject", ids[k], paths[k][0], NULL }) != 0)
            it_fail("operator: enroll %s refused", ids[k]);
    }
    int rc = gait(out, sizeof out, err, sizeof err,
                  (const char *const[]){ "identify", "--json", paths[1][1], NULL });
    if ((rc != 0 && rc != 6) || !strstr(out, "\"sec-2\""))
        it_fail("operator: identify of walker 2 gave exit %d: %s", rc, out);
    char *first = strstr(out, "\"subject\":\"sec-");
    if (!first || strncmp(first, "\"subject\":\"sec-2\"", 17) != 0)
        it_fail("operator: walker 2 is not the first candidate: %s", out);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "list", NULL }) != 0 ||
        !strstr(out, "sec-3"))
        it_fail("operator: list");
    /* gaitd reports that access control guards its domain */
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", "--json", NULL }) !=
            0 ||
        !strstr(out, "\"security\":\"access_controlled\""))
        it_fail("operator: status does not report access control: %s", out);

    /* the monitor watches while the capture identity streams walker 3 */
    as(kit, "wall", NULL);
    char watch_log[P_MAX];
    snprintf(watch_log, sizeof watch_log, "%s/watch.log", dir);
    pid_t wp = it_spawn((const char *const[]){ env.gait, "watch", "--count", "1", "--json",
                                               "--timeout", "30", "--domain", dom, NULL },
                        watch_log);
    it_sleep(2.0);
    as(kit, "cam1", NULL);
    if (gait(out, sizeof out, err, sizeof err,
             (const char *const[]){ "replay", "--rate", "4", "--stream-prefix", "secure-",
                                    paths[2][1], NULL }) != 0)
        it_fail("capture: replay");
    if (it_wait(wp, 40) != 0)
        it_fail("monitor: gait watch got no result of the secure stream");
    size_t wl;
    char *w = slurp(watch_log, &wl);
    if (!strstr(w, "secure-") || !strstr(w, "sec-3"))
        it_fail("monitor: the result does not name stream secure-* and walker sec-3: %s", w);
    it_log("monitor saw: %.200s", w);

    /* each role is refused what it was not granted, the topic named */
    as(kit, "wall", NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "list", NULL }) != 1 ||
        !strstr(err, "do not allow it to use gait/v1/GalleryQuery") || strstr(out, "SUBJECT"))
        it_fail("monitor: a gallery query was not refused by its permissions");
    as(kit, "cam1", NULL);
    if (gait(out, sizeof out, err, sizeof err,
             (const char *const[]){ "enroll", "--subject", "intruder", paths[0][1], NULL }) != 1 ||
        !strstr(err, "gait/v1/EnrollRequest"))
        it_fail("capture: an enrollment was not refused by its permissions");

    /* erasing: the operator may not (its permissions lack GalleryDelete,
     * and gaitd refuses GalleryQuery's older delete), the admin may, with
     * the reason kept */
    as(kit, "desk", NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "delete", "sec-1", NULL }) !=
            1 ||
        !strstr(err, "gait/v1/GalleryDelete"))
        it_fail("operator: a deletion was not refused by its permissions: %s", err);
    {
        gc_ctx c;
        it_ctx(&c, &env, 10); /* this process as the operator */
        char why[256] = "";
        int st = it_delete_request(&c, GAIT_TOPIC_GALLERY_QUERY, "sec-1", why, sizeof why, 10);
        if (st != gait_v1_STATUS_INVALID || !strstr(why, "gallery_query_delete"))
            it_fail("operator: GalleryQuery's GALLERY_DELETE: status %d (%s)", st, why);
        gc_close(&c);
    }
    as(kit, "dpo", NULL);
    if (gait(out, sizeof out, err, sizeof err,
             (const char *const[]){ "delete", "--reason", "erasure request 2026-17", "sec-1",
                                    NULL }) != 0 ||
        !strstr(out, "deleted sec-1"))
        it_fail("admin: delete sec-1: %s%s", out, err);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "list", NULL }) != 1 ||
        !strstr(err, "gait/v1/GalleryQuery"))
        it_fail("admin: a gallery list was not refused by its permissions");
    as(kit, "desk", NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "list", NULL }) != 0 ||
        strstr(out, "sec-1") || !strstr(out, "sec-2"))
        it_fail("operator: list after the admin's delete: %s", out);
    it_log("erasing: operator refused (permissions; GalleryQuery's delete off), admin deleted");

    /* outsiders are never answered: exit 3, no gaitd */
    as(other, "desk", NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "list", NULL }) != 3)
        it_fail("another kit's operator was answered");
    as(NULL, NULL, NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL }) != 3)
        it_fail("a participant without DDS Security was answered");
    as(kit, "forged", NULL);
    rc = gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL });
    if (rc == 0)
        it_fail("a participant with forged permissions was answered");

    /* the systemd credentials form: the same files under fixed names in
     * $CREDENTIALS_DIRECTORY */
    char creds[P_MAX];
    snprintf(creds, sizeof creds, "%s/creds", dir);
    if (mkdir(creds, 0700) != 0)
        it_fail("mkdir %s", creds);
    static const char *const cred[][2] = {
        { "identity_ca.pem", "dds-identity_ca.pem" }, { "permissions_ca.pem", "dds-permissions_ca.pem" },
        { "governance.p7s", "dds-governance.p7s" },   { "desk/cert.pem", "dds-cert.pem" },
        { "desk/key.pem", "dds-key.pem" },           { "desk/permissions.p7s", "dds-permissions.p7s" },
        { "crl.pem", "dds-crl.pem" },
    };
    for (size_t i = 0; i < sizeof cred / sizeof cred[0]; i++) {
        snprintf(a, sizeof a, "%s/%s", kit, cred[i][0]);
        snprintf(b, sizeof b, "%s/%s", creds, cred[i][1]);
        copy_replace(a, b, NULL, NULL);
    }
    setenv("CREDENTIALS_DIRECTORY", creds, 1);
    as(kit, "desk", "cyclonedds-credentials.xml");
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL }) != 0)
        it_fail("operator by systemd credentials: no answer");
    unsetenv("CREDENTIALS_DIRECTORY");

    /* Revocation: an operator's identity withdrawn before it expires. A
     * copy of its files and of its fragment without the revocation list
     * (what a thief of its laptop keeps) is refused by gaitd, restarted
     * with the new list; its own fragment names the list, and its own
     * participant refuses to start; the other identities stay. */
    it_kit_must((const char *const[]){ "add", kit, "operator", "temp", "--ca-pass", pass, NULL });
    /* outside the kit: the kit's commands rewrite its identities' fragments */
    char old_dir[P_MAX + 16], tmp[P_MAX + 32];
    snprintf(old_dir, sizeof old_dir, "%s/temp-old", dir);
    if (mkdir(old_dir, 0700) != 0)
        it_fail("mkdir %s", old_dir);
    static const char *const keep[] = { "cert.pem", "key.pem", "permissions.p7s" };
    for (size_t i = 0; i < sizeof keep / sizeof keep[0]; i++) {
        snprintf(a, sizeof a, "%s/temp/%s", kit, keep[i]);
        snprintf(b, sizeof b, "%s/%s", old_dir, keep[i]);
        copy_replace(a, b, NULL, NULL);
    }
    snprintf(a, sizeof a, "%s/temp/cyclonedds.xml", kit);
    snprintf(tmp, sizeof tmp, "%s/cyclonedds.tmp", old_dir);
    snprintf(b, sizeof b, "%s/cyclonedds.xml", old_dir);
    char own[P_MAX + 48];
    snprintf(own, sizeof own, "%s/cyclonedds-crl.xml", old_dir);
    char from[P_MAX + 16], to[P_MAX + 24];
    snprintf(from, sizeof from, "%s/temp/", kit);
    snprintf(to, sizeof to, "%s/", old_dir);
    copy_replace(a, own, from, to);
    copy_replace(own, tmp, "<CRL>", "<!-- no revocation list: ");
    copy_replace(tmp, b, "</CRL>", " -->");
    as(dir, "temp-old", NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL }) != 0)
        it_fail("the operator to be revoked (its copy): no answer before its revocation");
    it_kit_must((const char *const[]){ "revoke", kit, "temp", "--reason", "keyCompromise",
                                       "--ca-pass", pass, NULL });
    if (it_kit(out, sizeof out, (const char *const[]){ "check", kit, "desk", NULL }) != 0 ||
        !strstr(out, "revocation list: 1 revoked") || !strstr(out, "revoked: temp (serial"))
        it_fail("gait-security-kit check after the revocation: %s", out);
    fputs(out, stderr);
    /* the same certificate, elsewhere: named revoked */
    snprintf(a, sizeof a, "%s/temp", kit);
    if (mkdir(a, 0700) != 0)
        it_fail("mkdir %s", a);
    snprintf(a, sizeof a, "%s/cert.pem", old_dir);
    snprintf(b, sizeof b, "%s/temp/cert.pem", kit);
    copy_replace(a, b, NULL, NULL);
    if (it_kit(out, sizeof out, (const char *const[]){ "check", kit, "temp", NULL }) != 1)
        it_fail("gait-security-kit check passed a revoked certificate: %s", out);
    snprintf(a, sizeof a, "%s/temp", kit);
    it_rmtree(a);
    /* Cyclone reads the list when a participant starts */
    it_gaitd_stop_clean(&d, 10);
    as(kit, "gaitd", NULL);
    it_daemon_start(&d, env.gaitd, env.domain, state, gd_extra);
    if (it_daemon_wait_notify(&d, 30) != 0) {
        it_daemon_dump_log(&d, 4000);
        it_fail("secure gaitd not ready again within 30 s");
    }
    as(kit, "desk", NULL);
    if (gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL }) != 0)
        it_fail("operator desk: no answer after another operator's revocation");
    as(dir, "temp-old", NULL);
    if ((rc = gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL })) != 3)
        it_fail("the revoked operator's copy without the list: exit %d, want 3 (no answer)", rc);
    /* with the list in its fragment its own participant refuses it */
    as(dir, "temp-old", "cyclonedds-crl.xml");
    if ((rc = gait(out, sizeof out, err, sizeof err, (const char *const[]){ "status", NULL })) != 1 ||
        !strstr(err, "certificate revoked"))
        it_fail("the revoked operator with the list: exit %d, want 1 and Cyclone's 'certificate "
                "revoked'",
                rc);
    it_log("revoked: the operator's old copy unanswered, desk still answered");

    it_gaitd_stop_clean(&d, 10);
    it_log("ok: roles enforced, outsiders, forged permissions and a revoked identity unanswered");
    return 0;
}
