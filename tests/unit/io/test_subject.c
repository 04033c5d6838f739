/* Vicon subject parameters (gait/subject.h) on synthetic files: Nexus's
 * .mp lines (CRLF, a byte order mark, blanks, other parameters, 0 for
 * "not measured") and the .vsk XML (Parameter and StaticParameter at any
 * depth); every malformed or implausible file an error that names the
 * file, the line and the parameter, the output untouched; the values
 * into a trial. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gait/subject.h"
#include "gait/trial.h"
#include "iotest.h"

static int near(double a, double b)
{
    return fabs(a - b) < 1e-12;
}

static void check_values(const gait_subject_params *p)
{
    assert_true(near(p->mass_kg, 72.5));
    assert_true(near(p->height_m, 1.78));
    assert_true(near(p->measures.leg_length_m[0], 0.87) && near(p->measures.leg_length_m[1], 0.875));
    assert_true(near(p->measures.knee_width_m[0], 0.101) && near(p->measures.knee_width_m[1], 0.1025));
    assert_true(near(p->measures.ankle_width_m[0], 0.07) && isnan(p->measures.ankle_width_m[1]));
    assert_true(near(p->measures.marker_diameter_m, 0.014));
}

static const char mp[] = "\xef\xbb\xbf"
                         "$Bodymass = 72.5\r\n"
                         "$Height=1780\r\n"
                         "  $InterAsisDistance = 0\r\n"
                         "\r\n"
                         "$LeftLegLength = 870\r\n"
                         "$RightLegLength\t=\t875\r\n"
                         "$LeftKneeWidth = 101\r\n"
                         "$RightKneeWidth = 102.5\r\n"
                         "$LeftAnkleWidth = 70\r\n"
                         "$RightAnkleWidth = 0\r\n" /* not measured */
                         "$LeftThighRotation = 12\r\n"
                         "$MarkerDiameter = 14\r\n";

