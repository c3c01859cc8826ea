/* kilombo.h: the Kilombo simulator's additions to kilolib (its names), so
 * that Kilombo programs compile unchanged for kilobee. Written for kilobee;
 * Kilombo's API is the reference for names. */
#ifndef KILOBEE_KILOMBO_H
#define KILOBEE_KILOMBO_H

#include "kilolib.h"

/* Per-robot state: `REGISTER_USERDATA(T)` at file scope declares `mydata`, a
 * pointer to this robot's T, switched before every call. */
#ifdef KILOBEE_HOST
#define REGISTER_USERDATA(T)                                                   \
    T *mydata;                                                                 \
    const uint32_t kilobee_userdata_size = sizeof(T);                          \
    void kilobee_set_userdata(void *p) { mydata = (T *)p; }
#else
#define REGISTER_USERDATA(T)                                                   \
    T kilobee_userdata;                                                        \
    T *mydata = &kilobee_userdata;
#endif

/* Simulator callbacks: botinfo, json_state, reset and obstacles are accepted
 * (kilobee's arena wall replaces an obstacles callback). */
#ifdef KILOBEE_HOST
void kilobee_callback(const char *name, void (*f)(void));
#define SET_CALLBACK(type, f) kilobee_callback(#type, (void (*)(void))(f))
#else
#define SET_CALLBACK(type, f)
#endif

#endif
