/* The board's identity: the MCU's factory unique ID and the build id of
 * the running image. Read in the main loop only (the answer to command
 * IDENTIFY, docs/protocol.md "Boards on a bus"), never in the tick. */
#ifndef HAL_ID_H
#define HAL_ID_H

#include <stdint.h>

/* The 96-bit unique device ID: out[0] = U_ID[31:0], out[1] = U_ID[63:32],
 * out[2] = U_ID[95:64] (RM0440 "Device electronic signature", "Unique
 * device ID register (96 bits)"; hal/sim: a value per virtual board). */
void hal_uid(uint32_t out[3]);

/* The first 4 bytes of the running executable's GNU build-id note
 * (ld --build-id: a hash of the linked image), byte 0 the most significant;
 * 0 when the image has none. */
uint32_t hal_build_id(void);

#endif
