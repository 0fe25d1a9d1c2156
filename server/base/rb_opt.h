/* rb_opt.h: the one command-line vocabulary of every rtbush program (server/base).
 *
 * A program describes its options in a table and calls rb_opt_parse once. The conventions it
 * gives every tool (docs/cli.md):
 *   - GNU long options through getopt_long: `--opt value` and `--opt=value`, short letters where
 *     the table gives one, options and positional arguments in any order, `--` ends the options.
 *     Long names are taken whole: a prefix is refused with the name it would have meant (so
 *     `--speed` never silently means `--speed-kmh`).
 *   - `-h`/`--help` (usage, options, text; exit 0) and `--version` (program, version, git
 *     commit; exit 0) in every program, added by the parser.
 *   - Every value checked where it is parsed: numbers finite and within the table's bounds,
 *     choices spelled out; a bad one names the option, the value and what was expected.
 *   - Exit status: 0 success, 1 the work failed (a file unreadable, a server gone, a disk full),
 *     2 a usage error (unknown option, bad or missing value, wrong number of arguments),
 *     3 the input was damaged but what could be read was processed (log tools). */
#ifndef RB_OPT_H
#define RB_OPT_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { RB_EXIT_OK = 0, RB_EXIT_FAIL = 1, RB_EXIT_USAGE = 2, RB_EXIT_DAMAGED = 3 };

typedef enum rb_opt_kind {
    RB_OPT_FLAG,   /* no value: *(int *)dest = 1 */
    RB_OPT_STRING, /* *(const char **)dest = the value (points into argv) */
    RB_OPT_INT,    /* an integer within [min, max] into *(int *)dest */
    RB_OPT_INT64,  /* an integer within [min, max] into *(long long *)dest */
    RB_OPT_DOUBLE, /* a finite number within [min, max] into *(double *)dest */
    RB_OPT_CHOICE, /* one of choices[] (NULL-terminated): its index into *(int *)dest */
    RB_OPT_FN,     /* fn(value, dest, err, errn): 0, or -1 with the reason in err */
} rb_opt_kind;

/* flags */
#define RB_OPT_ABOVE_MIN 1u /* numbers: value > min rather than >= min */
#define RB_OPT_AUTO      2u /* RB_OPT_INT: the word "auto" is accepted and stored as 0 */
#define RB_OPT_OPTIONAL  4u /* RB_OPT_FN: the value is optional (--opt or --opt=value; fn gets
                               NULL without one) */

typedef struct rb_opt {
    const char *name; /* long name without "--"; NULL ends the table */
    int key;          /* short option letter, or 0 */
    rb_opt_kind kind;
    void *dest;
    const char *arg;  /* the value's name in --help ("S", "FILE"); NULL for FLAG */
    const char *help; /* one line for --help */
    double min, max;  /* numbers: bounds (min = max = 0: any finite value) */
    const char *const *choices;                                     /* RB_OPT_CHOICE */
    int (*fn)(const char *value, void *dest, char *err, size_t errn); /* RB_OPT_FN */
    unsigned flags;
} rb_opt;

/* Table entries (designated initializers, so -Wextra is content). n: long name, k: letter or 0,
 * d: destination, a: the value's name in --help, h: help line. */
#define RB_FLAG(n, k, d, h) {.name = (n), .key = (k), .kind = RB_OPT_FLAG, .dest = (d), .help = (h)}
#define RB_STR(n, k, d, a, h)                                                                      \
    {.name = (n), .key = (k), .kind = RB_OPT_STRING, .dest = (d), .arg = (a), .help = (h)}
/* integers within [lo, hi] into an int / a long long */
#define RB_INT(n, k, d, a, h, lo, hi)                                                              \
    {.name = (n), .key = (k), .kind = RB_OPT_INT, .dest = (d), .arg = (a), .help = (h),            \
     .min = (lo), .max = (hi)}
#define RB_INT64(n, k, d, a, h, lo, hi)                                                            \
    {.name = (n), .key = (k), .kind = RB_OPT_INT64, .dest = (d), .arg = (a), .help = (h),          \
     .min = (lo), .max = (hi)}
/* "auto" (stored as 0) or an integer within [lo, hi] */
#define RB_INT_AUTO(n, k, d, a, h, lo, hi)                                                         \
    {.name = (n), .key = (k), .kind = RB_OPT_INT, .dest = (d), .arg = (a), .help = (h),            \
     .min = (lo), .max = (hi), .flags = RB_OPT_AUTO}
/* a finite number within [lo, hi]; RB_POSNUM: within (0, hi] */
#define RB_NUM(n, k, d, a, h, lo, hi)                                                              \
    {.name = (n), .key = (k), .kind = RB_OPT_DOUBLE, .dest = (d), .arg = (a), .help = (h),         \
     .min = (lo), .max = (hi)}
#define RB_POSNUM(n, k, d, a, h, hi)                                                               \
    {.name = (n), .key = (k), .kind = RB_OPT_DOUBLE, .dest = (d), .arg = (a), .help = (h),         \
     .min = 0, .max = (hi), .flags = RB_OPT_ABOVE_MIN}
#define RB_CHOICE(n, k, d, a, h, list)                                                             \
    {.name = (n), .key = (k), .kind = RB_OPT_CHOICE, .dest = (d), .arg = (a), .help = (h),         \
     .choices = (list)}
#define RB_CALL(n, k, d, a, h, f)                                                                  \
    {.name = (n), .key = (k), .kind = RB_OPT_FN, .dest = (d), .arg = (a), .help = (h), .fn = (f)}
#define RB_OPT_END {.name = NULL}

typedef struct rb_opt_prog {
    const char *name;   /* program name in messages ("rtbush-run") */
    const char *usage;  /* after the name in the usage line ("[options] SCENARIO.yaml") */
    const char *about;  /* --help text before the options (may be NULL) */
    const char *footer; /* --help text after the options (may be NULL) */
    int min_pos;        /* positional arguments required */
    int max_pos;        /* allowed; -1: any number */
    FILE *out, *err;    /* --help/--version and errors; NULL: stdout, stderr */
} rb_opt_prog;

enum { RB_OPT_DONE = -1, RB_OPT_USAGE = -2 };

/* Parse argv against opts. Returns the index of the first positional argument (getopt_long
 * moves them to the end of argv), RB_OPT_DONE after --help or --version was printed, or
 * RB_OPT_USAGE after a usage error was printed (naming the option and value, then "try
 * '<prog> --help'"). A program returns RB_OPT_EXIT(k) for k < 0. */
int rb_opt_parse(const rb_opt_prog *p, const rb_opt *opts, int argc, char **argv);
#define RB_OPT_EXIT(k) ((k) == RB_OPT_DONE ? RB_EXIT_OK : RB_EXIT_USAGE)

/* Print "<prog>: <message>\ntry '<prog> --help'\n" to p's error stream; returns RB_OPT_USAGE
 * (for checks a program makes after parsing, e.g. two options that exclude each other). */
int rb_opt_usage_error(const rb_opt_prog *p, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* The build's version and git commit ("0.1.0", "1a2b3c4d5e6f" or "...-dirty" or "unknown"). */
const char *rb_version(void);
const char *rb_git_commit(void);

#ifdef __cplusplus
}
#endif
#endif
