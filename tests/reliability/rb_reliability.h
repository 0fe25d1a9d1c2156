/* rb_reliability.h: small helpers shared by the load tools of tests/reliability (rb_flood,
 * rb_soak): the monotonic clock, a paced sleep, the resident memory of a process, a seeded
 * random generator, and the datagrams the kernel dropped at a process's UDP sockets.
 * Header-only (static). */
#ifndef RB_RELIABILITY_H
#define RB_RELIABILITY_H

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static inline int64_t rel_now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static inline void rel_sleep_until(int64_t t_ns)
{
    struct timespec t = {(time_t)(t_ns / 1000000000), (long)(t_ns % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL) == EINTR) {
    }
}

/* VmRSS of a process (kB) from /proc/PID/status, -1 when it cannot be read (gone). */
static inline long rel_rss_kb(long pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%ld/status", pid);
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    long kb = -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6)) {
            sscanf(line + 6, "%ld", &kb);
            break;
        }
    fclose(f);
    return kb;
}

/* Datagrams the kernel dropped at the UDP sockets of process pid (a full receive buffer): the
 * "drops" column of /proc/net/udp for the socket inodes among /proc/PID/fd. -1 if unreadable. */
static inline long long rel_socket_drops(long pid)
{
    char path[64], link[64], line[512];
    unsigned long inodes[64];
    int n = 0;
    for (int fd = 0; fd < 256 && n < 64; fd++) {
        snprintf(path, sizeof path, "/proc/%ld/fd/%d", pid, fd);
        ssize_t k = readlink(path, link, sizeof link - 1);
        if (k <= 0) continue;
        link[k] = 0;
        if (sscanf(link, "socket:[%lu]", &inodes[n]) == 1) n++;
    }
    snprintf(path, sizeof path, "/proc/%ld/net/udp", pid);
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    long long drops = 0;
    while (fgets(line, sizeof line, f)) {
        unsigned long inode;
        long long d;
        /* sl local rem st tx:rx tr:when retrnsmt uid timeout inode ref pointer drops */
        if (sscanf(line, "%*s %*s %*s %*s %*s %*s %*s %*s %*s %lu %*s %*s %lld", &inode, &d) != 2)
            continue;
        for (int i = 0; i < n; i++)
            if (inodes[i] == inode) drops += d;
    }
    fclose(f);
    return drops;
}

/* xorshift64*: reproducible from --seed */
static inline uint64_t rel_rand(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12, x ^= x << 25, x ^= x >> 27;
    *s = x;
    return x * 2685821657736338717ULL;
}
static inline double rel_uniform(uint64_t *s) /* [0, 1) */
{
    return (double)(rel_rand(s) >> 11) * (1.0 / 9007199254740992.0);
}

#endif
