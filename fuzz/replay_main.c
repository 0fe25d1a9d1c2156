/* replay_main.c: the main of a fuzz target in a normal build (no libFuzzer): runs
 * LLVMFuzzerTestOneInput once per file, for every file named on the command line and every
 * regular file in every directory named there (not recursive; missing directories are skipped,
 * so an empty fuzz/regress/<target>/ need not exist). Exits 0 when every input ran (a crash or
 * a broken invariant aborts first), 1 on a usage error or an unreadable input, and 1 when no
 * input was found at all (a corpus that went missing is a failure, not a pass).
 *
 *   fuzz_<target>_replay [-v] DIR|FILE...
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

static int g_verbose;

static int run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return fprintf(stderr, "%s: cannot open\n", path), -1;
    size_t cap = 4096, n = 0;
    uint8_t *buf = malloc(cap);
    for (;;) {
        if (!buf) return fclose(f), fprintf(stderr, "%s: out of memory\n", path), -1;
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap) break;
        uint8_t *nb = realloc(buf, cap *= 2);
        if (!nb) free(buf);
        buf = nb;
    }
    int err = ferror(f);
    fclose(f);
    if (err) return free(buf), fprintf(stderr, "%s: read error\n", path), -1;
    if (g_verbose) fprintf(stderr, "%s (%zu bytes)\n", path, n);
    /* an exact-size copy, so that ASan sees reads past the input's end */
    uint8_t *exact = malloc(n ? n : 1);
    if (!exact) return free(buf), fprintf(stderr, "%s: out of memory\n", path), -1;
    memcpy(exact, buf, n);
    free(buf);
    LLVMFuzzerTestOneInput(exact, n);
    free(exact);
    return 0;
}

static int cmp_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every regular file of dir, in name order (reproducible). Returns the count, or -1. */
static int run_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    char **names = NULL;
    int n = 0, cap = 0, rc = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue; /* ., .., .gitkeep */
        if (n == cap) {
            char **nn = realloc(names, sizeof *names * (size_t)(cap = cap ? 2 * cap : 64));
            if (!nn) break;
            names = nn;
        }
        size_t len = strlen(dir) + strlen(e->d_name) + 2;
        names[n] = malloc(len);
        if (!names[n]) break;
        snprintf(names[n], len, "%s/%s", dir, e->d_name);
        n++;
    }
    closedir(d);
    if (n) qsort(names, (size_t)n, sizeof *names, cmp_names);
    int ran = 0;
    for (int i = 0; i < n; i++) {
        struct stat st;
        if (!rc && stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
            if (run_file(names[i]))
                rc = -1;
            else
                ran++;
        }
        free(names[i]);
    }
    free(names);
    return rc ? -1 : ran;
}

int main(int argc, char **argv)
{
    if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
    int total = 0, first = 1;
    if (argc > 1 && !strcmp(argv[1], "-v")) g_verbose = 1, first = 2;
    if (argc <= first) return fprintf(stderr, "usage: %s [-v] DIR|FILE...\n", argv[0]), 1;
    for (int i = first; i < argc; i++) {
        struct stat st;
        int n;
        if (stat(argv[i], &st) == 0 && S_ISDIR(st.st_mode))
            n = run_dir(argv[i]);
        else if (stat(argv[i], &st) == 0)
            n = run_file(argv[i]) ? -1 : 1;
        else
            n = 0; /* a regression folder not made yet */
        if (n < 0) return 1;
        printf("%s: %d inputs\n", argv[i], n);
        total += n;
    }
    if (!total) return fprintf(stderr, "%s: no inputs found\n", argv[0]), 1;
    printf("%s: %d inputs ran, no crash, no broken invariant\n", argv[0], total);
    return 0;
}
