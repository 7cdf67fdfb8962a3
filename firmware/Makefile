# cr-design controller firmware: ATmega328P at 16 MHz (Arduino Uno / Nano), avr-gcc + avr-libc.
#   make            build build/cr_controller.hex (TB6612FNG bridge)
#   make BRIDGE=DRV8833
#   make MOTORS=2   two motors, one per bridge channel (the ATmega328P has the pins for 1 or 2)
#   make flash PORT=/dev/ttyACM0     (avrdude, Arduino bootloader)
#   make host       build/libcrfw.so: the controller logic for the host (tests, emulator; MOTORS up to 4)
MCU    ?= atmega328p
F_CPU  ?= 16000000UL
PORT   ?= /dev/ttyACM0
BRIDGE ?= TB6612FNG
MOTORS ?= 1
CFLAGS  = -std=c99 -Wall -Wextra -Werror -DCTL_MOTORS=$(MOTORS)
AVRFLAGS = -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -ffunction-sections -fdata-sections -Wl,--gc-sections
ifeq ($(BRIDGE),DRV8833)
AVRFLAGS += -DBRIDGE_DRV8833
endif
SRC    = src/main.c src/controller.c src/protocol.c
LOGIC  = src/controller.c src/protocol.c

all: build/cr_controller.hex

build/cr_controller.elf: $(SRC) src/controller.h src/protocol.h
	@mkdir -p build
	avr-gcc $(AVRFLAGS) $(CFLAGS) -o $@ $(SRC)
	avr-size $@

build/cr_controller.hex: build/cr_controller.elf
	avr-objcopy -O ihex -R .eeprom $< $@

flash: build/cr_controller.hex
	avrdude -c arduino -p m328p -P $(PORT) -b 115200 -U flash:w:$<:i

host: build/libcrfw.so

build/libcrfw.so: $(LOGIC) src/controller.h src/protocol.h
	@mkdir -p build
	$(CC) $(CFLAGS) -O2 -shared -fPIC -o $@ $(LOGIC)

clean:
	rm -rf build

.PHONY: all flash host clean
