/* bee.c: the study's decision controller (docs/emulator.md) for Kilobots and
 * kilobee's emulator. All robots share decision windows. A dancing robot
 * walks (persistent random walk) and advertises its site, LED green for site
 * 1 and blue for site 2. An uncommitted robot stops, LED red, and records the
 * distinct robots it hears within MAX_DISTANCE_MM and the state each
 * advertised. At the end of a window it sets f_j = (heard dancing for j) /
 * (heard) in whole percent and commits to site j with probability
 * p_j = (1 - lambda) pi_j + lambda f_j (percent arithmetic, drawn in units of
 * 1/10000). A dance lasts DANCE_1 / DANCE_2 windows, then the robot stops,
 * forgets what it heard and listens a full window.
 *
 * Every parameter is a #define that kilobee's `defines` (or -D) overrides.
 * Fixed-width integer arithmetic only: the ATmega328P has a 16-bit int.
 *
 * With BEACON defined, windows follow a beacon (beacon.c) instead of each
 * robot's own clock: every message carries its sender's window number, a
 * robot ends its window when it hears a newer one (so robots relay the
 * beacon's number to those out of its range), and beacon messages are left
 * out of the counts. A relay (relay.c) sends the beacon's message format,
 * so it is treated exactly as a beacon. With BEACON_UID also defined, the
 * robot with that id is the beacon (for one program in kilobee's emulator). */
#include <kilombo.h>

#include "beacon.h"
#include "check.h"
#include "walk.h"

#ifndef LAMBDA              /* interdependence, percent */
#define LAMBDA 60
#endif
#ifndef PI_1                /* discovery probabilities, percent */
#define PI_1 30
#endif
#ifndef PI_2
#define PI_2 30
#endif
#ifndef DANCE_1             /* dance durations (qualities), windows */
#define DANCE_1 7
#endif
#ifndef DANCE_2
#define DANCE_2 10
#endif
#ifndef WINDOW_CENTITICKS   /* window length in 1/100 ticks: 800 loops of 10.3 ms = 8.24 s = 255.44 ticks */
#define WINDOW_CENTITICKS 25544UL
#endif
#ifndef MAX_DISTANCE_MM     /* messages estimated farther are ignored */
#define MAX_DISTANCE_MM 70
#endif
#ifndef MAX_HEARD           /* distinct senders remembered per window */
#define MAX_HEARD 48
#endif

/* A define out of its range stops the build, naming it (check.h). */
CHECK_RANGE(LAMBDA, 0, 100, "interdependence lambda in whole percent, allowed 0..100 (60 for 0.6)");
CHECK_RANGE(PI_1, 0, 100, "discovery probability of site 1 in whole percent, allowed 0..100 (30 for 0.3)");
CHECK_RANGE(PI_2, 0, 100, "discovery probability of site 2 in whole percent, allowed 0..100 (30 for 0.3)");
_Static_assert((long long)(PI_1) + (long long)(PI_2) <= 100,
               "PI_1 + PI_2 = " CHECK_STR(PI_1) " + " CHECK_STR(PI_2) ": discovery probabilities in whole percent, "
               "allowed a sum of at most 100");
CHECK_RANGE(DANCE_1, 1, 255, "dance duration (quality) of site 1 in decision windows, allowed 1..255");
CHECK_RANGE(DANCE_2, 1, 255, "dance duration (quality) of site 2 in decision windows, allowed 1..255");
CHECK_RANGE(WINDOW_CENTITICKS, 1, 4294967295LL,
            "decision window in 1/100 kilo_ticks (25544 for 800 loops of 10.3 ms), allowed 1..4294967295");
CHECK_RANGE(MAX_DISTANCE_MM, 0, 255, "acceptance distance in mm (as estimate_distance returns), allowed 0..255");
CHECK_RANGE(MAX_HEARD, 1, 255, "distinct senders remembered per window, allowed 1..255");
#ifdef BEACON_UID
CHECK_RANGE(BEACON_UID, 0, 65535, "kilo_uid of the beacon robot, allowed 0..65535");
#endif

/* The window a tick falls in. Windows close up to one tick early, so that a
 * camera frame taken at a window's end already shows the decisions. */
#define WINDOW_OF(t) ((uint32_t)(((t) * 100UL + 100UL) / WINDOW_CENTITICKS))

typedef struct {
    uint8_t site;            /* 0 uncommitted, 1 or 2 dancing */
    uint8_t last_detected;   /* distinct robots heard in the last window */
    uint8_t windows_left;    /* of the current dance */
    uint8_t heard_count;
    walk_t walk;             /* while dancing */
    uint16_t heard_id[MAX_HEARD];
    uint8_t heard_state[MAX_HEARD];
    uint32_t window;         /* current window number */
    uint32_t heard_window;   /* newest window number heard (BEACON) */
    uint32_t last_tick;
    message_t message;
} USERDATA;

REGISTER_USERDATA(USERDATA)


/* Uniform in [0, 10000): rejection keeps it exact. */
static uint16_t rand10000(void) {
    uint16_t r;
    do {
        r = rand16();
    } while (r >= 60000u);
    return (uint16_t)(r % 10000u);
}

