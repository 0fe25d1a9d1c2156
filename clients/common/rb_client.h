/* rb_client.h: option values the client programs share (clients/common, header only), for their
 * rb_opt tables (server/base/rb_opt.h).
 *
 * --prefix P: the channel prefix, the same in every tool (default "CAR1.", the server's). The
 * empty prefix is allowed (channels without one); at most RB_CLIENT_PREFIX_MAX characters, so that
 * "<prefix>VEHICLE_STATE" fits every channel buffer. */
#ifndef RB_CLIENT_H
#define RB_CLIENT_H

#include <stddef.h>
#include <stdio.h>
#include <string.h>

#define RB_CLIENT_DEFAULT_PREFIX "CAR1."
#define RB_CLIENT_PREFIX_MAX     100

/* RB_CALL("prefix", 0, &prefix, "P", "...", rb_client_prefix): *(const char **)dest = v */
static inline int rb_client_prefix(const char *v, void *dest, char *err, size_t n)
{
    if (strlen(v) > RB_CLIENT_PREFIX_MAX) {
        snprintf(err, n, "a prefix of at most %d characters", RB_CLIENT_PREFIX_MAX);
        return -1;
    }
    *(const char **)dest = v;
    return 0;
}

#endif
