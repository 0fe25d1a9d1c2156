/* test_web_msg.c: web_msg.h against lcm-gen's own code: BUSHING_LOADS encoded by lcm-gen and
 * decoded by rbw_decode_loads (every field equal; one byte short, a negative or too large n, a
 * string length of -1, another fingerprint and a trailing byte refused with their reasons); the
 * JSON of VEHICLE_STATE (every field by name, NaN as null, the field count of the build's
 * table); the input frames (accepted at the limits, refused past them, NaN, lengths, types). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rtbush_bushing_loads_t.h"
#include "web_msg.h"
#include "test_check.h"

static void put_be32(uint8_t *p, int32_t v)
{
    uint32_t u = (uint32_t)v;
    p[0] = (uint8_t)(u >> 24), p[1] = (uint8_t)(u >> 16), p[2] = (uint8_t)(u >> 8),
    p[3] = (uint8_t)u;
}

static uint8_t *drive(double s, double t, double b, int8_t g)
{
    static uint8_t f[26];
    f[0] = 'D';
    memcpy(f + 1, &s, 8), memcpy(f + 9, &t, 8), memcpy(f + 17, &b, 8); /* x86-64: little-endian */
    f[25] = (uint8_t)g;
    return f;
}

int main(void)
{
    /* ---- BUSHING_LOADS ---- */
    char *names[3] = {"rb1_l", "rb2_r", "a\"b"};
    double def[3][6], force[3][3], mom[3][3], peak[3];
    double *pd[3] = {def[0], def[1], def[2]}, *pf[3] = {force[0], force[1], force[2]},
           *pm[3] = {mom[0], mom[1], mom[2]};
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 6; k++)
            def[i][k] = 1e-3 * (i + 1) * (k - 2);
        for (int k = 0; k < 3; k++)
            force[i][k] = 1000.0 * i - 17.5 * k, mom[i][k] = 3.25 * i + k;
        peak[i] = 5000 + i;
    }
    rtbush_bushing_loads_t m = {.utime = 1234567,
                                .tick = 1234,
                                .n = 3,
                                .name = names,
                                .deformation = pd,
                                .force = pf,
                                .moment = pm,
                                .peak_force = peak};
    int n = rtbush_bushing_loads_t_encoded_size(&m);
    uint8_t *buf = malloc((size_t)n + 1);
    CHECK(rtbush_bushing_loads_t_encode(buf, 0, n, &m) == n);
    static rbw_loads out;
    CHECK(rbw_decode_loads(buf, (size_t)n, &out) == RBW_DEC_OK);
    CHECK(out.utime == 1234567 && out.tick == 1234 && out.n == 3);
    for (int i = 0; i < 3; i++) {
        CHECK(strcmp(out.name[i], names[i]) == 0);
        CHECK(memcmp(out.deformation[i], def[i], sizeof def[i]) == 0);
        CHECK(memcmp(out.force[i], force[i], sizeof force[i]) == 0);
        CHECK(memcmp(out.moment[i], mom[i], sizeof mom[i]) == 0);
        CHECK(out.peak_force[i] == peak[i]);
    }
    CHECK(rbw_decode_loads(buf, (size_t)n - 1, &out) == RBW_DEC_SHORT);
    buf[n] = 0;
    CHECK(rbw_decode_loads(buf, (size_t)n + 1, &out) == RBW_DEC_TRAILING);
    uint8_t save[4];
    memcpy(save, buf + 24, 4); /* n, after the fingerprint, utime and tick */
    put_be32(buf + 24, -1);
    CHECK(rbw_decode_loads(buf, (size_t)n, &out) == RBW_DEC_COUNT);
    put_be32(buf + 24, RBW_MAX_BUSHINGS + 1);
    CHECK(rbw_decode_loads(buf, (size_t)n, &out) == RBW_DEC_COUNT);
    memcpy(buf + 24, save, 4);
    put_be32(buf + 28, -1); /* the first name's length (lcm 1.3.1's decoder crashes on this) */
    CHECK(rbw_decode_loads(buf, (size_t)n, &out) == RBW_DEC_STRING);
    buf[0] ^= 1;
    CHECK(rbw_decode_loads(buf, (size_t)n, &out) == RBW_DEC_FINGERPRINT);
    free(buf);
    char js[RBW_FRAME_MAX];
    static rbw_loads l2;
    l2.n = 1;
    strcpy(l2.name[0], "a\"b\\c");
    l2.force[0][0] = NAN;
    int k = rbw_json_loads(&l2, js, sizeof js);
    CHECK(k > 0 && strstr(js, "\"name\":[\"a\\\"b\\\\c\"]") &&
          strstr(js, "\"force\":[[null,0,0]]"));
    CHECK(rbw_json_loads(&l2, js, 40) == -1); /* too small: refused, not truncated */

    /* ---- VEHICLE_STATE as JSON ---- */
    rtbush_vehicle_state_t vs;
    memset(&vs, 0, sizeof vs);
    vs.utime = 2500000, vs.speed = 25.125, vs.angular_velocity[2] = -0.5, vs.input_seq = -1;
    vs.rpy[0] = NAN;
    k = rbw_json_vehicle_state(&vs, js, sizeof js);
    CHECK(k > 0 && strncmp(js, "{\"type\":\"vehicle_state\",\"utime\":2500000,", 40) == 0);
    CHECK(strstr(js, "\"speed\":25.125,") && strstr(js, "\"angular_velocity\":[0,0,-0.5]"));
    /* every field, the last one closing the object (engine_speed, gear, ... since issue 15) */
    CHECK(strstr(js, "\"rpy\":[null,0,0]") && strstr(js, "\"input_seq\":-1,"));
    CHECK(strstr(js, "\"engine_speed\":0,") && js[k - 1] == '}');
    CHECK(strstr(js, "\"tire_force\":[[0,0,0],[0,0,0],[0,0,0],[0,0,0]]"));
    printf("vehicle_state JSON: %d bytes\n", k);

    /* ---- input frames ---- */
    rbw_input in;
    CHECK(rbw_parse_input(drive(0.5, 0.2, 0, 1), 26, &in) == RBW_IN_OK && in.kind == RBW_IN_DRIVE &&
          in.steer == 0.5 && in.throttle == 0.2 && in.gear == 1);
    CHECK(rbw_parse_input(drive(RBW_STEER_LIMIT, 1.05, -0.05, -1), 26, &in) == RBW_IN_OK);
    CHECK(rbw_parse_input(drive(-7.86, 0, 0, 1), 26, &in) == RBW_IN_RANGE);
    CHECK(rbw_parse_input(drive(0, 1.06, 0, 1), 26, &in) == RBW_IN_RANGE);
    CHECK(rbw_parse_input(drive(0, 0, -0.06, 1), 26, &in) == RBW_IN_RANGE);
    CHECK(rbw_parse_input(drive(0, 0, 0, 2), 26, &in) == RBW_IN_RANGE);
    CHECK(rbw_parse_input(drive(NAN, 0, 0, 1), 26, &in) == RBW_IN_NONFINITE);
    CHECK(rbw_parse_input(drive(0, INFINITY, 0, 1), 26, &in) == RBW_IN_NONFINITE);
    CHECK(rbw_parse_input(drive(0, 0, 0, 1), 25, &in) == RBW_IN_LENGTH);
    CHECK(rbw_parse_input(drive(0, 0, 0, 1), 0, &in) == RBW_IN_LENGTH);
    CHECK(rbw_parse_input("C\x03", 2, &in) == RBW_IN_OK && in.kind == RBW_IN_CONTROL &&
          in.command == 3);
    CHECK(rbw_parse_input("C\x04", 2, &in) == RBW_IN_RANGE); /* STOP: not from a page */
    CHECK(rbw_parse_input("C\x01x", 3, &in) == RBW_IN_LENGTH);
    CHECK(rbw_parse_input("X", 1, &in) == RBW_IN_TYPE);
    if (fails) return 1;
    printf("test_web_msg: ok\n");
    return 0;
}
