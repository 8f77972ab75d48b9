/* The hardware the firmware drives, for startup.c and main.c. */
#ifndef BOARD_IO_H
#define BOARD_IO_H

#include <stdbool.h>

/* The relay input: PA8 (Arduino D7 on the NUCLEO-F411RE), push-pull, active high. */
void relay_init_off(void);
void relay_set(bool on);

#endif
