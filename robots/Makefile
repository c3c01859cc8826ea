# Kilobot programs for the robots, built with avr-gcc against the real
# kilolib (not part of kilobee; see README.md):
#
#   make KILOLIB=/path/to/kilolib                    # build/*.hex, linked with kilolib.a
#   make KILOLIB=/path/to/kilolib DEFINES="-DLAMBDA=90 -DPI_1=20"
#   make check                                       # compile with kilobee's headers, object sizes
#   make check KILOLIB=/path/to/kilolib              # ... and link: sizes of the .elf on the robot
#   make objects [KILOLIB=...]                       # compile only
#
# Needs avr-gcc, avr-libc, avr-objcopy, avr-size (Debian: gcc-avr avr-libc binutils-avr).
# Parameters go in DEFINES; CFLAGS adds flags after the robot's own, which
# stay. A change of DEFINES, CFLAGS or KILOLIB rebuilds everything.

PROGRAMS := beacon bee botsseen counter distance gradient messages relay still timing walk
MCU := atmega328p
BUILD := build
KILOBEE_INCLUDE := ../crates/kilobee-kilolib/c/include
# kilolib's own flags for the ATmega328P (its Makefile), -Os for size.
KILOBOT_CFLAGS := -mmcu=$(MCU) -Os -funsigned-char -funsigned-bitfields -fpack-struct -fshort-enums \
                  -fno-common -DF_CPU=8000000 -Wall -Wextra
# Not taken from the environment: a host CFLAGS (-march=...) means nothing to avr-gcc.
CFLAGS :=
DEFINES :=
# The real kilolib's headers first: only kilombo.h then comes from kilobee.
INCLUDES := $(if $(KILOLIB),-I$(KILOLIB)) -I$(KILOBEE_INCLUDE)
KILOLIB_A := $(KILOLIB)/build/kilolib.a

ALL_CFLAGS := $(strip $(KILOBOT_CFLAGS) $(CFLAGS) $(DEFINES) $(INCLUDES))
OBJECTS := $(PROGRAMS:%=$(BUILD)/%.o)
ELFS := $(PROGRAMS:%=$(BUILD)/%.elf)
HEXES := $(PROGRAMS:%=$(BUILD)/%.hex)

ifeq ($(KILOLIB),)
all:
	@echo "set KILOLIB to a kilolib checkout with build/kilolib.a (make KILOLIB=/path/to/kilolib); make check builds without it"; exit 1
else
all: $(HEXES)
	avr-size $(ELFS)
endif

objects: $(OBJECTS)

check: $(OBJECTS) $(if $(KILOLIB),$(ELFS))
	@echo "objects (kilobee's headers$(if $(KILOLIB), after kilolib's), no kilolib: flash = text + data, SRAM = data + bss)"
	@avr-size $(OBJECTS)
ifneq ($(KILOLIB),)
	@echo "linked with $(KILOLIB_A), as flashed: flash = text + data, SRAM = data + bss (before the stack)"
	@avr-size $(ELFS)
endif

# The flags of the last build, rewritten only when they change: every object
# depends on it, so new DEFINES rebuild the objects and the hex files.
$(BUILD)/flags: FORCE | $(BUILD)
	@printf '%s\n' '$(subst ','\'',$(ALL_CFLAGS))' | cmp -s - $@ || printf '%s\n' '$(subst ','\'',$(ALL_CFLAGS))' > $@

$(BUILD):
	mkdir -p $@

$(BUILD)/%.o: %.c $(BUILD)/flags
	avr-gcc $(ALL_CFLAGS) -MMD -MP -c -o $@ $<

ifneq ($(KILOLIB),)
$(BUILD)/%.elf: $(BUILD)/%.o $(KILOLIB_A)
	avr-gcc $(KILOBOT_CFLAGS) $(CFLAGS) -o $@ $< $(KILOLIB_A)

$(BUILD)/%.hex: $(BUILD)/%.elf
	avr-objcopy -O ihex -R .eeprom -R .fuse -R .lock -R .signature $< $@

# Found when it exists; otherwise say how to make it.
$(KILOLIB_A):
	@echo "$@ not found: build it in kilolib with 'make build/kilolib.a' (KILOLIB=$(KILOLIB))"; exit 1
endif

clean:
	rm -rf $(BUILD)

-include $(OBJECTS:.o=.d)

.PHONY: all objects check clean FORCE
.SECONDARY: $(OBJECTS) $(ELFS)
