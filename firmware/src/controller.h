/* Controller logic: protocol dispatch, state machine, position loop and watchdogs.
 * Plain C99 without AVR headers; main.c wires it to the hardware, the host tests load it as a
 * shared library. cr_design/hardware/controller.py mirrors it; tests check they agree and that
 * these constants equal the Python ones. */
#ifndef CR_CONTROLLER_H
#define CR_CONTROLLER_H

#include <stdint.h>
#include "protocol.h"

#define FW_NAME "CRCTL"
#define FW_VERSION 2
/* Motors (channels) of this build, 1..4: make MOTORS=2, or -DCTL_MOTORS=2. */
#ifndef CTL_MOTORS
#define CTL_MOTORS 1
#endif
#if CTL_MOTORS < 1 || CTL_MOTORS > 4
#error "CTL_MOTORS: must be 1..4"
#endif
#define KP_NUM 3
#define KP_DEN 4
#define KD_NUM 3
#define KD_DEN 2
#define UMIN 40
#define UMAX 255
#define TOL 3
#define SETTLE_MS 30
#define STALL_WINDOW_MS 200
#define STALL_DUTY 120
#define STALL_COUNTS 20
#define LIM_MARGIN 50
#define LIM_DEFAULT 1000000
#define HB_DEFAULT_MS 500
#define HB_MIN_MS 100
#define HB_MAX_MS 10000
#define ERR_CLAMP 100000

enum ctl_state { ST_IDLE = 0, ST_MOVING = 1, ST_FAULT = 2 };
enum ctl_fault { FAULT_NONE = 0, FAULT_STALL = 1, FAULT_HEARTBEAT = 2, FAULT_LIMIT = 3 };

/* One motor's channel: its state, target, soft limits, loop and watchdog state. */
typedef struct {
    uint8_t state, fault;
    int32_t raw, offset, target, lim_lo, lim_hi;
    int16_t pwm;
    int32_t vel10, pos10;
    uint16_t settle, stall_ms;
    uint32_t stall_sum;
    int32_t stall_ref;
} chan_t;

typedef struct {
    uint32_t now_ms, last_rx_ms;
    uint16_t hb_ms;
    chan_t ch[CTL_MOTORS];
} ctl_t;

void ctl_init(ctl_t *c);
/* One 1 ms control tick with the raw encoder count of every motor (CTL_MOTORS of them); writes
 * their duties, -255..255 (0 = brake), into duty. */
void ctl_tick(ctl_t *c, const int32_t *raw_counts, int16_t *duty);
/* Execute one received line (without '\n'); writes the reply into out (PROTO_MAX_FRAME bytes)
 * and returns its length, or 0 when there is nothing to answer (an empty line). The line
 * buffer is modified. len > PROTO_MAX_FRAME - 1 is a bad frame (the UART code passes an
 * overflowed line that way). */
uint8_t ctl_handle_line(ctl_t *c, char *line, uint16_t len, char *out);
/* For ctypes: sizeof(ctl_t), and CTL_MOTORS. */
uint16_t ctl_size(void);
uint8_t ctl_motors(void);

#endif
