/* mf_check.h: the "checked" decoders gen_fields.py wants for test_msgfields_log2csv's scratch
 * types (they have strings). Test data only: they call the generated decoder, trusting its
 * input as msgs/rb_msgcheck.c does not; the test's log is made by the test. */
#ifndef MF_CHECK_H
#define MF_CHECK_H
#include "mf_mf_all_t.h"
#include "mf_mf_inner_t.h"
int mf_mf_all_t_decode_checked(const void *buf, int size, mf_mf_all_t *m);
int mf_mf_inner_t_decode_checked(const void *buf, int size, mf_mf_inner_t *m);
#endif
