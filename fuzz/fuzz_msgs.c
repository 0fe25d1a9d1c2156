/* fuzz_msgs.c: the checked decoders of the types with strings (msgs/rb_msgcheck.h) and the two
 * envelope verifiers (server/auth/rb_auth.h) on any bytes.
 *
 * The input is one message. It goes, as it is, to:
 *   rtbush_{sim_status,bushing_loads,sim_control,signed_sim_control}_t_decode_checked
 *   rb_auth_verify_driver_input on FUZZ.DRIVER_INPUT and rb_auth_verify_sim_control on
 *   FUZZ.SIM_CONTROL, with the fixed key of fuzz_key.h, at FUZZ_NOW_US
 * and, so that the fuzzer gets past the MAC without forging it, once more to each verifier with
 * its last 32 bytes replaced by the right MAC for that channel (the "re-signed" copy). Each
 * verification starts from the same fresh verifier (no replay window carried between inputs).
 *
 * Invariants: a checked decoder returns what its _check walk returns; on success that is at most
 * the input's size, every string is non-NULL and terminated within its allocation, n >= 0, and
 * re-encoding the message gives the input's first bytes back (exactly, when no string holds an
 * inner NUL); on a rejection the message is all zero. A verifier returns one reason and counts
 * it once; an accepted SIM_CONTROL envelope passes the checked walk with the exact size; the
 * re-signed copy never fails its MAC, and it is rejected as truncated exactly when the checked
 * walk does not end at its size.
 *
 * Found by this target (fixed): after a good MAC, rb_auth_verify_sim_control decoded the
 * envelope with lcm's generated decoder, which mallocs the argument's length unchecked and
 * crashed the server on a negative one (a key holder's datagram); auth.c now uses
 * rtbush_signed_sim_control_t_decode_checked.
 */
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_key.h"
#include "fuzz_util.h"
#include "rb_auth.h"
#include "rb_msgcheck.h"

enum { MAX_SIZE = 1 << 16 };

static rb_auth_verifier g_fresh; /* the key loaded, no sender seen */
static uint8_t g_copy[MAX_SIZE];
static uint8_t g_enc[MAX_SIZE];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    char path[512];
    fuzz_key_file(path, sizeof path);
    rb_error e;
    int r = rb_auth_verifier_open(&g_fresh, path, 1.0, &e);
    unlink(path);
    FUZZ_CHECK(r == 0);
    return 0;
}

static int all_zero(const void *p, size_t n)
{
    const uint8_t *b = p;
    for (size_t i = 0; i < n; i++)
        if (b[i]) return 0;
    return 1;
}

/* The string's bytes up to its NUL, all inside the allocation (ASan sees a read past it). */
static size_t check_string(const char *s)
{
    FUZZ_CHECK(s != NULL);
    return strlen(s);
}

/* Re-encoding gives the input's first len bytes when no string had an inner NUL (inner: the
 * re-encoding is shorter, and then only its size is compared). */
