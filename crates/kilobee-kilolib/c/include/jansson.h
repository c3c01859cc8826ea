/* jansson.h: the few Jansson calls Kilombo programs make in their optional
 * json_state callback, so that they compile and link in kilobee (which does
 * not write JSON states: the calls do nothing and return NULL or 0).
 * Emulator builds only. */
#ifndef KILOBEE_JANSSON_H
#define KILOBEE_JANSSON_H

typedef struct json_t json_t;

json_t *json_object(void);
json_t *json_array(void);
json_t *json_integer(long long value);
json_t *json_real(double value);
json_t *json_string(const char *value);
int json_object_set(json_t *object, const char *key, json_t *value);
int json_object_set_new(json_t *object, const char *key, json_t *value);
int json_array_append(json_t *array, json_t *value);
int json_array_append_new(json_t *array, json_t *value);
void json_decref(json_t *json);

#endif
