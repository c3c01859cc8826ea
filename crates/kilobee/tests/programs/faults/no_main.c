/* A program that forgot main(): nothing would ever call kilo_start. */
#include "fault.h"

void setup(void) {}

void loop(void) { mydata->loops++; }
