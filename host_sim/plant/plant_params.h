/* Parameters of the simulated test bed (plant, mechanics, sensors): the
 * same table type and checks as the controller's (ctl_params.h), so
 * `--set` and `sma_sim params` treat both alike. Values with their thesis
 * sources are in docs/plant.md.
 */
#ifndef PLANT_PARAMS_H
#define PLANT_PARAMS_H

#include "ctl_params.h"

/* X(id, key, unit, default, min, max, integer, meaning) */
#define PLANT_PARAM_TABLE(X)                                                   \
    X(K, "plant.k", "N/W", 1.7f, 0.01f, 100.0f, 0,                             \
      "G(s) = K/(T s + 1): static gain, power -> force (eq. 4.15)")            \
    X(T, "plant.t", "s", 0.7579f, 0.001f, 100.0f, 0,                           \
      "G(s) time constant T (eq. 4.15)")                                       \
    X(HK, "plant.hk", "W/m", 260.0f, 0.0f, 1.0e5f, 0,                          \
      "H(s) = K e^{-sL}(T1 s+1)/(T2 s+1): gain, strain -> power (eq. 7.3)")    \
    X(HL, "plant.hl", "s", 0.008f, 0.0f, 0.1f, 0,                              \
      "H(s) delay L")                                                          \
    X(HT1, "plant.ht1", "s", 1.9894f, 0.0f, 100.0f, 0, "H(s) zero time T1")     \
    X(HT2, "plant.ht2", "s", 0.0159f, 0.0005f, 100.0f, 0, "H(s) pole time T2")  \
    X(RNOM, "plant.rnom", "ohm", 90.0f, 10.0f, 1000.0f, 0,                     \
      "resistance the thesis used to identify G: P = I^2 Rnom (4.2.2)")        \
    X(RCOLD, "plant.rcold", "ohm", 94.0f, 10.0f, 1000.0f, 0,                   \
      "wire resistance cold, martensite (fig. 6.12)")                          \
    X(RHOT, "plant.rhot", "ohm", 81.4f, 10.0f, 1000.0f, 0,                     \
      "wire resistance hot, austenite (fig. 6.12); < rcold")                   \
    X(RPHALF, "plant.rphalf", "W", 2.6f, 0.01f, 20.0f, 0,                      \
      "lagged power at which R is half-way from cold to hot")                  \
    X(RN, "plant.rn", "-", 8.0f, 0.5f, 20.0f, 0,                               \
      "steepness of R(P): R = Rhot + (Rcold-Rhot)/(1+(P/Phalf)^n)")            \
    X(TWOWAY, "plant.twoway", "N", 0.0f, 0.0f, 5.0f, 0,                        \
      "two-way slack a cold wire develops (bed effect, not in G(s)); 0 = off") \
    X(TWOWAY_P, "plant.twoway_p", "W", 0.05f, 0.001f, 10.0f, 0,                \
      "lagged power above which a wire stays warm enough to take up slack")   \
    X(TWOWAY_TAU, "plant.twoway_tau", "s", 0.5f, 0.01f, 100.0f, 0,             \
      "two-way effect time constant")                                         \
    X(PULLEY, "plant.pulley", "-", 0.0f, 0.0f, 1.0f, 1,                        \
      "pulley 0 = locked (force experiments), 1 = free (4.1)")                 \
    X(MASS, "plant.mass", "kg", 0.0f, 0.0f, 10.0f, 0,                          \
      "pendulum mass m on the pulley; 0.079 in 6.5 and ch. 7 (table 7.1)")     \
    X(INERTIA, "plant.inertia", "kg m^2", 0.00059f, 1e-6f, 1.0f, 0,            \
      "moment of inertia I of the moving link (table 7.1)")                    \
    X(DAMPING, "plant.damping", "kg m^2/s", 0.007f, 0.0f, 10.0f, 0,            \
      "torsional damping c (table 7.1)")                                       \
    X(XCM, "plant.xcm", "m", 0.07925f, 0.0f, 1.0f, 0,                          \
      "distance joint axis -> link centre of mass (table 7.1)")                \
    X(RADIUS, "plant.r", "m", 0.008f, 0.001f, 0.1f, 0,                         \
      "pulley radius r (table 7.1)")                                           \
    X(NOISE, "sensor.noise", "N", 0.0f, 0.0f, 1.0f, 0,                         \
      "load-cell noise std dev; 0 turns all sensor noise off (thesis +-5 mN)") \
    X(NOISE_HF, "sensor.noise_hf", "-", 0.0f, 0.0f, 1.0f, 1,                   \
      "noise spectrum: 0 white, 1 high-frequency (first difference of white)") \
    X(RESONANCE, "sensor.resonance", "-", 0.0f, 0.0f, 1.0f, 1,                 \
      "load-cell 280 Hz resonance, zeta 0.04 (eq. B.1) on (1) or off (0)")     \
    X(ANTIALIAS, "sensor.antialias", "-", 0.0f, 0.0f, 1.0f, 1,                 \
      "analog 2nd-order anti-alias RC filter (eq. B.2) on (1) or off (0)")     \
    X(LC_RANGE, "sensor.lc_range", "N", 9.0f, 1.0f, 100.0f, 0,                 \
      "load-cell ADC span is +-this (16-bit, 0.27 mN/code)")                   \
    X(V_RANGE, "sensor.v_range", "V", 100.0f, 1.0f, 1000.0f, 0,                \
      "wire-voltage ADC full scale (16-bit)")                                  \
    X(IMAX, "sensor.imax", "A", 0.8f, 0.01f, 2.0f, 0,                          \
      "amplifier current at DAC full scale and its limit")                    \
    X(LC_L_SCALE, "sensor.lc_l_scale", "-", 1.0f, 0.5f, 2.0f, 0,               \
      "left load cell: true sensitivity / nominal (calibration finds it)")    \
    X(LC_R_SCALE, "sensor.lc_r_scale", "-", 1.0f, 0.5f, 2.0f, 0,               \
      "right load cell: true sensitivity / nominal")                          \
    X(LC_L_ZERO, "sensor.lc_l_zero", "N", 0.0f, -3.0f, 3.0f, 0,                \
      "left load cell: reading at zero force (bridge / amplifier offset)")    \
    X(LC_R_ZERO, "sensor.lc_r_zero", "N", 0.0f, -3.0f, 3.0f, 0,                \
      "right load cell: reading at zero force")                               \
    X(ENC_OFFSET, "sensor.enc_offset", "count", 0.0f, -100000.0f, 100000.0f, 1, \
      "encoder count with the pendulum at rest (theta = 0)")                  \
    X(AMBIENT, "plant.ambient", "C", 20.0f, -40.0f, 80.0f, 0,                  \
      "ambient temperature (used by the thermal plant)")                       \
    PLANT_THERMAL_PARAM_TABLE(X)

