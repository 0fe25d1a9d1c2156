/* rb_auth.h: authenticated control (docs/security.md): a shared key file, HMAC-SHA-256 from
 * libsodium and a per-sender replay window over DRIVER_INPUT and SIM_CONTROL.
 *
 * Off by default. With a key the two input channels carry signed envelopes
 * (msgs/rtbush/signed_driver_input_t.lcm, signed_sim_control_t.lcm): the inner message as its
 * own type, the signer's wall-clock utime, a sender id (random per signer process) and a counter
 * (1, 2, ... per signer), then a 32-byte MAC over the channel name, a zero byte and every encoded
 * byte before the MAC. One implementation for every program: the clients sign with
 * rb_auth_publish_* (a NULL signer publishes the plain type), the server verifies with
 * rb_auth_verify_*.
 *
 * Verification, in this order (the first failure is the reason; nothing but the counters
 * changes on a rejection):
 *   UNSIGNED   the plain type (driver_input_t on DRIVER_INPUT, sim_control_t on SIM_CONTROL)
 *   WRONG_TYPE any other fingerprint
 *   TRUNCATED  the envelope's fingerprint but not its size (or a bad inner string)
 *   BAD_MAC    the MAC does not match (another key, a changed byte, another channel); compared
 *              in constant time before anything else is read
 *   MALFORMED  sender 0 or a counter <= 0 (no signer makes them)
 *   STALE      |utime - now| > max_age: an old recording or clocks further apart than that
 *   REPLAY     the counter was seen from this sender, or is 64 or more below its highest
 *   SENDERS_FULL  a new sender while all RB_AUTH_SENDERS slots hold senders heard within
 *              max_age
 * A slot is reused only when its sender's newest utime is older than max_age; every message it
 * accepted is then stale, so eviction never reopens a replay. What is left: after a server
 * restart (the windows are lost) a message recorded in the last max_age can be replayed once.
 *
 * The key file: 64 hexadecimal digits (32 bytes) and an optional newline; a regular file owned
 * by the user running the program with no group or other permission (mode 0600 or 0400).
 * rtbush-keygen FILE writes one.
 *
 * No allocation in rb_auth_verify_driver_input or in signing (publishing goes through
 * lcm_publish, whose provider may copy). rb_auth_verify_sim_control decodes the argument string
 * (the generated decoder allocates it; the caller frees it with
 * rtbush_sim_control_t_decode_cleanup).
 */
#ifndef RB_AUTH_H
#define RB_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include <lcm/lcm.h>
#include <sodium/crypto_auth_hmacsha256.h>

#include "rb_base.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_control_t.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RB_AUTH_KEY_BYTES 32 /* HMAC-SHA-256 key */
#define RB_AUTH_MAC_BYTES 32
#define RB_AUTH_WINDOW    64  /* counters remembered per sender (a 64-bit bitmap) */
#define RB_AUTH_SENDERS   16  /* senders remembered at once */
#define RB_AUTH_MAX_AGE_S 1.0 /* default auth.max_age_s */

typedef struct rb_auth_key {
    uint8_t bytes[RB_AUTH_KEY_BYTES];
} rb_auth_key;

/* Read a key file (format and permissions above). 0, or -1 with err naming the file and what is
 * wrong (file:1:col for a bad digit). Initialises libsodium. */
int rb_auth_key_load(const char *path, rb_auth_key *key, rb_error *err);
/* Write a new random key to path (created with mode 0600; an existing file is refused). */
int rb_auth_key_generate(const char *path, rb_error *err);
void rb_auth_key_wipe(rb_auth_key *key);

/* HMAC-SHA-256 of channel, one zero byte, data[0..n). */
void rb_auth_mac(const rb_auth_key *key, const char *channel, const void *data, size_t n,
                 uint8_t mac[RB_AUTH_MAC_BYTES]);

/* The wall clock the envelopes carry (CLOCK_REALTIME, us). */
int64_t rb_auth_now_us(void);

/* ---- signing (clients) ---------------------------------------------------------------------- */

