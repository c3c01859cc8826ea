/* colours.c: still robots whose LED colours a camera can count by hand. In
 * window w (WINDOW loops each, counted by the program's own loop calls)
 * robot uid shows colour (uid % 3 + w) % 4 of red, green, yellow, off. With
 * REPORT defined, each robot also reports a detection of `uid` robots for
 * the window that just ended. */
#include <kilolib.h>

#ifndef WINDOW
#error "define WINDOW: loops per decision window (decision.window)"
#endif

static uint32_t loops;

static const uint8_t colours[4] = {RGB(1, 0, 0), RGB(0, 3, 0), RGB(2, 2, 0), RGB(0, 0, 0)};

static void setup(void) { loops = 0; }

static void loop(void) {
    uint32_t n = loops++;
    uint32_t w = n / WINDOW;
    set_color(colours[(kilo_uid % 3 + w) % 4]);
#ifdef REPORT
    if (n % WINDOW == 0 && w > 0) kilobee_report_detection(w - 1, kilo_uid, 0, 0);
#endif
}

int main(void) {
    kilo_init();
    kilo_start(setup, loop);
    return 0;
}
