/* gaitd configuration: defaults within bounds, parsing, bounds, overrides,
 * and deploy/gaitd.conf equal to --dump-config of the defaults. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "config.h"
#include "gait/error.h"

static void test_defaults_in_bounds(void **state)
{
    (void) state;
    size_t n;
    const gd_option *o = gd_config_options(&n);
    assert_true(n >= 20);
    gd_config c;
    char msg[256];
    for (size_t i = 0; i < n; i++) {
        gd_config_default(&c);
        assert_int_equal(gd_config_set(&c, o[i].name, o[i].def, msg, sizeof msg), 0);
        assert_non_null(o[i].help);
        assert_true(strlen(o[i].help) > 10);
        for (size_t j = 0; j < i; j++)
            assert_string_not_equal(o[i].name, o[j].name);
    }
    gd_config_default(&c);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), 0);
    assert_int_equal(c.domain_id, 0);
    assert_int_equal(c.workers, 3);
    assert_string_equal(c.state_dir, "/var/lib/gaitid");
    assert_true(c.refine == 1);
    /* every option the brief asks for exists */
    const char *need[] = { "domain_id", "state_dir", "workers", "max_streams", "max_frame_rate",
                           "queue_depth", "enroll_strides", "top_k", "target_fmr",
                           "status_period_ms", "log_level", "max_request_strides" };
    for (size_t i = 0; i < sizeof need / sizeof need[0]; i++)
        assert_non_null(gd_config_find(need[i]));
}

static void test_set_bounds(void **state)
{
    (void) state;
    gd_config c;
    char msg[256];
    gd_config_default(&c);
    assert_int_equal(gd_config_set(&c, "workers", "8", msg, sizeof msg), 0);
    assert_int_equal(c.workers, 8);
    assert_int_equal(gd_config_set(&c, "workers", "0", msg, sizeof msg), GAIT_ERANGE);
    assert_non_null(strstr(msg, "out of bounds"));
    assert_int_equal(gd_config_set(&c, "workers", "65", msg, sizeof msg), GAIT_ERANGE);
    assert_int_equal(gd_config_set(&c, "workers", "4x", msg, sizeof msg), GAIT_EINVAL);
    assert_int_equal(gd_config_set(&c, "workers", "", msg, sizeof msg), GAIT_EINVAL);
    assert_int_equal(gd_config_set(&c, "workers", "99999999999999999999", msg, sizeof msg), GAIT_EINVAL);
    assert_int_equal(c.workers, 8); /* untouched on failure */
    assert_int_equal(gd_config_set(&c, "target_fmr", "0.001", msg, sizeof msg), 0);
    assert_true(c.target_fmr == 0.001);
    assert_int_equal(gd_config_set(&c, "target_fmr", "nan", msg, sizeof msg), GAIT_EINVAL);
    assert_int_equal(gd_config_set(&c, "target_fmr", "inf", msg, sizeof msg), GAIT_EINVAL);
    assert_int_equal(gd_config_set(&c, "target_fmr", "0.9", msg, sizeof msg), GAIT_ERANGE);
    assert_int_equal(gd_config_set(&c, "max_frame_rate", "2001", msg, sizeof msg), GAIT_ERANGE);
    assert_int_equal(gd_config_set(&c, "refine", "no", msg, sizeof msg), 0);
    assert_int_equal(c.refine, 0);
    assert_int_equal(gd_config_set(&c, "refine", "maybe", msg, sizeof msg), GAIT_EINVAL);
    assert_int_equal(gd_config_set(&c, "nope", "1", msg, sizeof msg), GAIT_ENOTFOUND);
    char longs[2000];
    memset(longs, 'a', sizeof longs - 1);
    longs[sizeof longs - 1] = '\0';
    assert_int_equal(gd_config_set(&c, "daemon_id", longs, msg, sizeof msg), GAIT_ERANGE);
    assert_int_equal(gd_config_set(&c, "state_dir", longs, msg, sizeof msg), GAIT_ERANGE);
    assert_int_equal(gd_config_set(&c, "daemon_id", "a\tb", msg, sizeof msg), GAIT_EINVAL);
    /* cross checks */
    assert_int_equal(gd_config_set(&c, "daemon_id", "bad id", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), GAIT_EINVAL);
    gd_config_default(&c);
    assert_int_equal(gd_config_set(&c, "state_dir", "relative/dir", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), GAIT_EINVAL);
    gd_config_default(&c);
    assert_int_equal(gd_config_set(&c, "log_level", "loud", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), GAIT_EINVAL);
    gd_config_default(&c);
    assert_int_equal(gd_config_set(&c, "store_file", "../x.db", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), GAIT_EINVAL);
    /* a live enrollment's default strides within the request cap: equal
     * passes, one above is refused, naming both options */
    gd_config_default(&c);
    assert_int_equal(gd_config_set(&c, "max_request_strides", "6", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), 0);
    assert_int_equal(gd_config_set(&c, "max_request_strides", "5", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), GAIT_EINVAL);
    assert_non_null(strstr(msg, "enroll_strides: 6 is above max_request_strides (5)"));
    assert_int_equal(gd_config_set(&c, "enroll_strides", "5", msg, sizeof msg), 0);
    assert_int_equal(gd_config_validate(&c, msg, sizeof msg), 0);
}

