/* A NULL write in loop(). */
#include "fault.h"

static void setup(void) { set_color(RGB(1, 0, 0)); }

static void loop(void) {
    if (faulting()) {
        volatile int *p = (volatile int *)(uintptr_t)(mydata->loops - FAULT_LOOP);
        *p = 1;
    }
    mydata->loops++;
}

int main(void) {
    start(setup, loop);
    return 0;
}
