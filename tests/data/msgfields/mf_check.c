/* mf_check.c: see mf_check.h (test data only). */
#include "mf_check.h"

int mf_mf_all_t_decode_checked(const void *buf, int size, mf_mf_all_t *m)
{
    return mf_mf_all_t_decode(buf, 0, size, m);
}
int mf_mf_inner_t_decode_checked(const void *buf, int size, mf_mf_inner_t *m)
{
    return mf_mf_inner_t_decode(buf, 0, size, m);
}
