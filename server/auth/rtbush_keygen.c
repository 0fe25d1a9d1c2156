/* rtbush_keygen.c: rtbush-keygen FILE writes a new random key for authenticated control. */
#include <stdio.h>

#include "rb_auth.h"
#include "rb_opt.h"

int main(int argc, char **argv)
{
    static const rb_opt opts[] = {RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "rtbush-keygen",
        .usage = "FILE",
        .about = "Writes a new random 32-byte key (64 hexadecimal digits) to FILE with mode 0600,\n"
                 "for rtbush-server --key FILE (auth.key_file) and the clients' --key FILE.\n"
                 "An existing FILE is never overwritten. docs/security.md says how to share it.",
        .footer = "Exit status: 0 the key was written, 1 it could not be (FILE exists, cannot be "
                  "created or written), 2 bad options.",
        .min_pos = 1,
        .max_pos = 1};
    int k = rb_opt_parse(&prog, opts, argc, argv);
    if (k < 0) return RB_OPT_EXIT(k);
    const char *path = argv[k];
    rb_error e;
    char b[900];
    if (rb_auth_key_generate(path, &e)) {
        fprintf(stderr, "rtbush-keygen: %s\n", rb_error_str(&e, b, sizeof b));
        return RB_EXIT_FAIL;
    }
    fprintf(stderr, "rtbush-keygen: wrote %s (mode 0600)\n", path);
    return RB_EXIT_OK;
}
