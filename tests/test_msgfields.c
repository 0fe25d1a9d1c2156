/* test_msgfields.c: the field table's lookups and walker (msgs/rb_msgfields.h) on the rtbush
 * types. That every field of every .lcm file is in the table, with its value, is
 * test_msgfields_log2csv's and test_msgfields_monitor's (tests/test_msgfields.py, against
 * lcm-gen's Python); here: each type is found by its fingerprint and name, its column names and
 * counts are those rtbush-log2csv has always written, variable arrays follow their length field
 * (a negative one is empty), the walker stops when asked, and the table's decoder for a type
 * with strings is the checked one (rb_msgcheck.h).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb_msgcheck.h"
#include "rb_msgfields.h"
#include "rb_msgfields_types.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

static void every_type_by_fingerprint_and_name(void **state)
{
    assert_int_equal(rb_mf_ntypes, 11); /* msgs/rtbush/<type>.lcm: 11 files */
    for (int i = 0; i < rb_mf_ntypes; i++) {
        const rb_mf_type *t = rb_mf_types[i];
        assert_ptr_equal(rb_mf_by_hash(t->get_hash()), t);
        assert_ptr_equal(rb_mf_by_name(t->name), t);
        assert_ptr_equal(rb_mf_by_name(t->full_name), t);
        uint8_t b[8];
        uint64_t h = (uint64_t)t->get_hash();
        for (int k = 0; k < 8; k++)
            b[k] = (uint8_t)(h >> (56 - 8 * k));
        assert_ptr_equal(rb_mf_of_bytes(b, 8), t);
        assert_null(rb_mf_of_bytes(b, 7)); /* shorter than a fingerprint */
    }
    assert_ptr_equal(rb_mf_by_hash(__rtbush_sim_status_t_get_hash()), &rb_mf_rtbush_sim_status_t);
    assert_string_equal(rb_mf_rtbush_sim_status_t.c_name, "rtbush_sim_status_t");
    assert_int_equal(rb_mf_rtbush_sim_status_t.size, sizeof(rtbush_sim_status_t));
    assert_null(rb_mf_by_hash(0x0102030405060708));
    assert_null(rb_mf_by_name("nope_t"));
    /* strings or variable arrays, nested too: the checked decoders */
    assert_int_equal(rb_mf_rtbush_sim_status_t.checked, 1);
    assert_int_equal(rb_mf_rtbush_bushing_loads_t.checked, 1);
    assert_int_equal(rb_mf_rtbush_signed_sim_control_t.checked, 1);
    assert_int_equal(rb_mf_rtbush_driver_input_t.checked, 0);
    assert_int_equal(rb_mf_rtbush_signed_driver_input_t.checked, 0);
    assert_int_equal(rb_mf_rtbush_road_state_t.checked, 0); /* fixed size: road_id[32] */
}

static void fields_offsets_and_dims(void **state)
{
    const rb_mf_type *t = &rb_mf_rtbush_bushing_loads_t;
    const rb_mf_field *d = rb_mf_field_by_name(t, "deformation");
    assert_non_null(d);
    assert_int_equal(d->kind, RB_MF_DOUBLE);
    assert_int_equal(d->offset, offsetof(rtbush_bushing_loads_t, deformation));
    assert_int_equal(d->ndim, 2);
    assert_int_equal(d->variable, 1);
    assert_int_equal(d->dim[0].size, 0);
    assert_string_equal(t->fields[d->dim[0].len_field].name, "n");
    assert_int_equal(d->dim[0].len_offset, offsetof(rtbush_bushing_loads_t, n));
    assert_int_equal(d->dim[1].size, 6);
    const rb_mf_field *tf = rb_mf_field_by_name(&rb_mf_rtbush_vehicle_state_t, "tire_force");
    assert_int_equal(tf->ndim, 2);
    assert_int_equal(tf->variable, 0);
    assert_int_equal(tf->dim[0].size, 4);
    assert_int_equal(tf->dim[1].size, 3);
    const rb_mf_field *in = rb_mf_field_by_name(&rb_mf_rtbush_signed_driver_input_t, "input");
    assert_int_equal(in->kind, RB_MF_STRUCT);
    assert_ptr_equal(in->type, &rb_mf_rtbush_driver_input_t);
    assert_string_equal(rb_mf_kind_name(in), "rtbush.driver_input_t");
    assert_string_equal(rb_mf_kind_name(rb_mf_field_by_name(t, "name")), "string");
    const rb_mf_field *mac = rb_mf_field_by_name(&rb_mf_rtbush_signed_driver_input_t, "mac");
    assert_int_equal(mac->kind, RB_MF_BYTE);
    assert_int_equal(mac->dim[0].size, 32);
    assert_null(rb_mf_field_by_name(t, "nope"));
}

