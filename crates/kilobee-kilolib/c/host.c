/* The kilolib API inside kilobee's emulator: compiled with host flags (no
 * -fpack-struct: it includes libc headers) and linked with the program's
 * objects into one shared library. What a robot's program and kilolib keep
 * lives in this library's writable data, which kilobee swaps per robot
 * around each call (every robot has its own copy, as its own SRAM): the
 * program's globals, the kilo_ globals below and kilobee_h, which points at
 * the robot's host state (the emulator's side). Names starting kilobee_ are
 * the emulator's entry points. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <kilolib.h>

/* kilobee_h->flags */
#define KILOBEE_DETECTION 1u
#define KILOBEE_OBSTACLES 2u
#define KILOBEE_BOTINFO 4u
#define KILOBEE_SERIAL 8u
#define KILOBEE_PRINTED 16u

/* A serial line's longest text; the rest of a longer line is dropped. */
#define KILOBEE_LINE 255u

typedef void (*kilobee_emit_t)(void *sink, const char *line, uint32_t len);
typedef struct kilobee_sink kilobee_sink_t;

/* One robot's host state, outside its image (Rust allocates one per robot
 * and fills it before boot), shared with Rust by layout (program/layout.rs,
 * checked on load through kilobee_layout): naturally aligned fields with no
 * padding, so packing cannot change it. What a loop call touches comes first
 * (loop, the outputs word Rust reads after every call, delay_ticks): right
 * after a small image, in the image's cache line. */
typedef struct {
    void (*loop)(void);
    uint8_t left;
    uint8_t right;
    uint8_t color;
    uint8_t flags;
    uint32_t delay_ticks;
    void (*setup)(void);
    char *(*botinfo)(void);
    /* Where complete serial lines go (Rust's per-robot sink, which starts
     * with a kilobee_sink_t), and the line being printed (a per-robot
     * buffer of KILOBEE_LINE bytes). */
    kilobee_sink_t *sink;
    kilobee_emit_t emit;
    char *line;
    uint32_t soft;
    uint32_t hard;
    uint32_t delay_ms;
    uint32_t detection_window;
    uint32_t line_len;
    uint16_t detected;
    uint16_t per_site[8];
    uint8_t initial;
    uint8_t detection_sites;
} kilobee_host_t;

/* What the sink points to starts with this (Rust's per-robot side state,
 * program/serial.rs, shared by layout and checked on load through
 * kilobee_sink_layout): what only some calls touch, kept out of the host
 * state so that it stays small. */
struct kilobee_sink {
    /* The robot's distance calibration (kilolib's kilo_irhigh, kilo_irlow),
     * NULL for a robot without one: where estimate_distance reads it (the
     * program's own tables in its image when it names them, else the
     * robot's copy in the sink). */
    const uint16_t *ir_high;
    const uint16_t *ir_low;
    /* What the program printed since Rust last took it (KILOBEE_PRINTED):
     * bytes, newlines included, and lines. */
    uint32_t printed_bytes;
    uint32_t printed_lines;
};


/* Sizes and offsets Rust relies on, in the order of LAYOUT in
 * program/layout.rs, which compares them when the library is loaded. */
const uint32_t kilobee_layout[] = {
    sizeof(kilobee_host_t),
    offsetof(kilobee_host_t, sink),
    offsetof(kilobee_host_t, emit),
    offsetof(kilobee_host_t, line),
    offsetof(kilobee_host_t, soft),
    offsetof(kilobee_host_t, hard),
    offsetof(kilobee_host_t, delay_ms),
    offsetof(kilobee_host_t, detection_window),
    offsetof(kilobee_host_t, line_len),
    offsetof(kilobee_host_t, detected),
    offsetof(kilobee_host_t, per_site),
    offsetof(kilobee_host_t, initial),
    offsetof(kilobee_host_t, detection_sites),
    offsetof(kilobee_host_t, left),
    offsetof(kilobee_host_t, right),
    offsetof(kilobee_host_t, color),
    offsetof(kilobee_host_t, flags),
    sizeof(message_t),
    offsetof(message_t, data),
    offsetof(message_t, type),
    offsetof(message_t, crc),
};
const uint32_t kilobee_layout_len = sizeof(kilobee_layout) / sizeof(kilobee_layout[0]);

