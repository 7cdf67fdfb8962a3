/* Controller logic; see controller.h. Keep in step with cr_design/hardware/controller.py. */
#include <string.h>
#include "controller.h"

uint16_t ctl_size(void) { return (uint16_t)sizeof(ctl_t); }
uint8_t ctl_motors(void) { return CTL_MOTORS; }

void ctl_init(ctl_t *c)
{
    memset(c, 0, sizeof *c);
    c->hb_ms = HB_DEFAULT_MS;
    for (uint8_t m = 0; m < CTL_MOTORS; m++) {
        c->ch[m].state = ST_IDLE;
        c->ch[m].fault = FAULT_NONE;
        c->ch[m].lim_lo = -LIM_DEFAULT;
        c->ch[m].lim_hi = LIM_DEFAULT;
    }
}

static int32_t pos_of(const chan_t *h) { return h->raw - h->offset; }

/* C division truncates toward zero, as the Python mirror's tdiv. */
static void brake(chan_t *h, uint8_t state, uint8_t fault)
{
    h->state = state;
    h->fault = fault;
    h->pwm = 0;
}

static uint8_t start_move(chan_t *h, int64_t target)
{
    if (h->state == ST_FAULT) return ERR_FAULTED;
    if (target < h->lim_lo || target > h->lim_hi) return ERR_LIMIT;
    h->target = (int32_t)target;
    h->settle = 0;
    if (h->state != ST_MOVING) { /* a new target while moving keeps the stall window going */
        h->stall_ms = 0;
        h->stall_sum = 0;
        h->stall_ref = pos_of(h);
    }
    h->state = ST_MOVING;
    return ERR_NONE;
}

/* n_args without the channel; per_channel: takes an optional leading channel argument */
static const struct { const char *name; uint8_t n_args, per_channel; } COMMANDS[] = {
    {"ID", 0, 0}, {"PING", 0, 0}, {"STAT", 0, 1}, {"MOVE", 1, 1}, {"STOP", 0, 1},
    {"ZERO", 0, 1}, {"HOME", 0, 1}, {"LIM", 2, 1}, {"HB", 1, 0}, {"CHAN", 0, 0},
};
enum { C_ID, C_PING, C_STAT, C_MOVE, C_STOP, C_ZERO, C_HOME, C_LIM, C_HB, C_CHAN, N_COMMANDS };

uint8_t ctl_handle_line(ctl_t *c, char *line, uint16_t len, char *out)
{
    uint16_t i;
    for (i = 0; i < len; i++)
        if (line[i] != '\r' && line[i] != '\n') break;
    if (i == len) return 0; /* empty line: no reply */
    while (len > 0 && (line[len - 1] == '\r' || line[len - 1] == '\n')) len--;
    proto_request req;
    if (len + 1 > PROTO_MAX_FRAME || proto_parse_request(line, (uint8_t)len, &req) != 0)
        return proto_reply_end(out, proto_reply_begin(out, 0, ERR_BAD_FRAME));
    c->last_rx_ms = c->now_ms;

    uint8_t cmd;
    for (cmd = 0; cmd < N_COMMANDS; cmd++)
        if (strcmp(req.cmd, COMMANDS[cmd].name) == 0) break;
    uint8_t err = ERR_NONE, has_channel = 0;
    if (cmd == N_COMMANDS) {
        err = ERR_UNKNOWN_COMMAND;
    } else {
        has_channel = COMMANDS[cmd].per_channel && req.n_args == COMMANDS[cmd].n_args + 1;
        if (req.n_args != COMMANDS[cmd].n_args && !has_channel) err = ERR_BAD_ARGUMENT;
        for (i = 0; i < req.n_args && i < PROTO_MAX_ARGS; i++)
            if (req.args[i] < INT32_MIN || req.args[i] > INT32_MAX) err = ERR_BAD_ARGUMENT;
    }
    if (err == ERR_NONE && has_channel && (req.args[0] < 0 || req.args[0] >= CTL_MOTORS))
        err = ERR_BAD_CHANNEL;
    if (err != ERR_NONE)
        return proto_reply_end(out, proto_reply_begin(out, req.seq, err));
    chan_t *h = &c->ch[has_channel ? (uint8_t)req.args[0] : 0];
    const int64_t *a = req.args + has_channel; /* the arguments after the channel */

    uint8_t pos;
    switch (cmd) {
    case C_ID:
        pos = proto_reply_begin(out, req.seq, ERR_NONE);
        pos = proto_reply_str(out, pos, FW_NAME);
        pos = proto_reply_int(out, pos, PROTO_VERSION);
        pos = proto_reply_int(out, pos, FW_VERSION);
        return proto_reply_end(out, pos);
    case C_CHAN:
        pos = proto_reply_begin(out, req.seq, ERR_NONE);
        pos = proto_reply_int(out, pos, CTL_MOTORS);
        return proto_reply_end(out, pos);
    case C_STAT:
        pos = proto_reply_begin(out, req.seq, ERR_NONE);
        pos = proto_reply_int(out, pos, h->state);
        pos = proto_reply_int(out, pos, h->fault);
        pos = proto_reply_int(out, pos, pos_of(h));
        pos = proto_reply_int(out, pos, h->target);
        pos = proto_reply_int(out, pos, h->pwm);
        return proto_reply_end(out, pos);
    case C_PING:
        break;
    case C_MOVE:
        err = start_move(h, a[0]);
        break;
    case C_HOME:
        err = start_move(h, 0);
        break;
    case C_STOP: /* without a channel: every motor */
        for (uint8_t m = 0; m < CTL_MOTORS; m++) {
            chan_t *s = has_channel ? h : &c->ch[m];
            brake(s, ST_IDLE, FAULT_NONE);
            s->target = pos_of(s);
            if (has_channel) break;
        }
        break;
    case C_ZERO:
        if (h->state == ST_MOVING) { err = ERR_BUSY; break; }
        h->offset = h->raw;
        h->target = 0;
        break;
    case C_LIM:
        if (h->state == ST_MOVING) { err = ERR_BUSY; break; }
        if (a[0] >= a[1]) { err = ERR_BAD_ARGUMENT; break; }
        h->lim_lo = (int32_t)a[0];
        h->lim_hi = (int32_t)a[1];
        break;
    case C_HB:
        if (a[0] < HB_MIN_MS || a[0] > HB_MAX_MS) { err = ERR_BAD_ARGUMENT; break; }
        c->hb_ms = (uint16_t)a[0];
        break;
    }
    return proto_reply_end(out, proto_reply_begin(out, req.seq, err));
}

