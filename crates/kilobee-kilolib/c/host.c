/* The kilolib API inside kilobee's emulator: compiled with every program
 * (KILOBEE_HOST). Each worker thread loads its own copy of the program, so
 * this state is the thread's; before each call the emulator points it at one
 * robot (kilobee_enter), and reads the motors and LED back afterwards. Names
 * starting kilobee_ are the emulator's side. */
#include <stddef.h>
#include <stdint.h>

#include "kilolib.h"

/* One robot's state as the emulator keeps it (the layout is shared with Rust:
 * kilobee-kilolib/src/program.rs, checked on load through kilobee_layout). */
typedef struct {
    uint8_t left;
    uint8_t right;
    uint8_t color;
    uint8_t obstacles;
    uint8_t initial;
    uint8_t detection_ready;
    uint8_t detection_sites;
    uint8_t reserved;
    uint32_t soft;
    uint32_t hard;
    uint32_t detection_window;
    uint16_t detected;
    uint16_t per_site[8];
} kilobee_robot;

/* Sizes and offsets of the structs shared with Rust, in the order of LAYOUT
 * in program.rs, which compares them when the library is loaded. */
const uint32_t kilobee_layout[] = {
    sizeof(kilobee_robot),
    offsetof(kilobee_robot, left),
    offsetof(kilobee_robot, right),
    offsetof(kilobee_robot, color),
    offsetof(kilobee_robot, obstacles),
    offsetof(kilobee_robot, initial),
    offsetof(kilobee_robot, detection_ready),
    offsetof(kilobee_robot, detection_sites),
    offsetof(kilobee_robot, soft),
    offsetof(kilobee_robot, hard),
    offsetof(kilobee_robot, detection_window),
    offsetof(kilobee_robot, detected),
    offsetof(kilobee_robot, per_site),
    sizeof(((kilobee_robot *)0)->per_site),
    sizeof(message_t),
    offsetof(message_t, data),
    offsetof(message_t, type),
    offsetof(message_t, crc),
};
const uint32_t kilobee_layout_len = sizeof(kilobee_layout) / sizeof(kilobee_layout[0]);

uint16_t kilo_uid;
volatile uint32_t kilo_ticks;
uint8_t kilo_turn_left = 70;
uint8_t kilo_turn_right = 70;
uint8_t kilo_straight_left = 70;
uint8_t kilo_straight_right = 70;
message_tx_t kilo_message_tx;
message_tx_success_t kilo_message_tx_success;
message_rx_t kilo_message_rx;

static kilobee_robot *kilobee_current;
static void (*kilobee_setup_fn)(void);
static void (*kilobee_loop_fn)(void);
static int kilobee_booted;
static int kilobee_obstacles_seen;

/* Programs that register no user data. */
__attribute__((weak)) const uint32_t kilobee_userdata_size = 0;
__attribute__((weak)) void kilobee_set_userdata(void *p) { (void)p; }

int main(void);

void kilo_init(void) {}

void kilo_start(void (*setup)(void), void (*loop)(void)) {
    kilobee_setup_fn = setup;
    kilobee_loop_fn = loop;
}

void kilobee_callback(const char *name, void (*f)(void)) {
    (void)f;
    if (name[0] == 'o') {
        kilobee_obstacles_seen = 1;
    }
}

/* Points the API at robot `r` (booting the program on this thread first:
 * main registers the callbacks). */
void kilobee_enter(kilobee_robot *r, void *userdata, uint16_t uid, uint32_t ticks) {
    if (!kilobee_booted) {
        kilobee_booted = 1;
        main();
    }
    kilobee_current = r;
    kilobee_set_userdata(userdata);
    kilo_uid = uid;
    kilo_ticks = ticks;
    r->obstacles = (uint8_t)kilobee_obstacles_seen;
}

void kilobee_setup(void) {
    if (kilobee_setup_fn) kilobee_setup_fn();
}