/* The same for kilobee_sink_t (SINK_LAYOUT in program/layout.rs). */
const uint32_t kilobee_sink_layout[] = {
    sizeof(kilobee_sink_t),
    offsetof(kilobee_sink_t, ir_high),
    offsetof(kilobee_sink_t, ir_low),
    offsetof(kilobee_sink_t, printed_bytes),
    offsetof(kilobee_sink_t, printed_lines),
};
const uint32_t kilobee_sink_layout_len = sizeof(kilobee_sink_layout) / sizeof(kilobee_sink_layout[0]);

/* kilolib's state, in .data beside the program's initialised globals (and
 * Kilombo's mydata) rather than in .bss, in this order (host.c is compiled
 * with -fno-toplevel-reorder), kilo_ticks last: the part of the image a swap
 * copies is then one run of words (kilo_ticks is set on every entry and not
 * swapped). */
#define KILOBEE_DATA __attribute__((section(".data")))
KILOBEE_DATA message_rx_t kilo_message_rx;
KILOBEE_DATA message_tx_t kilo_message_tx;
KILOBEE_DATA message_tx_success_t kilo_message_tx_success;
KILOBEE_DATA volatile uint16_t kilo_tx_period;
KILOBEE_DATA uint16_t kilo_uid;
KILOBEE_DATA uint8_t kilo_turn_left;
KILOBEE_DATA uint8_t kilo_turn_right;
KILOBEE_DATA uint8_t kilo_straight_left;
KILOBEE_DATA uint8_t kilo_straight_right;

/* The resident robot's host state: kept by Rust per robot, its address in
 * each robot's image (hidden: reached without the GOT). */
__attribute__((visibility("hidden"))) KILOBEE_DATA kilobee_host_t *kilobee_h;
KILOBEE_DATA volatile uint32_t kilo_ticks;

int main(void);

/* Boots robot `uid` in the resident image (a copy of the boot image), with
 * its host state `host`: what kilolib reads from the EEPROM and sets before
 * main. `calibration` holds straight left, straight right, turn left, turn
 * right, low byte first. */
void kilobee_boot(kilobee_host_t *host, uint16_t uid, uint32_t calibration) {
    kilobee_h = host;
    kilo_uid = uid;
    kilo_tx_period = 3906;
    kilo_straight_left = (uint8_t)calibration;
    kilo_straight_right = (uint8_t)(calibration >> 8);
    kilo_turn_left = (uint8_t)(calibration >> 16);
    kilo_turn_right = (uint8_t)(calibration >> 24);
}

/* kilo_ticks at `t` (the robot's own clock, or the ticks of its loop count
 * under the ideal model), plus what delay() added. */
static inline void kilobee_at(uint32_t t) { kilo_ticks = t + kilobee_h->delay_ticks; }

void kilobee_main(uint32_t t) {
    kilobee_at(t);
    main();
}

void kilobee_setup(uint32_t t) {
    kilobee_at(t);
    if (kilobee_h->setup) kilobee_h->setup();
}

void kilobee_loop(uint32_t t) {
    kilobee_at(t);
    if (kilobee_h->loop) kilobee_h->loop();
}

/* The message to send, or NULL. */
message_t *kilobee_tx(uint32_t t) {
    kilobee_at(t);
    return kilo_message_tx ? kilo_message_tx() : NULL;
}

void kilobee_tx_success(uint32_t t) {
    kilobee_at(t);
    if (kilo_message_tx_success) kilo_message_tx_success();
}

/* A message received with `measurement`: the low-gain reading in the low 16
 * bits, the high-gain one in the high 16 (the robot model's raw readings, or
 * the ideal model's distance in mm in both). */
void kilobee_rx(uint32_t t, message_t *m, uint32_t measurement) {
    kilobee_at(t);
    distance_measurement_t d;
    d.low_gain = (int16_t)(uint16_t)measurement;
    d.high_gain = (int16_t)(uint16_t)(measurement >> 16);
    if (kilo_message_rx) kilo_message_rx(m, &d);
}

/* The botinfo callback's text (NULL without one). */
const char *kilobee_botinfo(uint32_t t) {
    kilobee_at(t);
    return kilobee_h->botinfo ? kilobee_h->botinfo() : NULL;
}

void kilo_init(void) {}

void kilo_start(void (*setup)(void), void (*loop)(void)) {
    kilobee_h->setup = setup;
    kilobee_h->loop = loop;
}

