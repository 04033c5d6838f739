/* Internal to core/src/io: the parsed C3D header and parameter section,
 * shared by the reader (c3d.c) and the writer's round-trip helpers. */
#ifndef GAIT_IO_C3D_INTERNAL_H
#define GAIT_IO_C3D_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "gait/c3d.h"

#define C3D_BLOCK 512u
#define C3D_KEY 0x50u
#define C3D_EVENT_KEY 12345
#define C3D_MAX_HEADER_EVENTS 18

typedef struct c3d_group {
    int id; /* positive */
    int locked;
    char name[128];
    char description[256];
} c3d_group;

typedef struct c3d_param {
    int group_id;
    int locked;
    char name[128];
    char description[256];
    int type; /* -1, 1, 2, 4 */
    int n_dims;
    int dims[7];
    size_t n_elems;
    size_t data_off; /* byte offset of the data in the file */
    size_t record_off;
    const char *group_name; /* resolved after parsing; "" when the group is missing */
} c3d_param;

struct gait_c3d {
    const unsigned char *buf; /* the whole file */
    size_t len;
    unsigned char *owned;     /* buf when the gait_c3d owns a copy */
    char name[256];
    int proc;
    /* header words */
    unsigned hdr_points, hdr_analog_total, hdr_first, hdr_last, hdr_data_block, hdr_analog_per_frame;
    double hdr_scale, hdr_rate;
    size_t param_off;
    c3d_param *params;
    size_t n_params, cap_params;
    c3d_group *groups;
    size_t n_groups, cap_groups;
};

uint16_t gait_c3d_u16(const gait_c3d *c, size_t off);
int16_t gait_c3d_i16(const gait_c3d *c, size_t off);
double gait_c3d_f32(const gait_c3d *c, size_t off);
/* VAX F float (DEC processor files): 4 bytes as stored. */
double gait_c3d_vax_to_double(const unsigned char b[4]);
/* IEEE-754 single to VAX F (for tests and the writer's DEC option). */
void gait_c3d_double_to_vax(double v, unsigned char b[4]);

/* Parse header + parameters of buf (not copied; must outlive c). */
int gait_c3d_parse_view(const unsigned char *buf, size_t len, const char *name, gait_c3d *c,
                        gait_error *err);
void gait_c3d_clear(gait_c3d *c);

#endif
