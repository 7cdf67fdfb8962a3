/* cr-design controller firmware for an ATmega328P at 16 MHz (Arduino Uno / Nano / Pro Mini).
 *
 * Drives one or two (-DCTL_MOTORS=2: one per channel, each winding its own tendons) Pololu micro
 * metal gearmotors (item 3078, 248.98:1, magnetic encoder 12 CPR on the motor shaft) through the
 * two channels of a TB6612FNG (default) or a DRV8833 (-DBRIDGE_DRV8833) dual H-bridge, closes
 * the position loops at 1 kHz and speaks docs/protocol.md on the USB serial port at 115200 8N1.
 * The ATmega328P has the pins for two motors; the host build of the logic takes up to four.
 * The logic (protocol, state machine, position loop, heartbeat / stall / limit watchdogs) is in
 * controller.c and protocol.c, which the host tests compile and run; this file only wires it to
 * the hardware. The AVR watchdog resets the board (motor off) if the main loop ever hangs.
 *
 * Pins (Arduino names):
 *   motor 0: D2 (PD2, INT0) encoder A, D3 (PD3, INT1) encoder B
 *   motor 1: A0 (PC0, PCINT8) encoder A, A1 (PC1, PCINT9) encoder B
 *   TB6612FNG: D9 (PB1, OC1A) PWMA, D7 (PD7) AIN1, D8 (PB0) AIN2, D4 (PD4) STBY;
 *              D10 (PB2, OC1B) PWMB, D5 (PD5) BIN1, D6 (PD6) BIN2
 *   DRV8833:   D9 (PB1, OC1A) AIN1, D10 (PB2, OC1B) AIN2, D4 (PD4) nSLEEP;
 *              D6 (PD6, OC0A) BIN1, D5 (PD5, OC0B) BIN2
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>
#include <stdint.h>

#include "controller.h"

#if CTL_MOTORS > 2
#error "CTL_MOTORS: the ATmega328P board has the pins for 1 or 2 motors (the host build takes up to 4)"
#endif

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#define BAUD 115200UL
#define RX_SIZE 128 /* power of two */

static volatile int32_t encoder_counts[CTL_MOTORS];
static volatile uint8_t encoder_state[CTL_MOTORS];
static volatile uint8_t ticks_pending;
static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;

/* Disable the watchdog as early as possible after a watchdog reset (it stays enabled). */
void wdt_init(void) __attribute__((naked, used, section(".init3")));
void wdt_init(void)
{
    MCUSR = 0;
    wdt_disable();
}

/* -- H-bridge -------------------------------------------------------------------------------- */
static void bridge_init(void)
{
    DDRB |= _BV(PB1) | _BV(PB0) | _BV(PB2);
    DDRD |= _BV(PD7) | _BV(PD4);
    /* Timer1: 8-bit phase-correct PWM, no prescaler: 16 MHz / 510 = 31.4 kHz (inaudible) */
    TCCR1A = _BV(WGM10);
    TCCR1B = _BV(CS10);
    OCR1A = 0;
    OCR1B = 0;
#if CTL_MOTORS > 1
    DDRD |= _BV(PD5) | _BV(PD6);
#ifdef BRIDGE_DRV8833
    /* Timer0 for motor 1's two inputs: phase-correct PWM, no prescaler, as Timer1 */
    TCCR0A = _BV(WGM00);
    TCCR0B = _BV(CS00);
    OCR0A = 0;
    OCR0B = 0;
#endif
#endif
    PORTD |= _BV(PD4); /* STBY / nSLEEP high: bridge enabled */
}

/* duty -255..255 of motor m; 0 = short brake (both low-side on), which holds the gearbox still */
static void bridge_set(uint8_t m, int16_t duty)
{
#ifdef BRIDGE_DRV8833
    /* slow decay: one input high, PWM on the other (inverted duty); brake: both high */
    uint8_t d = (uint8_t)(duty < 0 ? -duty : duty);
    if (m == 0) {
        if (duty == 0) {
            TCCR1A = _BV(WGM10);
            PORTB |= _BV(PB1) | _BV(PB2);
        } else if (duty > 0) {
            TCCR1A = _BV(WGM10) | _BV(COM1B1);
            PORTB |= _BV(PB1);
            OCR1B = (uint8_t)(255 - d);
        } else {
            TCCR1A = _BV(WGM10) | _BV(COM1A1);
            PORTB |= _BV(PB2);
            OCR1A = (uint8_t)(255 - d);
        }
        return;
    }
    if (duty == 0) {
        TCCR0A = _BV(WGM00);
        PORTD |= _BV(PD6) | _BV(PD5);
    } else if (duty > 0) {
        TCCR0A = _BV(WGM00) | _BV(COM0B1);
        PORTD |= _BV(PD6);
        OCR0B = (uint8_t)(255 - d);
    } else {
        TCCR0A = _BV(WGM00) | _BV(COM0A1);
        PORTD |= _BV(PD5);
        OCR0A = (uint8_t)(255 - d);
    }
#else
    /* motor 0: AIN1 PD7, AIN2 PB0, PWMA OC1A (PB1); motor 1: BIN1 PD5, BIN2 PD6, PWMB OC1B (PB2) */
    volatile uint8_t *in2_port = m == 0 ? &PORTB : &PORTD;
    uint8_t in1 = m == 0 ? _BV(PD7) : _BV(PD5), in2 = m == 0 ? _BV(PB0) : _BV(PD6);
    uint8_t com = m == 0 ? _BV(COM1A1) : _BV(COM1B1), pwm_pin = m == 0 ? _BV(PB1) : _BV(PB2);
    if (duty == 0) {
        PORTD |= in1;
        *in2_port |= in2;           /* IN1 = IN2 = H: short brake */
        TCCR1A &= (uint8_t)~com;
        PORTB |= pwm_pin;           /* PWM pin high */
        return;
    }
    if (duty > 0) {
        PORTD |= in1;
        *in2_port &= (uint8_t)~in2;
    } else {
        PORTD &= (uint8_t)~in1;
        *in2_port |= in2;
        duty = (int16_t)-duty;
    }
    if (m == 0) OCR1A = (uint8_t)duty;
    else OCR1B = (uint8_t)duty;
    TCCR1A |= com;
#endif
}

