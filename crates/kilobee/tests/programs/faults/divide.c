/* An integer division by zero in loop(): the divisor comes from kilo_uid,
 * so the compiler cannot fold it. */
#include "fault.h"

static void setup(void) { set_color(RGB(1, 0, 0)); }

static void loop(void) {
    if (mydata->loops == FAULT_LOOP) {
        mydata->sink += 1000u / (uint32_t)(kilo_uid - FAULT_ROBOT);
    }
    mydata->loops++;
}

int main(void) {
    start(setup, loop);
    return 0;
}