#ifdef BOTSSEEN
/* The detection experiment: the colour of a count of robots detected. */
static uint8_t bin_colour(uint8_t n) {
    switch (n / 4) {
    case 0: return RGB(1, 0, 0);       /* 0-3 */
    case 1: return RGB(0, 1, 0);       /* 4-7 */
    case 2: return RGB(0, 0, 1);       /* 8-11 */
    default: return RGB(1, 1, 1);      /* 12 or more */
    }
}
#endif

static void show(void) {
    if (mydata->site == 0) {
#ifdef BOTSSEEN
        set_color(bin_colour(mydata->last_detected));
#else
        set_color(RGB(1, 0, 0));
#endif
        set_motors(0, 0);
    } else {
#ifdef BOTSSEEN
        set_color(RGB(0, 0, 0));
#else
        set_color(mydata->site == 1 ? RGB(0, 1, 0) : RGB(0, 0, 1));
#endif
    }
}

static void commit(uint8_t site) {
    mydata->site = site;
    mydata->windows_left = site == 1 ? DANCE_1 : DANCE_2;
    walk_straight(&mydata->walk);
}

static void end_of_window(void) {
    if (mydata->site != 0) {
        if (--mydata->windows_left == 0) {
            mydata->site = 0;
            mydata->heard_count = 0;
        }
        return;
    }
    uint8_t n = mydata->heard_count, dancing[2] = {0, 0};
    for (uint8_t i = 0; i < n; i++) {
        uint8_t s = mydata->heard_state[i];
        if (s == 1 || s == 2) dancing[s - 1]++;
    }
    /* p_j in units of 1/10000: (100 - lambda) pi_j + lambda f_j, f_j in percent. */
    uint16_t p[2];
    const uint8_t pi[2] = {PI_1, PI_2};
    for (uint8_t j = 0; j < 2; j++) {
        uint16_t f = n ? (uint16_t)(100u * dancing[j] / n) : 0;
        p[j] = (uint16_t)((100u - LAMBDA) * pi[j] + LAMBDA * f);
    }
#ifdef KILOBEE_HOST
    const uint16_t per_site[2] = {dancing[0], dancing[1]};
    kilobee_report_detection(mydata->window - 1, n, per_site, 2);
#endif
    mydata->last_detected = n;
    uint16_t u = rand10000();
    mydata->heard_count = 0;
    if (u < p[0]) {
        commit(1);
    } else if (u < (uint16_t)(p[0] + p[1])) {
        commit(2);
    }
}

static uint8_t is_beacon(void) {
#if defined(BEACON) && defined(BEACON_UID)
    return kilo_uid == BEACON_UID;
#else
    return 0;
#endif
}

static message_t *tx(void) {
    if (is_beacon()) {
        beacon_message(&mydata->message, kilo_uid, WINDOW_OF(kilo_ticks));
        return &mydata->message;
    }
    mydata->message.type = NORMAL;
    mydata->message.data[0] = (uint8_t)(kilo_uid & 0xff);
    mydata->message.data[1] = (uint8_t)(kilo_uid >> 8);
    mydata->message.data[2] = mydata->site;
    put_window(&mydata->message, mydata->window);
    mydata->message.crc = message_crc(&mydata->message);
    return &mydata->message;
}

static void rx(message_t *m, distance_measurement_t *d) {
#ifdef BEACON
    uint32_t w = get_window(m);
    if (w > mydata->heard_window) mydata->heard_window = w;
    if (m->data[2] == BEACON_STATE) return;
#endif
    if (mydata->site != 0 || estimate_distance(d) > MAX_DISTANCE_MM) return;
    uint16_t id = (uint16_t)(m->data[0] | ((uint16_t)m->data[1] << 8));
    for (uint8_t i = 0; i < mydata->heard_count; i++) {
        if (mydata->heard_id[i] == id) return;
    }
    if (mydata->heard_count < MAX_HEARD) {
        mydata->heard_id[mydata->heard_count] = id;
        mydata->heard_state[mydata->heard_count] = m->data[2];
        mydata->heard_count++;
    }
}

static uint8_t initial_state(void) {
#ifdef KILOBEE_HOST
    return kilobee_initial_state();
#else
    /* On the robots: one in seven uncommitted, the rest split by id parity. */
    return (kilo_uid % 7 == 0) ? 0 : (uint8_t)(kilo_uid % 2 + 1);
#endif
}

static void setup(void) {
    mydata->window = WINDOW_OF(kilo_ticks);
    mydata->heard_window = mydata->window;
    mydata->last_tick = kilo_ticks;
    if (is_beacon()) {
        set_motors(0, 0);
        set_color(RGB(0, 0, 0));
        return;
    }
    /* Spin up first: spinup_motors() leaves both motors at full duty, so the
     * walk's duty must come after it. */
    spinup_motors();
    uint8_t s = initial_state();
    if (s) commit(s);
    show();
}

static void loop(void) {
    if (is_beacon()) return;
#ifdef BEACON
    uint32_t w = mydata->heard_window;
#else
    /* Windows change only with the clock: nothing to do between ticks. */
    if (kilo_ticks == mydata->last_tick) return;
    uint32_t w = WINDOW_OF(kilo_ticks);
#endif
    if (w > mydata->window) {
        mydata->window = w;
        end_of_window();
        show();
    }
    if (kilo_ticks != mydata->last_tick) {
        mydata->last_tick = kilo_ticks;
        if (mydata->site) walk_tick(&mydata->walk);
    }
}

int main(void) {
    kilo_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    kilo_start(setup, loop);
    return 0;
}
