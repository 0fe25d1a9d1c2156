/* rb_msgcheck.h: decoders for the rtbush types that carry strings, safe on any bytes.
 *
 * lcm 1.3.1's generated decoders read a string as an int32 length (counting its NUL) and then
 * malloc that length before checking that the bytes are there (one datagram: up to 2 GiB per
 * string; a negative length goes to malloc as a huge size_t), and they never check that the
 * string ends with its NUL (a later strlen reads past the allocation). These functions first
 * walk the wire layout (the 8-byte fingerprint, then the fields big-endian, as in the generated
 * rtbush_<type>.c) without allocating, and call the generated _decode only when it fits:
 *   - every string's length is >= 1, fits in the bytes left, and its last byte is 0;
 *   - bushing_loads_t: n >= 0, and the n strings and n * (6 + 3 + 3 + 1) doubles fit.
 * The types without strings (driver_input_t, vehicle_state_t, timing_t, signed_driver_input_t)
 * need none of this: their generated decoders check the size before reading and allocate
 * nothing.
 *
 * Return values, for every function here: the encoded length (bytes read from buf, <= size), or
 * one of the negative RB_MSGCHECK_* codes. Bytes after the encoded message are not read, as with
 * the generated decoders: a caller that wants the exact size compares the result with size.
 * On a rejection *m is all zero and nothing is allocated (no _decode_cleanup needed); on success
 * free it with the generated rtbush_<type>_decode_cleanup. A string may still hold a NUL before
 * its last byte (it then reads shorter); it never reads past its allocation.
 */
#ifndef RB_MSGCHECK_H
#define RB_MSGCHECK_H

#include "rtbush_bushing_loads_t.h"
#include "rtbush_signed_sim_control_t.h"
#include "rtbush_sim_control_t.h"
#include "rtbush_sim_status_t.h"

#ifdef __cplusplus
extern "C" {
#endif

enum rb_msgcheck_error {
    RB_MSGCHECK_TRUNCATED = -1,   /* shorter than its fields (a string or array past the end) */
    RB_MSGCHECK_FINGERPRINT = -2, /* another type's fingerprint */
    RB_MSGCHECK_BAD_STRING = -3,  /* a string length < 1, or a string's last byte not 0 */
    RB_MSGCHECK_BAD_COUNT = -4,   /* bushing_loads_t: n < 0 */
};
/* "truncated", "fingerprint", "bad string", "bad count"; "?" for anything else */
const char *rb_msgcheck_error_name(int code);

/* Walk only: the encoded length, or RB_MSGCHECK_*. Reads nothing past buf[size - 1]. */
int rtbush_sim_status_t_check(const void *buf, int size);
int rtbush_bushing_loads_t_check(const void *buf, int size);
int rtbush_sim_control_t_check(const void *buf, int size);
int rtbush_signed_sim_control_t_check(const void *buf, int size);

/* Check, then the generated decoder: rtbush_<type>_decode(buf, 0, size, m) on bytes that pass. */
int rtbush_sim_status_t_decode_checked(const void *buf, int size, rtbush_sim_status_t *m);
int rtbush_bushing_loads_t_decode_checked(const void *buf, int size, rtbush_bushing_loads_t *m);
int rtbush_sim_control_t_decode_checked(const void *buf, int size, rtbush_sim_control_t *m);
/* The envelope only (no MAC is checked here: rb_auth_verify_sim_control does that first). */
int rtbush_signed_sim_control_t_decode_checked(const void *buf, int size,
                                               rtbush_signed_sim_control_t *m);

#ifdef __cplusplus
}
#endif
#endif