/* the columns, joined with ',' */
typedef struct names {
    char buf[8192];
    size_t len;
    int n;
    int stop_at; /* stop the walk (return 7) at this column; -1: never */
} names;

static int add_name(void *ctx, const char *column, rb_mf_kind kind, const void *p)
{
    names *nm = ctx;
    if (nm->n == nm->stop_at) return 7;
    nm->len += (size_t)snprintf(nm->buf + nm->len, sizeof nm->buf - nm->len, "%s%s",
                                nm->n ? "," : "", column);
    nm->n++;
    return 0;
}

static void vehicle_state_columns_as_log2csv(void **state)
{
    /* clients/replay/test_replay_cli.sh's header, as rtbush-log2csv wrote it before the table */
    static const char want[] =
        "utime,tick,position_0,position_1,position_2,orientation_0,orientation_1,"
        "orientation_2,orientation_3,rpy_0,rpy_1,rpy_2,velocity_0,velocity_1,velocity_2,"
        "acceleration_0,acceleration_1,acceleration_2,angular_velocity_0,angular_velocity_1,"
        "angular_velocity_2,speed,steering_wheel_angle,road_wheel_angle_0,road_wheel_angle_1,"
        "wheel_spin_0,wheel_spin_1,wheel_spin_2,wheel_spin_3,wheel_load_0,wheel_load_1,"
        "wheel_load_2,wheel_load_3,tire_force_0_0,tire_force_0_1,tire_force_0_2,"
        "tire_force_1_0,tire_force_1_1,tire_force_1_2,tire_force_2_0,tire_force_2_1,"
        "tire_force_2_2,tire_force_3_0,tire_force_3_1,tire_force_3_2,aligning_moment_0,"
        "aligning_moment_1,aligning_moment_2,aligning_moment_3,input_seq,engine_speed,gear,clutch,"
        "abs_active,esc_active,steering_torque";
    rtbush_vehicle_state_t v;
    memset(&v, 0, sizeof v);
    v.tire_force[2][1] = -3.5;
    names nm = {.stop_at = -1};
    assert_int_equal(rb_mf_walk(&rb_mf_rtbush_vehicle_state_t, &v, add_name, &nm), 0);
    assert_string_equal(nm.buf, want);
    assert_int_equal(nm.n, 56);
    /* the element's address is the struct's */
    const rb_mf_field *tf = rb_mf_field_by_name(&rb_mf_rtbush_vehicle_state_t, "tire_force");
    const long idx[2] = {2, 1};
    assert_ptr_equal(rb_mf_elem(tf, &v, idx), &v.tire_force[2][1]);
    assert_true(rb_mf_real(tf->kind, rb_mf_elem(tf, &v, idx)) == -3.5);
    /* a visitor that stops: its value comes back, nothing more is visited */
    names stop = {.stop_at = 3};
    assert_int_equal(rb_mf_walk(&rb_mf_rtbush_vehicle_state_t, &v, add_name, &stop), 7);
    assert_string_equal(stop.buf, "utime,tick,position_0");
}