static int16_t tick_channel(ctl_t *c, chan_t *h, int32_t raw_counts)
{
    h->raw = raw_counts;
    int32_t pos = pos_of(h);
    if (c->now_ms % 10 == 0) {
        h->vel10 = pos - h->pos10;
        h->pos10 = pos;
    }
    if (h->state != ST_MOVING) {
        h->pwm = 0;
        return 0;
    }
    if ((uint32_t)(c->now_ms - c->last_rx_ms) > c->hb_ms) {
        brake(h, ST_FAULT, FAULT_HEARTBEAT);
        return 0;
    }
    /* beyond a soft limit and still moving away from it: a reversed motor or encoder runs away */
    if (((int64_t)pos < (int64_t)h->lim_lo - LIM_MARGIN && h->vel10 < 0) ||
        ((int64_t)pos > (int64_t)h->lim_hi + LIM_MARGIN && h->vel10 > 0)) {
        brake(h, ST_FAULT, FAULT_LIMIT);
        return 0;
    }
    int64_t err = (int64_t)h->target - pos;
    int32_t e = err > ERR_CLAMP ? ERR_CLAMP : (err < -ERR_CLAMP ? -ERR_CLAMP : (int32_t)err);
    int32_t u = e * KP_NUM / KP_DEN - h->vel10 * KD_NUM / KD_DEN;
    if (err > TOL && u > 0 && u < UMIN)
        u = UMIN;
    else if (err < -TOL && u < 0 && u > -UMIN)
        u = -UMIN;
    if (u > UMAX) u = UMAX;
    if (u < -UMAX) u = -UMAX;
    if (err >= -TOL && err <= TOL) {
        u = 0;
        h->settle++;
        if (h->settle >= SETTLE_MS) {
            brake(h, ST_IDLE, FAULT_NONE);
            return 0;
        }
    } else {
        h->settle = 0;
    }
    h->stall_ms++;
    h->stall_sum += (uint32_t)(u < 0 ? -u : u);
    if (h->stall_ms >= STALL_WINDOW_MS) {
        int32_t moved = pos - h->stall_ref;
        if (moved < 0) moved = -moved;
        if (h->stall_sum >= (uint32_t)STALL_DUTY * STALL_WINDOW_MS && moved < STALL_COUNTS) {
            brake(h, ST_FAULT, FAULT_STALL);
            return 0;
        }
        h->stall_ms = 0;
        h->stall_sum = 0;
        h->stall_ref = pos;
    }
    h->pwm = (int16_t)u;
    return (int16_t)u;
}

void ctl_tick(ctl_t *c, const int32_t *raw_counts, int16_t *duty)
{
    c->now_ms++;
    for (uint8_t m = 0; m < CTL_MOTORS; m++)
        duty[m] = tick_channel(c, &c->ch[m], raw_counts[m]);
}
