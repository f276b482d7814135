/* Host implementation of the board's I/O for host_sim: turns the simulated
 * bed's physical quantities into the raw codes the board's ADCs, encoder
 * timer and DAC exchange, so the core's calibration path runs in
 * simulation exactly as on the target. The target's drivers implement the
 * same raw interface (ctl_raw_t in, ctl_out_t out) in hal/stm32g4.
 */
#ifndef BED_IO_H
#define BED_IO_H

#include "ctl_step.h"
#include "plant.h"
#include "sensors.h"

/* Sample the bed: load cells, wire voltages (V = I R with the current that
 * flowed during the last tick) and the encoder. */
void bed_io_sample(sensors_t *sens, const plant_out_t *po,
                    const double i_a[2], ctl_raw_t *raw);

/* Drive the amplifiers: DAC codes and enable -> wire currents. */
void bed_io_drive(const sensors_t *sens, const ctl_out_t *out, double i_a[2]);

#endif
