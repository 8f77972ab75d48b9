/* The drive board's protocol and safety state machine. Portable: the caller feeds received
 * bytes and the millisecond clock, calls iw_board_tick from its main loop, sets the relay
 * from iw_board_output after every call, and sends what the tx callback hands it.
 * inchworm_mj/bridge/emulator.py (Board) is the same machine in Python. */
#ifndef IW_BOARD_H
#define IW_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "iw_protocol.h"

typedef void (*iw_tx_fn)(void *ctx, const uint8_t *data, size_t n);

#define IW_NO_CURRENT 0xFFFFu   /* iw_board_tick: no current sensor */
#define IW_NO_TEMP INT16_MIN    /* iw_board_tick: no temperature sensor */

typedef struct {
    iw_tx_fn tx;
    void *tx_ctx;
    uint32_t device_id;
    uint16_t seq;
    /* receiver */
    uint8_t rx[IW_MAX_WIRE];
    size_t rx_len;
    bool rx_overflow;
    uint16_t rx_errors;
    /* drive and output */
    bool drive_set, output, was_on;
    iw_set_drive drive;
    uint32_t on_since_ms, off_since_ms;
    bool heartbeat_seen;
    uint32_t last_heartbeat_ms, last_telemetry_ms;
    uint8_t fault;
    /* the last command and its reply, re-sent when the host retransmits it */
    bool have_last;
    uint16_t last_seq;
    uint8_t last_type;
    uint8_t last_reply[IW_MAX_WIRE + 1];
    size_t last_reply_len;
} iw_board;

/* reset_fault: IW_FAULT_WATCHDOG_RESET when the MCU was reset by its watchdog, else 0 */
void iw_board_init(iw_board *b, uint32_t device_id, uint32_t now_ms, uint8_t reset_fault,
                   iw_tx_fn tx, void *tx_ctx);
void iw_board_rx(iw_board *b, uint8_t byte, uint32_t now_ms);
/* measured_ma / temp_cdeg: sensor readings, or IW_NO_CURRENT / IW_NO_TEMP */
void iw_board_tick(iw_board *b, uint32_t now_ms, uint16_t measured_ma, int16_t temp_cdeg);
bool iw_board_output(const iw_board *b);

#endif