static void test_parse_ini(void **state)
{
    (void) state;
    gd_config c;
    char msg[256];
    const char *ok = "# comment\n"
                     "; other comment\n"
                     "[dds]\n"
                     "domain_id = 42\n"
                     "  daemon_id=\"lab-1\"  \n"
                     "\n"
                     "[limits]\r\n"
                     "max_streams = 3\r\n"
                     "[identify]\n"
                     "target_fmr = 0.001\n";
    gd_config_default(&c);
    assert_int_equal(gd_config_parse(&c, ok, strlen(ok), "t.conf", msg, sizeof msg), 0);
    assert_int_equal(c.domain_id, 42);
    assert_string_equal(c.daemon_id, "lab-1");
    assert_int_equal(c.max_streams, 3);
    assert_true(c.target_fmr == 0.001);

    const struct { const char *text; int rc; const char *where; } bad[] = {
        { "[dds]\nnope = 1\n", GAIT_ENOTFOUND, "t.conf:2" },
        { "domain_id = 1\n", GAIT_EFORMAT, "t.conf:1" },           /* outside its section */
        { "[limits]\ndomain_id = 1\n", GAIT_EFORMAT, "t.conf:2" }, /* wrong section */
        { "[nosuch]\n", GAIT_ENOTFOUND, "t.conf:1" },
        { "[dds\n", GAIT_EFORMAT, "t.conf:1" },
        { "[dds]\n\n\ndomain_id\n", GAIT_EFORMAT, "t.conf:4" },
        { "[dds]\ndomain_id = 233\n", GAIT_ERANGE, "t.conf:2" },
        { "[limits]\nmax_streams = -1\n", GAIT_ERANGE, "t.conf:2" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        gd_config_default(&c);
        int rc = gd_config_parse(&c, bad[i].text, strlen(bad[i].text), "t.conf", msg, sizeof msg);
        assert_int_equal(rc, bad[i].rc);
        assert_non_null(strstr(msg, bad[i].where));
    }
    /* a very long line is refused, not truncated */
    char *big = malloc(10000);
    assert_non_null(big);
    memset(big, 'x', 9999);
    big[9999] = '\0';
    assert_int_equal(gd_config_parse(&c, big, strlen(big), "t.conf", msg, sizeof msg), GAIT_EFORMAT);
    free(big);
}

static char *dump_to_string(const gd_config *c, size_t *len)
{
    char *buf = NULL;
    FILE *f = open_memstream(&buf, len);
    assert_non_null(f);
    gd_config_dump(c, f);
    fclose(f);
    return buf;
}

static void test_dump_roundtrip(void **state)
{
    (void) state;
    gd_config c, back;
    char msg[256];
    gd_config_default(&c);
    gd_config_set(&c, "domain_id", "7", msg, sizeof msg);
    gd_config_set(&c, "target_fmr", "0.0025", msg, sizeof msg);
    gd_config_set(&c, "normative_file", "/data/Schwartz2008.json", msg, sizeof msg);
    gd_config_set(&c, "refine", "false", msg, sizeof msg);
    /* blanks at the ends and quotes survive (the parser trims and unquotes) */
    gd_config_set(&c, "daemon_id", " lab 2 ", msg, sizeof msg);
    gd_config_set(&c, "store_file", "\"g.db\"", msg, sizeof msg);
    size_t len;
    char *text = dump_to_string(&c, &len);
    gd_config_default(&back);
    assert_int_equal(gd_config_parse(&back, text, len, "dump", msg, sizeof msg), 0);
    size_t n;
    const gd_option *o = gd_config_options(&n);
    for (size_t i = 0; i < n; i++) {
        char a[2048], b[2048];
        gd_config_format(&c, &o[i], a, sizeof a);
        gd_config_format(&back, &o[i], b, sizeof b);
        assert_string_equal(a, b);
    }
    assert_non_null(strstr(text, "\ndomain_id = 7\n"));
    assert_non_null(strstr(text, "\n#workers = 3\n"));
    assert_non_null(strstr(text, "\ndaemon_id = \" lab 2 \"\n"));
    assert_non_null(strstr(text, "\nstore_file = \"\"g.db\"\"\n"));
    free(text);
}

/* deploy/gaitd.conf is generated by `gaitd --no-config --dump-config`. */
static void test_deploy_file_matches(void **state)
{
    (void) state;
    const char *root = getenv("GAIT_SOURCE_ROOT");
    if (!root) {
        skip();
        return;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/deploy/gaitd.conf", root);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    char *file = malloc(1 << 20);
    assert_non_null(file);
    size_t n = fread(file, 1, (1 << 20) - 1, f);
    fclose(f);
    file[n] = '\0';
    gd_config c;
    gd_config_default(&c);
    size_t len;
    char *text = dump_to_string(&c, &len);
    if (len != n || memcmp(text, file, n)) {
        fprintf(stderr, "deploy/gaitd.conf differs from the config table: regenerate it with\n"
                        "  gaitd --no-config --dump-config > deploy/gaitd.conf\n");
        fail();
    }
    /* and it parses to the defaults */
    char msg[256];
    gd_config back;
    gd_config_default(&back);
    assert_int_equal(gd_config_parse(&back, file, n, path, msg, sizeof msg), 0);
    free(text);
    free(file);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_in_bounds),
        cmocka_unit_test(test_set_bounds),
        cmocka_unit_test(test_parse_ini),
        cmocka_unit_test(test_dump_roundtrip),
        cmocka_unit_test(test_deploy_file_matches),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