/* The thermal plant's rows (--plant thermal; docs/plant.md, "thermal
 * plant", gives every value's source). Temperatures are unloaded; the
 * stress shifts them by sigma / thermal.cs. */
#define PLANT_THERMAL_PARAM_TABLE(X)                                           \
    X(TH_D, "thermal.d", "m", 100e-6f, 10e-6f, 1e-3f, 0,                       \
      "wire diameter (Flexinol 0.004 in)")                                     \
    X(TH_LEN, "thermal.len", "m", 0.8f, 0.01f, 10.0f, 0,                       \
      "total wire length, doubled up: each strand is len/2")                  \
    X(TH_DENS, "thermal.density", "kg/m^3", 6450.0f, 1000.0f, 20000.0f, 0,     \
      "NiTi density")                                                          \
    X(TH_CP, "thermal.cp", "J/(kg K)", 620.0f, 100.0f, 5000.0f, 0,             \
      "specific heat")                                                         \
    X(TH_LATENT, "thermal.latent", "J/kg", 12100.0f, 0.0f, 1e5f, 0,            \
      "latent heat of the martensite <-> austenite transformation")           \
    X(TH_H, "thermal.h", "W/(m^2 K)", 115.0f, 1.0f, 1e5f, 0,                   \
      "free-convection coefficient, still air")                                \
    X(TH_HFORCED, "thermal.h_forced", "W/(m^2 K)", 400.0f, 1.0f, 1e5f, 0,      \
      "forced-air coefficient (thesis 8.2.2), used when thermal.forced = 1")   \
    X(TH_FORCED, "thermal.forced", "-", 0.0f, 0.0f, 1.0f, 1,                   \
      "cooling: 0 = free convection, 1 = forced air")                          \
    X(TH_EMIS, "thermal.emis", "-", 0.3f, 0.0f, 1.0f, 0,                       \
      "emissivity for radiation to the room")                                 \
    X(TH_AS, "thermal.as", "C", 68.0f, -100.0f, 300.0f, 0,                     \
      "austenite start, unloaded (> thermal.mf)")                              \
    X(TH_AF, "thermal.af", "C", 78.0f, -100.0f, 300.0f, 0,                     \
      "austenite finish, unloaded (> thermal.as, > thermal.ms)")               \
    X(TH_MS, "thermal.ms", "C", 52.0f, -100.0f, 300.0f, 0,                     \
      "martensite start, unloaded (> thermal.mf)")                             \
    X(TH_MF, "thermal.mf", "C", 42.0f, -100.0f, 300.0f, 0,                     \
      "martensite finish, unloaded (< thermal.ms)")                            \
    X(TH_FN, "thermal.fn", "-", 0.3f, 0.0f, 1.0f, 0,                          \
      "narrow-hysteresis (reversible) fraction of the transformation, Mf..Af") \
    X(TH_CS, "thermal.cs", "MPa/K", 7.0f, 0.5f, 50.0f, 0,                      \
      "stress shift of the transformation temperatures (Clausius-Clapeyron)")  \
    X(TH_EA, "thermal.ea", "GPa", 75.0f, 1.0f, 500.0f, 0,                      \
      "Young's modulus, austenite")                                            \
    X(TH_EM, "thermal.em", "GPa", 28.0f, 1.0f, 500.0f, 0,                      \
      "Young's modulus, martensite")                                           \
    X(TH_EPSL, "thermal.epsl", "-", 0.04f, 0.0f, 0.1f, 0,                      \
      "transformation strain (Flexinol 4 %)")                                  \
    X(TH_EPS0, "thermal.eps0", "-", 0.038f, 0.0f, 0.1f, 0,                      \
      "strand strain at the locked / centred position, from austenite length") \
    X(TH_RHOA, "thermal.rho_a", "uOhm cm", 79.9f, 1.0f, 1000.0f, 0,            \
      "resistivity, austenite at 20 C (fit: 81.4 ohm hot)")                   \
    X(TH_RHOM, "thermal.rho_m", "uOhm cm", 84.95f, 1.0f, 1000.0f, 0,            \
      "resistivity, martensite (fit: 94 ohm cold, 4 % longer)")               \
    X(TH_TCR, "thermal.tcr", "1/K", 0.0f, -0.01f, 0.01f, 0,                    \
      "temperature coefficient of the austenite resistivity")                 \
    X(TH_RHOR, "thermal.rho_r", "uOhm cm", 4.0f, 0.0f, 1000.0f, 0,            \
      "extra resistivity of the R-phase at its peak (fig. 6.12 overshoot)")    \
    X(TH_RS, "thermal.rs", "C", 39.0f, -100.0f, 300.0f, 0,                     \
      "R-phase: on cooling it forms below this (unloaded) ...")               \
    X(TH_RF, "thermal.rf", "C", 4.0f, -100.0f, 300.0f, 0,                     \
      "... and has gone again below this (< thermal.rs)")                      \
    X(TH_RTAU, "thermal.rtau", "s", 0.02f, 0.001f, 10.0f, 0,                   \
      "R-phase fraction time constant (keeps R continuous)")                   \
    X(TH_HSLOPE, "thermal.h_slope", "1/K", 0.004f, 0.0f, 0.01f, 0,               \
      "free convection: relative rise of h per K of wire-to-room difference")  \
    X(TH_HDTREF, "thermal.h_dtref", "K", 70.0f, 1.0f, 300.0f, 0,               \
      "wire-to-room difference at which h = thermal.h")

#define PLANT_PARAM_ENUM(id, key, unit, def, lo, hi, integer, help) PL_P_##id,
typedef enum { PLANT_PARAM_TABLE(PLANT_PARAM_ENUM) PL_P_COUNT } plant_param_id_t;
#undef PLANT_PARAM_ENUM

typedef struct {
    float v[PL_P_COUNT];
} plant_params_t;

extern const prm_def_t plant_param_defs[PL_P_COUNT];

void plant_params_defaults(plant_params_t *p);

/* Check every value and the set's consistency; on error *bad_key names the
 * offending row. */
prm_err_t plant_params_validate(const plant_params_t *p, int *bad_key);

#endif