/* Kilombo's SET_CALLBACK (kilombo.h's KILOBEE_CALLBACK_ codes). */
void kilobee_set_callback(int which, void (*f)(void)) {
    if (which == 1) {
        kilobee_h->botinfo = (char *(*)(void))f;
        kilobee_h->flags = (uint8_t)(kilobee_h->flags | (f ? KILOBEE_BOTINFO : 0u));
    } else if (which == 4) {
        kilobee_h->flags = (uint8_t)(kilobee_h->flags | KILOBEE_OBSTACLES);
    }
}

void set_motors(uint8_t left, uint8_t right) {
    kilobee_h->left = left;
    kilobee_h->right = right;
}

void delay(uint16_t ms) {
    kilobee_host_t *h = kilobee_h;
    h->delay_ms += ms;
    uint32_t t = (uint32_t)((uint64_t)h->delay_ms * TICKS_PER_SEC / 1000u);
    kilo_ticks += t - h->delay_ticks;
    h->delay_ticks = t;
}

void spinup_motors(void) {
    set_motors(255, 255);
    delay(15);
}

void set_color(uint8_t color) { kilobee_h->color = color; }

/* xorshift32, one state per robot. */
static uint32_t kilobee_xorshift(uint32_t *s) {
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

uint8_t rand_soft(void) { return (uint8_t)(kilobee_xorshift(&kilobee_h->soft) >> 24); }

void rand_seed(uint8_t seed) {
    uint32_t s = kilobee_h->soft ^ (0x9e3779b9u * ((uint32_t)seed + 1u));
    kilobee_h->soft = s ? s : 1u;
}

uint8_t rand_hard(void) { return (uint8_t)(kilobee_xorshift(&kilobee_h->hard) >> 24); }

int16_t get_voltage(void) { return 420; }
int16_t get_ambientlight(void) { return 500; }
int16_t get_temperature(void) { return 250; }

uint8_t kilobee_initial_state(void) { return kilobee_h->initial; }

void kilobee_report_detection(uint32_t window, uint16_t detected, const uint16_t *per_site, uint8_t sites) {
    kilobee_host_t *h = kilobee_h;
    h->flags = (uint8_t)(h->flags | KILOBEE_DETECTION);
    h->detection_sites = sites > 8 ? 8 : sites;
    h->detection_window = window;
    h->detected = detected;
    for (uint8_t j = 0; j < h->detection_sites; j++) h->per_site[j] = per_site[j];
}

/* One gain's distance beyond 33 mm from its calibration table, as kilolib
 * finds it: 0 above the first entry; else the segment that ends at the first
 * entry the reading exceeds (the last one when it exceeds none, or 90 for
 * the low gain), extrapolated in tenths of the table's 5 mm steps and stored
 * in a byte. kilolib computes it in doubles: slope = diff / 0.5 = 2 diff,
 * intercept = table[i] - slope * i * 0.5 = table[i] - diff * i, and
 * (int)((reading - intercept) * 10) / (int)slope. Every one of those values
 * is an integer far inside a double's 53 bits, so int arithmetic gives the
 * same bits. A flat segment (kilolib divides by zero) gives 255. */
static uint8_t kilobee_from_table(int reading, const uint16_t *table, int low) {
    if (reading > table[0]) return 0;
    int i = 1;
    while (i < 14 && !(reading > table[i])) i++;
    if (i == 14) {
        if (low) return 90;
        i = 13;
    }
    int diff = (int)table[i] - (int)table[i - 1];
    if (diff == 0) return 255;
    int scaled = (reading - ((int)table[i] - diff * i)) * 10;
    return (uint8_t)(scaled / (2 * diff));
}

/* kilolib's estimate for a calibrated robot: the high gain's distance
 * while its reading is below 900, the low gain's while it is above 700, a
 * blend weighted by the high-gain reading between, plus the robots' 33 mm,
 * returned in a byte (it wraps). kilolib blends in doubles, 33 + (h (900 -
 * g) + l (g - 700)) / 200.0 truncated: with both weights positive and the
 * numerator an integer, that is the integer quotient below. Without a
 * calibration (the ideal model) the reading is the distance in mm, at most
 * 255. */
uint8_t estimate_distance(const distance_measurement_t *d) {
    const kilobee_sink_t *h = kilobee_h->sink;
    if (!h || !h->ir_high) {
        int16_t mm = d->low_gain;
        return (uint8_t)(mm < 0 ? 0 : (mm > 255 ? 255 : mm));
    }
    int g = d->high_gain;
    int high = g < 900, low = g > 700;
    int dh = high ? kilobee_from_table(g, h->ir_high, 0) : 0;
    int dl = low ? kilobee_from_table(d->low_gain, h->ir_low, 1) : 0;
    int mm;
    if (high && low) {
        mm = (33 * 200 + dh * (900 - g) + dl * (g - 700)) / 200;
    } else {
        mm = 33 + (low ? dl : dh);
    }
    return (uint8_t)mm;
}

/* CRC-CCITT, reflected (polynomial 0x8408, initial 0xffff), of the data and
 * type bytes, as kilolib's: a byte at a time from a table in read-only data
 * (not in the swapped image), rather than bit by bit. */
static const uint16_t kilobee_crc_table[256] = {
    0x0000, 0x1189, 0x2312, 0x329b, 0x4624, 0x57ad, 0x6536, 0x74bf,
    0x8c48, 0x9dc1, 0xaf5a, 0xbed3, 0xca6c, 0xdbe5, 0xe97e, 0xf8f7,
    0x1081, 0x0108, 0x3393, 0x221a, 0x56a5, 0x472c, 0x75b7, 0x643e,
    0x9cc9, 0x8d40, 0xbfdb, 0xae52, 0xdaed, 0xcb64, 0xf9ff, 0xe876,
    0x2102, 0x308b, 0x0210, 0x1399, 0x6726, 0x76af, 0x4434, 0x55bd,
    0xad4a, 0xbcc3, 0x8e58, 0x9fd1, 0xeb6e, 0xfae7, 0xc87c, 0xd9f5,
    0x3183, 0x200a, 0x1291, 0x0318, 0x77a7, 0x662e, 0x54b5, 0x453c,
    0xbdcb, 0xac42, 0x9ed9, 0x8f50, 0xfbef, 0xea66, 0xd8fd, 0xc974,
    0x4204, 0x538d, 0x6116, 0x709f, 0x0420, 0x15a9, 0x2732, 0x36bb,
    0xce4c, 0xdfc5, 0xed5e, 0xfcd7, 0x8868, 0x99e1, 0xab7a, 0xbaf3,
    0x5285, 0x430c, 0x7197, 0x601e, 0x14a1, 0x0528, 0x37b3, 0x263a,
    0xdecd, 0xcf44, 0xfddf, 0xec56, 0x98e9, 0x8960, 0xbbfb, 0xaa72,
    0x6306, 0x728f, 0x4014, 0x519d, 0x2522, 0x34ab, 0x0630, 0x17b9,
    0xef4e, 0xfec7, 0xcc5c, 0xddd5, 0xa96a, 0xb8e3, 0x8a78, 0x9bf1,
    0x7387, 0x620e, 0x5095, 0x411c, 0x35a3, 0x242a, 0x16b1, 0x0738,
    0xffcf, 0xee46, 0xdcdd, 0xcd54, 0xb9eb, 0xa862, 0x9af9, 0x8b70,
    0x8408, 0x9581, 0xa71a, 0xb693, 0xc22c, 0xd3a5, 0xe13e, 0xf0b7,
    0x0840, 0x19c9, 0x2b52, 0x3adb, 0x4e64, 0x5fed, 0x6d76, 0x7cff,
    0x9489, 0x8500, 0xb79b, 0xa612, 0xd2ad, 0xc324, 0xf1bf, 0xe036,
    0x18c1, 0x0948, 0x3bd3, 0x2a5a, 0x5ee5, 0x4f6c, 0x7df7, 0x6c7e,
    0xa50a, 0xb483, 0x8618, 0x9791, 0xe32e, 0xf2a7, 0xc03c, 0xd1b5,
    0x2942, 0x38cb, 0x0a50, 0x1bd9, 0x6f66, 0x7eef, 0x4c74, 0x5dfd,
    0xb58b, 0xa402, 0x9699, 0x8710, 0xf3af, 0xe226, 0xd0bd, 0xc134,
    0x39c3, 0x284a, 0x1ad1, 0x0b58, 0x7fe7, 0x6e6e, 0x5cf5, 0x4d7c,
    0xc60c, 0xd785, 0xe51e, 0xf497, 0x8028, 0x91a1, 0xa33a, 0xb2b3,
    0x4a44, 0x5bcd, 0x6956, 0x78df, 0x0c60, 0x1de9, 0x2f72, 0x3efb,
    0xd68d, 0xc704, 0xf59f, 0xe416, 0x90a9, 0x8120, 0xb3bb, 0xa232,
    0x5ac5, 0x4b4c, 0x79d7, 0x685e, 0x1ce1, 0x0d68, 0x3ff3, 0x2e7a,
    0xe70e, 0xf687, 0xc41c, 0xd595, 0xa12a, 0xb0a3, 0x8238, 0x93b1,
    0x6b46, 0x7acf, 0x4854, 0x59dd, 0x2d62, 0x3ceb, 0x0e70, 0x1ff9,
    0xf78f, 0xe606, 0xd49d, 0xc514, 0xb1ab, 0xa022, 0x92b9, 0x8330,
    0x7bc7, 0x6a4e, 0x58d5, 0x495c, 0x3de3, 0x2c6a, 0x1ef1, 0x0f78,
};

uint16_t message_crc(const message_t *msg) {
    const uint8_t *bytes = (const uint8_t *)msg;
    uint16_t crc = 0xffff;
    for (int i = 0; i < 10; i++) crc = (uint16_t)((crc >> 8) ^ kilobee_crc_table[(uint8_t)(crc ^ bytes[i])]);
    return crc;
}

/* The serial port (debug.h, and every printf, puts, putchar, vprintf, and
 * putc and fputc to stdout of the program, redirected here at link time
 * with --wrap): characters go into the robot's line, and each complete line
 * to its sink. */
static void kilobee_serial(const char *s, size_t n) {
    kilobee_host_t *h = kilobee_h;
    if (!h->line || n == 0) return;
    /* Every byte goes down the robot's serial line, and takes its time. */
    kilobee_sink_t *sink = h->sink;
    sink->printed_bytes += (uint32_t)n;
    h->flags = (uint8_t)(h->flags | KILOBEE_PRINTED);
    for (size_t i = 0; i < n; i++) {
        if (s[i] == '\n') {
            h->emit(h->sink, h->line, h->line_len);
            h->line_len = 0;
            sink->printed_lines++;
            h->flags = (uint8_t)(h->flags | KILOBEE_SERIAL);
        } else if (h->line_len < KILOBEE_LINE) {
            h->line[h->line_len++] = s[i];
        }
    }
}

void debug_init(void) {}

int __wrap_vprintf(const char *format, va_list args) {
    char small[512];
    va_list again;
    va_copy(again, args);
    int n = vsnprintf(small, sizeof small, format, args);
    if (n >= 0 && (size_t)n < sizeof small) {
        kilobee_serial(small, (size_t)n);
    } else if (n >= 0) {
        char *big = malloc((size_t)n + 1);
        if (big) {
            vsnprintf(big, (size_t)n + 1, format, again);
            kilobee_serial(big, (size_t)n);
            free(big);
        }
    }
    va_end(again);
    return n;
}

int __wrap_printf(const char *format, ...) {
    va_list args;
    va_start(args, format);
    int n = __wrap_vprintf(format, args);
    va_end(args);
    return n;
}

int __wrap_puts(const char *s) {
    kilobee_serial(s, strlen(s));
    kilobee_serial("\n", 1);
    return 1;
}

int __wrap_putchar(int c) {
    char ch = (char)c;
    kilobee_serial(&ch, 1);
    return (unsigned char)c;
}

/* glibc's optimised putchar is an inline putc(c, stdout), and programs
 * write fputc(c, stdout): to stdout both go to the serial port too, to any
 * other stream as they would (fwrite is not redirected). */
static int kilobee_putc(int c, FILE *stream) {
    if (stream == stdout) return __wrap_putchar(c);
    unsigned char ch = (unsigned char)c;
    return fwrite(&ch, 1, 1, stream) == 1 ? ch : EOF;
}

int __wrap_putc(int c, FILE *stream) { return kilobee_putc(c, stream); }
int __wrap_fputc(int c, FILE *stream) { return kilobee_putc(c, stream); }

/* Jansson, for Kilombo's json_state callbacks (never called by kilobee). */
typedef struct json_t json_t;
json_t *json_object(void) { return NULL; }
json_t *json_array(void) { return NULL; }
json_t *json_integer(long long value) { (void)value; return NULL; }
json_t *json_real(double value) { (void)value; return NULL; }
json_t *json_string(const char *value) { (void)value; return NULL; }
int json_object_set(json_t *object, const char *key, json_t *value) { (void)object; (void)key; (void)value; return 0; }
int json_object_set_new(json_t *object, const char *key, json_t *value) { (void)object; (void)key; (void)value; return 0; }
int json_array_append(json_t *array, json_t *value) { (void)array; (void)value; return 0; }
int json_array_append_new(json_t *array, json_t *value) { (void)array; (void)value; return 0; }
void json_decref(json_t *json) { (void)json; }
