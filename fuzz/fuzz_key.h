/* fuzz_key.h: the fixed key of fuzz_msgs and of its signed seeds (make_seeds.c), as a key file
 * for rb_auth_verifier_open / rb_auth_signer_open (which read keys only from files). */
#ifndef RB_FUZZ_KEY_H
#define RB_FUZZ_KEY_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* 32 bytes, 00 01 02 ... 1f: not a secret, only the same in the seeds and the target */
#define FUZZ_KEY_HEX "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f"
/* The envelopes' clock: the seeds are signed at this utime and verified at it (max_age 1 s). */
#define FUZZ_NOW_US     INT64_C(1700000000000000)
#define FUZZ_SENDER     INT64_C(0x0123456789abcdef)
#define FUZZ_CH_INPUT   "FUZZ.DRIVER_INPUT"
#define FUZZ_CH_CONTROL "FUZZ.SIM_CONTROL"

/* Write the key to a new file (mkstemp: mode 0600, owned by this user) and put its path in
 * path[cap]; the caller unlinks it once the key is loaded. Aborts on failure. */
static inline void fuzz_key_file(char *path, size_t cap)
{
    const char *dir = getenv("TMPDIR");
    snprintf(path, cap, "%s/rb_fuzz_key_XXXXXX", dir && *dir ? dir : "/tmp");
    int fd = mkstemp(path);
    size_t n = strlen(FUZZ_KEY_HEX);
    if (fd < 0 || write(fd, FUZZ_KEY_HEX, n) != (ssize_t)n || close(fd)) {
        fprintf(stderr, "fuzz_key_file: cannot write %s\n", path);
        abort();
    }
}

#endif
