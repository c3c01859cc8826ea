/* fault.h: the common frame of the fault test programs. Each robot counts
 * its loops in its user data; robot FAULT_ROBOT (default 4) faults in the
 * callback its program names at loop FAULT_LOOP (default 17). Per-robot
 * state is in REGISTER_USERDATA, so the programs load with or without
 * per-robot memory. */
#include <kilombo.h>

#ifndef FAULT_ROBOT
#define FAULT_ROBOT 4
#endif
#ifndef FAULT_LOOP
#define FAULT_LOOP 17
#endif

typedef struct {
    uint32_t loops;
    volatile uint32_t spin;
    uint32_t sink;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)

/* Whether this robot faults now (in loop). */
static int faulting(void) { return kilo_uid == FAULT_ROBOT && mydata->loops == FAULT_LOOP; }

static message_t *tx(void) { return &mydata->message; }

static void start(void (*setup)(void), void (*loop)(void)) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_start(setup, loop);
}
