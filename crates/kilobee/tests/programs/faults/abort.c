/* abort() in loop(). */
#include <stdlib.h>

#include "fault.h"

static void setup(void) { set_color(RGB(1, 0, 0)); }

static void loop(void) {
    if (faulting()) {
        abort();
    }
    mydata->loops++;
}

int main(void) {
    start(setup, loop);
    return 0;
}
