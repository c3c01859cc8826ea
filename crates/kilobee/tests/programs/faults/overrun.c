/* Writes past the end of mydata, on and on, until the memory ends. */
#include "fault.h"

static void setup(void) { set_color(RGB(1, 0, 0)); }

static void loop(void) {
    if (faulting()) {
        volatile uint8_t *p = (volatile uint8_t *)mydata;
        for (uintptr_t i = sizeof(USERDATA);; i += 64) {
            p[i] = 0xa5;
        }
    }
    mydata->loops++;
}

int main(void) {
    start(setup, loop);
    return 0;
}
