/* rb_rtpriv.h: optional real-time privileges (memory locking, SCHED_FIFO, CPU affinity).
 *
 * Each request is tried on its own; what the process is not permitted to do is reported in a
 * message (with the limit or capability it needs) and skipped. The server works without any
 * of them, so nothing here is ever a fatal error.
 */
#ifndef RB_RTPRIV_H
#define RB_RTPRIV_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rb_rt_request {
    int lock_memory;   /* 1: mlockall (current and future pages) and prefault the stack */
    int fifo_priority; /* 1..99: SCHED_FIFO at this priority; 0: leave the scheduler alone */
    int cpu;           /* >= 0: pin the calling thread to this CPU; -1: no affinity */
} rb_rt_request;

enum { RB_RT_MLOCK = 1, RB_RT_FIFO = 2, RB_RT_AFFINITY = 4 };

/* Try what rq asks for; returns the RB_RT_* bits that took effect and writes one line per
 * request into msg ("mlockall: ok", "SCHED_FIFO 80: not permitted (...)", ...). */
unsigned rb_rt_privileges(const rb_rt_request *rq, char *msg, size_t n);

#ifdef __cplusplus
}
#endif
#endif
