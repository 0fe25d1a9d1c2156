/* fuzz_inputs_csv.c: the driver-input CSV reader (rb_inputs_load_csv, server/car/car.c) and
 * rtbush-replay's CSV loading on top of it (rb_replay_load_csv, clients/replay/rb_replay.c:
 * throttle folding, row lines in its messages) on any bytes. A history that loads has rows with
 * strictly increasing finite times and pedals within 0..1; sampling it anywhere gives finite
 * values. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fuzz_util.h"
#include "rb_car.h"
#include "rb_replay.h"

static FILE *g_null;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    g_null = fopen("/dev/null", "w");
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size);
    rb_input_series s;
    rb_error e;
    if (rb_inputs_load_csv(path, &s, &e)) {
        fuzz_check_error(&e, path);
        FUZZ_CHECK(s.n == 0 && !s.t); /* nothing kept on an error */
    } else {
        FUZZ_CHECK(s.n > 0);
        for (int i = 0; i < s.n; i++) {
            FUZZ_CHECK(isfinite(s.t[i]) && (i == 0 || s.t[i] > s.t[i - 1]));
            FUZZ_CHECK(s.throttle[i] >= 0 && s.throttle[i] <= 1 && s.brake[i] >= 0 &&
                       s.brake[i] <= 1);
        }
        double v[4], rate[4];
        const double ts[3] = {s.t[0] - 1, 0.5 * (s.t[0] + s.t[s.n - 1]), s.t[s.n - 1] + 1};
        for (int k = 0; k < 3; k++) {
            rb_inputs_at(&s, ts[k], v, rate);
            for (int q = 0; q < 4; q++)
                FUZZ_CHECK(isfinite(v[q]));
        }
        rb_inputs_free(&s);
    }
    rb_replay_source src;
    if (rb_replay_load_csv(path, 200.0, &src, g_null ? g_null : stderr) == 0) {
        for (int i = 0; i < src.n; i++)
            FUZZ_CHECK(src.s[i].throttle >= 0 && src.s[i].throttle <= 1);
        rb_replay_source_free(&src);
    }
    return 0;
}