void kilobee_loop(void) {
    if (kilobee_loop_fn) kilobee_loop_fn();
}

/* One emulator loop of robot `r`: enter and run loop, in one call. */
void kilobee_tick(kilobee_robot *r, void *userdata, uint16_t uid, uint32_t ticks) {
    kilobee_enter(r, userdata, uid, ticks);
    if (kilobee_loop_fn) kilobee_loop_fn();
}

/* The message to send, or NULL. */
message_t *kilobee_tx(void) { return kilo_message_tx ? kilo_message_tx() : NULL; }

void kilobee_tx_success(void) {
    if (kilo_message_tx_success) kilo_message_tx_success();
}

void kilobee_rx(message_t *m, uint16_t distance_mm) {
    distance_measurement_t d;
    d.low_gain = (int16_t)distance_mm;
    d.high_gain = (int16_t)distance_mm;
    if (kilo_message_rx) kilo_message_rx(m, &d);
}

void set_motors(uint8_t left, uint8_t right) {
    kilobee_current->left = left;
    kilobee_current->right = right;
}

void spinup_motors(void) {}

void set_color(uint8_t color) { kilobee_current->color = color; }

/* xorshift32, one state per robot. */
static uint32_t kilobee_xorshift(uint32_t *s) {
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

uint8_t rand_soft(void) { return (uint8_t)(kilobee_xorshift(&kilobee_current->soft) >> 24); }

void rand_seed(uint8_t seed) {
    uint32_t s = kilobee_current->soft ^ (0x9e3779b9u * ((uint32_t)seed + 1u));
    kilobee_current->soft = s ? s : 1u;
}

uint8_t rand_hard(void) { return (uint8_t)(kilobee_xorshift(&kilobee_current->hard) >> 24); }

void delay(uint16_t ms) { (void)ms; }

int16_t get_voltage(void) { return 420; }
int16_t get_ambientlight(void) { return 500; }
int16_t get_temperature(void) { return 250; }

uint8_t kilobee_initial_state(void) { return kilobee_current->initial; }

void kilobee_report_detection(uint32_t window, uint16_t detected, const uint16_t *per_site, uint8_t sites) {
    kilobee_robot *r = kilobee_current;
    r->detection_ready = 1;
    r->detection_sites = sites > 8 ? 8 : sites;
    r->detection_window = window;
    r->detected = detected;
    for (uint8_t j = 0; j < r->detection_sites; j++) r->per_site[j] = per_site[j];
}

uint8_t estimate_distance(const distance_measurement_t *d) {
    int16_t mm = d->low_gain;
    return (uint8_t)(mm < 0 ? 0 : (mm > 255 ? 255 : mm));
}

uint16_t message_crc(const message_t *msg) {
    const uint8_t *bytes = (const uint8_t *)msg;
    uint16_t crc = 0xffff;
    for (int i = 0; i < 10; i++) {
        uint8_t data = bytes[i] ^ (uint8_t)(crc & 0xff);
        data ^= (uint8_t)(data << 4);
        crc = (uint16_t)((((uint16_t)data << 8) | (crc >> 8)) ^ (uint8_t)(data >> 4) ^ ((uint16_t)data << 3));
    }
    return crc;
}

/* Jansson, for Kilombo's json_state callbacks (never called by kilobee). */
typedef struct json_t json_t;
json_t *json_object(void) { return NULL; }
json_t *json_array(void) { return NULL; }
json_t *json_integer(long long value) { (void)value; return NULL; }
json_t *json_real(double value) { (void)value; return NULL; }
json_t *json_string(const char *value) { (void)value; return NULL; }
int json_object_set_new(json_t *object, const char *key, json_t *value) { (void)object; (void)key; (void)value; return 0; }
int json_array_append_new(json_t *array, json_t *value) { (void)array; (void)value; return 0; }
void json_decref(json_t *json) { (void)json; }