static void variable_arrays_follow_n(void **state)
{
    char *name[3] = {"rb1_l", "rb1_r", "x"};
    double rows[3][6] = {{0}}, f[3][3] = {{0}}, mo[3][3] = {{0}}, peak[3] = {1, 2, 3};
    double *def[3] = {rows[0], rows[1], rows[2]}, *fp[3] = {f[0], f[1], f[2]},
           *mp[3] = {mo[0], mo[1], mo[2]};
    rows[1][4] = 42.25;
    rtbush_bushing_loads_t b = {10, 20, 2, name, def, fp, mp, peak};
    const rb_mf_type *t = &rb_mf_rtbush_bushing_loads_t;
    names nm = {.stop_at = -1};
    assert_int_equal(rb_mf_walk(t, &b, add_name, &nm), 0);
    assert_int_equal(nm.n, 3 + 2 * (1 + 6 + 3 + 3 + 1)); /* utime, tick, n; 14 per bushing */
    assert_non_null(strstr(nm.buf, ",n,name_0,name_1,deformation_0_0,"));
    assert_non_null(strstr(nm.buf, ",moment_1_2,peak_force_0,peak_force_1"));
    const rb_mf_field *d = rb_mf_field_by_name(t, "deformation");
    const long idx[2] = {1, 4};
    assert_int_equal(rb_mf_dim_len(d, 0, &b), 2);
    assert_ptr_equal(rb_mf_elem(d, &b, idx), &rows[1][4]);
    const rb_mf_field *nf = rb_mf_field_by_name(t, "name");
    const long one[1] = {1};
    assert_string_equal(rb_mf_str(rb_mf_elem(nf, &b, one)), "rb1_r");

    /* the same columns for the same n; other columns for another n; none for n < 0 */
    long n2, n3, nneg;
    uint64_t h2, h2b, h3, hneg;
    assert_int_equal(rb_mf_columns(t, &b, &n2, &h2), 0);
    peak[0] = 99; /* values do not change the columns */
    assert_int_equal(rb_mf_columns(t, &b, NULL, &h2b), 0);
    b.n = 3;
    assert_int_equal(rb_mf_columns(t, &b, &n3, &h3), 0);
    b.n = -5;
    assert_int_equal(rb_mf_columns(t, &b, &nneg, &hneg), 0);
    assert_int_equal(n2, 31);
    assert_int_equal(n3, 45);
    assert_int_equal(nneg, 3);
    assert_true(h2 == h2b);
    assert_true(h2 != h3 && h2 != hneg && h3 != hneg);
    assert_int_equal(rb_mf_dim_len(d, 0, &b), 0);
    /* a variable array that was never allocated: no element, nothing visited */
    b.n = 2, b.deformation = NULL;
    assert_null(rb_mf_elem(d, &b, idx));
    names none = {.stop_at = -1};
    assert_int_equal(rb_mf_walk(t, &b, add_name, &none), 0);
    assert_int_equal(none.n, 31 - 2 * 6);
}

static void nested_struct_columns(void **state)
{
    rtbush_signed_driver_input_t s;
    memset(&s, 0, sizeof s);
    names nm = {.stop_at = -1};
    assert_int_equal(rb_mf_walk(&rb_mf_rtbush_signed_driver_input_t, &s, add_name, &nm), 0);
    assert_int_equal(nm.n, 3 + 9 + 32);
    assert_non_null(strstr(nm.buf, "counter,input.utime,input.seq,input.steering_wheel_angle,"
                                   "input.throttle,input.brake,input.gear,input.flags,"
                                   "input.clutch,input.steering_torque,mac_0,"));
    assert_non_null(strstr(nm.buf, ",mac_31"));
}

/* the table's decoder of sim_status_t is the checked one: a string without its NUL is refused */
static void decoder_is_checked(void **state)
{
    const rb_mf_type *t = &rb_mf_rtbush_sim_status_t;
    rtbush_sim_status_t m = {0};
    m.model = "paper_car", m.variant = "bushing", m.scenario = "", m.message = "";
    m.server_version = "rtbush 0";
    m.rejected_stale = 77;
    uint8_t buf[512];
    int n = t->encoded_size(&m);
    assert_true(n > 0 && n <= (int)sizeof buf);
    assert_int_equal(t->encode(buf, (int)sizeof buf, &m), n);
    rtbush_sim_status_t d;
    assert_int_equal(t->decode(buf, n, &d), n);
    assert_string_equal(d.server_version, "rtbush 0");
    assert_int_equal(d.rejected_stale, 77);
    t->cleanup(&d);
    buf[n - 1] = 'x'; /* server_version's NUL, the last byte */
    memset(&d, 0x55, sizeof d);
    assert_int_equal(t->decode(buf, n, &d), RB_MSGCHECK_BAD_STRING);
    assert_int_equal(t->decode(buf, n - 1, &d), RB_MSGCHECK_TRUNCATED);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_type_by_fingerprint_and_name),
        cmocka_unit_test(fields_offsets_and_dims),
        cmocka_unit_test(vehicle_state_columns_as_log2csv),
        cmocka_unit_test(variable_arrays_follow_n),
        cmocka_unit_test(nested_struct_columns),
        cmocka_unit_test(decoder_is_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
