/* host_sim's board identity (hal_id.h): a virtual board has no factory
 * UID, so host_sim gives each one its own (sma_sim run --serial, else one
 * derived from the node it boots at), and the build id is the sma_sim
 * executable's own GNU build-id note. */
#ifndef HAL_ID_SIM_H
#define HAL_ID_SIM_H

#include <stdint.h>

/* The virtual board's UID, as hal_uid will return it. */
void hal_id_sim_set_uid(const uint32_t uid[3]);

/* The UID of virtual board 'serial': word 2 the constant "SMAS" and
 * words 0, 1 from the serial, so boards given different serials differ
 * and one board keeps its UID across runs. */
void hal_id_sim_uid_of(uint32_t serial, uint32_t out[3]);

#endif
