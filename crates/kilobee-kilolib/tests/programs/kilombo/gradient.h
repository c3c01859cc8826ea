/* Shared by the two files of a Kilombo-style program. */
#include <stdint.h>

typedef struct {
    uint8_t hops;
    message_t msg;
} USERDATA;
