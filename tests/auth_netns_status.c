/* auth_netns_status.c: auth_netns_status URL PREFIX SECONDS prints one line per SIM_STATUS
 * received on <PREFIX>SIM_STATUS (state and every rejected_* counter) until a STOPPED one or
 * SECONDS pass; tests/test_auth_netns.sh reads the last line. Exit 0 when one arrived, else 1. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <lcm/lcm.h>

#include "rtbush_sim_status_t.h"

static int g_n, g_stopped;

static void on_status(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    rtbush_sim_status_t m;
    if (rtbush_sim_status_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    printf("state=%d unauthenticated=%lld replay=%lld stale=%lld fingerprint=%lld truncated=%lld "
           "sequence=%lld other=%lld message=%s\n",
           m.state, (long long)m.rejected_unauthenticated, (long long)m.rejected_replay,
           (long long)m.rejected_stale, (long long)m.rejected_fingerprint,
           (long long)m.rejected_truncated, (long long)m.rejected_sequence,
           (long long)m.rejected_other, m.message);
    fflush(stdout);
    g_n++;
    g_stopped |= m.state == RTBUSH_SIM_STATUS_T_STOPPED;
    rtbush_sim_status_t_decode_cleanup(&m);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: auth_netns_status URL PREFIX SECONDS\n");
        return 2;
    }
    lcm_t *lcm = lcm_create(argv[1]);
    if (!lcm) return fprintf(stderr, "auth_netns_status: cannot open %s\n", argv[1]), 2;
    char ch[256];
    snprintf(ch, sizeof ch, "%sSIM_STATUS", argv[2]);
    lcm_subscribe(lcm, ch, on_status, NULL);
    time_t end = time(NULL) + atoi(argv[3]);
    while (!g_stopped && time(NULL) < end)
        lcm_handle_timeout(lcm, 100);
    lcm_destroy(lcm);
    return g_n > 0 ? 0 : 1;
}
