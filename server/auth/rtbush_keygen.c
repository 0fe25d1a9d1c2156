/* rtbush_keygen.c: rtbush-keygen FILE writes a new random key for authenticated control. */
#include <stdio.h>
#include <string.h>

#include "rb_auth.h"

int main(int argc, char **argv)
{
    if (argc == 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))) {
        printf("usage: rtbush-keygen FILE\n"
               "Writes a new random 32-byte key (64 hexadecimal digits) to FILE with mode 0600,\n"
               "for rtbush-server --key FILE (auth.key_file) and the clients' --key FILE.\n"
               "An existing FILE is never overwritten. docs/security.md says how to share it.\n");
        return 0;
    }
    if (argc != 2 || argv[1][0] == '-') {
        fprintf(stderr, "usage: rtbush-keygen FILE (see --help)\n");
        return 2;
    }
    rb_error e;
    char b[900];
    if (rb_auth_key_generate(argv[1], &e)) {
        fprintf(stderr, "rtbush-keygen: %s\n", rb_error_str(&e, b, sizeof b));
        return 1;
    }
    fprintf(stderr, "rtbush-keygen: wrote %s (mode 0600)\n", argv[1]);
    return 0;
}
