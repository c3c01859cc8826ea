/* kilolib.h: the Kilobot programming interface, with kilolib's names, types,
 * include guard and include lines, for kilobee's emulator (and for checking
 * a program against the ATmega328P without kilolib). Written for kilobee
 * from the public kilolib documentation. A robot build that puts
 * -I$(KILOLIB) before kilobee's include directory gets kilolib's own headers
 * instead, and only kilombo.h from kilobee.
 *
 * In the emulator (KILOBEE_HOST) every robot has its own copy of the
 * program's globals and statics, as every robot has its own SRAM. int is 16
 * bits on the robot: use fixed-width types. */
#ifndef __KILOLIB_H__
#define __KILOLIB_H__

#include <stdint.h>

#include <message.h>
#include <message_crc.h>

#ifdef KILOBEE_HOST
/* In kilobee the API is linked into the program's own library: reached
 * directly, without the GOT or PLT. */
#pragma GCC visibility push(hidden)
#endif
/* An LED colour with 2 bits (0..3) per channel: kilolib's exact expression. */
#define RGB(r,g,b) (r&3)|(((g&3)<<2))|((b&3)<<4)
/* kilo_ticks advance about 31 times a second (in kilobee's robot channel
 * model 30.52 a second of the robot's own clock, as the robot's timer). */
#define TICKS_PER_SEC 31

/* What a receiver measured of a message's signal; read it with
 * estimate_distance. In kilobee's robot channel model the two raw ADC
 * readings; in its ideal model the distance in mm in both. */
typedef struct {
    int16_t low_gain;
    int16_t high_gain;
} distance_measurement_t;

typedef void (*message_rx_t)(message_t *, distance_measurement_t *d);
typedef message_t *(*message_tx_t)(void);
typedef void (*message_tx_success_t)(void);

/* The clock: ticks since the start (delay() advances it too). */
extern volatile uint32_t kilo_ticks;
/* The broadcast period in timer ticks (3906 as kilolib sets it); kilobee's
 * emulator broadcasts every ir.period and does not read it. */
extern volatile uint16_t kilo_tx_period;
/* The robot's id. */
extern uint16_t kilo_uid;
/* The robot's calibrated duties for turning and going straight (in kilobee
 * drawn per robot, 65..75). */
extern uint8_t kilo_turn_left;
extern uint8_t kilo_turn_right;
extern uint8_t kilo_straight_left;
extern uint8_t kilo_straight_right;

/* Message callbacks: a message received, the message to send (NULL for
 * none), and told after a successful send. */
extern message_rx_t kilo_message_rx;
extern message_tx_t kilo_message_tx;
extern message_tx_success_t kilo_message_tx_success;

/* The distance to the sender in whole mm, from the robot's calibration
 * tables (kilolib's kilo_irhigh and kilo_irlow, which this header does not
 * declare, as kilolib's does not: a program that reads them declares
 * extern uint16_t kilo_irhigh[14], kilo_irlow[14]). In kilobee's robot
 * channel model kilolib's interpolation of those tables; in its ideal
 * model (no calibration) the true distance plus noise rounded up, at most
 * 255. */
uint8_t estimate_distance(const distance_measurement_t *d);
/* Busy-waits ms milliseconds (in kilobee: advances the robot's kilo_ticks,
 * but does not lengthen its loop). */
void delay(uint16_t ms);
uint8_t rand_hard(void);
uint8_t rand_soft(void);
void rand_seed(uint8_t seed);
/* Fixed in kilobee: 500, 420 (4.20 V), 250. */
int16_t get_ambientlight(void);
int16_t get_voltage(void);
int16_t get_temperature(void);
/* Duty cycles 0..255 of the left (counter-clockwise) and right motors. */
void set_motors(uint8_t left, uint8_t right);
/* Both motors at 255 for 15 ms (and left there: set the duty after). */
void spinup_motors(void);
void set_color(uint8_t color);
void kilo_init(void);
/* Calls setup once, then loop for ever (in kilobee: records them and
 * returns; the emulator calls loop once a loop). */
void kilo_start(void (*setup)(void), void (*loop)(void));

#ifdef KILOBEE_HOST
/* The robot's initial state in the scenario (swarm.initial, assigned as for
 * kilobee's own controllers). Emulator only. */
uint8_t kilobee_initial_state(void);
/* Reports what an uncommitted robot heard in window `window` (0-based): the
 * distinct robots and, of them, how many advertised each site 1..sites (at
 * most 8). kilobee records it as the robot's detection. Emulator only. */
void kilobee_report_detection(uint32_t window, uint16_t detected, const uint16_t *per_site, uint8_t sites);
#endif

#ifdef KILOBEE_HOST
#pragma GCC visibility pop
#endif

#endif
