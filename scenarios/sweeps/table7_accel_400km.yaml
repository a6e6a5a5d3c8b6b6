# Seed 000, Table 7: thrust-acceleration knowledge-error variations on the
# Phase 2b 400-km case (maneuvers of 6-11 m/s).
# Baseline = 10 % of Table 6's 1-sigma values; each variation raises one parameter to its Table 6
# 1-sigma (the actual value used, not sampled), "all" raises every one. Every case sets all six
# parameters explicitly (nodes/roles/gnc_averager/accelerometer.py AccelerometerParams field names), so the
# result does not depend on the base scenario's accelerometer section.
name: table7_accel_400km
base: ../phase2b_400km.yaml
seed: 1
spacecraft: mms1
cases:
  - name: baseline
    set:
      accelerometer:
        direction_bias_fm_deg: 0.0681
        direction_bias_ar_deg: 0.0447
        magnitude_bias_ug: 0.15
        magnitude_drift_um_s_sqrt_s: 2.25
        scale_factor_percent: 0.001625
        temperature_bias_ug_per_c: 0.3
  - name: direction_bias_fm
    set:
      accelerometer:
        direction_bias_fm_deg: 0.681
        direction_bias_ar_deg: 0.0447
        magnitude_bias_ug: 0.15
        magnitude_drift_um_s_sqrt_s: 2.25
        scale_factor_percent: 0.001625
        temperature_bias_ug_per_c: 0.3
  - name: direction_bias_ar
    set:
      accelerometer:
        direction_bias_fm_deg: 0.0681
        direction_bias_ar_deg: 0.447
        magnitude_bias_ug: 0.15
        magnitude_drift_um_s_sqrt_s: 2.25
        scale_factor_percent: 0.001625
        temperature_bias_ug_per_c: 0.3
  - name: magnitude_bias
    set:
      accelerometer:
        direction_bias_fm_deg: 0.0681
        direction_bias_ar_deg: 0.0447
        magnitude_bias_ug: 1.5
        magnitude_drift_um_s_sqrt_s: 2.25
        scale_factor_percent: 0.001625
        temperature_bias_ug_per_c: 0.3
  - name: magnitude_drift
    set:
      accelerometer:
        direction_bias_fm_deg: 0.0681
        direction_bias_ar_deg: 0.0447
        magnitude_bias_ug: 0.15
        magnitude_drift_um_s_sqrt_s: 22.5
        scale_factor_percent: 0.001625
        temperature_bias_ug_per_c: 0.3
  - name: scale_factor
    set:
      accelerometer:
        direction_bias_fm_deg: 0.0681
        direction_bias_ar_deg: 0.0447
        magnitude_bias_ug: 0.15
        magnitude_drift_um_s_sqrt_s: 2.25
        scale_factor_percent: 0.01625
        temperature_bias_ug_per_c: 0.3
  - name: temperature
    set:
      accelerometer:
        direction_bias_fm_deg: 0.0681
        direction_bias_ar_deg: 0.0447
        magnitude_bias_ug: 0.15
        magnitude_drift_um_s_sqrt_s: 2.25
        scale_factor_percent: 0.001625
        temperature_bias_ug_per_c: 3.0
  - name: all
    set:
      accelerometer:
        direction_bias_fm_deg: 0.681
        direction_bias_ar_deg: 0.447
        magnitude_bias_ug: 1.5
        magnitude_drift_um_s_sqrt_s: 22.5
        scale_factor_percent: 0.01625
        temperature_bias_ug_per_c: 3.0