typedef struct rb_auth_signer {
    rb_auth_key key;
    crypto_auth_hmacsha256_state keyed; /* HMAC state after the key block, copied per message */
    int64_t sender;                     /* random, non-zero, drawn at open */
    int64_t counter;                    /* the last counter used (0 before the first) */
} rb_auth_signer;

/* Load the key and draw a sender id. 0, or -1 with err. */
int rb_auth_signer_open(rb_auth_signer *s, const char *key_path, rb_error *err);
void rb_auth_signer_close(rb_auth_signer *s);
/* Encode m as a signed envelope for channel into buf (cap bytes), stamped utime_us (the signer's
 * CLOCK_REALTIME, rb_auth_now_us). The length, or -1 when buf is too small. Each call uses the
 * next counter. */
int rb_auth_sign_driver_input(rb_auth_signer *s, const char *channel,
                              const rtbush_driver_input_t *m, int64_t utime_us, void *buf, int cap);
int rb_auth_sign_sim_control(rb_auth_signer *s, const char *channel, const rtbush_sim_control_t *m,
                             int64_t utime_us, void *buf, int cap);
/* Publish m on channel: signed (stamped now) with s, the plain type when s is NULL. 0 or -1. */
int rb_auth_publish_driver_input(lcm_t *lcm, const char *channel, const rtbush_driver_input_t *m,
                                 rb_auth_signer *s);
int rb_auth_publish_sim_control(lcm_t *lcm, const char *channel, const rtbush_sim_control_t *m,
                                rb_auth_signer *s);

/* ---- verification (server) ------------------------------------------------------------------ */

enum rb_auth_reason {
    RB_AUTH_OK = 0,
    RB_AUTH_UNSIGNED,
    RB_AUTH_WRONG_TYPE,
    RB_AUTH_TRUNCATED,
    RB_AUTH_BAD_MAC,
    RB_AUTH_MALFORMED,
    RB_AUTH_STALE,
    RB_AUTH_REPLAY,
    RB_AUTH_SENDERS_FULL,
    RB_AUTH_NREASON
};
const char *rb_auth_reason_name(int reason); /* "ok", "unsigned", ... */

typedef struct rb_auth_sender {
    int64_t id;           /* 0: free slot */
    int64_t top;          /* highest counter accepted */
    uint64_t seen;        /* bit i: counter top - i accepted */
    int64_t newest_utime; /* newest envelope utime accepted (us) */
} rb_auth_sender;

typedef struct rb_auth_verifier {
    rb_auth_key key;
    crypto_auth_hmacsha256_state keyed; /* HMAC state after the key block, copied per message */
    int64_t max_age_us;
    rb_auth_sender sender[RB_AUTH_SENDERS];
    int64_t accepted;
    int64_t rejected[RB_AUTH_NREASON]; /* by reason ([0] unused) */
    int64_t last_sender;               /* sender of the last envelope with a good MAC */
} rb_auth_verifier;

/* Load the key; max_age_s > 0. 0, or -1 with err. */
int rb_auth_verifier_open(rb_auth_verifier *v, const char *key_path, double max_age_s,
                          rb_error *err);
void rb_auth_verifier_close(rb_auth_verifier *v);
/* Verify an envelope received on channel at now_us (CLOCK_REALTIME); on RB_AUTH_OK the inner
 * input is in *m and the sender's window has moved. Counted in v either way. */
int rb_auth_verify_driver_input(rb_auth_verifier *v, const char *channel, const void *data,
                                uint32_t n, int64_t now_us, rtbush_driver_input_t *m);
/* The same for SIM_CONTROL; on RB_AUTH_OK *m holds a NUL-terminated argument the caller frees
 * (rtbush_sim_control_t_decode_cleanup). */
int rb_auth_verify_sim_control(rb_auth_verifier *v, const char *channel, const void *data,
                               uint32_t n, int64_t now_us, rtbush_sim_control_t *m);

#ifdef __cplusplus
}
#endif
#endif