#define CHECK_REENCODES(T, m, data, len)                                                           \
    do {                                                                                           \
        int n_ = T##_encoded_size(m);                                                              \
        FUZZ_CHECK(n_ <= (len));                                                                   \
        if (n_ == (len)) {                                                                         \
            FUZZ_CHECK(T##_encode(g_enc, 0, (int)sizeof g_enc, m) == n_);                          \
            FUZZ_CHECK(!memcmp(g_enc, (data), (size_t)n_));                                        \
        }                                                                                          \
    } while (0)

/* The decoded-or-zero contract, common to the four types. */
#define CHECK_RESULT(T, m, r, data, size)                                                          \
    do {                                                                                           \
        FUZZ_CHECK((r) == T##_check((data), (size)));                                              \
        if ((r) < 0) {                                                                             \
            FUZZ_CHECK((r) >= RB_MSGCHECK_BAD_COUNT);                                              \
            FUZZ_CHECK(all_zero((m), sizeof *(m)));                                                \
        } else {                                                                                   \
            FUZZ_CHECK((r) <= (size));                                                             \
        }                                                                                          \
    } while (0)

static void decoders(const uint8_t *data, int size)
{
    rtbush_sim_status_t st;
    int r = rtbush_sim_status_t_decode_checked(data, size, &st);
    CHECK_RESULT(rtbush_sim_status_t, &st, r, data, size);
    if (r >= 0) {
        check_string(st.model), check_string(st.variant), check_string(st.scenario);
        check_string(st.message);
        CHECK_REENCODES(rtbush_sim_status_t, &st, data, r);
        rtbush_sim_status_t_decode_cleanup(&st);
    }

    rtbush_bushing_loads_t bl;
    r = rtbush_bushing_loads_t_decode_checked(data, size, &bl);
    CHECK_RESULT(rtbush_bushing_loads_t, &bl, r, data, size);
    if (r >= 0) {
        FUZZ_CHECK(bl.n >= 0);
        double sum = 0; /* every value read: ASan checks each array's extent */
        for (int i = 0; i < bl.n; i++) {
            check_string(bl.name[i]);
            for (int j = 0; j < 6; j++)
                sum += bl.deformation[i][j];
            for (int j = 0; j < 3; j++)
                sum += bl.force[i][j] + bl.moment[i][j];
            sum += bl.peak_force[i];
        }
        (void)sum;
        CHECK_REENCODES(rtbush_bushing_loads_t, &bl, data, r);
        rtbush_bushing_loads_t_decode_cleanup(&bl);
    }

    rtbush_sim_control_t sc;
    r = rtbush_sim_control_t_decode_checked(data, size, &sc);
    CHECK_RESULT(rtbush_sim_control_t, &sc, r, data, size);
    if (r >= 0) {
        check_string(sc.argument);
        CHECK_REENCODES(rtbush_sim_control_t, &sc, data, r);
        rtbush_sim_control_t_decode_cleanup(&sc);
    }

    rtbush_signed_sim_control_t ssc;
    r = rtbush_signed_sim_control_t_decode_checked(data, size, &ssc);
    CHECK_RESULT(rtbush_signed_sim_control_t, &ssc, r, data, size);
    if (r >= 0) {
        check_string(ssc.control.argument);
        CHECK_REENCODES(rtbush_signed_sim_control_t, &ssc, data, r);
        rtbush_signed_sim_control_t_decode_cleanup(&ssc);
    }
}

static int64_t counted(const rb_auth_verifier *v)
{
    int64_t n = v->accepted;
    for (int i = 1; i < RB_AUTH_NREASON; i++) {
        FUZZ_CHECK(v->rejected[i] >= 0);
        n += v->rejected[i];
    }
    return n;
}

static int has_fingerprint(const uint8_t *p, int size, int64_t hash)
{
    if (size < 8) return 0;
    uint64_t h = 0;
    for (int i = 0; i < 8; i++)
        h = h << 8 | p[i];
    return (int64_t)h == hash;
}

/* Verify data as a DRIVER_INPUT envelope; resigned: its MAC was made right. */
static void verify_input(const uint8_t *data, int size, int resigned)
{
    rb_auth_verifier v = g_fresh;
    rtbush_driver_input_t m;
    memset(&m, 0, sizeof m);
    int r = rb_auth_verify_driver_input(&v, FUZZ_CH_INPUT, data, (uint32_t)size, FUZZ_NOW_US, &m);
    FUZZ_CHECK(r >= 0 && r < RB_AUTH_NREASON);
    FUZZ_CHECK(counted(&v) == 1);
    if (resigned) FUZZ_CHECK(r != RB_AUTH_BAD_MAC);
}

static void verify_control(const uint8_t *data, int size, int resigned)
{
    int signed_type = has_fingerprint(data, size, __rtbush_signed_sim_control_t_get_hash());
    int walk = rtbush_signed_sim_control_t_check(data, size);
    rb_auth_verifier v = g_fresh;
    rtbush_sim_control_t m;
    memset(&m, 0, sizeof m);
    int r = rb_auth_verify_sim_control(&v, FUZZ_CH_CONTROL, data, (uint32_t)size, FUZZ_NOW_US, &m);
    FUZZ_CHECK(r >= 0 && r < RB_AUTH_NREASON);
    FUZZ_CHECK(counted(&v) == 1);
    if (r == RB_AUTH_OK) {
        FUZZ_CHECK(walk == size);
        check_string(m.argument);
        rtbush_sim_control_t_decode_cleanup(&m);
    }
    if (resigned) {
        FUZZ_CHECK(r != RB_AUTH_BAD_MAC);
        if (signed_type) FUZZ_CHECK((r == RB_AUTH_TRUNCATED) == (walk != size));
    }
}

/* data with its last 32 bytes replaced by the MAC for channel (into g_copy) */
static const uint8_t *resign(const uint8_t *data, int size, const char *channel)
{
    memcpy(g_copy, data, (size_t)size);
    rb_auth_mac(&g_fresh.key, channel, g_copy, (size_t)size - RB_AUTH_MAC_BYTES,
                g_copy + size - RB_AUTH_MAC_BYTES);
    return g_copy;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > MAX_SIZE) return 0;
    int n = (int)size;
    decoders(data, n);
    verify_input(data, n, 0);
    verify_control(data, n, 0);
    if (n >= 8 + RB_AUTH_MAC_BYTES) {
        verify_input(resign(data, n, FUZZ_CH_INPUT), n, 1);
        verify_control(resign(data, n, FUZZ_CH_CONTROL), n, 1);
    }
    return 0;
}
