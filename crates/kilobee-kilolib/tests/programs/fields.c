/* A user data struct with every kind of field the debugger flattens: built
 * by kilobee for its DWARF, and natively with -DREFERENCE to print each
 * field's offsetof and sizeof (tests/dwarf.rs compares the two). */
#include <stddef.h>
#include <stdint.h>

typedef struct {
    int32_t a;
    uint8_t b[3];
} INNER;

typedef enum { IDLE, BUSY } MODE;

typedef struct {
    int8_t s;
    uint16_t u;
    float f;
    INNER inner;
    double big[20];
    char name[6];
    int16_t pair[2];
    uint8_t *p;
    MODE mode;
    unsigned flag : 1;
    double d;
} USERDATA;

#ifdef REFERENCE
#include <stdio.h>
#define FIELD(x) printf("%s %zu %zu\n", #x, offsetof(USERDATA, x), sizeof(((USERDATA *)0)->x))
int main(void) {
    FIELD(s);
    FIELD(u);
    FIELD(f);
    FIELD(inner.a);
    FIELD(inner.b[0]);
    FIELD(inner.b[1]);
    FIELD(inner.b[2]);
    FIELD(big);
    FIELD(name);
    FIELD(pair[0]);
    FIELD(pair[1]);
    FIELD(p);
    FIELD(mode);
    FIELD(d);
    return 0;
}
#else
#include <kilolib.h>
#include <kilombo.h>

REGISTER_USERDATA(USERDATA)

int8_t offset = -3;
char label[8] = "fields";

static void setup(void) { mydata->s = offset; }
static void loop(void) { mydata->u++; }

int main(void) {
    kilo_init();
    kilo_start(setup, loop);
    return 0;
}
#endif
