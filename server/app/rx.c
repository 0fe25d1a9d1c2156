/* rx.c: LCM reception on its own thread into a single-producer single-consumer ring (rb_rx.h). */
#define _GNU_SOURCE
#include "rb_rx.h"

#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

enum { RX_MAXCHAN = 8 };

struct rb_rx {
    lcm_t *lcm;
    int nchan;
    lcm_subscription_t *sub[RX_MAXCHAN];
    rb_rx_direct_fn direct[RX_MAXCHAN];
    void *direct_user;
    int slots, slot_bytes;
    rb_rx_msg *msg;          /* (slots) */
    uint8_t *bytes;          /* (slots * slot_bytes) */
    _Atomic uint64_t head;   /* written by the receiver: messages put */
    _Atomic uint64_t tail;   /* written by the consumer: messages taken */
    _Atomic int64_t dropped;
    _Atomic int stop;
    pthread_t thread;
    int started;
};

/* A subscription's user data: the ring and the channel's index (nchan of them follow the
 * struct in its allocation). */
typedef struct rx_sub {
    rb_rx *rx;
    int chan;
} rx_sub;

static void on_message(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    rx_sub *u = user;
    rb_rx *rx = u->rx;
    if (rx->direct[u->chan]) { /* handled here, on the receiver thread */
        rx->direct[u->chan](rb, channel, rx->direct_user);
        return;
    }
    uint64_t head = atomic_load_explicit(&rx->head, memory_order_relaxed);
    uint64_t tail = atomic_load_explicit(&rx->tail, memory_order_acquire);
    if (head - tail >= (uint64_t)rx->slots) {
        atomic_fetch_add_explicit(&rx->dropped, 1, memory_order_relaxed);
        return;
    }
    size_t k = (size_t)(head % (uint64_t)rx->slots);
    rb_rx_msg *m = &rx->msg[k];
    uint8_t *dst = rx->bytes + k * (size_t)rx->slot_bytes;
    uint32_t n = rb->data_size < (uint32_t)rx->slot_bytes ? rb->data_size : (uint32_t)rx->slot_bytes;
    memcpy(dst, rb->data, n);
    m->chan = u->chan;
    m->size = n;
    m->recv_utime = rb->recv_utime;
    m->data = dst;
    atomic_store_explicit(&rx->head, head + 1, memory_order_release);
}

static void *receiver(void *arg)
{
    rb_rx *rx = arg;
    /* every CPU: a server pinned to one core for its real-time tick (realtime.cpu) must not
     * make its receiver wait behind it there */
    cpu_set_t all;
    CPU_ZERO(&all);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    for (long c = 0; c < n && c < CPU_SETSIZE; c++)
        CPU_SET((int)c, &all);
    pthread_setaffinity_np(pthread_self(), sizeof all, &all);
    while (!atomic_load_explicit(&rx->stop, memory_order_relaxed)) {
        if (lcm_handle_timeout(rx->lcm, 20) < 0) { /* a provider error: do not spin on it */
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    }
    return NULL;
}

static rx_sub *sub_user(rb_rx *rx, int c)
{
    /* the per-channel user data lives in the rb_rx allocation, after the struct */
    return (rx_sub *)(rx + 1) + c;
}

rb_rx *rb_rx_open(lcm_t *lcm, const char *const *channels, int nchan,
                  const rb_rx_direct_fn *direct, void *direct_user, int slots, int slot_bytes,
                  rb_error *err)
{
    if (!lcm || nchan < 1 || nchan > RX_MAXCHAN || slots < 2 || slot_bytes < 64) {
        rb_error_set(err, "server", 0, 0, "rb_rx: bad arguments (%d channels, %d slots, %d bytes)",
                     nchan, slots, slot_bytes);
        return NULL;
    }
    rb_rx *rx = calloc(1, sizeof *rx + (size_t)nchan * sizeof(rx_sub));
    if (!rx) goto oom;
    rx->lcm = lcm, rx->nchan = nchan, rx->slots = slots, rx->slot_bytes = slot_bytes;
    rx->direct_user = direct_user;
    for (int c = 0; c < nchan; c++)
        rx->direct[c] = direct ? direct[c] : NULL;
    rx->msg = calloc((size_t)slots, sizeof *rx->msg);
    rx->bytes = malloc((size_t)slots * (size_t)slot_bytes);
    if (!rx->msg || !rx->bytes) goto oom;
    memset(rx->bytes, 0, (size_t)slots * (size_t)slot_bytes); /* resident now, not in the loop */
    for (int c = 0; c < nchan; c++) {
        rx_sub *u = sub_user(rx, c);
        u->rx = rx, u->chan = c;
        if (!(rx->sub[c] = lcm_subscribe(lcm, channels[c], on_message, u))) {
            rb_error_set(err, "server", 0, 0, "lcm_subscribe(%s) failed", channels[c]);
            rb_rx_close(rx);
            return NULL;
        }
        /* LCM's own queue between its thread and lcm_handle: as deep as the ring */
        lcm_subscription_set_queue_capacity(rx->sub[c], slots);
    }
    pthread_attr_t at;
    struct sched_param sp = {0};
    pthread_attr_init(&at);
    pthread_attr_setinheritsched(&at, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&at, SCHED_OTHER);
    pthread_attr_setschedparam(&at, &sp);
    int rc = pthread_create(&rx->thread, &at, receiver, rx);
    pthread_attr_destroy(&at);
    if (rc) {
        rb_error_set(err, "server", 0, 0, "rb_rx: cannot start the receiver thread");
        rb_rx_close(rx);
        return NULL;
    }
    rx->started = 1;
    return rx;
oom:
    rb_error_set(err, "server", 0, 0, "out of memory");
    if (rx) rb_rx_close(rx);
    return NULL;
}

const rb_rx_msg *rb_rx_peek(rb_rx *rx)
{
    uint64_t tail = atomic_load_explicit(&rx->tail, memory_order_relaxed);
    uint64_t head = atomic_load_explicit(&rx->head, memory_order_acquire);
    if (tail == head) return NULL;
    return &rx->msg[tail % (uint64_t)rx->slots];
}

void rb_rx_next(rb_rx *rx)
{
    uint64_t tail = atomic_load_explicit(&rx->tail, memory_order_relaxed);
    atomic_store_explicit(&rx->tail, tail + 1, memory_order_release);
}

int64_t rb_rx_dropped(const rb_rx *rx)
{
    return atomic_load_explicit(&((rb_rx *)rx)->dropped, memory_order_relaxed);
}

void rb_rx_close(rb_rx *rx)
{
    if (!rx) return;
    if (rx->started) {
        atomic_store(&rx->stop, 1);
        pthread_join(rx->thread, NULL);
    }
    for (int c = 0; c < rx->nchan; c++)
        if (rx->sub[c]) lcm_unsubscribe(rx->lcm, rx->sub[c]);
    free(rx->msg);
    free(rx->bytes);
    free(rx);
}
