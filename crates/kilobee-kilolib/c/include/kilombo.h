/* kilombo.h: the Kilombo simulator's additions to kilolib (its names), so
 * that Kilombo programs build unchanged for kilobee's emulator and for the
 * robot. Written for kilobee; Kilombo's API is the reference for names. It
 * compiles over kilobee's kilolib.h or kilolib's own (-I$(KILOLIB) first). */
#ifndef KILOBEE_KILOMBO_H
#define KILOBEE_KILOMBO_H

#include <kilolib.h>

/* Per-robot state: `REGISTER_USERDATA(T)` at file scope defines a T and
 * `mydata` pointing at it, a plain global in every build (in kilobee every
 * robot has its own copy of the program's globals). */
#define REGISTER_USERDATA(T)                                                   \
    T kilobee_userdata;                                                        \
    T *mydata = &kilobee_userdata;

#ifdef KILOBEE_HOST
/* Simulator callbacks: botinfo (its text is recorded with the trajectory),
 * json_state, reset and obstacles (accepted; kilobee's arena wall replaces
 * obstacles). Another name does not compile. */
#define KILOBEE_CALLBACK_botinfo 1
#define KILOBEE_CALLBACK_json_state 2
#define KILOBEE_CALLBACK_reset 3
#define KILOBEE_CALLBACK_obstacles 4
#pragma GCC visibility push(hidden)
void kilobee_set_callback(int which, void (*f)(void));
#pragma GCC visibility pop
#define SET_CALLBACK(type, f)                                                  \
    do {                                                                       \
        /* A mark in the library: kilobee knows the callbacks set without     \
         * running the program. */                                            \
        static const char kilobee_uses_##type __attribute__((used)) = 1;       \
        (void)kilobee_uses_##type;                                            \
        kilobee_set_callback(KILOBEE_CALLBACK_##type, (void (*)(void))(f));    \
    } while (0)
#else
#define SET_CALLBACK(type, f)
#endif

#endif
