/* fuzz_replay_log.c: reading an LCM event log the way rtbush-replay does (rb_replay_load_log,
 * clients/replay/rb_replay.c: lcm_eventlog_* and the generated DRIVER_INPUT decoder) on any
 * bytes. Every event on CAR1.DRIVER_INPUT either decodes into a sample with finite values or
 * is counted as bad; a failed load leaves nothing allocated. The pass length of what loaded is
 * computed as the player would. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fuzz_util.h"
#include "rb_replay.h"

static FILE *g_null;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    g_null = fopen("/dev/null", "w");
    return 0;
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* lcm 1.3.1's lcm_eventlog_read_next_event callocs an event's data length as its header says
 * (up to 2 GiB) before reading: virtual and untouched in glibc, but zeroed page by page under
 * ASan, which took the fuzzer down to a few runs a second. That is the library's, not ours to
 * fix: walk the events the way it does (byte-wise search for the magic word, 24 bytes of
 * header, channel, data) and skip inputs with an event longer than the bytes left. */
static int lengths_fit(const uint8_t *d, size_t n)
{
    uint32_t magic = 0;
    for (size_t i = 0; i < n;) {
        magic = magic << 8 | d[i++];
        if (magic != 0xEDA1DA01u) continue;
        if (n - i < 24) return 1; /* a short header: the reader stops there */
        int32_t ch = (int32_t)be32(d + i + 16), len = (int32_t)be32(d + i + 20);
        i += 24;
        if (ch < 0 || len < 0 || (size_t)ch + (size_t)len > n - i) return 0;
        i += (size_t)ch + (size_t)len, magic = 0;
    }
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!lengths_fit(data, size)) return 0;
    const char *path = fuzz_file(data, size);
    rb_replay_source src;
    int bad = -1;
    if (rb_replay_load_log(path, "CAR1.DRIVER_INPUT", &src, &bad, g_null ? g_null : stderr)) {
        FUZZ_CHECK(src.n == 0 && !src.s && bad >= 0);
        return 0;
    }
    FUZZ_CHECK(src.n > 0 && bad >= 0 && !src.is_csv);
    for (int i = 0; i < src.n; i++) {
        const rb_replay_sample *q = &src.s[i];
        FUZZ_CHECK(isfinite(q->t) && isfinite(q->steer) && isfinite(q->throttle) &&
                   isfinite(q->brake));
    }
    rb_replay_opts o = rb_replay_opts_default();
    FUZZ_CHECK(rb_replay_pass_length(&src, &o) == src.n);
    rb_replay_source_free(&src);
    return 0;
}
