/* Frame parsing and formatting of the cr-design controller protocol (docs/protocol.md).
 * Plain C99, no AVR headers: it compiles for the ATmega328P and on the host (tests). */
#ifndef CR_PROTOCOL_H
#define CR_PROTOCOL_H

#include <stdint.h>

#define PROTO_VERSION 1
#define PROTO_MAX_FRAME 64 /* bytes, newline included */
#define PROTO_MAX_ARGS 3 /* LIM <channel> <lo> <hi> */

enum proto_error {
    ERR_NONE = 0,
    ERR_BAD_FRAME = 1,
    ERR_UNKNOWN_COMMAND = 2,
    ERR_BAD_ARGUMENT = 3,
    ERR_LIMIT = 4,
    ERR_FAULTED = 5,
    ERR_BUSY = 6,
    ERR_BAD_CHANNEL = 7
};

typedef struct {
    uint8_t seq;
    const char *cmd;   /* points into the caller's line buffer (NUL-terminated by the parser) */
    uint8_t n_args;    /* arguments found (may exceed PROTO_MAX_ARGS: then only counted) */
    int64_t args[PROTO_MAX_ARGS];
} proto_request;

uint8_t proto_crc8(const char *data, uint8_t len);

/* Parse one request line (without '\n'; trailing '\r' allowed) in place.
 * Returns 0 when the frame is valid, -1 when it is a bad frame. */
int8_t proto_parse_request(char *line, uint8_t len, proto_request *req);

/* Reply builder: begin, then fields, then end; returns the frame length (newline included). */
uint8_t proto_reply_begin(char *out, uint8_t seq, uint8_t err);
uint8_t proto_reply_int(char *out, uint8_t pos, int32_t value);
uint8_t proto_reply_str(char *out, uint8_t pos, const char *s);
uint8_t proto_reply_end(char *out, uint8_t pos);

#endif