static const char vsk[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\" ?>\n"
    "<KinematicModel VERSION=\"1.0\" MODEL=\"PlugInGait\">\n"
    "  <Parameters>\n"
    "    <Parameter NAME=\"Bodymass\" PRIOR=\"70\" VALUE=\"72.5\"/>\n"
    "    <Parameter NAME=\"Height\" VALUE=\"1780\"/>\n"
    "    <Parameter NAME=\"InterAsisDistance\" VALUE=\"0\"/>\n"
    "    <Parameter NAME=\"LeftLegLength\" VALUE=\"870\"/>\n"
    "    <Parameter NAME=\"RightLegLength\" VALUE=\"875\"/>\n"
    "    <Group><StaticParameter NAME=\"LeftKneeWidth\" VALUE=\"101\"/>\n"
    "      <StaticParameter NAME=\"RightKneeWidth\" VALUE=\"102.5\"/></Group>\n"
    "    <Parameter NAME=\"LeftAnkleWidth\" VALUE=\"70\"/>\n"
    "    <Parameter NAME=\"RightAnkleWidth\" VALUE=\"0\"/>\n"
    "    <Parameter NAME=\"MarkerDiameter\" VALUE=\"14\"/>\n"
    "    <Parameter NAME=\"LeftShankRotation\"/>\n"
    "  </Parameters>\n"
    "  <Skeleton><Segment NAME=\"Pelvis\"/></Skeleton>\n"
    "</KinematicModel>\n";

static void test_subject_formats(void **state)
{
    (void)state;
    gait_subject_params p;
    gait_error e;
    assert_int_equal(gait_subject_params_read_mem(mp, sizeof mp - 1, "s.mp", &p, &e), GAIT_OK);
    check_values(&p);
    assert_int_equal(p.vsk, 0);
    assert_int_equal(p.n_read, 9); /* ours, the zero included */
    assert_int_equal(gait_subject_params_read_mem(vsk, sizeof vsk - 1, "s.vsk", &p, &e), GAIT_OK);
    check_values(&p);
    assert_int_equal(p.vsk, 1);
    /* from files, and into a trial (over its own PROCESSING) */
    const char *path = iotest_write("Subject.vsk", vsk, sizeof vsk - 1);
    assert_non_null(path);
    assert_int_equal(gait_subject_params_read(path, &p, &e), GAIT_OK);
    check_values(&p);
    gait_trial *t;
    assert_int_equal(gait_trial_create(&t, 2, 1, 100.0, NULL), GAIT_OK);
    gait_trial_measures m;
    gait_trial_measures_unknown(&m);
    m.ankle_width_m[1] = 0.072;
    m.knee_width_m[0] = 0.12;
    gait_trial_set_measures(t, &m);
    gait_trial_set_subject(t, 80.0, NAN);
    gait_subject_params_apply(&p, t);
    gait_trial_measures_get(t, &m);
    double mass, height;
    gait_trial_subject(t, &mass, &height);
    assert_true(near(mass, 72.5) && near(height, 1.78));
    assert_true(near(m.knee_width_m[0], 0.101));   /* the file's replaces the trial's */
    assert_true(near(m.ankle_width_m[1], 0.072));  /* none in the file: the trial's kept */
    gait_trial_free(t);
    iotest_cleanup();
}

/* Each malformed file: the code, a message naming file, line and
 * parameter, and out untouched. */
static void bad(const char *text, int code, const char *want1, const char *want2)
{
    gait_subject_params p, keep;
    memset(&p, 0x5a, sizeof p);
    keep = p;
    gait_error e;
    assert_int_equal(gait_subject_params_read_mem(text, strlen(text), "Subj.mp", &p, &e), code);
    print_message("%s\n", e.msg);
    assert_non_null(strstr(e.msg, want1));
    if (want2)
        assert_non_null(strstr(e.msg, want2));
    assert_memory_equal(&p, &keep, sizeof p);
}

static void test_subject_errors(void **state)
{
    (void)state;
    bad("$Bodymass = 70\n$LeftKneeWidth = 1010\n", GAIT_EFORMAT, "Subj.mp:2: LeftKneeWidth 1010 mm",
        "40..250");
    bad("$Bodymass = 70\n$Height = 1.78\n", GAIT_EFORMAT, "Subj.mp:2: Height", "500..2500 mm");
    bad("$LeftLegLength = 87O\n", GAIT_EFORMAT, "Subj.mp:1: LeftLegLength: '87O' is not a number", NULL);
    bad("$LeftLegLength = -870\n", GAIT_EFORMAT, "LeftLegLength -870 mm", NULL);
    bad("$LeftLegLength = nan\n", GAIT_EFORMAT, "not a number", NULL);
    bad("$LeftLegLength =\n", GAIT_EFORMAT, "not a number", NULL);
    bad("a text file\nwith nothing of ours\n", GAIT_ENODATA, "Subj.mp: no subject parameter", NULL);
    bad("", GAIT_ENODATA, "no subject parameter", NULL);
    bad("<KinematicModel><Parameter NAME=\"Bodymass\" VALUE=\"70\"", GAIT_EFORMAT,
        "not a .vsk (XML)", NULL);
    bad("<a>\n<Parameter NAME=\"LeftAnkleWidth\" VALUE=\"7\"/></a>", GAIT_EFORMAT,
        "Subj.mp:2: LeftAnkleWidth 7 mm", NULL);
    bad("<a><b/></a>", GAIT_ENODATA, "in this .vsk", NULL);
    /* an internal entity is XML (and checked as any value); an external
     * one is not fetched */
    bad("<!DOCTYPE a [<!ENTITY w \"1010\">]><a><Parameter NAME=\"LeftKneeWidth\" VALUE=\"&w;\"/></a>",
        GAIT_EFORMAT, "LeftKneeWidth 1010 mm", NULL);
    bad("<!DOCTYPE a [<!ENTITY w SYSTEM \"file:///proc/self/cmdline\">]><a><Parameter "
        "NAME=\"LeftKneeWidth\" VALUE=\"&w;\"/></a>",
        GAIT_EFORMAT, "external entity", NULL);
    gait_subject_params p;
    assert_int_equal(gait_subject_params_read_mem(NULL, 0, "x", &p, NULL), GAIT_ENODATA);
    assert_int_equal(gait_subject_params_read_mem("x", 1, "x", NULL, NULL), GAIT_EINVAL);
    assert_int_equal(gait_subject_params_read("/nonexistent/Subject.mp", &p, NULL), GAIT_EIO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_subject_formats),
        cmocka_unit_test(test_subject_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
