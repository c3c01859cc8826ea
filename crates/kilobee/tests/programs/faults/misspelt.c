/* A typo: set_colour instead of set_color. C compilers accept the call as an
 * implicit declaration (a warning), so only the link can catch it. */
#include "fault.h"

static void setup(void) {}

static void loop(void) { set_colour(RGB(1, 0, 0)); }

int main(void) {
    start(setup, loop);
    return 0;
}
