/* kilolib.h: the Kilobot programming interface (kilolib's names), for
 * programs that run both in kilobee's emulator and on the ATmega328P.
 * Written for kilobee from the public kilolib and Kilombo documentation.
 *
 * In the emulator (KILOBEE_HOST, set by kilobee) every robot runs the same
 * compiled program: kilobee switches the globals below, with the user data,
 * before each call into the program, and each worker thread has its own copy
 * of the program. Use fixed-width types: int is 16 bits on the AVR. */
#ifndef KILOBEE_KILOLIB_H
#define KILOBEE_KILOLIB_H

#include <stdint.h>

#include "message.h"

/* kilo_ticks advance about 31 times a second. */
#define TICKS_PER_SEC 31

/* An LED colour with 2 bits (0..3) per channel. */
#define RGB(r, g, b) ((uint8_t)(((r) & 3) | (((g) & 3) << 2) | (((b) & 3) << 4)))

/* What a receiver measured of a message's signal; read it with
 * estimate_distance. */
typedef struct {
    int16_t low_gain;
    int16_t high_gain;
} distance_measurement_t;

typedef message_t *(*message_tx_t)(void);
typedef void (*message_tx_success_t)(void);
typedef void (*message_rx_t)(message_t *, distance_measurement_t *);

/* The robot's id, and the clock (ticks since the start). */
extern uint16_t kilo_uid;
extern volatile uint32_t kilo_ticks;

/* Calibrated motor values for turning and for going straight. */
extern uint8_t kilo_turn_left;
extern uint8_t kilo_turn_right;
extern uint8_t kilo_straight_left;
extern uint8_t kilo_straight_right;

/* Message callbacks: the message to send (NULL for none), told after a
 * successful send, and a message received. */
extern message_tx_t kilo_message_tx;
extern message_tx_success_t kilo_message_tx_success;
extern message_rx_t kilo_message_rx;

void kilo_init(void);
/* Calls setup once, then loop for ever (in the emulator: once a loop). */
void kilo_start(void (*setup)(void), void (*loop)(void));

void set_motors(uint8_t left, uint8_t right);
void spinup_motors(void);
void set_color(uint8_t color);

uint8_t rand_soft(void);
void rand_seed(uint8_t seed);
uint8_t rand_hard(void);

void delay(uint16_t ms);

/* Fixed in the emulator: 420 (4.20 V), 500, 250. */
int16_t get_voltage(void);
int16_t get_ambientlight(void);
int16_t get_temperature(void);

/* The distance to the sender in whole mm, rounded up (at most 255). */
uint8_t estimate_distance(const distance_measurement_t *d);

#ifdef KILOBEE_HOST
/* The robot's initial state in the scenario (swarm.initial, assigned as for
 * kilobee's own controllers). Emulator only. */
uint8_t kilobee_initial_state(void);
/* Reports what an uncommitted robot heard in window `window` (0-based): the
 * distinct robots and, of them, how many advertised each site 1..sites (at
 * most 8). kilobee records it as the robot's detection. Emulator only. */
void kilobee_report_detection(uint32_t window, uint16_t detected, const uint16_t *per_site, uint8_t sites);
#endif

#endif
