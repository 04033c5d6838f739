/* A minimal C3D file builder for the unit tests, written independently of
 * the library's writer: any processor (Intel, DEC, MIPS), any parameter
 * type, locked records, raw control over header words. DEC floats are made
 * the textbook way (IEEE bits of 4 x value with the 16-bit halves swapped),
 * not with the library's converter. */
#ifndef GAIT_TEST_C3DBUILD_H
#define GAIT_TEST_C3DBUILD_H

#include <stddef.h>

typedef struct cb {
    unsigned char *p;
    size_t n, cap;
    int proc;           /* 84, 85, 86 */
    size_t last_next;   /* offset field of the previous record */
    int have_last;
    size_t param_start;
} cb;

void cb_init(cb *b, int proc);
void cb_free(cb *b);
void cb_u8(cb *b, int v);
void cb_i16(cb *b, int v);
void cb_f32(cb *b, double v);
void cb_bytes(cb *b, const void *d, size_t n);
void cb_pad(cb *b); /* to the next 512-byte block */
void cb_set_i16(cb *b, size_t off, int v);
void cb_set_f32(cb *b, size_t off, double v);
/* DEC float bytes of v (textbook method). */
void cb_vax(double v, unsigned char out[4]);

/* Header block: fills words 1-12 (param block 2, data block patched later
 * with cb_set_i16(b, 16, ...)). */
void cb_header(cb *b, int points, int analog_total, int first, int last, double scale, int analog_per_frame,
               double rate);
/* Start the parameter section (4 bytes). */
void cb_params_begin(cb *b);
/* Records. id > 0; locked gives a negative name length. */
void cb_group(cb *b, const char *name, int id, int locked, const char *desc);
void cb_param(cb *b, const char *name, int group_id, int locked, int type, int nd, const int *dims,
              const void *values /* doubles for numbers, chars for CHAR */, const char *desc);
/* End: pad, patch the block count; returns the data start block. */
int cb_params_end(cb *b);

/* Convenience */
void cb_param_i16(cb *b, const char *name, int gid, int v);
void cb_param_f32(cb *b, const char *name, int gid, double v);
void cb_param_str(cb *b, const char *name, int gid, const char *s);
/* n strings of width w (blank padded) */
void cb_param_strs(cb *b, const char *name, int gid, int w, int n, const char *const *s);

#endif
