/* Kilombo's optional JSON state of one robot, in a file of its own. */
#include <kilombo.h>
#include <jansson.h>

#include "gradient.h"

extern USERDATA *mydata;

json_t *json_state(void) {
    json_t *state = json_object();
    json_object_set_new(state, "hops", json_integer(mydata->hops));
    return state;
}