/* -- encoders: 4x quadrature decoding on both edges of both channels ----------------------- */
static const int8_t QUAD[16] = {0, 1, -1, 0, -1, 0, 0, 1, 1, 0, 0, -1, 0, -1, 1, 0};

static void encoder_update(uint8_t m, uint8_t ab)
{
    encoder_counts[m] += QUAD[(encoder_state[m] << 2) | ab];
    encoder_state[m] = ab;
}

ISR(INT0_vect) { encoder_update(0, (uint8_t)((PIND >> PD2) & 0x03)); }
ISR(INT1_vect, ISR_ALIASOF(INT0_vect));
#if CTL_MOTORS > 1
ISR(PCINT1_vect) { encoder_update(1, (uint8_t)(PINC & 0x03)); }
#endif

static void encoder_init(void)
{
    DDRD &= (uint8_t)~(_BV(PD2) | _BV(PD3));
    PORTD |= _BV(PD2) | _BV(PD3); /* pull-ups (the Pololu encoder has push-pull outputs; harmless) */
    encoder_state[0] = (uint8_t)((PIND >> PD2) & 0x03);
    EICRA = _BV(ISC00) | _BV(ISC10); /* any change */
    EIMSK = _BV(INT0) | _BV(INT1);
#if CTL_MOTORS > 1
    DDRC &= (uint8_t)~(_BV(PC0) | _BV(PC1));
    PORTC |= _BV(PC0) | _BV(PC1);
    encoder_state[1] = (uint8_t)(PINC & 0x03);
    PCMSK1 = _BV(PCINT8) | _BV(PCINT9);
    PCICR = _BV(PCIE1);
#endif
}

static void encoder_read(int32_t *out)
{
    uint8_t sreg = SREG;
    cli();
    for (uint8_t m = 0; m < CTL_MOTORS; m++) out[m] = encoder_counts[m];
    SREG = sreg;
}

/* -- 1 kHz tick ------------------------------------------------------------------------------ */
static void tick_init(void)
{
    TCCR2A = _BV(WGM21);             /* CTC */
    TCCR2B = _BV(CS22);              /* /64 */
    OCR2A = (uint8_t)(F_CPU / 64 / 1000 - 1);
    TIMSK2 = _BV(OCIE2A);
}

ISR(TIMER2_COMPA_vect)
{
    if (ticks_pending < 255) ticks_pending++;
}

/* -- UART ------------------------------------------------------------------------------------ */
static void uart_init(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = (uint16_t)((F_CPU / (8UL * BAUD)) - 1 + ((F_CPU % (8UL * BAUD)) * 2 >= 8UL * BAUD ? 1 : 0));
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
}

ISR(USART_RX_vect)
{
    uint8_t c = UDR0;
    uint8_t next = (uint8_t)((rx_head + 1) & (RX_SIZE - 1));
    if (next != rx_tail) {
        rx_buf[rx_head] = c;
        rx_head = next;
    }
}

static int16_t uart_getc(void)
{
    if (rx_head == rx_tail) return -1;
    uint8_t c = rx_buf[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1) & (RX_SIZE - 1));
    return c;
}

static void uart_write(const char *s, uint8_t n)
{
    for (uint8_t i = 0; i < n; i++) {
        while (!(UCSR0A & _BV(UDRE0))) wdt_reset();
        UDR0 = (uint8_t)s[i];
    }
}

/* -- main loop ------------------------------------------------------------------------------- */
static ctl_t ctl;

static void run_ticks(void)
{
    int32_t counts[CTL_MOTORS];
    int16_t duty[CTL_MOTORS];
    while (ticks_pending) {
        cli();
        ticks_pending--;
        sei();
        encoder_read(counts);
        ctl_tick(&ctl, counts, duty);
        for (uint8_t m = 0; m < CTL_MOTORS; m++) bridge_set(m, duty[m]);
    }
}

int main(void)
{
    char line[PROTO_MAX_FRAME];
    char reply[PROTO_MAX_FRAME + 4];
    uint8_t len = 0, overflow = 0;

    bridge_init();
    for (uint8_t m = 0; m < CTL_MOTORS; m++) bridge_set(m, 0);
    encoder_init();
    uart_init();
    tick_init();
    ctl_init(&ctl);
    wdt_enable(WDTO_60MS);
    sei();

    for (;;) {
        wdt_reset();
        run_ticks();
        int16_t c = uart_getc();
        if (c < 0) continue;
        if (c != '\n') {
            if (len < sizeof line) line[len++] = (char)c;
            else overflow = 1;
            continue;
        }
        uint8_t n;
        if (overflow) /* longer than a frame: not executed, answered as a bad frame */
            n = proto_reply_end(reply, proto_reply_begin(reply, 0, ERR_BAD_FRAME));
        else
            n = ctl_handle_line(&ctl, line, len, reply);
        len = 0;
        overflow = 0;
        run_ticks();
        if (n) uart_write(reply, n);
    }
}
